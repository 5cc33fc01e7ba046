#include "sim/mujoco/mujoco222_compat.h"

#include <tinyxml2.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "sim/mujoco/mujoco_model.h"
#include "sim/util/error.h"

namespace rfb::sim {

namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLDocument;
using tinyxml2::XMLElement;

// Every element carries its origin ("file:line") in this attribute while we work; it is removed
// before the text is written.
constexpr const char* kSourceAttribute = "rfb_source";

constexpr double kPi = 3.14159265358979323846;

// Option attributes and flags of MuJoCo 3 that 2.2.2 does not know. None of them changes a
// quantity the parity checks compare (they tune the solver or the integration of damping).
const std::set<std::string> kMujoco3OptionAttributes = {
    "ls_iterations", "ls_tolerance", "ccd_iterations", "ccd_tolerance", "sdf_iterations",
    "sdf_initpoints", "actuatorgroupdisable", "sleep_tolerance"};
const std::set<std::string> kMujoco3Flags = {"eulerdamp", "nativeccd", "island", "autoreset",
                                             "invdiscrete", "sleep"};
// Sensor elements 2.2.2 understands; others are dropped (sensors do not enter the parity checks).
const std::set<std::string> kMujoco222Sensors = {
    "touch", "accelerometer", "velocimeter", "gyro", "force", "torque", "magnetometer",
    "rangefinder", "jointpos", "jointvel", "tendonpos", "tendonvel", "actuatorpos", "actuatorvel",
    "actuatorfrc", "ballquat", "ballangvel", "jointlimitpos", "jointlimitvel", "jointlimitfrc",
    "tendonlimitpos", "tendonlimitvel", "tendonlimitfrc", "framepos", "framequat", "framexaxis",
    "frameyaxis", "framezaxis", "framelinvel", "frameangvel", "framelinacc", "frameangacc",
    "subtreecom", "subtreelinvel", "subtreeangmom", "clock", "user"};
const std::set<std::string> kActuatorTags = {"general", "motor", "position", "velocity",
                                             "intvelocity", "damper", "cylinder", "muscle",
                                             "adhesion"};

std::string SourceOf(const XMLElement* element) {
  const char* source = element->Attribute(kSourceAttribute);
  return source ? source : "";
}

std::string Describe(const XMLElement* element) {
  std::string where = SourceOf(element) + " " + element->Name();
  if (const char* name = element->Attribute("name")) where += std::string(" '") + name + "'";
  return where;
}

[[noreturn]] void FailAt(const XMLElement* element, const std::string& message) {
  throw InputError(SourceOf(element) + ": " + message);
}

void TagSources(XMLElement* element, const std::string& file) {
  element->SetAttribute(kSourceAttribute, (file + ":" + std::to_string(element->GetLineNum())).c_str());
  for (XMLElement* child = element->FirstChildElement(); child; child = child->NextSiblingElement())
    TagSources(child, file);
}

void RemoveSourceTags(XMLElement* element) {
  element->DeleteAttribute(kSourceAttribute);
  for (XMLElement* child = element->FirstChildElement(); child; child = child->NextSiblingElement())
    RemoveSourceTags(child);
}

void LoadDocument(XMLDocument* doc, const std::string& path) {
  if (!fs::exists(path)) throw InputError(path + ": file not found");
  if (doc->LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    const int line = doc->ErrorLineNum();
    ThrowInputError(path, line, std::string("malformed XML: ") + doc->ErrorStr());
  }
}

std::vector<double> ParseNumbers(const XMLElement* element, const char* attribute) {
  std::vector<double> values;
  const char* text = element->Attribute(attribute);
  if (!text) return values;
  std::istringstream in(text);
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v))
      FailAt(element, std::string("attribute '") + attribute + "': '" + token + "' is not a finite number");
    values.push_back(v);
  }
  return values;
}

