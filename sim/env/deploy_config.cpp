#include "sim/env/deploy_config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "sim/env/standing_pose.h"
#include "sim/env/toml_reader.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

namespace fs = std::filesystem;

std::string Resolve(const std::string& deploy_file, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  const fs::path dir = fs::path(deploy_file).parent_path();
  return (dir / path).lexically_normal().string();
}

void RequirePositive(const TomlTableReader& r, const toml::table& t, const std::string& key, double value, bool allow_zero = false) {
  if (allow_zero ? value >= 0.0 : value > 0.0) return;
  r.Fail(*t.get(key), key, std::string("expected a number ") + (allow_zero ? ">= 0" : "> 0") + ", found " + std::to_string(value));
}

}  // namespace

std::string DeployConfig::Where(const std::string& key) const {
  const auto it = where.find(key);
  const std::string place = it == where.end() ? file + ": " : it->second;
  return place + "key '" + key + "'";
}

DeployConfig ParseDeployConfig(const std::string& text, const std::string& path) {
  const toml::table root = ParseTomlText(text, path);
  DeployConfig c;
  c.file = path;
  TomlTableReader top(root, path, "", &c.where);

  std::string model, policy;
  if (!top.String("model", &model))
    throw InputError(path + ": key 'model': expected the robot model file (MJCF), e.g. model = \"../robots/g1/g1_29dof.xml\"");
  c.model_file = Resolve(path, model);
  if (top.String("policy", &policy)) c.policy_file = Resolve(path, policy);

  // [control]
  const toml::table* control = top.Table("control");
  if (!control) throw InputError(path + ": table [control]: expected (it names the policy's joints)");
  {
    TomlTableReader r(*control, path, "control", &c.where);
    if (r.Number("sim_dt", &c.sim_dt)) RequirePositive(r, *control, "sim_dt", c.sim_dt);
    long long decimation = c.decimation;
    if (r.Integer("decimation", &decimation) && decimation < 1)
      r.Fail(*control->get("decimation"), "decimation", "expected an integer >= 1, found " + std::to_string(decimation));
    c.decimation = static_cast<int>(decimation);
    if (!r.Strings("joints", &c.joints))
      throw InputError(path + ": key 'control.joints': expected the policy's joint order, an array of model joint names");
    std::set<std::string> unique;
    for (size_t i = 0; i < c.joints.size(); ++i)
      if (!unique.insert(c.joints[i]).second)
        r.Fail(*control->get("joints"), "joints", "joint '" + c.joints[i] + "' appears twice");
    const int n = static_cast<int>(c.joints.size());
    auto check_count = [&](const std::string& key, const std::vector<double>& v, bool allow_one) {
      if (static_cast<int>(v.size()) == n || (allow_one && v.size() == 1)) return;
      r.Fail(*control->get(key), key, "expected " + std::string(allow_one ? "1 or " : "") + std::to_string(n) +
                                          " values (one per joint in control.joints), found " + std::to_string(v.size()));
    };
    if (r.Numbers("default_joint_pos", &c.default_joint_pos, false)) check_count("default_joint_pos", c.default_joint_pos, false);
    if (r.Numbers("action_scale", &c.action_scale, true)) check_count("action_scale", c.action_scale, true);
    if (r.Number("action_clip", &c.action_clip)) RequirePositive(r, *control, "action_clip", c.action_clip);
    r.RejectUnknown({"sim_dt", "decimation", "joints", "default_joint_pos", "action_scale", "action_clip"});
  }

  // [pd]
  if (const toml::table* pd = top.Table("pd")) {
    TomlTableReader r(*pd, path, "pd", &c.where);
    if (r.String("recipe", &c.pd_recipe) && c.pd_recipe != "armature" && c.pd_recipe != "model")
      r.Fail(*pd->get("recipe"), "recipe", "expected \"armature\" (kp = a w^2, kd = 2 zeta a w) or \"model\" (the model's position actuators), found \"" +
                                               c.pd_recipe + "\"");
    if (r.Number("natural_frequency_hz", &c.natural_frequency_hz)) RequirePositive(r, *pd, "natural_frequency_hz", c.natural_frequency_hz);
    if (r.Number("damping_ratio", &c.damping_ratio)) RequirePositive(r, *pd, "damping_ratio", c.damping_ratio, true);
    r.PerJoint("kp", &c.kp);
    r.PerJoint("kd", &c.kd);
    r.RejectUnknown({"recipe", "natural_frequency_hz", "damping_ratio", "kp", "kd"});
  }

  // [command]
  if (const toml::table* command = top.Table("command")) {
    TomlTableReader r(*command, path, "command", &c.where);
    std::vector<double> v;
    if (r.Numbers("velocity", &v, false)) {
      if (v.size() != 3) r.Fail(*command->get("velocity"), "velocity", "expected 3 numbers [vx, vy, yaw_rate], found " + std::to_string(v.size()));
      c.velocity_command = Vec3(v[0], v[1], v[2]);
    }
    r.RejectUnknown({"velocity"});
  }

  // [[observation]]
  const toml::node* obs = top.Get("observation");
  if (!obs) throw InputError(path + ": key 'observation': expected an array of tables [[observation]] with term = \"...\"");
  const auto* terms = obs->as_array();
  if (!terms || !terms->is_array_of_tables())
    top.Fail(*obs, "observation", "expected an array of tables [[observation]], each with term = \"...\"");
  for (size_t i = 0; i < terms->size(); ++i) {
    const toml::table& t = *terms->get(i)->as_table();
    const std::string prefix = "observation[" + std::to_string(i) + "]";
    TomlTableReader r(t, path, prefix, &c.where);
    ObservationTermConfig term;
    term.where = r.WhereOf(t, "term");
    if (!r.String("term", &term.term)) throw InputError(term.where + ": expected the term's name, e.g. term = \"base_ang_vel\"");
    r.Numbers("scale", &term.scale, true);
    // Every other key is a parameter of the term (checked against the registry when built).
    for (const auto& [k, v] : t) {
      const std::string key(k.str());
      if (key == "term" || key == "scale") continue;
      term.parameters[key] = r.NumberOf(v, key);
      r.Get(key);
    }
    c.observation.push_back(std::move(term));
  }
  if (c.observation.empty()) top.Fail(*obs, "observation", "expected at least one [[observation]] term");

  if (const toml::table* options = top.Table("observation_options")) {
    TomlTableReader r(*options, path, "observation_options", &c.where);
    if (r.Number("clip", &c.observation_clip)) RequirePositive(r, *options, "clip", c.observation_clip);
    r.RejectUnknown({"clip"});
  }

  // [episode]
  if (const toml::table* episode = top.Table("episode")) {
    TomlTableReader r(*episode, path, "episode", &c.where);
    if (r.Number("seconds", &c.seconds)) RequirePositive(r, *episode, "seconds", c.seconds);
    r.String("keyframe", &c.keyframe);
    if (r.Number("fall_height", &c.fall_height)) RequirePositive(r, *episode, "fall_height", c.fall_height, true);
    r.Bool("stop_on_fall", &c.stop_on_fall);
    r.RejectUnknown({"seconds", "keyframe", "fall_height", "stop_on_fall"});
  }

  // [policy_state]
  if (const toml::table* policy_table = top.Table("policy_state")) {
    TomlTableReader r(*policy_table, path, "policy_state", &c.where);
    if (const toml::node* shapes = r.Get("shapes")) {
      const auto* a = shapes->as_array();
      if (!a || a->empty()) r.Fail(*shapes, "shapes", "expected an array of shapes, e.g. [[1, 1, 64]] (one per state tensor)");
      for (size_t i = 0; i < a->size(); ++i) {
        const auto* s = a->get(i)->as_array();
        if (!s || s->empty()) r.Fail(*a->get(i), "shapes", "expected each shape as an array of positive integers, e.g. [1, 64]");
        std::vector<std::int64_t> shape;
        for (size_t k = 0; k < s->size(); ++k) {
          const auto* d = s->get(k)->as_integer();
          if (!d || d->get() < 1) r.Fail(*s->get(k), "shapes", "expected positive integer dimensions");
          shape.push_back(d->get());
        }
        c.state_shapes.push_back(shape);
      }
    }
    r.RejectUnknown({"shapes"});
  }

  top.RejectUnknown({"model", "policy", "control", "pd", "command", "observation", "observation_options", "episode", "policy_state"});
  return c;
}

