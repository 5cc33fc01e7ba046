#include "sim/mujoco/mjcf_writer.h"

#include <tinyxml2.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <set>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

constexpr const char* kGroundName = "rfb_ground";

// Shortest text that reads back to the same double (so the compiled model sees the exact values).
std::string Num(double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, end);
}

std::string Nums(std::initializer_list<double> values) {
  std::string out;
  for (double v : values) {
    if (!out.empty()) out += ' ';
    out += Num(v);
  }
  return out;
}

std::string Five(const double (&v)[5]) { return Nums({v[0], v[1], v[2], v[3], v[4]}); }
std::string VecText(const Vec3& v) { return Nums({v.x(), v.y(), v.z()}); }
std::string QuatText(const Quat& q) { return Nums({q.w(), q.x(), q.y(), q.z()}); }

[[noreturn]] void Fail(const SourceLocation& where, const std::string& message) {
  ThrowInputError(where.file, where.line, message);
}

const char* MujocoIntegrator(Integrator integrator) {
  switch (integrator) {
    case Integrator::kEuler: return "Euler";
    case Integrator::kRK4: return "RK4";
    // libmujoco 2.2.2 has no implicitfast; implicit differs from it only by also linearising
    // the Coriolis/centrifugal forces.
    case Integrator::kImplicit:
    case Integrator::kImplicitFast: return "implicit";
  }
  return "Euler";
}

const char* MujocoJointType(JointType type) {
  switch (type) {
    case JointType::kFree: return "free";
    case JointType::kBall: return "ball";
    case JointType::kSlide: return "slide";
    case JointType::kHinge: return "hinge";
  }
  return "hinge";
}

// Binary STL of a mesh's triangles (80-byte header, count, 50 bytes per triangle).
std::string BinaryStl(const Mesh& mesh) {
  std::string bytes(80, '\0');
  std::memcpy(bytes.data(), "rfb mesh", 8);  // must not start with "solid" (ASCII STL marker)
  const auto count = static_cast<uint32_t>(mesh.faces.size());
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (const Eigen::Vector3i& face : mesh.faces) {
    float record[12];
    const Eigen::Vector3f& a = mesh.vertices[face[0]];
    const Eigen::Vector3f& b = mesh.vertices[face[1]];
    const Eigen::Vector3f& c = mesh.vertices[face[2]];
    Eigen::Vector3f normal = (b - a).cross(c - a);
    if (normal.norm() > 0.0f) normal.normalize();
    const Eigen::Vector3f* points[4] = {&normal, &a, &b, &c};
    for (int p = 0; p < 4; ++p)
      for (int k = 0; k < 3; ++k) record[3 * p + k] = (*points[p])[k];
    bytes.append(reinterpret_cast<const char*>(record), sizeof(record));
    bytes.append(2, '\0');  // attribute byte count
  }
  return bytes;
}

void CheckMesh(const RobotModel& model, int index) {
  const Mesh& mesh = model.meshes[index];
  if (mesh.vertices.size() < 4) Fail(mesh.source, "mesh '" + mesh.name + "' needs at least 4 vertices for MuJoCo");
  for (const Eigen::Vector3f& v : mesh.vertices)
    if (!v.allFinite()) Fail(mesh.source, "mesh '" + mesh.name + "' has a non-finite vertex");
  const int n = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& f : mesh.faces)
    if (f.minCoeff() < 0 || f.maxCoeff() >= n) Fail(mesh.source, "mesh '" + mesh.name + "' has a face index out of range");
}

class Writer {
 public:
  Writer(const RobotModel& model, const MjcfWriterOptions& options) : model_(model), options_(options) {}

  MjcfDocument Write() {
    children_.assign(model_.bodies.size(), {});
    for (size_t i = 1; i < model_.bodies.size(); ++i) children_[model_.bodies[i].parent].push_back(static_cast<int>(i));
    root_with_free_joint_ = options_.fixed_base ? FreeJointRootBody(model_) : -1;
    // Every body gets a name (contact excludes refer to bodies by name): its own where it is
    // unique, a generated one otherwise.
    std::set<std::string> taken;
    body_name_.resize(model_.bodies.size());
    for (size_t i = 0; i < model_.bodies.size(); ++i) {
      const std::string& name = model_.bodies[i].name;
      if (i > 0 && !name.empty() && name.rfind("rfb_body_", 0) != 0 && taken.insert(name).second) body_name_[i] = name;
    }
    for (size_t i = 1; i < model_.bodies.size(); ++i)
      if (body_name_[i].empty()) body_name_[i] = "rfb_body_" + std::to_string(i);
    body_name_[0] = "world";

    out_.OpenElement("mujoco");
    out_.PushAttribute("model", model_.name.empty() ? "rfb_model" : model_.name.c_str());
    WriteCompilerAndOptions();
    WriteAssets();
    out_.OpenElement("worldbody");
    doc_.body_of_mj_body.push_back(0);
    if (options_.ground_plane) WriteGround();
    WriteBodyContents(0);
    for (int child : children_[0]) WriteBody(child);
    out_.CloseElement();  // worldbody
    WriteContactExcludes();
    out_.CloseElement();  // mujoco
    doc_.xml = out_.CStr();
    return std::move(doc_);
  }

