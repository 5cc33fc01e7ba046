// The MJCF importer. Structure follows MuJoCo's own compiler so that results can be compared
// with libmujoco field by field:
//   1. sections are read by kind in MuJoCo's order (compiler, option, default, asset, worldbody,
//      contact, actuator, keyframe, ...), wherever they appear in the file or its includes;
//   2. every element starts as a copy of its default class (class attribute, else the childclass
//      of the nearest enclosing body or frame, else "main") and its attributes override fields;
//   3. bodies are numbered depth-first in document order; a body's joints, geoms and sites are
//      numbered by body, in declaration order (MuJoCo's order).
// Semantics decided here (see also mjcf_importer.h):
//   - autolimits defaults to true (MuJoCo >= 3.0). MuJoCo 2.2.2 rejects a range without a
//     "limited" attribute unless autolimits="true", so this only gives meaning to files 2.2.2
//     refuses (e.g. the Unitree G1 files, written for MuJoCo 3).
//   - mesh inertia follows MuJoCo 2.2.2 (equivalent-box "legacy" method unless
//     exactmeshinertia="true" or the MuJoCo 3 mesh attribute inertia="exact").
//   - position actuators: MuJoCo 3 semantics for kv and dampratio (kv = 2 dampratio sqrt(kp M)
//     with M the joint-space inertia at the reference pose, armature included, over gear^2).
#include "sim/mjcf/mjcf_importer.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "sim/mesh/mesh.h"
#include "sim/mjcf/mjcf_math.h"
#include "sim/mjcf/mjcf_xml.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace mjcf {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

// ------------------------------------------------------------------------------ settings, specs

enum class InertiaFromGeom { kFalse, kTrue, kAuto };

struct CompilerSettings {
  bool degree = true;  // MuJoCo's default angle unit is degrees
  char eulerseq[3] = {'x', 'y', 'z'};
  std::string meshdir;
  std::string assetdir;
  bool autolimits = true;
  InertiaFromGeom inertiafromgeom = InertiaFromGeom::kAuto;
  int inertiagrouprange[2] = {0, 5};
  double boundmass = 0;
  double boundinertia = 0;
  double settotalmass = -1;
  bool balanceinertia = false;
  bool discardvisual = false;
  bool fusestatic = false;
  bool exactmeshinertia = false;
  bool strippath = false;
  bool fitaabb = false;
};

// An element's orientation as MuJoCo keeps it: the quat attribute and each alternative
// separately (already turned into quaternions). At compile time the alternatives override the
// quat in the order axisangle, xyaxes, zaxis, euler, the last one defined winning; one inherited
// from a default class counts too (MuJoCo's behaviour).
struct Orientation {
  Quat quat = Quat::Identity();  // raw, normalised when resolved
  std::optional<Quat> axisangle, xyaxes, zaxis, euler;
};

struct JointSpec {
  JointType type = JointType::kHinge;
  Vec3 pos = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  Limited limited = Limited::kAuto;
  Limited actuatorfrclimited = Limited::kAuto;
  double range[2] = {0, 0};
  double actuatorfrcrange[2] = {0, 0};
  double ref = 0, springref = 0, stiffness = 0, armature = 0, damping = 0, frictionloss = 0, margin = 0;
  double solreflimit[2] = {0.02, 1.0};
  double solimplimit[5] = {0.9, 0.95, 0.001, 0.5, 2.0};
  double solreffriction[2] = {0.02, 1.0};
  double solimpfriction[5] = {0.9, 0.95, 0.001, 0.5, 2.0};
};

struct GeomSpec {
  GeomType type = GeomType::kSphere;
  double size[3] = {0, 0, 0};
  int contype = 1, conaffinity = 1, condim = 3, group = 0, priority = 0;
  double friction[3] = {1, 0.005, 0.0001};
  double solmix = 1, margin = 0, gap = 0;
  double solref[2] = {0.02, 1.0};
  double solimp[5] = {0.9, 0.95, 0.001, 0.5, 2.0};
  double density = 1000;
  std::optional<double> mass;
  std::optional<std::array<double, 6>> fromto;
  Vec3 pos = Vec3::Zero();
  Orientation orientation;
  std::string mesh;
  double fitscale = 1;
  double rgba[4] = {0.5, 0.5, 0.5, 1};
};

struct SiteSpec {
  double size[3] = {0.005, 0.005, 0.005};
  Vec3 pos = Vec3::Zero();
  Orientation orientation;
  std::optional<std::array<double, 6>> fromto;
  int type = 2;  // MuJoCo geom type code of the site's shape (visual only)
};

struct MeshSpec {
  Vec3 scale = Vec3::Ones();
  Vec3 refpos = Vec3::Zero();
  Quat refquat = Quat::Identity();
  std::optional<MeshInertiaMethod> inertia;  // MuJoCo 3 <mesh inertia="...">
};

// MuJoCo keeps one actuator default per class, shared by all actuator kinds; the shortcut
// elements (motor, position, velocity) are translated into gain/bias parameters as they are read.
enum { kDynNone = 0, kGainFixed = 0, kBiasNone = 0, kBiasAffine = 1 };
struct ActuatorSpec {
  Limited ctrllimited = Limited::kAuto, forcelimited = Limited::kAuto;
  double ctrlrange[2] = {0, 0};
  double forcerange[2] = {0, 0};
  double gear[6] = {1, 0, 0, 0, 0, 0};
  int dyntype = kDynNone, gaintype = kGainFixed, biastype = kBiasNone;
  double dynprm[10] = {1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  double gainprm[10] = {1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  double biasprm[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  double inheritrange = 0;
};

struct DefaultClass {
  std::string name;
  JointSpec joint;
  GeomSpec geom;
  SiteSpec site;
  MeshSpec mesh;
  ActuatorSpec actuator;
};

// A rigid offset applied by enclosing <frame> elements (identity outside frames).
struct FrameOffset {
  Vec3 pos = Vec3::Zero();
  Quat quat = Quat::Identity();
  void Apply(Vec3* p, Quat* q) const {
    *p = pos + quat * *p;
    *q = quat * *q;
  }
};

// A compiled mesh asset and what geoms need from it.
struct MeshAsset {
  std::string name;
  SourceLocation source;
  MeshMassProperties props;
  int model_index = -1;  // into RobotModel::meshes
};

// Mass properties of one geom, in the body frame: principal moments in the geom frame.
struct GeomMass {
  double mass = 0;
  Vec3 principal = Vec3::Zero();
};

// ---------------------------------------------------------------------------------- the importer

class Importer {
 public:
  Importer(const std::string& xml, const std::string& path) : files_(xml, path) {
    model_.source_file = path;
  }
  RobotModel Run();

 private:
  // Sections.
  std::vector<const XMLElement*> Sections(const char* name);
  void ReadTopLevelNames();
  void ReadCompiler(const XMLElement* e);
  void ReadOption(const XMLElement* e);
  void ReadDefaults(const XMLElement* e, int parent_class, bool top_level);
  void ReadAssets(const XMLElement* e);
  void ReadMesh(const XMLElement* e);
  void CountMeshFileUses();
  // Bodies: the body element, what it holds, and its mass properties.
  struct PendingGeom {
    GeomSpec spec;
    std::string name;
    SourceLocation where;
    FrameOffset frame;
  };
  struct PendingChild {
    const XMLElement* element;
    int childclass;
    FrameOffset frame;
  };
  struct BodyContents {
    std::vector<PendingGeom> geoms;
    std::vector<PendingChild> children;
    const XMLElement* inertial = nullptr;
  };
  struct BodyMass {  // an inertial frame with principal moments, or a full tensor when known
    Vec3 pos = Vec3::Zero();
    Quat quat = Quat::Identity();
    double mass = 0;
    Vec3 principal = Vec3::Zero();  // decreasing order when `full` is set
    std::optional<Mat3> full;       // tensor in the body frame (fullinertia, several geoms)
  };
  void ReadBody(const std::vector<const XMLElement*>& elements, int parent, int childclass,
                const FrameOffset& frame);
  int AddBody(const XMLElement* e, int parent, int* childclass, const FrameOffset& frame);
  void CollectBodyContents(const XMLElement* container, int body, int cls, const FrameOffset& offset,
                           bool in_frame, BodyContents* out);
  BodyMass ReadInertial(const XMLElement* e);
  std::optional<BodyMass> MassFromGeoms(const Body& body, const std::vector<int>& geom_indices,
                                        const std::vector<GeomMass>& geom_masses) const;
  void SetBodyInertial(Body& body, const BodyMass& m) const;
  bool InInertiaGroups(int group) const {
    return group >= compiler_.inertiagrouprange[0] && group <= compiler_.inertiagrouprange[1];
  }
  void ReadContact(const XMLElement* e);
  void ReadActuators(const XMLElement* e);
  void ReadKeyframes(const XMLElement* e);
  void RejectSection(const XMLElement* e, const std::string& what);

  // Element readers (shared by defaults and real elements).
  void ReadJointAttributes(Attributes& a, JointSpec& j);
  void ReadGeomAttributes(Attributes& a, GeomSpec& g);
  void ReadSiteAttributes(Attributes& a, SiteSpec& s);
  void ReadMeshAttributes(Attributes& a, MeshSpec& m);
  void ReadActuatorAttributes(Attributes& a, const std::string& kind, ActuatorSpec& act);
  void ReadOrientation(Attributes& a, Orientation& o, bool allow_fullinertia = false,
                       std::optional<Mat3>* fullinertia = nullptr);

  // Compilation helpers.
  int ClassOf(Attributes& a, int inherited);
  int ClassNamed(const Attributes& a, const std::string& name) const;
  Attributes Attrs(const XMLElement* e) { return Attributes(e, files_.Where(e), &model_.warnings); }
  void AddJoint(int body, const JointSpec& spec, const std::string& name, const SourceLocation& where,
                bool is_free_element);
  int AddGeom(int body, GeomSpec spec, const std::string& name, const SourceLocation& where,
              const FrameOffset& frame, bool infer_inertia, GeomMass* mass_out);
  void AddSite(int body, const SiteSpec& spec, const std::string& name, const SourceLocation& where,
               const FrameOffset& frame);
  void CheckBodyJoints(int body);
  double ReflectedInertia(int joint) const;
  void FuseStaticBodies();
  std::string ResolveMeshPath(const std::string& file) const;
  [[noreturn]] void Fail(const SourceLocation& w, const std::string& m) const {
    ThrowInputError(w.file, w.line, m);
  }

  XmlFiles files_;
  RobotModel model_;
  CompilerSettings compiler_;
  std::vector<DefaultClass> classes_;  // [0] is "main"
  std::map<std::string, int> class_index_;
  std::map<std::string, MeshAsset> meshes_;
  std::map<std::string, TriangleMesh> mesh_files_;  // raw file contents, read once per load
  std::map<std::string, int> mesh_file_uses_;       // how many mesh assets still need a file
  std::vector<int> weld_of_body_;  // MuJoCo weldid: nearest ancestor-or-self with joints
  struct PendingDampratio {
    int actuator;
    double dampratio;
  };
  std::vector<PendingDampratio> dampratios_;
  bool may_reference_bodies_ = false;  // cameras, lights, sensors, excludes, actuators, skins
};

// ------------------------------------------------------------------------------- small helpers

const std::vector<std::pair<const char*, int>> kGeomTypes = {
    {"plane", static_cast<int>(GeomType::kPlane)},   {"sphere", static_cast<int>(GeomType::kSphere)},
    {"capsule", static_cast<int>(GeomType::kCapsule)}, {"cylinder", static_cast<int>(GeomType::kCylinder)},
    {"box", static_cast<int>(GeomType::kBox)},       {"ellipsoid", static_cast<int>(GeomType::kEllipsoid)},
    {"mesh", static_cast<int>(GeomType::kMesh)},     {"hfield", -1},
    {"sdf", -2}};

int RequiredSizeCount(GeomType t) {
  switch (t) {
    case GeomType::kSphere: return 1;
    case GeomType::kCapsule:
    case GeomType::kCylinder: return 2;
    case GeomType::kBox:
    case GeomType::kEllipsoid: return 3;
    default: return 0;
  }
}

Quat Resolve(const Orientation& o, const SourceLocation& where, const char* what) {
  for (const std::optional<Quat>* alt : {&o.euler, &o.zaxis, &o.xyaxes, &o.axisangle})
    if (*alt) return **alt;
  const double n = o.quat.norm();
  if (!(n >= kEps)) ThrowInputError(where.file, where.line, std::string(what) + " quaternion has zero length");
  return Quat(o.quat.coeffs() / n);
}

// Limited flag after MuJoCo's "auto" rule.
bool ResolveLimited(Limited flag, const double range[2], bool autolimits, const SourceLocation& where,
                    const std::string& what, const std::string& attr) {
  if (flag != Limited::kAuto) return flag == Limited::kTrue;
  const bool has_range = !(range[0] == 0 && range[1] == 0);
  if (has_range && !autolimits)
    ThrowInputError(where.file, where.line,
                    what + " has " + attr + "range but no " + attr +
                        "limited; set <compiler autolimits=\"true\"> or give " + attr + "limited");
  return has_range;
}

std::string OrDefault(const std::optional<std::string>& s) { return s ? *s : std::string(); }

// MuJoCo refuses two named objects of one kind with the same name.
template <typename T>
void CheckUniqueNames(const std::vector<T>& items, const char* kind) {
  std::map<std::string, size_t> seen;
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].name.empty()) continue;
    if (!seen.emplace(items[i].name, i).second)
      ThrowInputError(items[i].source.file, items[i].source.line,
                      std::string(kind) + " name '" + items[i].name + "' is used twice (first at " +
                          items[seen[items[i].name]].source.ToString() + ")");
  }
}