DeployConfig LoadDeployConfig(const std::string& path) {
  if (!fs::exists(path)) throw InputError(path + ": no such deploy file");
  return ParseDeployConfig(ReadFileToString(path), path);
}

// --- Resolution against the model --------------------------------------------------------

namespace {

double PerJoint(const PerJointValues& values, const std::string& joint, size_t index, double fallback) {
  if (values.list.size() == 1) return values.list[0];
  if (!values.list.empty()) return values.list[index];
  const auto it = values.by_name.find(joint);
  return it == values.by_name.end() ? fallback : it->second;
}

void CheckPerJoint(const PerJointValues& values, const std::vector<std::string>& joints) {
  if (values.empty()) return;
  if (values.list.size() > 1 && values.list.size() != joints.size())
    throw InputError(values.where + ": expected 1 or " + std::to_string(joints.size()) +
                     " values (one per joint in control.joints), found " + std::to_string(values.list.size()));
  for (double v : values.list)
    if (!(v >= 0.0)) throw InputError(values.where + ": expected numbers >= 0");
  for (const auto& [name, v] : values.by_name) {
    if (std::find(joints.begin(), joints.end(), name) == joints.end())
      throw InputError(values.where + ": joint '" + name + "' is not in control.joints");
    if (!(v >= 0.0)) throw InputError(values.where + ": " + name + ": expected a number >= 0");
  }
}

const Keyframe* FindKeyframe(const RobotModel& model, const std::string& name) {
  for (const Keyframe& k : model.keyframes)
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace

DeployPlan PlanDeployment(const DeployConfig& c, RobotModel* model_ptr, bool have_reference) {
  RobotModel& model = *model_ptr;
  DeployPlan plan;
  plan.simulator.timestep = c.sim_dt;
  plan.decimation = c.decimation;
  plan.seconds = c.seconds;
  plan.stop_on_fall = c.stop_on_fall;
  plan.velocity_command = c.velocity_command;

  AdoptSceneFloor(&model, &plan.simulator);

  for (const Joint& j : model.joints)
    if (j.type == JointType::kFree) {
      plan.root_body = j.body;
      plan.root_qpos = j.qpos_address;
      plan.root_dof = j.dof_address;
      break;
    }

  // Policy joints by name onto the model's actuated joints.
  const std::vector<int> actuated = ActuatedJoints(model);
  for (size_t i = 0; i < c.joints.size(); ++i) {
    const int j = model.FindJoint(c.joints[i]);
    if (j < 0) throw InputError(c.Where("control.joints") + ": joint '" + c.joints[i] + "' is not in the model " + c.model_file);
    if (std::find(actuated.begin(), actuated.end(), j) == actuated.end())
      throw InputError(c.Where("control.joints") + ": joint '" + c.joints[i] + "' is not an actuated joint of " + c.model_file);
    plan.policy_joints.push_back(j);
  }
  for (int j : actuated)
    if (std::find(plan.policy_joints.begin(), plan.policy_joints.end(), j) == plan.policy_joints.end()) plan.held_joints.push_back(j);
  const int n = static_cast<int>(plan.policy_joints.size());

  // Initial pose: the named keyframe, else the standing one.
  if (!c.keyframe.empty()) {
    const Keyframe* key = FindKeyframe(model, c.keyframe);
    if (!key) {
      std::string names;
      for (const Keyframe& k : model.keyframes) names += (names.empty() ? "" : ", ") + k.name;
      throw InputError(c.Where("episode.keyframe") + ": the model has no keyframe '" + c.keyframe + "' (it has: " +
                       (names.empty() ? "none" : names) + ")");
    }
    if (key->qpos.size() != model.nq()) throw InputError(c.model_file + ": keyframe '" + key->name + "' has the wrong qpos size");
    plan.initial_qpos = key->qpos;
    plan.initial_pose = "keyframe '" + key->name + "'";
  } else {
    plan.initial_qpos = StandingQpos(model);
    plan.initial_pose = model.keyframes.empty() ? "reference pose on the ground (no keyframe)" : "the model's standing keyframe";
  }

  // Default angles: the deploy file's, else the initial pose's. The start pose takes them.
  plan.default_joint_pos.resize(n);
  bool pose_changed = false;
  for (int i = 0; i < n; ++i) {
    const int adr = model.joints[plan.policy_joints[i]].qpos_address;
    if (c.default_joint_pos.empty()) {
      plan.default_joint_pos[i] = plan.initial_qpos[adr];
    } else {
      plan.default_joint_pos[i] = c.default_joint_pos[i];
      pose_changed = pose_changed || plan.initial_qpos[adr] != c.default_joint_pos[i];
      plan.initial_qpos[adr] = c.default_joint_pos[i];
    }
  }
  if (pose_changed && plan.root_qpos >= 0) {
    const double low = LowestCollisionPoint(model, plan.initial_qpos);  // keep the feet on the ground
    if (std::isfinite(low)) plan.initial_qpos[plan.root_qpos + 2] -= low;
    plan.initial_pose += ", policy joints at default_joint_pos, lowest point on the ground";
  }
  plan.held_target.resize(static_cast<Eigen::Index>(plan.held_joints.size()));
  for (size_t i = 0; i < plan.held_joints.size(); ++i)
    plan.held_target[static_cast<Eigen::Index>(i)] = plan.initial_qpos[model.joints[plan.held_joints[i]].qpos_address];

  // Gains: the recipe for every actuated joint, then the overrides for policy joints.
  CheckPerJoint(c.kp, c.joints);
  CheckPerJoint(c.kd, c.joints);
  PdGains recipe;
  try {
    recipe = c.pd_recipe == "model" ? PdGainsFromPositionActuators(model)
                                    : PdGainsFromArmature(model, c.natural_frequency_hz, c.damping_ratio);
  } catch (const InputError& e) {
    throw InputError(c.Where("pd.recipe") + ": the '" + c.pd_recipe + "' gain recipe does not apply to " + c.model_file + ": " + e.what());
  }
  auto recipe_of = [&](int joint) {
    for (const PdJointGains& g : recipe.joints)
      if (g.joint == joint) return g;
    throw InputError(c.model_file + ": no gains for joint '" + model.joints[joint].name + "'");
  };
  plan.gains.source = recipe.source;
  if (!c.kp.empty() || !c.kd.empty()) plan.gains.source += ", kp/kd overrides from the deploy file";
  for (int i = 0; i < n; ++i) {
    PdJointGains g = recipe_of(plan.policy_joints[i]);
    g.kp = PerJoint(c.kp, c.joints[i], static_cast<size_t>(i), g.kp);
    g.kd = PerJoint(c.kd, c.joints[i], static_cast<size_t>(i), g.kd);
    plan.gains.joints.push_back(g);
  }
  for (int j : plan.held_joints) plan.gains.joints.push_back(recipe_of(j));

  plan.action_scale = c.action_scale.size() == 1 ? VecX::Constant(n, c.action_scale[0])
                                                 : VecX(Eigen::Map<const VecX>(c.action_scale.data(), n));
  plan.action_clip = c.action_clip;

  plan.observation = ObservationBuilder(c.observation, n, plan.root_qpos >= 0, have_reference, c.observation_clip);

  if (plan.root_qpos >= 0) {
    const double start_z = plan.initial_qpos[plan.root_qpos + 2];
    plan.fall_height = c.fall_height > 0.0 ? c.fall_height : 0.5 * start_z;
  }
  return plan;
}

}  // namespace rfb::sim
