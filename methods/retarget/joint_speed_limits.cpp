#include "methods/retarget/joint_speed_limits.h"

#include "sim/env/toml_reader.h"

namespace rfb::retarget {

std::map<std::string, double> LoadJointSpeedLimits(const std::string& path, const sim::RobotModel& model) {
  const toml::table root = sim::ParseTomlFile(path);
  sim::TomlTableReader top(root, path, "");
  const toml::table* table = top.Table("joint_speed_limits");
  if (!table) ThrowInputError(path, 0, "expected a [joint_speed_limits] table (joint name = rad/s)");
  top.RejectUnknown({"joint_speed_limits"});
  std::set<std::string> hinges;
  for (const sim::Joint& j : model.joints)
    if (j.type == sim::JointType::kHinge) hinges.insert(j.name);
  sim::TomlTableReader r(*table, path, "joint_speed_limits");
  std::map<std::string, double> limits;
  for (const auto& [k, node] : *table) {
    const std::string name(k.str());
    if (!hinges.count(name)) r.Fail(node, name, "not a hinge joint of the model " + model.name);
    r.Positive(name, &limits[name]);
  }
  for (const std::string& h : hinges)
    if (!limits.count(h)) ThrowInputError(path, 0, "no limit for joint '" + h + "' (every hinge of the model needs one)");
  return limits;
}

}  // namespace rfb::retarget