 private:
  bool KeepGeom(const Geom& g) const {
    if (g.body == 0 && g.type == GeomType::kPlane) return false;  // the options decide the ground
    if (options_.collision_geoms_only && !g.collides()) return false;
    return true;
  }

  void WriteCompilerAndOptions() {
    out_.OpenElement("compiler");
    out_.PushAttribute("angle", "radian");
    out_.PushAttribute("inertiafromgeom", "false");  // every body carries its explicit inertial
    out_.PushAttribute("balanceinertia", "false");
    out_.PushAttribute("boundmass", "0");
    out_.PushAttribute("boundinertia", "0");
    out_.PushAttribute("autolimits", "false");
    out_.CloseElement();

    const double timestep = options_.timestep > 0.0 ? options_.timestep : model_.options.timestep;
    if (!(timestep > 0.0)) throw InputError(model_.source_file + ": timestep must be positive");
    const Vec3 gravity = options_.gravity ? model_.options.gravity : Vec3::Zero();
    out_.OpenElement("option");
    out_.PushAttribute("timestep", Num(timestep).c_str());
    out_.PushAttribute("gravity", VecText(gravity).c_str());
    out_.PushAttribute("integrator", MujocoIntegrator(model_.options.integrator));
    out_.PushAttribute("iterations", std::to_string(std::max(1, model_.options.iterations)).c_str());
    out_.PushAttribute("cone", model_.options.cone == FrictionCone::kElliptic ? "elliptic" : "pyramidal");
    out_.PushAttribute("impratio", Num(model_.options.impratio).c_str());
    out_.OpenElement("flag");
    out_.PushAttribute("energy", "enable");
    out_.CloseElement();
    out_.CloseElement();

    // libmujoco 2.2.2 preallocates contacts and constraint rows (and sizes its stack from
    // njmax squared). Size them from the geometry: a fallen G1 makes well under 4 contacts per
    // collision geom; the simulator reports an overflow instead of dropping contacts silently.
    int colliding = 0, rows_per_contact = 4;  // pyramidal condim 3
    for (const Geom& g : model_.geoms) {
      if (!KeepGeom(g) || !g.collides()) continue;
      ++colliding;
      rows_per_contact = std::max(rows_per_contact, g.condim <= 1 ? 1 : 2 * (g.condim - 1));
    }
    const int nconmax = 100 + 4 * colliding;
    const int njmax = rows_per_contact * nconmax + 2 * static_cast<int>(model_.joints.size()) + 50;
    out_.OpenElement("size");
    out_.PushAttribute("nconmax", std::to_string(nconmax).c_str());
    out_.PushAttribute("njmax", std::to_string(njmax).c_str());
    out_.CloseElement();
  }

  void WriteAssets() {
    std::vector<bool> used(model_.meshes.size(), false);
    for (const Geom& g : model_.geoms) {
      if (!KeepGeom(g) || g.type != GeomType::kMesh) continue;
      if (g.mesh < 0 || g.mesh >= static_cast<int>(model_.meshes.size()))
        Fail(g.source, "geom '" + g.name + "' refers to a missing mesh");
      used[g.mesh] = true;
    }
    bool any = false;
    for (bool u : used) any = any || u;
    if (!any) return;
    out_.OpenElement("asset");
    for (size_t i = 0; i < model_.meshes.size(); ++i) {
      if (!used[i]) continue;
      CheckMesh(model_, static_cast<int>(i));
      const Mesh& mesh = model_.meshes[i];
      out_.OpenElement("mesh");
      out_.PushAttribute("name", MeshName(static_cast<int>(i)).c_str());
      if (!mesh.faces.empty()) {
        const std::string file = MeshName(static_cast<int>(i)) + ".stl";
        out_.PushAttribute("file", file.c_str());
        doc_.assets.emplace_back(file, BinaryStl(mesh));
      } else {  // a point cloud: MuJoCo takes its convex hull
        std::string vertices;
        for (const Eigen::Vector3f& v : mesh.vertices) {
          if (!vertices.empty()) vertices += ' ';
          vertices += Nums({v.x(), v.y(), v.z()});
        }
        out_.PushAttribute("vertex", vertices.c_str());
      }
      out_.CloseElement();
    }
    out_.CloseElement();
  }