// --------------------------------------------------------------------------------------- Run

std::vector<const XMLElement*> Importer::Sections(const char* name) {
  std::vector<const XMLElement*> out;
  for (const XMLElement* e : files_.Children(files_.root()))
    if (std::strcmp(e->Name(), name) == 0) out.push_back(e);
  return out;
}

RobotModel Importer::Run() {
  ReadTopLevelNames();
  for (const XMLElement* e : Sections("compiler")) ReadCompiler(e);
  for (const XMLElement* e : Sections("option")) ReadOption(e);
  classes_.push_back(DefaultClass{"main", {}, {}, {}, {}, {}});
  class_index_["main"] = 0;
  for (const XMLElement* e : Sections("default")) ReadDefaults(e, 0, true);
  CountMeshFileUses();
  for (const XMLElement* e : Sections("asset")) ReadAssets(e);

  Body world;
  world.name = "world";
  world.source = files_.Where(files_.root());
  model_.bodies.push_back(world);
  weld_of_body_.push_back(0);
  // All <worldbody> sections together form body 0 (MuJoCo merges them).
  std::vector<const XMLElement*> worlds = Sections("worldbody");
  for (const XMLElement* e : worlds) Attrs(e).Finish();
  if (!worlds.empty()) ReadBody(worlds, -1, 0, FrameOffset{});

  for (const XMLElement* e : Sections("contact")) ReadContact(e);
  for (const XMLElement* e : Sections("equality")) RejectSection(e, "equality constraints");
  for (const XMLElement* e : Sections("tendon")) RejectSection(e, "tendons");
  for (const XMLElement* e : Sections("actuator")) ReadActuators(e);
  for (const XMLElement* e : Sections("sensor")) may_reference_bodies_ |= e->FirstChildElement() != nullptr;
  if (compiler_.fusestatic) {
    // MuJoCo 2.2.2 fuses only models with no element that could name a body.
    if (may_reference_bodies_) {
      model_.warnings.push_back({files_.Where(files_.root()),
                                 "fusestatic not applied: the model has cameras, lights, sensors, contact "
                                 "excludes or actuators (MuJoCo 2.2.2 skips fusing such models)"});
    } else {
      FuseStaticBodies();
    }
  }

  // Total mass override (after bounds, as in MuJoCo).
  if (compiler_.settotalmass > 0) {
    const double total = model_.TotalMass();
    if (total > kMinVal) {
      const double scale = compiler_.settotalmass / total;
      for (Body& b : model_.bodies) {
        b.inertial.mass *= scale;
        b.inertial.inertia *= scale;
      }
    }
  }

  CheckUniqueNames(model_.bodies, "body");
  CheckUniqueNames(model_.joints, "joint");
  CheckUniqueNames(model_.geoms, "geom");
  CheckUniqueNames(model_.sites, "site");
  CheckUniqueNames(model_.actuators, "actuator");
  model_.Finalize();
  for (const PendingDampratio& d : dampratios_) {
    Actuator& act = model_.actuators[d.actuator];
    act.kv = d.dampratio * 2 * std::sqrt(act.kp * ReflectedInertia(act.joint) / (act.gear * act.gear));
  }
  for (const XMLElement* e : Sections("keyframe")) ReadKeyframes(e);
  return std::move(model_);
}

void Importer::ReadTopLevelNames() {
  Attributes root = Attrs(files_.root());
  model_.name = OrDefault(root.Text("model"));
  root.Finish();
  static const std::set<std::string> kKnown = {
      "compiler", "option", "size", "visual", "statistic", "default", "custom", "extension",
      "asset", "worldbody", "contact", "equality", "tendon", "actuator", "sensor", "keyframe",
      "deformable", "plugin"};
  for (const XMLElement* e : files_.Children(files_.root())) {
    const std::string name = e->Name();
    const SourceLocation where = files_.Where(e);
    if (!kKnown.count(name)) {
      model_.warnings.push_back({where, "unknown element <" + name + "> ignored"});
    } else if (name == "sensor") {
      if (e->FirstChildElement()) model_.warnings.push_back({where, "<sensor> section ignored (sensors do not change the physics)"});
    } else if (name == "extension" || name == "plugin" || name == "deformable") {
      if (e->FirstChildElement() || e->FirstAttribute()) Fail(where, "<" + name + "> is not supported by this importer");
    }
    // size, visual, statistic and custom carry no physics of a rigid tree: skipped quietly.
  }
}

// ----------------------------------------------------------------------------- compiler, option

