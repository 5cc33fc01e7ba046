// Per-joint speed limits for the retargeter's velocity limit, from a TOML file:
//   [joint_speed_limits]
//   left_hip_pitch_joint = 32.0   # rad/s, one entry for every hinge of the model
// data/robots/g1/joint_speed_limits.toml holds the G1's motor limits.
#pragma once

#include <map>
#include <string>

#include "sim/model/robot_model.h"

namespace rfb::retarget {

// InputError naming the file and line for a bad value or a name that is no hinge of `model`,
// and the file for a hinge without a limit.
std::map<std::string, double> LoadJointSpeedLimits(const std::string& path, const sim::RobotModel& model);

}  // namespace rfb::retarget
