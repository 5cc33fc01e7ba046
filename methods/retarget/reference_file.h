// G1 reference motions as .npz files with the fields of mjlab/BeyondMimic motion files, so
// references can be exchanged with those tools:
//   fps             (1,) int64 (float64 when the rate is not a whole number)
//   joint_pos       (T, 29) float32, rad, qpos order
//   joint_vel       (T, 29) float32, rad/s
//   body_pos_w      (T, B, 3) float32, m, world (Z-up)
//   body_quat_w     (T, B, 4) float32, wxyz
//   body_lin_vel_w  (T, B, 3) float32, m/s
//   body_ang_vel_w  (T, B, 3) float32, rad/s, world frame
// and ours:
//   joint_names, body_names   uint8: the names, UTF-8, one per line (this project's .npy code
//                             has no string dtype; bytes(a).decode().split("\n") in numpy)
//   qpos            (T, 36) float64: root xyz, root quat wxyz, joints
//   foot_contact    (T, 2) bool: left, right
//   ik_converged    (T,) bool: false where the IK did not converge (see retarget.h)
#pragma once

#include <string>
#include <vector>

#include "methods/retarget/retarget.h"

namespace rfb::retarget {

void WriteReferenceNpz(const std::string& path, const ReferenceMotion& reference);

// Names stored as uint8 text, and back.
std::vector<std::string> NamesFromBytes(const std::vector<long long>& bytes);

}  // namespace rfb::retarget
