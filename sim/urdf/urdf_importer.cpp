#include "sim/urdf/urdf_importer.h"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "sim/mesh/mesh.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::sim {

namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

constexpr double kMinValue = 1e-15;       // MuJoCo's mjMINVAL
constexpr double kDefaultDensity = 1000;  // MuJoCo's default geom density, kg/m^3
constexpr double kPi = 3.14159265358979323846;

struct Pose {
  Vec3 pos = Vec3::Zero();
  Quat quat = Quat::Identity();
  Pose operator*(const Pose& child) const { return {pos + quat * child.pos, quat * child.quat}; }
};

Pose FromUrdf(const urdf::Pose& p) {
  Pose out;
  out.pos = Vec3(p.position.x, p.position.y, p.position.z);
  out.quat = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized();
  return out;
}

// Mass properties in some frame: mass, COM, inertia about the COM.
Inertial Transformed(const Inertial& in, const Pose& frame) {
  Inertial out;
  out.mass = in.mass;
  out.com = frame.pos + frame.quat * in.com;
  const Mat3 R = frame.quat.toRotationMatrix();
  out.inertia = R * in.inertia * R.transpose();
  return out;
}

// Two sets of mass properties in the same frame, combined (parallel-axis theorem), as MuJoCo's
// fusestatic and inertia-from-geoms do.
Inertial Combined(const Inertial& a, const Inertial& b) {
  Inertial out;
  out.mass = a.mass + b.mass;
  if (out.mass < kMinValue) return Inertial{};
  out.com = (a.mass * a.com + b.mass * b.com) / out.mass;
  for (const Inertial* part : {&a, &b}) {
    const Vec3 d = part->com - out.com;
    out.inertia += part->inertia + part->mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  return out;
}

// The URDF's <mujoco><compiler> settings that matter here, with MuJoCo's URDF defaults.
struct CompilerSettings {
  std::string meshdir;
  bool discardvisual = true;
  bool fusestatic = true;
  bool strippath = true;
  bool exactmeshinertia = false;
  enum class FromGeom { kAuto, kTrue, kFalse } inertiafromgeom = FromGeom::kAuto;
};

class UrdfImporter {
 public:
  UrdfImporter(const std::string& xml, const std::string& path, const UrdfOptions& options)
      : xml_(xml), path_(path), options_(options) {
    dir_ = fs::absolute(path).parent_path();
  }

  RobotModel Run() {
    if (doc_.Parse(xml_.c_str()) != tinyxml2::XML_SUCCESS)
      ThrowInputError(path_, doc_.ErrorLineNum(), std::string("malformed XML: ") + doc_.ErrorStr());
    root_ = doc_.RootElement();
    if (!root_ || std::strcmp(root_->Name(), "robot") != 0)
      ThrowInputError(path_, root_ ? root_->GetLineNum() : 0, "expected a <robot> root element (URDF)");
    model_.source_file = path_;
    if (const char* name = root_->Attribute("name")) model_.name = name;
    ReadMujocoExtension();
    IndexElements();
    ParseWithUrdfdom();
    ReadMaterials();
    model_.bodies.resize(1);
    model_.bodies[0].name = "world";
    model_.bodies[0].source = {path_, root_->GetLineNum()};
    for (const std::string& root : roots_) {
      if (root == "world") {
        EmitStatic(root, 0, Pose{});
      } else {
        Emit(root, 0, Pose{}, options_.floating_base ? JointKind::kRootFree : JointKind::kNone);
      }
    }
    CheckMovingBodies();
    model_.Finalize();
    return std::move(model_);
  }

 private:
  enum class JointKind { kNone, kFromUrdf, kRootFree };

  [[noreturn]] void Fail(const XMLElement* e, const std::string& message) const {
    ThrowInputError(path_, e ? e->GetLineNum() : 0, message);
  }
  void Warn(const XMLElement* e, const std::string& message) {
    model_.warnings.push_back({{path_, e ? e->GetLineNum() : 0}, message});
  }
  SourceLocation Where(const XMLElement* e) const { return {path_, e ? e->GetLineNum() : 0}; }

  // Checks that an attribute holds exactly `count` finite numbers (URDF numbers are checked here,
  // so that errors name the line; urdfdom only reports that parsing failed).
  std::vector<double> Numbers(const XMLElement* e, const char* attribute, int count, bool required) const {
    std::vector<double> values;
    const char* text = e->Attribute(attribute);
    if (!text) {
      if (required) Fail(e, std::string("<") + e->Name() + "> needs attribute '" + attribute + "'");
      return values;
    }
    std::istringstream in(text);
    std::string token;
    while (in >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v))
        Fail(e, std::string("attribute '") + attribute + "' of <" + e->Name() + ">: '" + token +
                    "' is not a finite number");
      values.push_back(v);
    }
    if (static_cast<int>(values.size()) != count)
      Fail(e, std::string("attribute '") + attribute + "' of <" + e->Name() + "> needs " + std::to_string(count) +
                  " number" + (count > 1 ? "s" : "") + ", got " + std::to_string(values.size()));
    return values;
  }

  bool ReadBool(const XMLElement* e, const char* attribute, bool fallback) const {
    const char* text = e->Attribute(attribute);
    if (!text) return fallback;
    if (std::strcmp(text, "true") == 0) return true;
    if (std::strcmp(text, "false") == 0) return false;
    Fail(e, std::string("attribute '") + attribute + "' must be \"true\" or \"false\"");
  }

  void ReadMujocoExtension() {
    const XMLElement* mujoco = root_->FirstChildElement("mujoco");
    if (!mujoco) return;
    for (const XMLElement* e = mujoco->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "compiler") {
        for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
          const std::string name = a->Name();
          if (name == "meshdir") compiler_.meshdir = a->Value();
          else if (name == "discardvisual") compiler_.discardvisual = ReadBool(e, "discardvisual", true);
          else if (name == "fusestatic") compiler_.fusestatic = ReadBool(e, "fusestatic", true);
          else if (name == "strippath") compiler_.strippath = ReadBool(e, "strippath", true);
          else if (name == "exactmeshinertia") compiler_.exactmeshinertia = ReadBool(e, "exactmeshinertia", false);
          else if (name == "inertiafromgeom") {
            const std::string v = a->Value();
            if (v == "auto") compiler_.inertiafromgeom = CompilerSettings::FromGeom::kAuto;
            else if (v == "true") compiler_.inertiafromgeom = CompilerSettings::FromGeom::kTrue;
            else if (v == "false") compiler_.inertiafromgeom = CompilerSettings::FromGeom::kFalse;
            else Fail(e, "inertiafromgeom must be auto, true or false");
          } else if (name == "angle" || name == "texturedir" || name == "convexhull" || name == "eulerseq") {
            // URDF angles are always radians and rpy; the others do not change the physics here.
          } else if (name == "boundmass" || name == "boundinertia" || name == "settotalmass" ||
                     name == "balanceinertia" || name == "coordinate" || name == "autolimits" ||
                     name == "inertiagrouprange" || name == "fitaabb") {
            const std::string v = a->Value();
            if (v != "0" && v != "false" && v != "local" && v != "true" && v != "-1" && v != "0 5")
              Fail(e, "compiler attribute '" + name + "' is not supported by the URDF importer");
            if ((name == "balanceinertia" && v == "true") || (name == "coordinate" && v != "local"))
              Fail(e, "compiler attribute '" + name + "=\"" + v + "\"' is not supported by the URDF importer");
          } else {
            Warn(e, "compiler attribute '" + name + "' ignored");
          }
        }
      } else if (tag == "option") {
        for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
          const std::string name = a->Name();
          if (name == "timestep") {
            model_.options.timestep = Numbers(e, "timestep", 1, true)[0];
            if (!(model_.options.timestep > 0)) Fail(e, "timestep must be positive");
          } else if (name == "gravity") {
            const auto g = Numbers(e, "gravity", 3, true);
            model_.options.gravity = Vec3(g[0], g[1], g[2]);
          } else if (name == "iterations") {
            model_.options.iterations = static_cast<int>(Numbers(e, "iterations", 1, true)[0]);
          } else if (name == "integrator") {
            const std::string v = a->Value();
            if (v == "Euler") model_.options.integrator = Integrator::kEuler;
            else if (v == "RK4") model_.options.integrator = Integrator::kRK4;
            else if (v == "implicit") model_.options.integrator = Integrator::kImplicit;
            else if (v == "implicitfast") model_.options.integrator = Integrator::kImplicitFast;
            else Fail(e, "integrator must be Euler, RK4, implicit or implicitfast");
          } else {
            Warn(e, "option attribute '" + name + "' ignored");
          }
        }
      } else {
        Warn(e, "<mujoco> element <" + tag + "> ignored");
      }
    }
  }

  void IndexElements() {
    for (const XMLElement* e = root_->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "link") {
        const char* name = e->Attribute("name");
        if (!name || !*name) Fail(e, "<link> needs a name");
        if (link_elements_.count(name)) Fail(e, std::string("link '") + name + "' is defined twice");
        link_elements_[name] = e;
        link_order_.push_back(name);
      }
    }
    for (const XMLElement* e = root_->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
      const char* name = e->Attribute("name");
      if (!name || !*name) Fail(e, "<joint> needs a name");
      if (joint_elements_.count(name)) Fail(e, std::string("joint '") + name + "' is defined twice");
      static const std::set<std::string> kTypes = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"};
      const char* type = e->Attribute("type");
      if (!type || !kTypes.count(type))
        Fail(e, std::string("joint '") + name + "': type must be one of revolute, continuous, prismatic, fixed, floating, planar");
      const XMLElement* parent = e->FirstChildElement("parent");
      const XMLElement* child = e->FirstChildElement("child");
      if (!parent || !parent->Attribute("link")) Fail(e, std::string("joint '") + name + "' needs <parent link=\"...\"/>");
      if (!child || !child->Attribute("link")) Fail(e, std::string("joint '") + name + "' needs <child link=\"...\"/>");
      const std::string parent_link = parent->Attribute("link"), child_link = child->Attribute("link");
      if (!link_elements_.count(parent_link)) Fail(parent, "joint '" + std::string(name) + "': no link named '" + parent_link + "'");
      if (!link_elements_.count(child_link)) Fail(child, "joint '" + std::string(name) + "': no link named '" + child_link + "'");
      if (parent_joint_of_.count(child_link)) Fail(e, "link '" + child_link + "' has two parent joints");
      if (const XMLElement* origin = e->FirstChildElement("origin")) {
        Numbers(origin, "xyz", 3, false);
        Numbers(origin, "rpy", 3, false);
      }
      if (const XMLElement* axis = e->FirstChildElement("axis")) {
        const auto xyz = Numbers(axis, "xyz", 3, false);
        if (!xyz.empty() && Vec3(xyz[0], xyz[1], xyz[2]).norm() < 1e-12)
          Fail(axis, std::string("joint '") + name + "' has a zero-length axis");
      }
      const XMLElement* limit = e->FirstChildElement("limit");
      if (limit)
        for (const char* a : {"lower", "upper", "effort", "velocity"}) Numbers(limit, a, 1, false);
      if ((std::strcmp(type, "revolute") == 0 || std::strcmp(type, "prismatic") == 0) &&
          (!limit || !limit->Attribute("effort") || !limit->Attribute("velocity")))
        Fail(limit ? limit : e, std::string("joint '") + name + "' (" + type +
                                    ") needs <limit effort=\"...\" velocity=\"...\"/> (URDF requires it)");
      if (const XMLElement* dynamics = e->FirstChildElement("dynamics"))
        for (const char* a : {"damping", "friction"}) Numbers(dynamics, a, 1, false);
      if (e->FirstChildElement("mimic"))
        Warn(e->FirstChildElement("mimic"), std::string("joint '") + name + "': <mimic> ignored (as MuJoCo does)");
      joint_elements_[name] = e;
      parent_joint_of_[child_link] = name;
      children_of_[parent_link].push_back(child_link);
    }
    for (const std::string& link : link_order_) {
      if (!parent_joint_of_.count(link)) roots_.push_back(link);
      const XMLElement* e = link_elements_[link];
      if (const XMLElement* inertial = e->FirstChildElement("inertial")) {
        if (const XMLElement* origin = inertial->FirstChildElement("origin")) {
          Numbers(origin, "xyz", 3, false);
          Numbers(origin, "rpy", 3, false);
        }
        const XMLElement* mass = inertial->FirstChildElement("mass");
        if (!mass) Fail(inertial, "link '" + link + "': <inertial> needs <mass value=\"...\"/>");
        if (Numbers(mass, "value", 1, true)[0] < 0) Fail(mass, "link '" + link + "': negative mass");
        const XMLElement* inertia = inertial->FirstChildElement("inertia");
        if (!inertia) Fail(inertial, "link '" + link + "': <inertial> needs <inertia .../>");
        for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) Numbers(inertia, a, 1, true);
      }
      for (const XMLElement* g = e->FirstChildElement(); g; g = g->NextSiblingElement()) {
        const std::string tag = g->Name();
        if (tag != "visual" && tag != "collision") continue;
        if (const XMLElement* origin = g->FirstChildElement("origin")) {
          Numbers(origin, "xyz", 3, false);
          Numbers(origin, "rpy", 3, false);
        }
        const XMLElement* geometry = g->FirstChildElement("geometry");
        if (!geometry || !geometry->FirstChildElement())
          Fail(g, "link '" + link + "': <" + tag + "> needs a <geometry> with a shape");
        const XMLElement* shape = geometry->FirstChildElement();
        const std::string kind = shape->Name();
        if (kind == "box") Numbers(shape, "size", 3, true);
        else if (kind == "sphere") Numbers(shape, "radius", 1, true);
        else if (kind == "cylinder") {
          Numbers(shape, "radius", 1, true);
          Numbers(shape, "length", 1, true);
        } else if (kind == "mesh") {
          if (!shape->Attribute("filename")) Fail(shape, "<mesh> needs a filename");
          Numbers(shape, "scale", 3, false);
        } else {
          Fail(shape, "link '" + link + "': unknown geometry <" + kind + "> (expected box, sphere, cylinder or mesh)");
        }
      }
    }
    if (roots_.empty()) Fail(root_, "no root link: every link has a parent joint (a cycle)");
    if (options_.floating_base && roots_.size() == 1 && roots_[0] == "world")
      Fail(link_elements_["world"], "floating_base: the root link is 'world', which is welded to the world by definition");
  }

  void ParseWithUrdfdom() {
    // urdfdom reports problems through console_bridge; the exception below carries the message.
    const console_bridge::LogLevel saved = console_bridge::getLogLevel();
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
    urdf_ = urdf::parseURDF(xml_);
    console_bridge::setLogLevel(saved);
    if (!urdf_) throw InputError(path_ + ": urdfdom could not build a model from this URDF (check link/joint structure: one root, no cycles, limits on revolute and prismatic joints)");
  }

  void ReadMaterials() {
    // MuJoCo looks materials up by name anywhere in the file; the first with a color wins.
    std::function<void(const XMLElement*)> visit = [&](const XMLElement* e) {
      if (std::strcmp(e->Name(), "material") == 0)
        if (const char* name = e->Attribute("name"); name && !material_rgba_.count(name))
          if (const XMLElement* color = e->FirstChildElement("color"))
            if (color->Attribute("rgba")) {
              const auto c = Numbers(color, "rgba", 4, true);
              material_rgba_[name] = Eigen::Vector4d(c[0], c[1], c[2], c[3]);
            }
      for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) visit(c);
    };
    visit(root_);
  }

  // The link's geoms in its own frame, in document order (visual and collision interleaved).
  std::vector<Geom> LinkGeoms(const std::string& link_name) {
    std::vector<Geom> geoms;
    const XMLElement* e = link_elements_.at(link_name);
    std::optional<Eigen::Vector4d> rgba;
    for (const XMLElement* g = e->FirstChildElement(); g; g = g->NextSiblingElement()) {
      const std::string tag = g->Name();
      if (tag != "visual" && tag != "collision") continue;
      const bool collision = tag == "collision";
      if (!collision) {
        if (const XMLElement* material = g->FirstChildElement("material")) {
          if (const XMLElement* color = material->FirstChildElement("color")) {
            const auto c = Numbers(color, "rgba", 4, true);
            rgba = Eigen::Vector4d(c[0], c[1], c[2], c[3]);
          } else if (const char* name = material->Attribute("name")) {
            if (auto it = material_rgba_.find(name); it != material_rgba_.end()) rgba = it->second;
          }
        }
        if (compiler_.discardvisual) continue;
      }
      Geom geom;
      geom.source = Where(g);
      // geom.name stays empty: MuJoCo 2.2.2 leaves URDF geoms unnamed.
      if (collision) {
        geom.contype = 1;
        geom.conaffinity = 1;
        geom.group = 0;
        geom.density = kDefaultDensity;
      } else {
        geom.contype = 0;
        geom.conaffinity = 0;
        geom.group = 1;
        geom.density = 0;
      }
      if (rgba) geom.rgba = *rgba;
      Pose pose;
      if (const XMLElement* origin = g->FirstChildElement("origin")) pose = OriginPose(origin);
      const XMLElement* shape = g->FirstChildElement("geometry")->FirstChildElement();
      const std::string kind = shape->Name();
      if (kind == "box") {
        const auto s = Numbers(shape, "size", 3, true);
        geom.type = GeomType::kBox;
        geom.size = Vec3(s[0], s[1], s[2]) / 2;  // MuJoCo uses half sizes
      } else if (kind == "sphere") {
        geom.type = GeomType::kSphere;
        geom.size = Vec3(Numbers(shape, "radius", 1, true)[0], 0, 0);
      } else if (kind == "cylinder") {
        geom.type = GeomType::kCylinder;
        geom.size = Vec3(Numbers(shape, "radius", 1, true)[0], Numbers(shape, "length", 1, true)[0] / 2, 0);
      } else {
        geom.type = GeomType::kMesh;
        auto scale = Numbers(shape, "scale", 3, false);
        const Vec3 mesh_scale = scale.empty() ? Vec3::Ones() : Vec3(scale[0], scale[1], scale[2]);
        geom.mesh = MeshIndex(shape, shape->Attribute("filename"), mesh_scale);
        const Mesh& mesh = model_.meshes[geom.mesh];
        // The geom moves with the mesh's inertial frame (see RobotModel's Mesh).
        pose = pose * Pose{mesh.frame_pos, mesh.frame_quat};
      }
      for (int k = 0; k < 3; ++k)
        if (geom.type != GeomType::kMesh && geom.size[k] < 0) Fail(shape, "negative geometry size");
      geom.pos = pose.pos;
      geom.quat = pose.quat;
      geoms.push_back(geom);
    }
    return geoms;
  }

  Pose OriginPose(const XMLElement* origin) const {
    Pose pose;
    const auto xyz = Numbers(origin, "xyz", 3, false);
    const auto rpy = Numbers(origin, "rpy", 3, false);
    if (!xyz.empty()) pose.pos = Vec3(xyz[0], xyz[1], xyz[2]);
    if (!rpy.empty()) {
      // Roll about x, then pitch about y, then yaw about z, all fixed axes.
      pose.quat = Quat(Eigen::AngleAxisd(rpy[2], Vec3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vec3::UnitY()) *
                       Eigen::AngleAxisd(rpy[0], Vec3::UnitX()));
    }
    return pose;
  }

  std::string ResolveMeshFile(const std::string& filename) const {
    std::string file = filename;
    const std::string package = "package://";
    if (file.rfind(package, 0) == 0) file = file.substr(package.size());
    else if (file.rfind("file://", 0) == 0) file = file.substr(7);
    if (compiler_.strippath) file = fs::path(file).filename().string();
    fs::path p(file);
    if (p.is_absolute()) return p.string();
    fs::path dir = compiler_.meshdir.empty() ? dir_ : (fs::path(compiler_.meshdir).is_absolute() ? fs::path(compiler_.meshdir) : dir_ / compiler_.meshdir);
    return (dir / p).lexically_normal().string();
  }

  int MeshIndex(const XMLElement* shape, const std::string& filename, const Vec3& scale) {
    const std::string resolved = ResolveMeshFile(filename);
    // MuJoCo names URDF meshes after the file (no directory, no extension); the same file with
    // another scale gets a "1" appended.
    std::string name = fs::path(filename).stem().string();
    for (;;) {
      const int existing = FindMesh(name);
      if (existing < 0) break;
      if (model_.meshes[existing].scale == scale) return existing;
      name += "1";
    }
    Mesh mesh;
    mesh.name = name;
    mesh.file = resolved;
    mesh.scale = scale;
    mesh.source = Where(shape);
    if (options_.load_meshes) {
      TriangleMesh triangles;
      try {
        auto cached = mesh_files_.find(resolved);
        if (cached == mesh_files_.end()) cached = mesh_files_.emplace(resolved, ReadMeshFile(resolved)).first;
        triangles = cached->second;
      } catch (const InputError& error) {
        Fail(shape, std::string("mesh: ") + error.what());
      }
      const MeshMassProperties props =
          CompileMesh(triangles, Vec3::Zero(), Quat::Identity(), scale,
                      compiler_.exactmeshinertia ? MeshInertiaMethod::kExact : MeshInertiaMethod::kLegacy,
                      kDefaultDensity, Where(shape).ToString() + ": mesh '" + name + "'");
      mesh.vertices = std::move(triangles.vertices);
      mesh.faces = std::move(triangles.faces);
      mesh.frame_pos = props.frame_pos;
      mesh.frame_quat = props.frame_quat;
      mesh_props_[static_cast<int>(model_.meshes.size())] = props;
    }
    model_.meshes.push_back(std::move(mesh));
    return static_cast<int>(model_.meshes.size()) - 1;
  }

  int FindMesh(const std::string& name) const {
    for (size_t i = 0; i < model_.meshes.size(); ++i)
      if (model_.meshes[i].name == name) return static_cast<int>(i);
    return -1;
  }

  // Mass properties of one geom in the link frame (MuJoCo's primitive and mesh formulas).
  Inertial GeomInertial(const Geom& g) const {
    Inertial in;
    double volume = 0;
    Vec3 principal = Vec3::Zero();  // per unit mass
    const Vec3& s = g.size;
    switch (g.type) {
      case GeomType::kSphere:
        volume = 4.0 / 3.0 * kPi * s[0] * s[0] * s[0];
        principal = Vec3::Constant(0.4 * s[0] * s[0]);
        break;
      case GeomType::kBox:
        volume = 8 * s[0] * s[1] * s[2];
        principal = Vec3(s[1] * s[1] + s[2] * s[2], s[0] * s[0] + s[2] * s[2], s[0] * s[0] + s[1] * s[1]) / 3.0;
        break;
      case GeomType::kCylinder:
        volume = kPi * s[0] * s[0] * 2 * s[1];
        principal = Vec3((3 * s[0] * s[0] + 4 * s[1] * s[1]) / 12, (3 * s[0] * s[0] + 4 * s[1] * s[1]) / 12, s[0] * s[0] / 2);
        break;
      case GeomType::kMesh: {
        auto it = mesh_props_.find(g.mesh);
        if (it == mesh_props_.end())
          Fail(nullptr, "mass from a mesh geom needs the mesh file (load_meshes is off)");
        volume = it->second.geom_volume;
        in.mass = g.density * volume;
        const Vec3 diagonal = it->second.PrincipalInertia(in.mass);
        in.inertia = diagonal.asDiagonal();
        return Transformed(in, Pose{g.pos, g.quat});
      }
      default:
        break;
    }
    in.mass = g.density * volume;
    in.inertia = (in.mass * principal).asDiagonal();
    return Transformed(in, Pose{g.pos, g.quat});
  }

  // The link's own mass properties in its frame: explicit <inertial>, or from its geoms.
  Inertial LinkInertial(const std::string& link_name, const std::vector<Geom>& geoms) const {
    const urdf::LinkConstSharedPtr link = urdf_->getLink(link_name);
    const bool explicit_inertial = link && link->inertial;
    const bool from_geoms = compiler_.inertiafromgeom == CompilerSettings::FromGeom::kTrue ||
                            (compiler_.inertiafromgeom == CompilerSettings::FromGeom::kAuto && !explicit_inertial);
    if (from_geoms) {
      Inertial total;
      for (const Geom& g : geoms) total = Combined(total, GeomInertial(g));
      return total;
    }
    Inertial in;
    if (!explicit_inertial) return in;
    const urdf::Inertial& u = *link->inertial;
    in.mass = u.mass;
    Mat3 inertia;
    inertia << u.ixx, u.ixy, u.ixz, u.ixy, u.iyy, u.iyz, u.ixz, u.iyz, u.izz;
    in.inertia = inertia;
    return Transformed(in, FromUrdf(u.origin));
  }

  // Adds the joints of a link's body (from its parent URDF joint) in the body frame.
  void AddJoints(int body_index, const std::string& link_name, JointKind kind) {
    Body& body = model_.bodies[body_index];
    auto add = [&](Joint joint) {
      joint.body = body_index;
      model_.bodies[body_index].joints.push_back(static_cast<int>(model_.joints.size()));
      model_.joints.push_back(std::move(joint));
    };
    if (kind == JointKind::kRootFree) {
      Joint joint;
      joint.name = options_.floating_joint_name;
      joint.type = JointType::kFree;
      joint.source = body.source;
      add(joint);
      return;
    }
    if (kind != JointKind::kFromUrdf) return;
    const std::string joint_name = parent_joint_of_.at(link_name);
    const XMLElement* e = joint_elements_.at(joint_name);
    const urdf::JointConstSharedPtr uj = urdf_->getJoint(joint_name);
    Vec3 axis = Vec3::UnitX();  // URDF's default axis
    if (const XMLElement* a = e->FirstChildElement("axis"); a && a->Attribute("xyz")) {
      const auto xyz = Numbers(a, "xyz", 3, true);
      axis = Vec3(xyz[0], xyz[1], xyz[2]);
    }
    axis.normalize();
    Joint joint;
    joint.name = joint_name;
    joint.source = Where(e);
    joint.axis = axis;
    // Limits: limited iff both bounds are given and lower < upper (MuJoCo's URDF rule).
    if (const XMLElement* limit = e->FirstChildElement("limit")) {
      const bool both = limit->Attribute("lower") && limit->Attribute("upper");
      if (both) {
        joint.range[0] = Numbers(limit, "lower", 1, true)[0];
        joint.range[1] = Numbers(limit, "upper", 1, true)[0];
        joint.limited = joint.range[0] < joint.range[1];
        if (!joint.limited) joint.range[0] = joint.range[1] = 0;
      }
      if (limit->Attribute("effort")) {
        const double effort = Numbers(limit, "effort", 1, true)[0];
        if (effort > 0) {
          joint.actuator_force_limited = true;
          joint.actuator_force_range[0] = -effort;
          joint.actuator_force_range[1] = effort;
        }
      }
    }
    if (uj->dynamics) {
      joint.damping = uj->dynamics->damping;
      joint.frictionloss = uj->dynamics->friction;
    }
    switch (uj->type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
        joint.type = JointType::kHinge;
        add(joint);
        break;
      case urdf::Joint::PRISMATIC:
        joint.type = JointType::kSlide;
        add(joint);
        break;
      case urdf::Joint::FLOATING:
        if (model_.bodies[body_index].parent != 0)
          Fail(e, "joint '" + joint_name + "': a floating joint must connect a link to the world (MuJoCo free joints are top-level only)");
        joint.type = JointType::kFree;
        joint.limited = false;
        joint.actuator_force_limited = false;
        joint.axis = Vec3::UnitZ();
        add(joint);
        break;
      case urdf::Joint::PLANAR: {
        // Two slides spanning the plane normal to `axis` and a hinge about it; the limit applies
        // to the first slide only and the dynamics to all three (as in MuJoCo).
        const Quat frame = Quat::FromTwoVectors(Vec3::UnitZ(), axis);
        const Mat3 R = (axis.z() < -1 + 1e-12) ? Mat3(Eigen::AngleAxisd(kPi, Vec3::UnitX())) : frame.toRotationMatrix();
        Joint tx = joint, ty = joint, rz = joint;
        tx.name = joint_name + "_TX";
        tx.type = JointType::kSlide;
        tx.axis = R.col(0);
        ty.name = joint_name + "_TY";
        ty.type = JointType::kSlide;
        ty.axis = R.col(1);
        rz.name = joint_name + "_RZ";
        rz.type = JointType::kHinge;
        ty.limited = rz.limited = false;
        ty.range[0] = ty.range[1] = rz.range[0] = rz.range[1] = 0;
        add(tx);
        add(ty);
        add(rz);
        break;
      }
      default:
        break;
    }
  }

  // Mass, geoms and children of a link merged into the body `target` at `frame` (fusestatic).
  void EmitStatic(const std::string& link_name, int target, const Pose& frame) {
    const std::vector<Geom> geoms = LinkGeoms(link_name);
    const Inertial own = LinkInertial(link_name, geoms);
    if (target > 0 && own.mass >= kMinValue) {
      Body& body = model_.bodies[target];
      body.inertial = Combined(body.inertial, Transformed(own, frame));
    } else if (target == 0 && own.mass >= kMinValue) {
      char mass[32];
      std::snprintf(mass, sizeof(mass), "%.6g", own.mass);
      Warn(link_elements_.at(link_name), "link '" + link_name + "' (" + mass +
                                             " kg) is welded to the world, so its mass is not part of the model "
                                             "(as in MuJoCo); a floating base keeps it (UrdfOptions::floating_base, --floating-base)");
    }
    for (Geom g : geoms) {
      const Pose pose = frame * Pose{g.pos, g.quat};
      g.pos = pose.pos;
      g.quat = pose.quat;
      AddGeom(target, std::move(g));
    }
    EmitChildren(link_name, target, frame);
  }

  void EmitChildren(const std::string& link_name, int target, const Pose& frame) {
    auto it = children_of_.find(link_name);
    if (it == children_of_.end()) return;
    for (const std::string& child : it->second) {
      const XMLElement* joint = joint_elements_.at(parent_joint_of_.at(child));
      Pose origin;
      if (const XMLElement* o = joint->FirstChildElement("origin")) origin = OriginPose(o);
      const bool fixed = std::strcmp(joint->Attribute("type"), "fixed") == 0;
      Emit(child, target, frame * origin, fixed ? JointKind::kNone : JointKind::kFromUrdf);
    }
  }

  void Emit(const std::string& link_name, int parent_body, const Pose& frame, JointKind kind) {
    if (kind == JointKind::kNone && compiler_.fusestatic) {
      EmitStatic(link_name, parent_body, frame);
      return;
    }
    const XMLElement* e = link_elements_.at(link_name);
    Body body;
    body.name = link_name;
    body.parent = parent_body;
    body.pos = frame.pos;
    body.quat = frame.quat.normalized();
    body.source = Where(e);
    const int index = static_cast<int>(model_.bodies.size());
    model_.bodies.push_back(std::move(body));
    AddJoints(index, link_name, kind);
    const std::vector<Geom> geoms = LinkGeoms(link_name);
    model_.bodies[index].inertial = LinkInertial(link_name, geoms);
    for (Geom g : geoms) AddGeom(index, std::move(g));
    EmitChildren(link_name, index, Pose{});
  }

  void AddGeom(int body, Geom geom) {
    geom.body = body;
    model_.bodies[body].geoms.push_back(static_cast<int>(model_.geoms.size()));
    model_.geoms.push_back(std::move(geom));
  }

  // MuJoCo refuses moving bodies whose mass or principal inertia is below mjMINVAL.
  void CheckMovingBodies() const {
    for (const Body& b : model_.bodies) {
      if (b.joints.empty()) continue;
      Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (b.inertial.inertia + b.inertial.inertia.transpose()));
      if (b.inertial.mass < kMinValue || eig.eigenvalues().minCoeff() < kMinValue)
        ThrowInputError(b.source.file, b.source.line,
                        "link '" + b.name + "' is moved by a joint but has no mass or no inertia "
                        "(mass and every principal moment must exceed 1e-15, as MuJoCo requires)");
    }
  }

  std::string xml_;
  std::string path_;
  UrdfOptions options_;
  fs::path dir_;
  tinyxml2::XMLDocument doc_;
  const XMLElement* root_ = nullptr;
  CompilerSettings compiler_;
  urdf::ModelInterfaceSharedPtr urdf_;
  RobotModel model_;
  std::map<std::string, const XMLElement*> link_elements_;
  std::vector<std::string> link_order_;
  std::map<std::string, const XMLElement*> joint_elements_;
  std::map<std::string, std::string> parent_joint_of_;            // child link -> joint
  std::map<std::string, std::vector<std::string>> children_of_;   // parent link -> children, file order
  std::vector<std::string> roots_;
  std::map<std::string, Eigen::Vector4d> material_rgba_;
  std::map<std::string, TriangleMesh> mesh_files_;
  std::map<int, MeshMassProperties> mesh_props_;
};

}  // namespace

RobotModel ParseUrdfString(const std::string& xml, const std::string& virtual_path, const UrdfOptions& options) {
  UrdfImporter importer(xml, virtual_path, options);
  return importer.Run();
}

RobotModel LoadUrdf(const std::string& path, const UrdfOptions& options) {
  return ParseUrdfString(ReadFileToString(path), path, options);
}

}  // namespace rfb::sim