  void WriteContactExcludes() {
    if (model_.contact_excludes.empty()) return;
    out_.OpenElement("contact");
    for (const ContactExclude& e : model_.contact_excludes) {
      const int n = static_cast<int>(model_.bodies.size());
      if (e.body1 < 0 || e.body1 >= n || e.body2 < 0 || e.body2 >= n) Fail(e.source, "contact exclude refers to a missing body");
      out_.OpenElement("exclude");
      out_.PushAttribute("body1", body_name_[e.body1].c_str());
      out_.PushAttribute("body2", body_name_[e.body2].c_str());
      out_.CloseElement();
    }
    out_.CloseElement();
  }

  static std::string MeshName(int index) { return "rfb_mesh_" + std::to_string(index); }

  void WriteGround() {
    out_.OpenElement("geom");
    out_.PushAttribute("name", kGroundName);
    out_.PushAttribute("type", "plane");
    out_.PushAttribute("size", "0 0 1");
    out_.PushAttribute("friction", Nums({options_.ground_friction, 0.005, 0.0001}).c_str());
    out_.PushAttribute("condim", "3");
    // With self-collision off, robot geoms use contype 0 / conaffinity 2 and meet only this plane.
    out_.PushAttribute("contype", options_.self_collision ? "1" : "2");
    out_.PushAttribute("conaffinity", options_.self_collision ? "1" : "0");
    out_.CloseElement();
    doc_.ground_mj_geom = static_cast<int>(doc_.geom_of_mj_geom.size());
    doc_.geom_of_mj_geom.push_back(-1);
  }

  // A name only where it is non-empty and not yet taken by an element of the same kind.
  void PushName(const std::string& name, std::set<std::string>& taken) {
    if (name.empty() || name == kGroundName || !taken.insert(name).second) return;
    out_.PushAttribute("name", name.c_str());
  }