std::string FormatNumber(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

std::string FormatNumbers(std::initializer_list<double> values) {
  std::string text;
  for (double v : values) text += (text.empty() ? "" : " ") + FormatNumber(v);
  return text;
}

// MJCF default classes, enough to find the effective value of an attribute.
class DefaultResolver {
 public:
  void Collect(XMLElement* default_element, const std::string& parent) {
    const char* class_attribute = default_element->Attribute("class");
    const std::string name = class_attribute ? class_attribute : (parent.empty() ? "main" : "");
    if (name.empty()) FailAt(default_element, "nested <default> without a class name");
    classes_[name] = Class{default_element, parent};
    for (XMLElement* child = default_element->FirstChildElement("default"); child;
         child = child->NextSiblingElement("default"))
      Collect(child, name);
  }

  bool HasClass(const std::string& name) const { return classes_.count(name) > 0; }

  // The class an element of the tree uses: its own, else the nearest ancestor body's childclass.
  std::string ClassOf(const XMLElement* element) const {
    if (const char* own = element->Attribute("class")) return own;
    for (const XMLElement* e = element->Parent() ? element->Parent()->ToElement() : nullptr; e;
         e = e->Parent() ? e->Parent()->ToElement() : nullptr)
      if (const char* child_class = e->Attribute("childclass")) return child_class;
    return "main";
  }

  // The element's attribute, else the nearest class in the chain whose <tag> sets it.
  const char* Find(const XMLElement* element, const std::string& tag, const char* attribute) const {
    if (const char* own = element->Attribute(attribute)) return own;
    std::string name = ClassOf(element);
    if (!HasClass(name) && name != "main") FailAt(element, "unknown default class '" + name + "'");
    for (int guard = 0; guard < 1000 && !name.empty(); ++guard) {
      auto it = classes_.find(name);
      if (it == classes_.end()) break;
      for (const XMLElement* d = it->second.element->FirstChildElement(tag.c_str()); d;
           d = d->NextSiblingElement(tag.c_str()))
        if (const char* value = d->Attribute(attribute)) return value;
      name = it->second.parent;
    }
    return nullptr;
  }

  // Removes `attribute` from every <tag> in every default class; returns the elements changed.
  std::vector<XMLElement*> RemoveFromDefaults(const std::string& tag, const char* attribute) {
    std::vector<XMLElement*> changed;
    for (auto& [name, cls] : classes_)
      for (XMLElement* d = cls.element->FirstChildElement(tag.c_str()); d; d = d->NextSiblingElement(tag.c_str()))
        if (d->Attribute(attribute)) {
          d->DeleteAttribute(attribute);
          changed.push_back(d);
        }
    return changed;
  }

 private:
  struct Class {
    XMLElement* element = nullptr;
    std::string parent;
  };
  std::map<std::string, Class> classes_;
};

std::optional<double> FindNumber(const DefaultResolver& defaults, const XMLElement* element,
                                 const std::string& tag, const char* attribute) {
  const char* text = defaults.Find(element, tag, attribute);
  if (!text) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || !std::isfinite(v)) FailAt(element, std::string("attribute '") + attribute + "' is not a number");
  return v;
}

std::optional<std::pair<double, double>> FindRange(const DefaultResolver& defaults, const XMLElement* element,
                                                   const std::string& tag, const char* attribute) {
  const char* text = defaults.Find(element, tag, attribute);
  if (!text) return std::nullopt;
  std::istringstream in(text);
  double lo = 0, hi = 0;
  if (!(in >> lo >> hi) || !std::isfinite(lo) || !std::isfinite(hi))
    FailAt(element, std::string("attribute '") + attribute + "' must hold two numbers");
  return std::make_pair(lo, hi);
}

// "limited" semantics with autolimits: "true"/"false" as written, "auto" or absent -> whether
// a range is given.
bool IsLimited(const char* limited_text, bool has_range, bool autolimits) {
  if (limited_text == nullptr || std::strcmp(limited_text, "auto") == 0) return autolimits && has_range;
  return std::strcmp(limited_text, "true") == 0;
}

void ForEachElement(XMLElement* root, const std::function<void(XMLElement*)>& visit) {
  visit(root);
  for (XMLElement* child = root->FirstChildElement(); child; child = child->NextSiblingElement())
    ForEachElement(child, visit);
}

class MjcfConverter {
 public:
  MjcfConverter(const std::string& path, CompatModel* out) : path_(path), out_(out) {
    main_dir_ = fs::absolute(path).parent_path();
  }

