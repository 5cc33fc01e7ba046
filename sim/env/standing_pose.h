// The standing pose of a floating robot and the stiff gains that hold it: what the engine-parity
// scenarios (bench/parity), the deploy plans (deploy_config.h) and the benchmarks start from.
//
// The standing gains follow REFERENCES.md §4's armature recipe at a higher natural frequency
// (default 25 Hz, damping ratio 1): stiff enough for static balance (each ankle > m g h / 2
// ~ 115 N m/rad on the G1), stable under explicit PD at 5 ms.
#pragma once

#include <map>
#include <string>

#include "sim/control/pd_control.h"
#include "sim/model/robot_model.h"

namespace rfb::sim {

// The standing pose: the keyframe named like "stand", else "home", else the first keyframe;
// without keyframes the reference pose with the joints named in `fallback` set to its angles and
// the root lifted so that the lowest collision geom touches z = 0.
VecX StandingQpos(const RobotModel& model, const std::map<std::string, double>& fallback = {});

// The hinge and slide joint values of a model's standing pose, by joint name (a fallback for
// models of the same robot that have no keyframe).
std::map<std::string, double> StandingJointAngles(const RobotModel& model);

// Lowest point of all collision geoms at qpos (m, world z).
double LowestCollisionPoint(const RobotModel& model, const VecX& qpos);

// The stiff standing gains described above.
PdGains StandingPdGains(const RobotModel& model, double natural_frequency_hz = 25.0, double damping_ratio = 1.0);

}  // namespace rfb::sim