void Importer::ReadCompiler(const XMLElement* e) {
  Attributes a = Attrs(e);
  int angle = 0;
  if (a.Keyword("angle", {{"radian", 0}, {"degree", 1}}, &angle)) compiler_.degree = angle == 1;
  if (auto seq = a.Text("eulerseq")) {
    if (seq->size() != 3 || seq->find_first_not_of("xyzXYZ") != std::string::npos)
      a.Fail("attribute 'eulerseq': expected 3 letters from xyzXYZ, got \"" + *seq + "\"");
    std::copy(seq->begin(), seq->end(), compiler_.eulerseq);
  }
  if (auto v = a.Text("meshdir")) compiler_.meshdir = *v;
  if (auto v = a.Text("assetdir")) compiler_.assetdir = *v;
  a.Bool("autolimits", &compiler_.autolimits);
  int ifg = 0;
  if (a.Keyword("inertiafromgeom", {{"false", 0}, {"true", 1}, {"auto", 2}}, &ifg))
    compiler_.inertiafromgeom = static_cast<InertiaFromGeom>(ifg);
  double range[2];
  if (a.Numbers("inertiagrouprange", range, 2)) {
    for (int i = 0; i < 2; ++i) {
      if (range[i] != std::floor(range[i]) || std::abs(range[i]) > 1e6)
        a.Fail("attribute 'inertiagrouprange': expected two integer group numbers");
      compiler_.inertiagrouprange[i] = static_cast<int>(range[i]);
    }
  }
  a.Number("boundmass", &compiler_.boundmass);
  a.Number("boundinertia", &compiler_.boundinertia);
  a.Number("settotalmass", &compiler_.settotalmass);
  a.Bool("balanceinertia", &compiler_.balanceinertia);
  a.Bool("discardvisual", &compiler_.discardvisual);
  a.Bool("fusestatic", &compiler_.fusestatic);
  a.Bool("exactmeshinertia", &compiler_.exactmeshinertia);
  a.Bool("strippath", &compiler_.strippath);
  a.Bool("fitaabb", &compiler_.fitaabb);
  int coordinate = 0;
  if (a.Keyword("coordinate", {{"local", 0}, {"global", 1}}, &coordinate) && coordinate == 1)
    a.Fail("coordinate=\"global\" is not supported (removed in MuJoCo 2.3.3); use local coordinates");
  // Affect only rendering, speed or saving, never the compiled physics.
  a.Ignore({"texturedir", "convexhull", "usethread", "saveinertial", "alignfree"});
  a.Finish();
  for (const XMLElement* child : files_.Children(e)) {
    if (std::strcmp(child->Name(), "lengthrange") != 0)
      model_.warnings.push_back({files_.Where(child), "unknown element <" + std::string(child->Name()) + "> in <compiler> ignored"});
  }
}

void Importer::ReadOption(const XMLElement* e) {
  Attributes a = Attrs(e);
  Options& o = model_.options;
  a.Number("timestep", &o.timestep);
  if (!(o.timestep > 0)) a.Fail("attribute 'timestep': must be positive");
  a.Vector3("gravity", &o.gravity);
  int integrator = 0;
  if (a.Keyword("integrator", {{"Euler", 0}, {"RK4", 1}, {"implicit", 2}, {"implicitfast", 3}}, &integrator))
    o.integrator = static_cast<Integrator>(integrator);
  a.Int("iterations", &o.iterations);
  int cone = 0;
  if (a.Keyword("cone", {{"pyramidal", 0}, {"elliptic", 1}}, &cone))
    o.cone = cone == 1 ? FrictionCone::kElliptic : FrictionCone::kPyramidal;
  a.Number("impratio", &o.impratio);
  // Solver numerics: not part of RobotModel; each backend chooses its own.
  for (const char* name : {"tolerance", "ls_iterations", "ls_tolerance", "noslip_iterations",
                           "noslip_tolerance", "mpr_iterations", "mpr_tolerance", "ccd_iterations",
                           "ccd_tolerance", "sdf_iterations", "sdf_initpoints", "solver", "jacobian"}) {
    if (a.Has(name)) {
      a.Warn("solver setting '" + std::string(name) + "' is not imported (backends use their own)");
      a.Ignore({name});
    }
  }
  // Medium and wind: fluid forces are not modelled.
  a.Unsupported("density", "0");
  a.Unsupported("viscosity", "0");
  a.Unsupported("wind", "0 0 0");
  a.Ignore({"magnetic", "apirate", "o_margin", "o_solref", "o_solimp", "o_friction", "actuatorgroupdisable"});
  a.Finish();
  for (const XMLElement* child : files_.Children(e)) {
    Attributes f = Attrs(child);
    if (std::strcmp(child->Name(), "flag") != 0) {
      f.Warn("unknown element ignored");
      continue;
    }
    // Flags that switch parts of the physics off (or contact overrides on): defaults only.
    for (const char* on : {"constraint", "equality", "frictionloss", "limit", "contact", "passive",
                           "spring", "damper", "gravity", "clampctrl", "actuation", "refsafe", "filterparent"})
      f.Unsupported(on, "enable");
    f.Unsupported("override", "disable");
    // Implicit damping in the Euler integrator (MuJoCo 3); irrelevant to the other integrators.
    if (o.integrator == Integrator::kEuler) f.Unsupported("eulerdamp", "enable");
    // Numerics of the solver and collision pipeline: each backend uses its own.
    const std::pair<const char*, const char*> numerics[] = {{"warmstart", "enable"}, {"midphase", "enable"},
                                                            {"nativeccd", "enable"}, {"multiccd", "disable"},
                                                            {"island", "disable"},   {"eulerdamp", "enable"}};
    for (const auto& [flag, default_value] : numerics) {
      auto v = f.Text(flag);
      if (v && *v != default_value)
        f.Warn("solver flag " + std::string(flag) + "=\"" + *v + "\" is not imported (backends use their own)");
    }
    f.Ignore({"energy", "fwdinv", "invdiscrete", "sensor", "sensornoise", "autoreset", "sleep"});
    f.Finish();
  }
}

// ------------------------------------------------------------------------------------ defaults

int Importer::ClassOf(Attributes& a, int inherited) {
  auto name = a.Text("class");
  return name ? ClassNamed(a, *name) : inherited;
}

int Importer::ClassNamed(const Attributes& a, const std::string& name) const {
  auto it = class_index_.find(name);
  if (it == class_index_.end()) a.Fail("unknown default class '" + name + "'");
  return it->second;
}

void Importer::ReadDefaults(const XMLElement* e, int parent_class, bool top_level) {
  Attributes a = Attrs(e);
  int this_class = parent_class;
  auto name = a.Text("class");
  if (top_level) {
    if (name && *name != "main") a.Fail("the top-level <default> is the class \"main\"; got class=\"" + *name + "\"");
  } else {
    if (!name || name->empty()) a.Fail("a nested <default> needs a class name");
    if (class_index_.count(*name)) a.Fail("default class '" + *name + "' is defined twice");
    DefaultClass c = classes_[parent_class];
    c.name = *name;
    this_class = static_cast<int>(classes_.size());
    classes_.push_back(std::move(c));
    class_index_[*name] = this_class;
  }
  a.Finish();

  // First this class's own element defaults, then nested classes (which copy them).
  std::vector<const XMLElement*> children = files_.Children(e);
  for (const XMLElement* child : children) {
    const std::string kind = child->Name();
    if (kind == "default") continue;
    Attributes c = Attrs(child);
    DefaultClass& dc = classes_[this_class];
    if (kind == "joint") {
      ReadJointAttributes(c, dc.joint);
    } else if (kind == "geom") {
      ReadGeomAttributes(c, dc.geom);
    } else if (kind == "site") {
      ReadSiteAttributes(c, dc.site);
    } else if (kind == "mesh") {
      ReadMeshAttributes(c, dc.mesh);
    } else if (kind == "motor" || kind == "position" || kind == "velocity" || kind == "general" ||
               kind == "intvelocity" || kind == "damper" || kind == "cylinder" || kind == "muscle" ||
               kind == "adhesion") {
      ReadActuatorAttributes(c, kind, dc.actuator);
    } else if (kind == "camera" || kind == "light" || kind == "material" || kind == "texture" ||
               kind == "tendon" || kind == "pair" || kind == "equality" || kind == "flex" || kind == "hfield") {
      continue;  // defaults for elements that are visual or rejected where they are used
    } else {
      c.Warn("unknown element in <default> ignored");
      continue;
    }
    c.Finish();
  }
  for (const XMLElement* child : children)
    if (std::strcmp(child->Name(), "default") == 0) ReadDefaults(child, this_class, false);
}

void Importer::ReadOrientation(Attributes& a, Orientation& o, bool allow_fullinertia,
                               std::optional<Mat3>* fullinertia) {
  int count = 0;
  for (const char* n : {"quat", "axisangle", "xyaxes", "zaxis", "euler"}) count += a.Has(n);
  if (allow_fullinertia) count += a.Has("fullinertia");
  if (count > 1) a.Fail("more than one orientation given (quat, axisangle, xyaxes, zaxis, euler" +
                        std::string(allow_fullinertia ? ", fullinertia" : "") + ")");
  double q[4];
  if (a.Numbers("quat", q, 4)) o.quat = Quat(q[0], q[1], q[2], q[3]);
  double aa[4];
  if (a.Numbers("axisangle", aa, 4)) {
    Vec3 axis(aa[0], aa[1], aa[2]);
    if (NormalizeInPlace(axis) < kEps) a.Fail("attribute 'axisangle': axis too small");
    const double angle = compiler_.degree ? aa[3] / 180.0 * kPi : aa[3];
    o.axisangle = QuatFromAxisAngle(axis, angle);
  }
  double xy[6];
  if (a.Numbers("xyaxes", xy, 6)) {
    Vec3 x(xy[0], xy[1], xy[2]), y(xy[3], xy[4], xy[5]);
    if (NormalizeInPlace(x) < kEps) a.Fail("attribute 'xyaxes': x axis too small");
    y -= x * x.dot(y);
    if (NormalizeInPlace(y) < kEps) a.Fail("attribute 'xyaxes': y axis too small or parallel to x");
    Vec3 z = x.cross(y);
    if (NormalizeInPlace(z) < kEps) a.Fail("attribute 'xyaxes': cross(x, y) too small");
    o.xyaxes = QuatFromFrame(x, y, z);
  }
  Vec3 zaxis;
  if (a.Vector3("zaxis", &zaxis)) {
    if (zaxis.norm() < kEps) a.Fail("attribute 'zaxis': too small");
    o.zaxis = QuatFromZAxis(zaxis);
  }
  double euler[3];
  if (a.Numbers("euler", euler, 3)) {
    if (compiler_.degree)
      for (double& v : euler) v = v / 180.0 * kPi;
    o.euler = QuatFromEuler(euler, compiler_.eulerseq);
  }
  if (allow_fullinertia) {
    double f[6];
    if (a.Numbers("fullinertia", f, 6)) {
      Mat3 m;
      m << f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2];
      *fullinertia = m;
    }
  }
}