  void Run() {
    LoadDocument(&doc_, path_);
    XMLElement* root = doc_.RootElement();
    if (root == nullptr || std::strcmp(root->Name(), "mujoco") != 0)
      ThrowInputError(path_, root ? root->GetLineNum() : 0, "the root element must be <mujoco>");
    TagSources(root, path_);
    std::vector<std::string> include_stack = {fs::weakly_canonical(path_).string()};
    InlineIncludes(root, &include_stack);
    FixCompiler(root);
    FixOptions(root);
    for (XMLElement* d = root->FirstChildElement("default"); d; d = d->NextSiblingElement("default"))
      defaults_.Collect(d, "");
    FixJointsAndActuators(root);
    FixSensors(root);
    RemoveSourceTags(root);
    tinyxml2::XMLPrinter printer;
    doc_.Print(&printer);
    out_->xml = printer.CStr();
    if (!damp_ratio_actuators_.empty()) ResolveDampRatios();
  }

 private:
  void Note(const std::string& kind, const XMLElement* element, const std::string& change) {
    out_->changes.push_back({kind, Describe(element), change});
  }
  void Note(const std::string& kind, const std::string& where, const std::string& change) {
    out_->changes.push_back({kind, where, change});
  }

  void InlineIncludes(XMLElement* element, std::vector<std::string>* stack) {
    for (XMLElement* child = element->FirstChildElement(); child;) {
      XMLElement* next = child->NextSiblingElement();
      if (std::strcmp(child->Name(), "include") == 0) {
        const char* file = child->Attribute("file");
        if (!file) FailAt(child, "<include> needs a 'file' attribute");
        // MuJoCo resolves include files relative to the main model file's directory.
        const fs::path included = fs::path(file).is_absolute() ? fs::path(file) : main_dir_ / file;
        const std::string key = fs::weakly_canonical(included).string();
        for (const std::string& open : *stack)
          if (open == key) FailAt(child, "include cycle: '" + std::string(file) + "' includes itself");
        if (!fs::exists(included)) FailAt(child, "included file '" + included.string() + "' not found");
        auto doc = std::make_unique<XMLDocument>();
        LoadDocument(doc.get(), included.string());
        XMLElement* included_root = doc->RootElement();
        if (!included_root || std::strcmp(included_root->Name(), "mujoco") != 0)
          FailAt(child, "included file '" + included.string() + "' must have a <mujoco> root");
        TagSources(included_root, included.string());
        stack->push_back(key);
        // Expand nested includes inside the included document first, then splice its children.
        InlineIncludes(included_root, stack);
        stack->pop_back();
        // Splice the included children in order, right before the <include> element.
        for (XMLElement* part = included_root->FirstChildElement(); part; part = part->NextSiblingElement()) {
          tinyxml2::XMLNode* copy = part->DeepClone(&doc_);
          if (tinyxml2::XMLNode* before = child->PreviousSibling())
            element->InsertAfterChild(before, copy);
          else
            element->InsertFirstChild(copy);
        }
        Note("include", child, std::string("inlined '") + file + "'");
        element->DeleteChild(child);
      } else {
        InlineIncludes(child, stack);
      }
      child = next;
    }
  }

  void FixCompiler(XMLElement* root) {
    bool has_autolimits = false, has_meshdir = false, has_texturedir = false;
    XMLElement* first = nullptr;
    for (XMLElement* c = root->FirstChildElement("compiler"); c; c = c->NextSiblingElement("compiler")) {
      if (!first) first = c;
      if (const char* angle = c->Attribute("angle")) degrees_ = std::strcmp(angle, "degree") == 0;
      if (const char* autolimits = c->Attribute("autolimits")) {
        has_autolimits = true;
        autolimits_ = std::strcmp(autolimits, "true") == 0;
      }
      for (const char* dir_attribute : {"meshdir", "texturedir", "assetdir"}) {
        const char* dir = c->Attribute(dir_attribute);
        if (!dir) continue;
        if (std::strcmp(dir_attribute, "meshdir") == 0) has_meshdir = true;
        if (std::strcmp(dir_attribute, "texturedir") == 0) has_texturedir = true;
        if (!fs::path(dir).is_absolute()) {
          const std::string absolute = (main_dir_ / dir).lexically_normal().string();
          c->SetAttribute(dir_attribute, absolute.c_str());
        }
      }
      if (const char* assetdir = c->Attribute("assetdir")) {
        // 2.2.2 has no assetdir: it becomes meshdir and texturedir where those are not given.
        if (!c->Attribute("meshdir")) c->SetAttribute("meshdir", assetdir);
        if (!c->Attribute("texturedir")) c->SetAttribute("texturedir", assetdir);
        has_meshdir = has_texturedir = true;
        c->DeleteAttribute("assetdir");
        Note("assetdir", c, "assetdir -> meshdir and texturedir");
      }
    }
    if (!first) {
      first = root->InsertNewChildElement("compiler");
      root->InsertFirstChild(first);
      first->SetAttribute(kSourceAttribute, (path_ + ":" + std::to_string(root->GetLineNum())).c_str());
    }
    if (!has_autolimits) {
      first->SetAttribute("autolimits", "true");
      autolimits_ = true;
      Note("autolimits", first, "autolimits=\"true\" made explicit (MuJoCo 3 default; 2.2.2 defaults to false)");
    }
    const std::string dir = main_dir_.string();
    if (!has_meshdir) first->SetAttribute("meshdir", dir.c_str());
    if (!has_texturedir) first->SetAttribute("texturedir", dir.c_str());
  }