  void WriteBody(int index) {
    const Body& body = model_.bodies[index];
    if (body.mocap) Fail(body.source, "body '" + body.name + "': mocap bodies are not simulated by the MuJoCo backend");
    out_.OpenElement("body");
    out_.PushAttribute("name", body_name_[index].c_str());
    out_.PushAttribute("pos", VecText(body.pos).c_str());
    out_.PushAttribute("quat", QuatText(body.quat).c_str());
    doc_.body_of_mj_body.push_back(index);
    if (body.inertial.mass > 0.0) {
      const Inertial& in = body.inertial;
      out_.OpenElement("inertial");
      out_.PushAttribute("pos", VecText(in.com).c_str());
      out_.PushAttribute("mass", Num(in.mass).c_str());
      const Mat3& I = in.inertia;
      out_.PushAttribute("fullinertia", Nums({I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)}).c_str());
      out_.CloseElement();
    }
    for (int j : body.joints) WriteJoint(j, index);
    WriteBodyContents(index);
    for (int child : children_[index]) WriteBody(child);
    out_.CloseElement();
  }

  void WriteJoint(int index, int body) {
    const Joint& j = model_.joints[index];
    if (j.type == JointType::kFree && body == root_with_free_joint_) return;  // welded (fixed base)
    if (j.type == JointType::kFree && model_.bodies[body].parent != 0)
      Fail(j.source, "joint '" + j.name + "': a free joint must belong to a child of the world body");
    out_.OpenElement("joint");
    PushName(j.name, joint_names_);
    out_.PushAttribute("type", MujocoJointType(j.type));
    if (j.type != JointType::kFree) {
      out_.PushAttribute("pos", VecText(j.pos).c_str());
      if (j.type != JointType::kBall) out_.PushAttribute("axis", VecText(j.axis).c_str());
      out_.PushAttribute("limited", j.limited ? "true" : "false");
      if (j.limited) out_.PushAttribute("range", Nums({j.range[0], j.range[1]}).c_str());
      if (j.type == JointType::kHinge || j.type == JointType::kSlide) {
        out_.PushAttribute("ref", Num(j.ref).c_str());
        out_.PushAttribute("stiffness", Num(j.stiffness).c_str());
        out_.PushAttribute("springref", Num(j.springref).c_str());
      }
    } else {
      out_.PushAttribute("limited", "false");
    }
    if (j.type != JointType::kFree) {
      out_.PushAttribute("margin", Num(j.margin).c_str());
      out_.PushAttribute("solreflimit", Nums({j.solref_limit[0], j.solref_limit[1]}).c_str());
      out_.PushAttribute("solimplimit", Five(j.solimp_limit).c_str());
    }
    out_.PushAttribute("solreffriction", Nums({j.solref_friction[0], j.solref_friction[1]}).c_str());
    out_.PushAttribute("solimpfriction", Five(j.solimp_friction).c_str());
    out_.PushAttribute("armature", Num(j.armature).c_str());
    out_.PushAttribute("damping", Num(j.damping).c_str());
    out_.PushAttribute("frictionloss", Num(j.frictionloss).c_str());
    out_.CloseElement();
    doc_.joint_of_mj_joint.push_back(index);
  }

  void WriteBodyContents(int body) {
    for (int g : model_.bodies[body].geoms)
      if (KeepGeom(model_.geoms[g])) WriteGeom(g);
    for (int s : model_.bodies[body].sites) WriteSite(s);
  }

  void WriteGeom(int index) {
    const Geom& g = model_.geoms[index];
    out_.OpenElement("geom");
    PushName(g.name, geom_names_);
    out_.PushAttribute("type", ToString(g.type));
    switch (g.type) {
      case GeomType::kSphere: out_.PushAttribute("size", Num(g.size[0]).c_str()); break;
      case GeomType::kCapsule:
      case GeomType::kCylinder: out_.PushAttribute("size", Nums({g.size[0], g.size[1]}).c_str()); break;
      case GeomType::kMesh: out_.PushAttribute("mesh", MeshName(g.mesh).c_str()); break;
      default: out_.PushAttribute("size", VecText(g.size).c_str());
    }
    out_.PushAttribute("pos", VecText(g.pos).c_str());
    out_.PushAttribute("quat", QuatText(g.quat).c_str());
    int contype = g.contype, conaffinity = g.conaffinity;
    if (!options_.self_collision) {
      // Keep exactly the ground pairs the model allows against a contype = conaffinity = 1 plane.
      const bool meets_ground = (g.contype & 1) != 0 || (g.conaffinity & 1) != 0;
      contype = 0;
      conaffinity = meets_ground ? 2 : 0;
    }
    out_.PushAttribute("contype", std::to_string(contype).c_str());
    out_.PushAttribute("conaffinity", std::to_string(conaffinity).c_str());
    out_.PushAttribute("condim", std::to_string(g.condim).c_str());
    out_.PushAttribute("friction", VecText(g.friction).c_str());
    out_.PushAttribute("priority", std::to_string(g.priority).c_str());
    out_.PushAttribute("margin", Num(g.margin).c_str());
    out_.PushAttribute("gap", Num(g.gap).c_str());
    out_.PushAttribute("solref", Nums({g.solref[0], g.solref[1]}).c_str());
    out_.PushAttribute("solimp", Five(g.solimp).c_str());
    out_.PushAttribute("solmix", Num(g.solmix).c_str());
    out_.PushAttribute("group", std::to_string(g.group).c_str());
    out_.PushAttribute("rgba", Nums({g.rgba[0], g.rgba[1], g.rgba[2], g.rgba[3]}).c_str());
    out_.CloseElement();
    doc_.geom_of_mj_geom.push_back(index);
  }

  void WriteSite(int index) {
    const Site& s = model_.sites[index];
    out_.OpenElement("site");
    PushName(s.name, site_names_);
    out_.PushAttribute("pos", VecText(s.pos).c_str());
    out_.PushAttribute("quat", QuatText(s.quat).c_str());
    out_.PushAttribute("size", VecText(s.size).c_str());
    out_.CloseElement();
  }

  const RobotModel& model_;
  const MjcfWriterOptions& options_;
  std::vector<std::vector<int>> children_;
  int root_with_free_joint_ = -1;
  tinyxml2::XMLPrinter out_;
  MjcfDocument doc_;
  std::vector<std::string> body_name_;
  std::set<std::string> joint_names_, geom_names_, site_names_;
};

}  // namespace

int FreeJointRootBody(const RobotModel& model) {
  for (const Joint& j : model.joints)
    if (j.type == JointType::kFree) return j.body;
  return -1;
}

MjcfDocument WriteMjcf(const RobotModel& model, const MjcfWriterOptions& options) {
  if (model.bodies.empty()) throw InputError(model.source_file + ": model has no world body");
  return Writer(model, options).Write();
}

void WriteMjcfToDirectory(const MjcfDocument& document, const std::string& directory) {
  std::filesystem::create_directories(directory);
  for (const auto& [name, bytes] : document.assets) WriteFileAtomically(directory + "/" + name, bytes);
  WriteFileAtomically(directory + "/model.xml", document.xml);
}

}  // namespace rfb::sim