void Importer::ReadJointAttributes(Attributes& a, JointSpec& j) {
  int type = 0;
  if (a.Keyword("type", {{"free", 0}, {"ball", 1}, {"slide", 2}, {"hinge", 3}}, &type))
    j.type = static_cast<JointType>(type);
  a.Vector3("pos", &j.pos);
  a.Vector3("axis", &j.axis);
  a.LimitedFlag("limited", &j.limited);
  a.LimitedFlag("actuatorfrclimited", &j.actuatorfrclimited);
  a.Numbers("range", j.range, 2);
  a.Numbers("actuatorfrcrange", j.actuatorfrcrange, 2);
  a.Number("ref", &j.ref);
  a.Number("springref", &j.springref);
  a.Number("stiffness", &j.stiffness);
  a.Number("armature", &j.armature);
  a.Number("damping", &j.damping);
  a.Number("frictionloss", &j.frictionloss);
  a.Number("margin", &j.margin);
  a.NumberPrefix("solreflimit", j.solreflimit, 2);
  a.NumberPrefix("solimplimit", j.solimplimit, 5);
  a.NumberPrefix("solreffriction", j.solreffriction, 2);
  a.NumberPrefix("solimpfriction", j.solimpfriction, 5);
  a.Unsupported("springdamper", "0 0");
  a.Unsupported("actuatorgravcomp", "false");
  a.Ignore({"group", "user"});
}

void Importer::ReadGeomAttributes(Attributes& a, GeomSpec& g) {
  int type = 0;
  if (a.Keyword("type", kGeomTypes, &type)) {
    if (type < 0) a.Fail(std::string("geom type '") + (type == -1 ? "hfield" : "sdf") + "' is not supported");
    g.type = static_cast<GeomType>(type);
  }
  a.NumberPrefix("size", g.size, 3);
  a.Int("contype", &g.contype);
  a.Int("conaffinity", &g.conaffinity);
  a.Int("condim", &g.condim);
  a.Int("group", &g.group);
  a.Int("priority", &g.priority);
  a.NumberPrefix("friction", g.friction, 3);
  a.Number("solmix", &g.solmix);
  a.NumberPrefix("solref", g.solref, 2);
  a.NumberPrefix("solimp", g.solimp, 5);
  a.Number("margin", &g.margin);
  a.Number("gap", &g.gap);
  a.Number("density", &g.density);
  double mass;
  if (a.Number("mass", &mass)) g.mass = mass;
  std::array<double, 6> fromto;
  if (a.Numbers("fromto", fromto.data(), 6)) g.fromto = fromto;
  a.Vector3("pos", &g.pos);
  ReadOrientation(a, g.orientation);
  if (auto mesh = a.Text("mesh")) g.mesh = *mesh;
  a.Number("fitscale", &g.fitscale);
  a.Numbers("rgba", g.rgba, 4);
  a.Unsupported("hfield");
  a.Unsupported("shellinertia", "false");
  a.Unsupported("fluidshape", "none");
  a.Unsupported("condim_solver");
  a.Ignore({"material", "user", "fluidcoef"});
}

void Importer::ReadSiteAttributes(Attributes& a, SiteSpec& s) {
  int type = 0;
  if (a.Keyword("type", kGeomTypes, &type)) s.type = type;
  a.NumberPrefix("size", s.size, 3);
  a.Vector3("pos", &s.pos);
  ReadOrientation(a, s.orientation);
  std::array<double, 6> fromto;
  if (a.Numbers("fromto", fromto.data(), 6)) s.fromto = fromto;
  a.Ignore({"group", "material", "rgba", "user"});
}

void Importer::ReadMeshAttributes(Attributes& a, MeshSpec& m) {
  a.Vector3("scale", &m.scale);
  a.Vector3("refpos", &m.refpos);
  double q[4];
  if (a.Numbers("refquat", q, 4)) m.refquat = Quat(q[0], q[1], q[2], q[3]);
  int inertia = 0;
  if (a.Keyword("inertia", {{"legacy", 0}, {"exact", 1}, {"convex", 2}, {"shell", 3}}, &inertia)) {
    if (inertia >= 2) a.Fail("attribute 'inertia': only \"legacy\" and \"exact\" are supported");
    m.inertia = inertia == 1 ? MeshInertiaMethod::kExact : MeshInertiaMethod::kLegacy;
  }
  a.Ignore({"smoothnormal", "maxhullvert", "content_type"});
}

void Importer::ReadActuatorAttributes(Attributes& a, const std::string& kind, ActuatorSpec& act) {
  a.LimitedFlag("ctrllimited", &act.ctrllimited);
  a.LimitedFlag("forcelimited", &act.forcelimited);
  a.Numbers("ctrlrange", act.ctrlrange, 2);
  a.Numbers("forcerange", act.forcerange, 2);
  a.NumberPrefix("gear", act.gear, 6);
  a.Unsupported("cranklength", "0");
  // Activation limits only matter for actuators with internal state, which are rejected.
  a.Ignore({"group", "user", "lengthrange", "actlimited", "actrange", "actearly", "actdim", "nsample",
            "interp", "delay"});
  if (kind == "general") {
    int v = 0;
    if (a.Keyword("dyntype", {{"none", 0}, {"integrator", 1}, {"filter", 2}, {"filterexact", 3}, {"muscle", 4}, {"user", 5}}, &v))
      act.dyntype = v;
    if (a.Keyword("gaintype", {{"fixed", 0}, {"affine", 1}, {"muscle", 2}, {"user", 3}}, &v)) act.gaintype = v;
    if (a.Keyword("biastype", {{"none", 0}, {"affine", 1}, {"muscle", 2}, {"user", 3}}, &v)) act.biastype = v;
    a.NumberPrefix("dynprm", act.dynprm, 10);
    a.NumberPrefix("gainprm", act.gainprm, 10);
    a.NumberPrefix("biasprm", act.biasprm, 10);
  } else if (kind == "motor") {
    act.gainprm[0] = 1;
    act.dyntype = kDynNone;
    act.gaintype = kGainFixed;
    act.biastype = kBiasNone;
  } else if (kind == "position") {
    double kp = act.gainprm[0];
    a.Number("kp", &kp);
    double kv = 0, dampratio = 0, timeconst = 0;
    const bool has_kv = a.Number("kv", &kv);
    const bool has_dampratio = a.Number("dampratio", &dampratio);
    if (has_kv && has_dampratio) a.Fail("kv and dampratio cannot both be given");
    if (has_dampratio && kp < 0) a.Fail("dampratio needs a non-negative kp");
    if (kv < 0 || dampratio < 0) a.Fail("kv and dampratio cannot be negative");
    act.gainprm[0] = kp;
    act.biasprm[1] = -kp;
    if (has_kv) act.biasprm[2] = -kv;
    if (has_dampratio) act.biasprm[2] = dampratio;  // positive: a damping ratio (MuJoCo 3 encoding)
    if (a.Number("timeconst", &timeconst) && timeconst != 0)
      a.Fail("attribute 'timeconst': filtered position actuators are not supported");
    a.Number("inheritrange", &act.inheritrange);
    act.dyntype = kDynNone;
    act.gaintype = kGainFixed;
    act.biastype = kBiasAffine;
  } else if (kind == "velocity") {
    double kv = act.gainprm[0];
    a.Number("kv", &kv);
    act.gainprm[0] = kv;
    act.biasprm[0] = act.biasprm[1] = 0;
    act.biasprm[2] = -kv;
    act.dyntype = kDynNone;
    act.gaintype = kGainFixed;
    act.biastype = kBiasAffine;
  } else {
    a.Fail("actuator kind <" + kind + "> is not supported (motor, position, velocity and general are)");
  }
}

// -------------------------------------------------------------------------------------- assets

std::string Importer::ResolveMeshPath(const std::string& file) const {
  fs::path f(file);
  if (compiler_.strippath) f = f.filename();
  if (f.is_absolute()) return f.string();
  const std::string& dir = !compiler_.meshdir.empty() ? compiler_.meshdir : compiler_.assetdir;
  fs::path d(dir);
  fs::path full = d.is_absolute() ? d / f : fs::path(files_.main_dir()) / d / f;
  return full.lexically_normal().string();
}

void Importer::ReadAssets(const XMLElement* e) {
  Attributes(e, files_.Where(e), &model_.warnings).Finish();
  for (const XMLElement* child : files_.Children(e)) {
    const std::string kind = child->Name();
    if (kind == "mesh") {
      ReadMesh(child);
    } else if (kind == "texture" || kind == "material" || kind == "skin") {
      may_reference_bodies_ |= kind == "skin";
      continue;  // appearance only
    } else if (kind == "hfield") {
      continue;  // a geom that uses it is rejected
    } else {
      Attributes(child, files_.Where(child), &model_.warnings).Warn("unknown asset ignored");
    }
  }
}

void Importer::CountMeshFileUses() {
  for (const XMLElement* asset : Sections("asset"))
    for (const XMLElement* e : files_.Children(asset))
      if (std::strcmp(e->Name(), "mesh") == 0 && e->Attribute("file")) ++mesh_file_uses_[ResolveMeshPath(e->Attribute("file"))];
}