  void FixOptions(XMLElement* root) {
    for (XMLElement* option = root->FirstChildElement("option"); option;
         option = option->NextSiblingElement("option")) {
      if (const char* integrator = option->Attribute("integrator");
          integrator && std::strcmp(integrator, "implicitfast") == 0) {
        option->SetAttribute("integrator", "implicit");
        Note("integrator", option, "integrator implicitfast -> implicit (2.2.2 has no implicitfast)");
      }
      for (const std::string& attribute : kMujoco3OptionAttributes)
        if (option->Attribute(attribute.c_str())) {
          option->DeleteAttribute(attribute.c_str());
          Note("solver option", option, "dropped solver option '" + attribute + "' (not in 2.2.2; no effect on the checked quantities)");
        }
      for (XMLElement* flag = option->FirstChildElement("flag"); flag; flag = flag->NextSiblingElement("flag"))
        for (const std::string& name : kMujoco3Flags)
          if (flag->Attribute(name.c_str())) {
            flag->DeleteAttribute(name.c_str());
            Note("flag", flag, "dropped flag '" + name + "' (not in 2.2.2; no effect on the checked quantities)");
          }
    }
  }

  // Joint attributes as the model's compiler would see them.
  struct JointInfo {
    XMLElement* element = nullptr;
    bool hinge_like = true;   // angles (converted when angle="degree")
    bool limited = false;
    double range[2] = {0, 0};  // radians for hinges
    bool force_limited = false;
    double force_range[2] = {0, 0};
  };

  JointInfo ReadJoint(XMLElement* joint) {
    JointInfo info;
    info.element = joint;
    const bool freejoint = std::strcmp(joint->Name(), "freejoint") == 0;
    const char* type = freejoint ? "free" : defaults_.Find(joint, "joint", "type");
    const std::string type_name = type ? type : "hinge";
    info.hinge_like = type_name == "hinge" || type_name == "ball";
    if (!freejoint) {
      auto range = FindRange(defaults_, joint, "joint", "range");
      info.limited = IsLimited(defaults_.Find(joint, "joint", "limited"), range.has_value(), autolimits_);
      if (range) {
        const double scale = (info.hinge_like && degrees_) ? kPi / 180.0 : 1.0;
        info.range[0] = range->first * scale;
        info.range[1] = range->second * scale;
      }
      auto force = FindRange(defaults_, joint, "joint", "actuatorfrcrange");
      info.force_limited = IsLimited(defaults_.Find(joint, "joint", "actuatorfrclimited"), force.has_value(), autolimits_);
      if (force) {
        info.force_range[0] = force->first;
        info.force_range[1] = force->second;
      }
    }
    return info;
  }

