#include "methods/motion/skeleton.h"

namespace rfb::motion {

const std::array<std::string, kNumJoints>& JointNames() {
  static const std::array<std::string, kNumJoints> names = {
      "pelvis",     "left_hip",       "right_hip",      "spine1",     "left_knee",   "right_knee",
      "spine2",     "left_ankle",     "right_ankle",    "spine3",     "left_foot",   "right_foot",
      "neck",       "left_collar",    "right_collar",   "head",       "left_shoulder", "right_shoulder",
      "left_elbow", "right_elbow",    "left_wrist",     "right_wrist"};
  return names;
}

Eigen::Vector3d ToRobotWorld(const Eigen::Vector3d& h) { return {h.z(), h.x(), h.y()}; }
Eigen::Vector3d FromRobotWorld(const Eigen::Vector3d& r) { return {r.y(), r.z(), r.x()}; }

}  // namespace rfb::motion