void Importer::ReadMesh(const XMLElement* e) {
  Attributes a = Attrs(e);
  const int cls = ClassOf(a, 0);
  MeshSpec spec = classes_[cls].mesh;
  ReadMeshAttributes(a, spec);
  auto file = a.Text("file");
  auto name = a.Text("name");
  auto vertex = a.NumberList("vertex");
  auto face = a.NumberList("face");
  a.Ignore({"normal", "texcoord"});
  a.Unsupported("plugin");
  a.Finish();
  if (!name) {
    if (!file) a.Fail("a mesh needs a name or a file");
    name = fs::path(*file).stem().string();  // MuJoCo names a nameless mesh after its file
  }
  if (meshes_.count(*name)) a.Fail("mesh '" + *name + "' is defined twice");
  if (file && vertex) a.Fail("a mesh takes either a file or vertex data, not both");

  TriangleMesh triangles;
  std::string resolved;
  if (file) {
    resolved = ResolveMeshPath(*file);
    auto cached = mesh_files_.find(resolved);
    if (cached == mesh_files_.end()) {
      try {
        cached = mesh_files_.emplace(resolved, ReadMeshFile(resolved)).first;
      } catch (const InputError& err) {
        a.Fail("mesh '" + *name + "': " + err.what());
      }
    }
    // Compiling changes the vertices: the last asset that uses a file takes it, others copy.
    if (--mesh_file_uses_[resolved] <= 0) {
      triangles = std::move(cached->second);
      mesh_files_.erase(cached);
    } else {
      triangles = cached->second;
    }
  } else if (vertex) {
    if (!face || face->empty()) a.Fail("a mesh given by vertices also needs faces (convex hulls are not computed)");
    if (vertex->size() % 3 || vertex->size() < 12) a.Fail("attribute 'vertex': needs at least 4 vertices of 3 numbers");
    if (face->size() % 3) a.Fail("attribute 'face': needs triples of vertex indices");
    for (size_t i = 0; i < vertex->size(); i += 3)
      triangles.vertices.emplace_back(static_cast<float>((*vertex)[i]), static_cast<float>((*vertex)[i + 1]),
                                      static_cast<float>((*vertex)[i + 2]));
    for (size_t i = 0; i < face->size(); i += 3) {
      Eigen::Vector3i f;
      for (int k = 0; k < 3; ++k) {
        const double idx = (*face)[i + k];
        if (idx != std::floor(idx) || idx < 0 || idx >= static_cast<double>(triangles.vertices.size()))
          a.Fail("attribute 'face': vertex index out of range");
        f[k] = static_cast<int>(idx);
      }
      triangles.faces.push_back(f);
    }
  } else {
    a.Fail("mesh '" + *name + "' has neither a file nor vertex data");
  }

  const MeshInertiaMethod method =
      spec.inertia ? *spec.inertia : (compiler_.exactmeshinertia ? MeshInertiaMethod::kExact : MeshInertiaMethod::kLegacy);
  MeshAsset asset;
  asset.name = *name;
  asset.source = a.where();
  asset.props = CompileMesh(triangles, spec.refpos, spec.refquat, spec.scale, method, classes_[cls].geom.density,
                            a.where().ToString() + ": mesh '" + *name + "'");
  Mesh mesh;
  mesh.name = *name;
  mesh.file = resolved;
  mesh.scale = spec.scale;
  mesh.vertices = std::move(triangles.vertices);
  mesh.faces = std::move(triangles.faces);
  mesh.frame_pos = asset.props.frame_pos;
  mesh.frame_quat = asset.props.frame_quat;
  mesh.source = a.where();
  asset.model_index = static_cast<int>(model_.meshes.size());
  model_.meshes.push_back(std::move(mesh));
  meshes_[*name] = std::move(asset);
}

// -------------------------------------------------------------------------------- bodies, world

// Reads a <body> (or the <worldbody> sections when parent < 0): the body itself, its joints,
// geoms, sites and inertial, then its child bodies (depth-first, MuJoCo's numbering).
void Importer::ReadBody(const std::vector<const XMLElement*>& elements, int parent, int childclass,
                        const FrameOffset& frame) {
  const bool is_world = parent < 0;
  const int body_index = is_world ? 0 : AddBody(elements.front(), parent, &childclass, frame);
  BodyContents contents;
  for (const XMLElement* container : elements)
    CollectBodyContents(container, body_index, childclass, FrameOffset{}, false, &contents);
  if (!is_world) CheckBodyJoints(body_index);

  // Geoms, with mass properties where MuJoCo infers them (inertiafromgeom, inertiagrouprange).
  const bool explicit_inertial = contents.inertial != nullptr;
  const bool geoms_give_inertia =
      !is_world && (compiler_.inertiafromgeom == InertiaFromGeom::kTrue ||
                    (!explicit_inertial && compiler_.inertiafromgeom == InertiaFromGeom::kAuto));
  std::vector<int> geom_indices;
  std::vector<GeomMass> geom_masses;
  for (PendingGeom& g : contents.geoms) {
    const bool infer = !is_world && (!explicit_inertial || compiler_.inertiafromgeom == InertiaFromGeom::kTrue) &&
                       InInertiaGroups(g.spec.group);
    GeomMass gm;
    geom_indices.push_back(AddGeom(body_index, g.spec, g.name, g.where, g.frame, infer, &gm));
    geom_masses.push_back(gm);
  }

  if (!is_world) {
    Body& body = model_.bodies[body_index];
    std::optional<BodyMass> mass;
    if (explicit_inertial) mass = ReadInertial(contents.inertial);
    if (geoms_give_inertia) {
      if (std::optional<BodyMass> from_geoms = MassFromGeoms(body, geom_indices, geom_masses)) mass = from_geoms;
    }
    if (!mass) {
      // MuJoCo 2.2.2 copies the body frame into an undefined inertial frame (mass stays 0).
      mass = BodyMass{};
      mass->pos = body.pos;
      mass->quat = body.quat;
    }
    SetBodyInertial(body, *mass);
  }

  for (const PendingChild& c : contents.children) ReadBody({c.element}, body_index, c.childclass, c.frame);
}

int Importer::AddBody(const XMLElement* e, int parent, int* childclass, const FrameOffset& frame) {
  Attributes a = Attrs(e);
  Body body;
  body.name = OrDefault(a.Text("name"));
  body.parent = parent;
  body.source = a.where();
  if (auto cc = a.Text("childclass")) *childclass = ClassNamed(a, *cc);
  a.Vector3("pos", &body.pos);
  Orientation o;
  ReadOrientation(a, o);
  body.quat = Resolve(o, body.source, "body");
  frame.Apply(&body.pos, &body.quat);
  a.Bool("mocap", &body.mocap);
  a.Unsupported("gravcomp", "0");
  a.Ignore({"user", "sleep"});
  a.Finish();
  model_.bodies.push_back(std::move(body));
  weld_of_body_.push_back(weld_of_body_[parent]);
  return static_cast<int>(model_.bodies.size()) - 1;
}

// The elements of a body (or of a <frame> inside it, with the frame's offset and childclass):
// joints and sites are added at once, geoms wait for the inertial, child bodies for the end.
void Importer::CollectBodyContents(const XMLElement* container, int body, int cls, const FrameOffset& offset,
                                   bool in_frame, BodyContents* out) {
  const bool is_world = body == 0;
  for (const XMLElement* c : files_.Children(container)) {
    const std::string kind = c->Name();
    const SourceLocation where = files_.Where(c);
    if (kind == "body") {
      out->children.push_back({c, cls, offset});
    } else if (kind == "geom") {
      Attributes a = Attrs(c);
      PendingGeom g{classes_[ClassOf(a, cls)].geom, OrDefault(a.Text("name")), where, offset};
      ReadGeomAttributes(a, g.spec);
      a.Finish();
      const bool visual = g.spec.contype == 0 && g.spec.conaffinity == 0;
      if (!(compiler_.discardvisual && visual)) out->geoms.push_back(std::move(g));
    } else if (kind == "site") {
      Attributes a = Attrs(c);
      SiteSpec site = classes_[ClassOf(a, cls)].site;
      const std::string name = OrDefault(a.Text("name"));
      ReadSiteAttributes(a, site);
      a.Finish();
      AddSite(body, site, name, where, offset);
    } else if (kind == "joint" || kind == "freejoint") {
      if (is_world) Fail(where, "<" + kind + "> cannot be used in <worldbody>");
      if (in_frame) Fail(where, "<" + kind + "> inside a <frame> is not supported");
      Attributes a = Attrs(c);
      const std::string name = OrDefault(a.Text("name"));
      JointSpec joint;  // a <freejoint> takes no defaults
      if (kind == "freejoint") {
        joint.type = JointType::kFree;
        a.Ignore({"group", "align"});
      } else {
        joint = classes_[ClassOf(a, cls)].joint;
        ReadJointAttributes(a, joint);
      }
      a.Finish();
      AddJoint(body, joint, name, where, kind == "freejoint");
    } else if (kind == "inertial") {
      if (is_world) Fail(where, "<inertial> cannot be used in <worldbody>");
      if (out->inertial) Fail(where, "a body has at most one <inertial>");
      out->inertial = c;
    } else if (kind == "frame") {
      Attributes a = Attrs(c);
      int inner_cls = cls;
      if (auto cc = a.Text("childclass")) inner_cls = ClassNamed(a, *cc);
      FrameOffset inner;
      a.Vector3("pos", &inner.pos);
      Orientation o;
      ReadOrientation(a, o);
      inner.quat = Resolve(o, where, "frame");
      a.Ignore({"name"});
      a.Finish();
      offset.Apply(&inner.pos, &inner.quat);
      CollectBodyContents(c, body, inner_cls, inner, true, out);
    } else if (kind == "camera" || kind == "light") {
      may_reference_bodies_ = true;  // rendering only, but it blocks fusestatic
    } else if (kind == "composite" || kind == "flexcomp" || kind == "plugin" || kind == "attach" ||
               kind == "replicate") {
      Fail(where, "<" + kind + "> is not supported by this importer");
    } else {
      model_.warnings.push_back({where, "unknown element <" + kind + "> in <body> ignored"});
    }
  }
}