  void FixJointsAndActuators(XMLElement* root) {
    // Joints in the tree, by name.
    std::map<std::string, JointInfo> joints;
    std::vector<XMLElement*> tree_joints;
    for (XMLElement* world = root->FirstChildElement("worldbody"); world; world = world->NextSiblingElement("worldbody"))
      ForEachElement(world, [&](XMLElement* e) {
        if (std::strcmp(e->Name(), "joint") == 0 || std::strcmp(e->Name(), "freejoint") == 0) {
          tree_joints.push_back(e);
          if (const char* name = e->Attribute("name")) joints[name] = ReadJoint(e);
        }
      });
    std::map<std::string, int> actuators_per_joint;
    std::vector<XMLElement*> actuators;
    for (XMLElement* section = root->FirstChildElement("actuator"); section;
         section = section->NextSiblingElement("actuator"))
      for (XMLElement* a = section->FirstChildElement(); a; a = a->NextSiblingElement()) {
        if (!kActuatorTags.count(a->Name())) continue;
        actuators.push_back(a);
        if (const char* joint = a->Attribute("joint")) ++actuators_per_joint[joint];
      }
    for (XMLElement* actuator : actuators) FixActuator(actuator, joints, actuators_per_joint);
    // Joints whose actuator force limit had no actuator to move to: nothing to keep.
    for (XMLElement* joint : tree_joints) {
      const char* name = joint->Attribute("name");
      for (const char* attribute : {"actuatorfrcrange", "actuatorfrclimited", "actuatorgravcomp"}) {
        if (!joint->Attribute(attribute)) continue;
        joint->DeleteAttribute(attribute);
        if (std::strcmp(attribute, "actuatorfrcrange") == 0 && (!name || !actuators_per_joint.count(name)))
          Note("actuatorfrcrange", joint, "dropped actuatorfrcrange: no actuator drives this joint");
        if (std::strcmp(attribute, "actuatorgravcomp") == 0)
          Note("actuatorgravcomp", joint, "dropped actuatorgravcomp (not in 2.2.2; no effect on the checked quantities)");
      }
    }
    for (const char* attribute : {"actuatorfrcrange", "actuatorfrclimited", "actuatorgravcomp"})
      for (XMLElement* d : defaults_.RemoveFromDefaults("joint", attribute))
        Note("default", d, std::string("removed default '") + attribute + "' (applied to the actuators instead)");
    for (const std::string& tag : kActuatorTags)
      for (const char* attribute : {"inheritrange", "dampratio"})
        for (XMLElement* d : defaults_.RemoveFromDefaults(tag, attribute))
          Note("default", d, std::string("removed default '") + attribute + "' (made explicit on each actuator)");
    ConvertPositionKvDefaults(root);
  }

  void FixActuator(XMLElement* actuator, const std::map<std::string, JointInfo>& joints,
                   const std::map<std::string, int>& actuators_per_joint) {
    const std::string tag = actuator->Name();
    const std::string where = Describe(actuator);  // before any renaming
    const char* joint_name = actuator->Attribute("joint");
    const JointInfo* joint = nullptr;
    if (joint_name) {
      auto it = joints.find(joint_name);
      if (it != joints.end()) joint = &it->second;
    }
    std::vector<double> gear = ParseNumbers(actuator, "gear");
    if (gear.empty()) {
      auto g = FindNumber(defaults_, actuator, tag, "gear");
      gear.push_back(g.value_or(1.0));
    }
    // Joint actuator force range -> actuator force range (force at the joint = gear * force).
    if (joint && joint->force_limited) {
      if (gear[0] == 0) FailAt(actuator, "gear 0 on an actuator of a joint with actuatorfrcrange");
      double lo = joint->force_range[0] / gear[0], hi = joint->force_range[1] / gear[0];
      if (lo > hi) std::swap(lo, hi);
      auto own = FindRange(defaults_, actuator, tag, "forcerange");
      const bool own_limited = IsLimited(defaults_.Find(actuator, tag, "forcelimited"), own.has_value(), autolimits_);
      if (own && own_limited) {
        lo = std::max(lo, own->first);
        hi = std::min(hi, own->second);
      }
      actuator->SetAttribute("forcerange", FormatNumbers({lo, hi}).c_str());
      actuator->SetAttribute("forcelimited", "true");
      std::string change = "forcerange " + FormatNumbers({lo, hi}) + " from joint '" + joint_name +
                           "' actuatorfrcrange";
      if (own && own_limited) change += " (intersected with the actuator's own forcerange)";
      if (actuators_per_joint.at(joint_name) > 1)
        change += "; NOTE: " + std::to_string(actuators_per_joint.at(joint_name)) +
                  " actuators share this joint, so the per-actuator limit only approximates the joint limit";
      Note("actuatorfrcrange", where, change);
    }
    if (tag != "position") return;
    // inheritrange: ctrlrange = centre +- inheritrange * half the joint range.
    if (auto inherit = FindNumber(defaults_, actuator, tag, "inheritrange"); inherit && *inherit > 0) {
      if (!joint || !joint->limited) FailAt(actuator, "inheritrange needs a limited joint");
      const double centre = 0.5 * (joint->range[0] + joint->range[1]);
      const double half = 0.5 * (joint->range[1] - joint->range[0]) * *inherit;
      actuator->SetAttribute("ctrlrange", FormatNumbers({centre - half, centre + half}).c_str());
      actuator->SetAttribute("ctrllimited", "true");
      Note("inheritrange", where, "inheritrange " + FormatNumber(*inherit) + " -> ctrlrange " +
                         FormatNumbers({centre - half, centre + half}));
    }
    actuator->DeleteAttribute("inheritrange");
    const double kp = FindNumber(defaults_, actuator, tag, "kp").value_or(1.0);
    double kv = FindNumber(defaults_, actuator, tag, "kv").value_or(0.0);
    auto damp_ratio = FindNumber(defaults_, actuator, tag, "dampratio");
    actuator->DeleteAttribute("dampratio");
    actuator->DeleteAttribute("kv");
    if (damp_ratio && *damp_ratio > 0) {
      if (!joint_name) FailAt(actuator, "dampratio is supported for joint actuators only");
      damp_ratio_actuators_.push_back({where, actuator->Attribute("name") ? actuator->Attribute("name") : "",
                                       kp, *damp_ratio, gear[0]});
    }
    if (kv != 0 || (damp_ratio && *damp_ratio > 0)) {
      // 2.2.2's <position> has no kv: the same force law as a <general> actuator.
      actuator->SetName("general");
      actuator->DeleteAttribute("kp");
      actuator->SetAttribute("gaintype", "fixed");
      actuator->SetAttribute("biastype", "affine");
      actuator->SetAttribute("gainprm", FormatNumber(kp).c_str());
      actuator->SetAttribute("biasprm", FormatNumbers({0.0, -kp, -kv}).c_str());
      if (!damp_ratio) Note("position kv", where, "position kp " + FormatNumber(kp) + " kv " + FormatNumber(kv) +
                                          " -> general (gainprm kp, biasprm 0 -kp -kv)");
    }
  }

