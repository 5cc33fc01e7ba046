// Synthetic joint motion for the motion tests: forward kinematics on a SkeletonSpec.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "methods/motion/skeleton.h"

namespace rfb::motion::test_clips {

// Every bone swings about a local axis with its own phase, the root heading turns by
// `total_turn_rad` over the clip (starting at 0.4 rad) and the root travels along that heading
// at `speed_per_frame` (skeleton units per frame) while bobbing up and down by 3% of a unit.
inline JointPositions SyntheticClip(const SkeletonSpec& skeleton, const std::vector<double>& lengths, int frames,
                                    double total_turn_rad, double speed_per_frame, double swing_rad) {
  using Vec3 = Eigen::Vector3d;
  const double unit = skeleton.length_unit == "mm" ? 1000.0 : 1.0;
  JointPositions joints(frames, 3 * skeleton.num_joints);
  Vec3 root = Vec3(1.5, 0.95, -2.0) * unit;
  for (int t = 0; t < frames; ++t) {
    const double yaw = 0.4 + total_turn_rad * t / std::max(1, frames - 1);
    const Eigen::Quaterniond heading(Eigen::AngleAxisd(yaw, Vec3::UnitY()));
    root += heading * Vec3(0, 0, speed_per_frame);
    const Vec3 root_now = root + Vec3(0, 0.03 * unit * std::sin(0.3 * t), 0);
    std::vector<Eigen::Quaterniond> global(skeleton.num_joints, heading);
    joints.row(t).segment<3>(0) = root_now.transpose();
    for (int j = 1; j < skeleton.num_joints; ++j) {
      const int parent = skeleton.parents[j];
      const Vec3 axis = Vec3(std::sin(1.3 * j), std::cos(0.7 * j), 0.5).normalized();
      const Eigen::Quaterniond local(Eigen::AngleAxisd(swing_rad * std::sin(0.21 * t + j), axis));
      global[j] = global[parent] * local;
      joints.row(t).segment<3>(3 * j) =
          joints.row(t).segment<3>(3 * parent) + (global[j] * (lengths[j] * skeleton.raw_offsets[j])).transpose();
    }
  }
  return joints;
}

// The rest pose repeated, with an offset per frame given by `offset(t)` (a Vec3).
template <typename Offset>
JointPositions MovedRestPose(int frames, Offset offset) {
  const auto rest = RestPose(HumanML3DSkeleton());
  JointPositions joints(frames, rest.size());
  for (int t = 0; t < frames; ++t) {
    joints.row(t) = rest;
    const Eigen::Vector3d d = offset(t);
    for (int j = 0; j < kNumJoints; ++j) joints.row(t).segment<3>(3 * j) += d.transpose();
  }
  return joints;
}

}  // namespace rfb::motion::test_clips