Importer::BodyMass Importer::ReadInertial(const XMLElement* e) {
  Attributes a = Attrs(e);
  BodyMass m;
  if (!a.Vector3("pos", &m.pos)) a.Fail("attribute 'pos' is required");
  if (!a.Number("mass", &m.mass)) a.Fail("attribute 'mass' is required");
  Orientation o;
  std::optional<Mat3> fullinertia;
  ReadOrientation(a, o, true, &fullinertia);
  const bool has_diag = a.Vector3("diaginertia", &m.principal);
  if (has_diag && fullinertia) a.Fail("give either diaginertia or fullinertia, not both");
  if (!has_diag && !fullinertia) a.Fail("one of 'diaginertia' or 'fullinertia' is required");
  a.Finish();
  m.quat = Resolve(o, a.where(), "inertial");
  if (fullinertia) {
    Eigen::SelfAdjointEigenSolver<Mat3> eig(*fullinertia);
    m.principal = eig.eigenvalues().reverse();
    if (!(m.principal[2] >= kEps)) a.Fail("attribute 'fullinertia': inertia must have positive eigenvalues");
    m.full = *fullinertia;
  }
  return m;
}

// MuJoCo's GeomFrame: one geom gives its own frame and moments; several are combined about their
// common centre of mass. Geoms outside inertiagrouprange do not count. None: no result.
std::optional<Importer::BodyMass> Importer::MassFromGeoms(const Body& body, const std::vector<int>& geom_indices,
                                                          const std::vector<GeomMass>& geom_masses) const {
  std::vector<int> sel;
  for (size_t i = 0; i < geom_indices.size(); ++i)
    if (InInertiaGroups(model_.geoms[geom_indices[i]].group)) sel.push_back(static_cast<int>(i));
  if (sel.empty()) return std::nullopt;
  BodyMass m;
  if (sel.size() == 1) {
    const Geom& g = model_.geoms[geom_indices[sel[0]]];
    m.pos = g.pos;
    m.quat = g.quat;
    m.mass = geom_masses[sel[0]].mass;
    m.principal = geom_masses[sel[0]].principal;
    return m;
  }
  Vec3 first_moment = Vec3::Zero();
  for (int i : sel) {
    m.mass += geom_masses[i].mass;
    first_moment += geom_masses[i].mass * model_.geoms[geom_indices[i]].pos;
  }
  if (m.mass < kMinVal) Fail(body.source, "body '" + body.name + "': mass of its geoms is too small to compute a centre of mass");
  m.pos = first_moment / m.mass;
  Mat3 total = Mat3::Zero();
  for (int i : sel) {
    const Geom& g = model_.geoms[geom_indices[i]];
    const Mat3 r = g.quat.toRotationMatrix();
    total += r * geom_masses[i].principal.asDiagonal() * r.transpose() + OffsetInertia(geom_masses[i].mass, g.pos - m.pos);
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig(total);
  m.principal = eig.eigenvalues().reverse();
  if (!(m.principal[2] >= kEps)) Fail(body.source, "body '" + body.name + "': inertia from geoms has a zero principal moment");
  m.full = total;
  return m;
}

// Bounds and the triangle inequality, applied to the principal moments as MuJoCo does, then the
// full tensor in the body frame.
void Importer::SetBodyInertial(Body& body, const BodyMass& m) const {
  double mass = std::max(m.mass, compiler_.boundmass);
  Vec3 principal = m.principal.cwiseMax(compiler_.boundinertia);
  if (mass < 0 || (principal.array() < 0).any()) Fail(body.source, "body '" + body.name + "': mass and inertia cannot be negative");
  if (principal[0] + principal[1] < principal[2] || principal[0] + principal[2] < principal[1] ||
      principal[1] + principal[2] < principal[0]) {
    if (!compiler_.balanceinertia)
      Fail(body.source, "body '" + body.name + "': inertia must satisfy A + B >= C (or set <compiler balanceinertia=\"true\">)");
    principal.setConstant(principal.sum() / 3);
  }
  body.inertial.mass = mass;
  body.inertial.com = m.pos;
  if (m.full && principal == m.principal) {
    body.inertial.inertia = *m.full;  // exact, not rebuilt from an eigendecomposition
    return;
  }
  Mat3 axes = m.quat.toRotationMatrix();
  if (m.full) axes = Eigen::SelfAdjointEigenSolver<Mat3>(*m.full).eigenvectors().rowwise().reverse();
  body.inertial.inertia = axes * principal.asDiagonal() * axes.transpose();
}

void Importer::AddJoint(int body, const JointSpec& spec, const std::string& name, const SourceLocation& where,
                        bool is_free_element) {
  Joint j;
  j.name = name;
  j.type = spec.type;
  j.body = body;
  j.source = where;
  const std::string what = "joint '" + name + "'";
  j.pos = spec.pos;
  j.axis = spec.axis;
  bool limited = false;
  if (j.type == JointType::kFree) {
    j.pos = Vec3::Zero();
    j.axis = Vec3::UnitZ();
    if (spec.limited == Limited::kTrue) Fail(where, what + ": a free joint cannot be limited");
  } else {
    limited = ResolveLimited(spec.limited, spec.range, compiler_.autolimits, where, what, "");
  }
  if (j.type == JointType::kBall) j.axis = Vec3::UnitZ();
  if (NormalizeInPlace(j.axis) < kEps) Fail(where, what + ": zero-length axis");
  j.limited = limited;
  j.range[0] = spec.range[0];
  j.range[1] = spec.range[1];
  const bool angular = j.type == JointType::kHinge || j.type == JointType::kBall;
  if (limited) {
    if (j.type != JointType::kBall && !(j.range[0] < j.range[1]))
      Fail(where, what + ": range lower bound must be below the upper bound");
    if (j.type == JointType::kBall && j.range[0] != 0) Fail(where, what + ": a ball joint range must start at 0");
    if (compiler_.degree && angular) {
      j.range[0] *= kPi / 180.0;
      j.range[1] *= kPi / 180.0;
    }
  }
  j.ref = spec.ref;
  j.springref = spec.springref;
  if (compiler_.degree && j.type == JointType::kHinge) {
    j.ref *= kPi / 180.0;
    j.springref *= kPi / 180.0;
  }
  j.armature = spec.armature;
  j.damping = spec.damping;
  j.frictionloss = spec.frictionloss;
  j.stiffness = spec.stiffness;
  j.margin = spec.margin;
  std::copy(spec.solreflimit, spec.solreflimit + 2, j.solref_limit);
  std::copy(spec.solimplimit, spec.solimplimit + 5, j.solimp_limit);
  std::copy(spec.solreffriction, spec.solreffriction + 2, j.solref_friction);
  std::copy(spec.solimpfriction, spec.solimpfriction + 5, j.solimp_friction);
  if (!is_free_element) {
    j.actuator_force_limited = ResolveLimited(spec.actuatorfrclimited, spec.actuatorfrcrange, compiler_.autolimits,
                                              where, what, "actuatorfrc");
    j.actuator_force_range[0] = spec.actuatorfrcrange[0];
    j.actuator_force_range[1] = spec.actuatorfrcrange[1];
    if (j.actuator_force_limited && !(j.actuator_force_range[0] <= j.actuator_force_range[1]))
      Fail(where, what + ": actuatorfrcrange lower bound must not exceed the upper bound");
  }
  if (j.type == JointType::kFree && model_.bodies[body].parent != 0)
    Fail(where, what + ": a free joint can only move a child of the world");
  model_.bodies[body].joints.push_back(static_cast<int>(model_.joints.size()));
  model_.joints.push_back(std::move(j));
  weld_of_body_[body] = body;
}

void Importer::CheckBodyJoints(int body) {
  const Body& b = model_.bodies[body];
  int dofs = 0;
  bool seen_ball = false;
  for (int ji : b.joints) {
    const Joint& j = model_.joints[ji];
    dofs += j.dof_size();
    if ((j.type == JointType::kBall || j.type == JointType::kHinge) && seen_ball)
      Fail(j.source, "joint '" + j.name + "': a rotation after a ball joint in the same body is not allowed");
    if (j.type == JointType::kBall) seen_ball = true;
    if (j.type == JointType::kFree && b.joints.size() > 1)
      Fail(j.source, "joint '" + j.name + "': a free joint must be the only joint of its body");
  }
  if (dofs > 6) Fail(b.source, "body '" + b.name + "' has more than 6 degrees of freedom");
  if (b.mocap && (!b.joints.empty() || b.parent != 0)) Fail(b.source, "mocap body '" + b.name + "' must be a fixed child of the world");
}

int Importer::AddGeom(int body, GeomSpec spec, const std::string& name, const SourceLocation& where,
                      const FrameOffset& frame, bool infer_inertia, GeomMass* mass_out) {
  const std::string what = "geom '" + name + "'";
  Geom g;
  g.name = name;
  g.body = body;
  g.source = where;
  g.type = spec.type;
  if (spec.condim != 1 && spec.condim != 3 && spec.condim != 4 && spec.condim != 6)
    Fail(where, what + ": condim must be 1, 3, 4 or 6");
  Vec3 size(spec.size[0], spec.size[1], spec.size[2]);
  Vec3 pos = spec.pos;
  Quat quat = Resolve(spec.orientation, where, "geom");

  const MeshAsset* mesh = nullptr;
  if (!spec.mesh.empty()) {
    auto it = meshes_.find(spec.mesh);
    if (it == meshes_.end()) Fail(where, what + ": unknown mesh '" + spec.mesh + "'");
    mesh = &it->second;
  } else if (g.type == GeomType::kMesh) {
    Fail(where, what + ": a mesh geom needs a 'mesh' attribute");
  }
  if (spec.fromto) {
    if (g.type != GeomType::kCapsule && g.type != GeomType::kCylinder && g.type != GeomType::kEllipsoid &&
        g.type != GeomType::kBox)
      Fail(where, what + ": fromto needs a capsule, cylinder, ellipsoid or box");
    if (mesh) Fail(where, what + ": fromto cannot be used with a mesh");
    if (pos != Vec3::Zero()) Fail(where, what + ": both pos and fromto given");
    const auto& ft = *spec.fromto;
    const Vec3 from(ft[0], ft[1], ft[2]), to(ft[3], ft[4], ft[5]);
    const Vec3 axis = from - to;
    size[1] = axis.norm() / 2;
    if (size[1] < kEps) Fail(where, what + ": fromto points are too close");
    if (g.type == GeomType::kEllipsoid || g.type == GeomType::kBox) {
      size[2] = size[1];
      size[1] = size[0];
    }
    pos = (from + to) / 2;
    quat = QuatFromZAxis(axis);
  }
  if (mesh) {
    const MeshMassProperties& mp = mesh->props;
    if (g.type != GeomType::kMesh) {
      // A primitive fitted to the mesh's equivalent inertia box (MuJoCo's default fit).
      if (compiler_.fitaabb) Fail(where, what + ": fitaabb is not supported");
      const Vec3& b = mp.box_half_sizes;
      switch (g.type) {
        case GeomType::kSphere: size[0] = b.sum() / 3; break;
        case GeomType::kCapsule:
          size[0] = (b[0] + b[1]) / 2;
          size[1] = std::max(0.0, b[2] - size[0] / 2);
          break;
        case GeomType::kCylinder:
          size[0] = (b[0] + b[1]) / 2;
          size[1] = b[2];
          break;
        case GeomType::kBox:
        case GeomType::kEllipsoid: size = b; break;
        default: Fail(where, what + ": cannot fit this geom type to a mesh");
      }
      size *= spec.fitscale;
    } else {
      g.mesh = mesh->model_index;
      size = mp.aabb_half_sizes;
    }
    pos += quat * mp.frame_pos;
    quat = quat * mp.frame_quat;
  }
  // MuJoCo checks sizes after the mesh fit.
  if (g.type == GeomType::kPlane) {
    if (!(size[2] > 0)) Fail(where, what + ": plane size[2] (grid spacing) must be positive");
    if (weld_of_body_[body] != 0) Fail(where, what + ": planes are only allowed in static bodies");
  } else {
    for (int i = 0; i < RequiredSizeCount(g.type); ++i)
      if (!(size[i] > 0)) Fail(where, what + ": size must be positive (" + ToString(g.type) + " needs " +
                                          std::to_string(RequiredSizeCount(g.type)) + " positive numbers)");
  }
  frame.Apply(&pos, &quat);
  g.size = size;
  g.pos = pos;
  g.quat = quat.normalized();
  g.contype = spec.contype;
  g.conaffinity = spec.conaffinity;
  g.condim = spec.condim;
  g.friction = Vec3(spec.friction[0], spec.friction[1], spec.friction[2]);
  g.priority = spec.priority;
  g.density = spec.density;
  g.mass = spec.mass;
  g.margin = spec.margin;
  g.gap = spec.gap;
  std::copy(spec.solref, spec.solref + 2, g.solref);
  std::copy(spec.solimp, spec.solimp + 5, g.solimp);
  g.solmix = spec.solmix;
  g.group = spec.group;
  g.rgba = Eigen::Vector4d(spec.rgba[0], spec.rgba[1], spec.rgba[2], spec.rgba[3]);

  // Mass and inertia, MuJoCo's rule: an explicit mass sets the density from the volume.
  GeomMass gm;
  if (infer_inertia) {
    const bool is_mesh = g.type == GeomType::kMesh;
    const double volume = is_mesh ? mesh->props.geom_volume : PrimitiveVolume(g.type, size);
    if (spec.mass) {
      if (*spec.mass != 0 && volume > kMinVal) gm.mass = *spec.mass;
    } else {
      gm.mass = spec.density * volume;
    }
    if (gm.mass != 0) gm.principal = is_mesh ? mesh->props.PrincipalInertia(gm.mass) : PrimitiveInertia(g.type, size, gm.mass);
    if (gm.mass < 0 || (gm.principal.array() < 0).any() || spec.density < 0)
      Fail(where, what + ": mass, inertia or density are negative");
  }
  *mass_out = gm;
  model_.bodies[body].geoms.push_back(static_cast<int>(model_.geoms.size()));
  model_.geoms.push_back(std::move(g));
  return static_cast<int>(model_.geoms.size()) - 1;
}

void Importer::AddSite(int body, const SiteSpec& spec, const std::string& name, const SourceLocation& where,
                       const FrameOffset& frame) {
  Site s;
  s.name = name;
  s.body = body;
  s.source = where;
  s.size = Vec3(spec.size[0], spec.size[1], spec.size[2]);
  s.pos = spec.pos;
  s.quat = Resolve(spec.orientation, where, "site");
  if (spec.fromto) {
    const auto& ft = *spec.fromto;
    const Vec3 from(ft[0], ft[1], ft[2]), to(ft[3], ft[4], ft[5]);
    const Vec3 axis = from - to;
    s.size[1] = axis.norm() / 2;
    if (s.size[1] < kEps) Fail(where, "site '" + name + "': fromto points are too close");
    if (spec.type == static_cast<int>(GeomType::kEllipsoid) || spec.type == static_cast<int>(GeomType::kBox)) {
      s.size[2] = s.size[1];
      s.size[1] = s.size[0];
    }
    s.pos = (from + to) / 2;
    s.quat = QuatFromZAxis(axis);
  }
  if (spec.type == static_cast<int>(GeomType::kMesh) || spec.type == static_cast<int>(GeomType::kPlane) || spec.type < 0)
    Fail(where, "site '" + name + "': sites cannot be meshes, planes or height fields");
  frame.Apply(&s.pos, &s.quat);
  model_.bodies[body].sites.push_back(static_cast<int>(model_.sites.size()));
  model_.sites.push_back(std::move(s));
}

// MuJoCo's fusestatic: every body without joints (and not mocap) is merged into its parent, the
// world included; its geoms and sites move to the parent, masses combine (the world's stays 0),
// its children are re-attached to the parent.
void Importer::FuseStaticBodies() {
  // Implemented as a rebuild of the body list in depth-first order.
  const std::vector<Body> old = model_.bodies;
  std::vector<int> new_index(old.size(), -1);
  std::vector<Vec3> offset_pos(old.size(), Vec3::Zero());  // old body frame in its new body
  std::vector<Quat> offset_quat(old.size(), Quat::Identity());
  std::vector<Body> bodies;
  bodies.push_back(old[0]);
  new_index[0] = 0;
  for (size_t i = 1; i < old.size(); ++i) {
    const Body& b = old[i];
    const int p = b.parent;
    const bool fuse = b.joints.empty() && !b.mocap;
    if (fuse) {
      new_index[i] = new_index[p];
      offset_quat[i] = offset_quat[p] * b.quat;
      offset_pos[i] = offset_pos[p] + offset_quat[p] * b.pos;
      if (new_index[p] == 0) continue;  // fused into the world: its mass is of no consequence
      Body& target = bodies[new_index[p]];
      // Combine mass properties in the target body's frame.
      const Mat3 r = offset_quat[i].toRotationMatrix();
      const double m1 = target.inertial.mass, m2 = b.inertial.mass;
      const Vec3 c2 = offset_pos[i] + offset_quat[i] * b.inertial.com;
      const double m = m1 + m2;
      Vec3 com = m > 0 ? Vec3((m1 * target.inertial.com + m2 * c2) / m) : target.inertial.com;
      Mat3 inertia = target.inertial.inertia + OffsetInertia(m1, target.inertial.com - com) +
                     r * b.inertial.inertia * r.transpose() + OffsetInertia(m2, c2 - com);
      target.inertial = Inertial{m, com, inertia};
    } else {
      Body nb = b;
      nb.parent = new_index[p];
      nb.pos = offset_pos[p] + offset_quat[p] * b.pos;
      nb.quat = offset_quat[p] * b.quat;
      nb.geoms.clear();
      nb.sites.clear();
      new_index[i] = static_cast<int>(bodies.size());
      bodies.push_back(nb);
    }
  }
  // Geoms and sites: re-attach, moving fused ones into their new body's frame, and renumber by body.
  std::vector<std::vector<int>> geoms_of(bodies.size()), sites_of(bodies.size());
  for (size_t i = 0; i < old.size(); ++i) {
    for (int gi : old[i].geoms) {
      Geom& g = model_.geoms[gi];
      g.pos = offset_pos[i] + offset_quat[i] * g.pos;
      g.quat = offset_quat[i] * g.quat;
      g.body = new_index[i];
      geoms_of[new_index[i]].push_back(gi);
    }
    for (int si : old[i].sites) {
      Site& s = model_.sites[si];
      s.pos = offset_pos[i] + offset_quat[i] * s.pos;
      s.quat = offset_quat[i] * s.quat;
      s.body = new_index[i];
      sites_of[new_index[i]].push_back(si);
    }
  }
  std::vector<Geom> geoms;
  std::vector<Site> sites;
  for (size_t b = 0; b < bodies.size(); ++b) {
    for (int gi : geoms_of[b]) {
      bodies[b].geoms.push_back(static_cast<int>(geoms.size()));
      geoms.push_back(model_.geoms[gi]);
    }
    for (int si : sites_of[b]) {
      bodies[b].sites.push_back(static_cast<int>(sites.size()));
      sites.push_back(model_.sites[si]);
    }
  }
  for (Joint& j : model_.joints) j.body = new_index[j.body];
  std::vector<int> welds(bodies.size(), 0);
  for (size_t i = 0; i < old.size(); ++i) welds[new_index[i]] = weld_of_body_[i] ? new_index[weld_of_body_[i]] : 0;
  model_.bodies = std::move(bodies);
  model_.geoms = std::move(geoms);
  model_.sites = std::move(sites);
  weld_of_body_ = std::move(welds);
}

// ------------------------------------------------------------------ contact, actuators, keys

void Importer::RejectSection(const XMLElement* e, const std::string& what) {
  for (const XMLElement* child : files_.Children(e))
    Fail(files_.Where(child), "<" + std::string(child->Name()) + ">: " + what + " are not supported by this importer");
}

void Importer::ReadContact(const XMLElement* e) {
  for (const XMLElement* child : files_.Children(e)) {
    Attributes a = Attrs(child);
    const std::string kind = child->Name();
    if (kind != "exclude") {
      if (kind == "pair") a.Fail("explicit contact pairs are not supported by this importer");
      a.Warn("unknown element in <contact> ignored");
      continue;
    }
    ContactExclude ex;
    ex.source = a.where();
    for (int k = 0; k < 2; ++k) {
      const char* attr = k == 0 ? "body1" : "body2";
      auto name = a.Text(attr);
      if (!name) a.Fail(std::string("attribute '") + attr + "' is required");
      const int index = model_.FindBody(*name);
      if (index < 0) a.Fail(std::string("attribute '") + attr + "': unknown body '" + *name + "'");
      (k == 0 ? ex.body1 : ex.body2) = index;
    }
    a.Ignore({"name"});
    a.Finish();
    model_.contact_excludes.push_back(ex);
    may_reference_bodies_ = true;
  }
}

void Importer::ReadActuators(const XMLElement* e) {
  for (const XMLElement* child : files_.Children(e)) {
    Attributes a = Attrs(child);
    const std::string kind = child->Name();
    ActuatorSpec spec = classes_[ClassOf(a, 0)].actuator;
    ReadActuatorAttributes(a, kind, spec);
    Actuator act;
    act.name = OrDefault(a.Text("name"));
    act.source = a.where();
    const std::string what = "actuator '" + act.name + "'";
    for (const char* trn : {"tendon", "site", "body", "jointinparent", "cranksite", "slidersite", "refsite"})
      if (a.Has(trn)) a.Fail(std::string("attribute '") + trn + "': only joint transmissions are supported");
    auto joint = a.Text("joint");
    if (!joint) a.Fail("attribute 'joint' is required");
    act.joint = model_.FindJoint(*joint);
    if (act.joint < 0) a.Fail("attribute 'joint': unknown joint '" + *joint + "'");
    a.Finish();
    const Joint& j = model_.joints[act.joint];
    if (j.type == JointType::kFree || j.type == JointType::kBall)
      a.Fail("attribute 'joint': only hinge and slide joints can be actuated by this importer");
    act.gear = spec.gear[0];

    // Classify the general actuator as one of the kinds RobotModel knows.
    if (spec.dyntype != kDynNone) a.Fail(what + ": actuator dynamics (dyntype) are not supported");
    if (spec.gaintype != kGainFixed) a.Fail(what + ": only fixed gains are supported");
    for (int i = 1; i < 10; ++i)
      if (spec.gainprm[i] != 0) a.Fail(what + ": gainprm beyond the first value is not supported");
    const double gain = spec.gainprm[0];
    if (spec.biastype == kBiasNone) {
      if (gain != 1) a.Fail(what + ": a motor with gain other than 1 is not supported (use gear)");
      act.type = ActuatorType::kMotor;
    } else if (spec.biastype == kBiasAffine) {
      for (int i = 3; i < 10; ++i)
        if (spec.biasprm[i] != 0) a.Fail(what + ": biasprm beyond the third value is not supported");
      if (spec.biasprm[0] != 0) a.Fail(what + ": a constant bias (biasprm[0]) is not supported");
      if (spec.biasprm[1] == 0 && gain != 0 && spec.biasprm[2] == -gain) {
        act.type = ActuatorType::kVelocity;
        act.kv = gain;
      } else if (spec.biasprm[1] == -gain) {
        act.type = ActuatorType::kPosition;
        act.kp = gain;
        if (spec.biasprm[2] <= 0) {
          act.kv = -spec.biasprm[2];
        } else {
          dampratios_.push_back({static_cast<int>(model_.actuators.size()), spec.biasprm[2]});
        }
      } else {
        a.Fail(what + ": gain/bias parameters are not a motor, position (PD) or velocity servo");
      }
    } else {
      a.Fail(what + ": only none and affine bias types are supported");
    }

    act.ctrl_limited = ResolveLimited(spec.ctrllimited, spec.ctrlrange, compiler_.autolimits, act.source, what, "ctrl");
    act.ctrl_range[0] = spec.ctrlrange[0];
    act.ctrl_range[1] = spec.ctrlrange[1];
    if (spec.inheritrange > 0) {
      if (spec.ctrlrange[0] != 0 || spec.ctrlrange[1] != 0) a.Fail(what + ": ctrlrange and inheritrange cannot both be given");
      if (!j.limited) a.Fail(what + ": inheritrange needs a limited joint");
      const double mid = (j.range[0] + j.range[1]) / 2, half = (j.range[1] - j.range[0]) / 2 * spec.inheritrange;
      act.ctrl_limited = true;
      act.ctrl_range[0] = mid - half;
      act.ctrl_range[1] = mid + half;
    }
    if (act.ctrl_limited && !(act.ctrl_range[0] < act.ctrl_range[1])) a.Fail(what + ": invalid ctrlrange (lower must be below upper)");
    act.force_limited = ResolveLimited(spec.forcelimited, spec.forcerange, compiler_.autolimits, act.source, what, "force");
    act.force_range[0] = spec.forcerange[0];
    act.force_range[1] = spec.forcerange[1];
    if (act.force_limited && !(act.force_range[0] < act.force_range[1])) a.Fail(what + ": invalid forcerange (lower must be below upper)");
    model_.actuators.push_back(std::move(act));
    may_reference_bodies_ = true;
  }
}

// Joint-space inertia of a hinge or slide joint at the reference pose (MuJoCo dof_M0): the
// composite inertia of the joint body's subtree seen along the joint axis, plus armature.
double Importer::ReflectedInertia(int joint) const {
  const Joint& j = model_.joints[joint];
  const int root = j.body;
  // Poses of the subtree bodies in the root body's frame (bodies are in depth-first order).
  const int n = static_cast<int>(model_.bodies.size());
  std::vector<Vec3> pos(n, Vec3::Zero());
  std::vector<Quat> quat(n, Quat::Identity());
  std::vector<bool> inside(n, false);
  inside[root] = true;
  double mass = 0;
  Vec3 first_moment = Vec3::Zero();
  Mat3 inertia_at_origin = Mat3::Zero();
  for (int b = root; b < n; ++b) {
    const Body& body = model_.bodies[b];
    if (b != root) {
      if (body.parent < 0 || !inside[body.parent]) continue;
      inside[b] = true;
      pos[b] = pos[body.parent] + quat[body.parent] * body.pos;
      quat[b] = quat[body.parent] * body.quat;
    }
    const Mat3 r = quat[b].toRotationMatrix();
    const Vec3 com = pos[b] + quat[b] * body.inertial.com;
    const double m = body.inertial.mass;
    mass += m;
    first_moment += m * com;
    inertia_at_origin += r * body.inertial.inertia * r.transpose() + OffsetInertia(m, com);
  }
  if (j.type == JointType::kSlide) return mass + j.armature;
  // Inertia about the anchor: shift from the origin to the anchor point through the COM.
  const Vec3 c = mass > 0 ? Vec3(first_moment / mass) : Vec3::Zero();
  const Mat3 about_com = inertia_at_origin - OffsetInertia(mass, c);
  const Mat3 about_anchor = about_com + OffsetInertia(mass, c - j.pos);
  return j.axis.dot(about_anchor * j.axis) + j.armature;
}

void Importer::ReadKeyframes(const XMLElement* e) {
  const VecX q0 = model_.ReferenceQpos();
  for (const XMLElement* child : files_.Children(e)) {
    Attributes a = Attrs(child);
    if (std::strcmp(child->Name(), "key") != 0) {
      a.Warn("unknown element in <keyframe> ignored");
      continue;
    }
    Keyframe k;
    k.name = OrDefault(a.Text("name"));
    a.Number("time", &k.time);
    auto sized = [&](const char* attr, int n, const VecX& fallback) {
      auto v = a.NumberList(attr);
      if (!v || v->empty()) return fallback;
      if (static_cast<int>(v->size()) != n)
        a.Fail(std::string("attribute '") + attr + "': expected " + std::to_string(n) + " numbers, got " +
               std::to_string(v->size()));
      return VecX(Eigen::Map<const VecX>(v->data(), n));
    };
    k.qpos = sized("qpos", model_.nq(), q0);
    k.qvel = sized("qvel", model_.nv(), VecX::Zero(model_.nv()));
    k.ctrl = sized("ctrl", model_.nu(), VecX::Zero(model_.nu()));
    if (auto act = a.NumberList("act"); act && !act->empty()) a.Fail("attribute 'act': the model has no actuator activations");
    for (const char* mocap : {"mpos", "mquat"})
      if (auto v = a.NumberList(mocap); v && !v->empty()) a.Warn(std::string("attribute '") + mocap + "' (mocap poses) not imported");
    a.Finish();
    model_.keyframes.push_back(std::move(k));
  }
}

}  // namespace
}  // namespace mjcf

RobotModel ParseMjcfString(const std::string& xml, const std::string& virtual_path) {
  return mjcf::Importer(xml, virtual_path).Run();
}

RobotModel LoadMjcf(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": file not found");
  return ParseMjcfString(ReadFileToString(path), path);
}

}  // namespace rfb::sim