  // A kv in a <position> default is not 2.2.2 syntax either; it was folded into each actuator.
  void ConvertPositionKvDefaults(XMLElement*) {
    for (XMLElement* d : defaults_.RemoveFromDefaults("position", "kv"))
      Note("default", d, "removed default 'kv' (made explicit on each actuator)");
  }

  void FixSensors(XMLElement* root) {
    for (XMLElement* section = root->FirstChildElement("sensor"); section;
         section = section->NextSiblingElement("sensor"))
      for (XMLElement* s = section->FirstChildElement(); s;) {
        XMLElement* next = s->NextSiblingElement();
        if (!kMujoco222Sensors.count(s->Name())) {
          Note("sensor", s, "dropped sensor (type not in 2.2.2; sensors are not part of the checks)");
          section->DeleteChild(s);
        }
        s = next;
      }
  }

  // kv from dampratio needs the joint-space inertia at qpos0, which we take from 2.2.2 itself.
  void ResolveDampRatios() {
    MjModelPtr model = CompileMujocoText(out_->xml, path_);
    MjDataPtr data(mj_makeData(model.get()));
    // Position-dependent stages only (no collision detection): M at qpos0.
    mj_kinematics(model.get(), data.get());
    mj_comPos(model.get(), data.get());
    mj_crb(model.get(), data.get());
    XMLDocument doc;
    doc.Parse(out_->xml.c_str());
    for (const DampRatio& d : damp_ratio_actuators_) {
      const int id = d.name.empty() ? -1 : mj_name2id(model.get(), mjOBJ_ACTUATOR, d.name.c_str());
      if (id < 0) throw InputError(d.where + ": dampratio needs a named actuator");
      const int dof = model->jnt_dofadr[model->actuator_trnid[2 * id]];
      const double m0 = data->qM[model->dof_Madr[dof]];
      const double mass = m0 / (d.gear * d.gear);
      const double kv = d.damp_ratio * 2.0 * std::sqrt(d.kp * mass);
      // Patch the text: rewrite the biasprm of that actuator.
      XMLElement* root = doc.RootElement();
      for (XMLElement* section = root->FirstChildElement("actuator"); section; section = section->NextSiblingElement("actuator"))
        for (XMLElement* a = section->FirstChildElement(); a; a = a->NextSiblingElement())
          if (a->Attribute("name") && d.name == a->Attribute("name"))
            a->SetAttribute("biasprm", FormatNumbers({0.0, -d.kp, -kv}).c_str());
      out_->changes.push_back({"dampratio", d.where, "dampratio " + FormatNumber(d.damp_ratio) + " -> kv " + FormatNumber(kv) +
                                            " (M0 " + FormatNumber(m0) + " at qpos0 from MuJoCo 2.2.2)"});
    }
    tinyxml2::XMLPrinter printer;
    doc.Print(&printer);
    out_->xml = printer.CStr();
  }

