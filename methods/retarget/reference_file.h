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
//   joint_names, body_names   (N,) '<U{longest}' strings: numpy str arrays, so that
//                             np.load(f)["joint_names"] lists the names (files written before
//                             this form hold uint8 UTF-8 text, one name per line; still read)
//   qpos            (T, 36) float64: root xyz, root quat wxyz, joints
//   foot_contact    (T, 2) bool: left, right
//   ik_converged    (T,) bool: false where the IK did not converge (see retarget.h)
#pragma once

#include <string>
#include <vector>

#include "methods/motion/npy.h"
#include "methods/retarget/retarget.h"

namespace rfb::retarget {

void WriteReferenceNpz(const std::string& path, const ReferenceMotion& reference);

// The names of a joint_names / body_names array: a 1-d '<U' string array, or the older 1-d uint8
// array of UTF-8 text with one name per line. Anything else is an InputError naming `where`
// (e.g. "file.npz:joint_names").
std::vector<std::string> NamesFromNpy(const motion::NpyArray& array, const std::string& where);

// A 1-d '<U' array of the names, as numpy stores a list of str.
motion::NpyArray NamesArray(const std::vector<std::string>& names);

// The older form's uint8 text split at newlines ("" gives no names).
std::vector<std::string> NamesFromBytes(const std::vector<long long>& bytes);

}  // namespace rfb::retarget