  struct DampRatio {
    std::string where;
    std::string name;
    double kp = 1.0;
    double damp_ratio = 0.0;
    double gear = 1.0;
  };

  std::string path_;
  CompatModel* out_;
  fs::path main_dir_;
  XMLDocument doc_;
  DefaultResolver defaults_;
  bool degrees_ = true;       // MJCF default angle unit
  bool autolimits_ = true;
  std::vector<DampRatio> damp_ratio_actuators_;
};

// URDF: 2.2.2 reads it directly. Mesh paths are made absolute; optionally a floating base.
void ConvertUrdf(const std::string& path, const CompatOptions& options, CompatModel* out) {
  XMLDocument doc;
  LoadDocument(&doc, path);
  XMLElement* robot = doc.RootElement();
  if (!robot || std::strcmp(robot->Name(), "robot") != 0)
    ThrowInputError(path, robot ? robot->GetLineNum() : 0, "the root element of a URDF file must be <robot>");
  const fs::path dir = fs::absolute(path).parent_path();
  XMLElement* mujoco = robot->FirstChildElement("mujoco");
  if (!mujoco) {
    mujoco = robot->InsertNewChildElement("mujoco");
    robot->InsertFirstChild(mujoco);
  }
  XMLElement* compiler = mujoco->FirstChildElement("compiler");
  if (!compiler) compiler = mujoco->InsertNewChildElement("compiler");
  const char* meshdir = compiler->Attribute("meshdir");
  const std::string absolute = meshdir ? (fs::path(meshdir).is_absolute() ? fs::path(meshdir) : dir / meshdir).lexically_normal().string()
                                       : dir.string();
  compiler->SetAttribute("meshdir", absolute.c_str());
  if (options.urdf_floating_base) {
    // The root link: the one that is no joint's child.
    std::set<std::string> children;
    for (XMLElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint"))
      if (XMLElement* child = j->FirstChildElement("child"))
        if (const char* link = child->Attribute("link")) children.insert(link);
    const char* root_link = nullptr;
    for (XMLElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link"))
      if (const char* name = l->Attribute("name"); name && !children.count(name)) {
        root_link = name;
        break;
      }
    if (!root_link) throw InputError(path + ": no root link");
    if (std::strcmp(root_link, "world") == 0)
      throw InputError(path + ": the root link is 'world'; a floating base cannot be added");
    XMLElement* world = doc.NewElement("link");
    world->SetAttribute("name", "world");
    robot->InsertEndChild(world);
    XMLElement* joint = doc.NewElement("joint");
    joint->SetAttribute("name", options.urdf_floating_joint_name.c_str());
    joint->SetAttribute("type", "floating");
    joint->InsertNewChildElement("parent")->SetAttribute("link", "world");
    joint->InsertNewChildElement("child")->SetAttribute("link", root_link);
    robot->InsertEndChild(joint);
    out->changes.push_back({"floating base", path, std::string("floating base: link 'world' and floating joint '") +
                                      options.urdf_floating_joint_name + "' to root link '" + root_link + "'"});
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  out->xml = printer.CStr();
}

bool LooksLikeUrdf(const std::string& path) {
  std::string extension = fs::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".urdf";
}

}  // namespace

CompatModel MakeMujoco222Compatible(const std::string& path, const CompatOptions& options) {
  CompatModel out;
  out.source_path = path;
  out.is_urdf = LooksLikeUrdf(path);
  if (out.is_urdf) {
    ConvertUrdf(path, options, &out);
  } else {
    MjcfConverter converter(path, &out);
    converter.Run();
  }
  return out;
}

}  // namespace rfb::sim
