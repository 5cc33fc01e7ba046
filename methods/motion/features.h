// The HumanML3D 263-d motion feature representation (and KIT-ML's 251-d variant), both ways.
// Layout and conventions: REFERENCES.md §8.
//
// FeaturesFromJoints follows HumanML3D's motion_representation procedure step by step:
//   1. uniform skeleton: every bone keeps its direction and gets the target length; the root
//      position is scaled by target/source length of the lower leg (two bones, first frame);
//   2. floor: the lowest joint over the whole clip is put at y = 0;
//   3. the root's first-frame xz goes to the origin; the first frame is turned to face +Z;
//   4. foot contacts: squared displacement of each foot joint to the next frame below the
//      skeleton's threshold (0.002 m^2 for HumanML3D), joints (7, 10) then (8, 11);
//   5. a per-bone inverse kinematics: each bone's global rotation is the shortest arc from its
//      rest direction to its actual direction; the root heading comes from the hips and
//      shoulders, smoothed over time with a Gaussian (sigma 20 frames, edge values repeated)
//      and set to identity in the first frame;
//   6. the feature blocks (T joint frames give T-1 rows):
//        [0]      root rotation velocity about y: arcsin of the y component of the quaternion
//                 r_rot[t+1] * r_rot[t]^-1, i.e. half the yaw change (rad/frame / 2)
//        [1:3]    root linear velocity x, z in the root frame of t+1 (m/frame)
//        [3]      root height (m)
//        ric      (J-1) x 3 joint positions relative to the root's xz, turned by the root heading
//        rot      (J-1) x 6 joint rotations relative to the parent bone (first two matrix columns)
//        vel      J x 3 joint displacements t -> t+1 turned by the root heading at t (m/frame)
//        contact  4 flags (left ankle, left toe, right ankle, right toe)
// Two deliberate details, both documented in features.cpp: the facing direction used inside the
// inverse kinematics reproduces HumanML3D's own hip/shoulder combination, and the per-frame
// rotation quaternion is taken with w >= 0 before the arcsin (HumanML3D does not do this; it
// differs only when the heading crosses +-180 degrees between two frames, where HumanML3D's
// value has the wrong sign and its joints cannot be recovered).
//
// JointsFromFeatures is HumanML3D's recover_from_ric: it integrates the root rotation and
// velocity and places the ric positions around the root. It returns one frame per feature row.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "methods/motion/skeleton.h"

namespace rfb::motion {

// Feature matrix: rows = frames - 1, columns = 263 (HumanML3D) or 251 (KIT-ML).
using Features = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kHumanML3DFeatureDim = 263;
constexpr int kKitFeatureDim = 251;

// Column ranges [begin, end) of the feature blocks for a skeleton with `num_joints` joints.
struct FeatureLayout {
  int root_begin = 0, root_end = 4;  // rotation velocity, linear velocity x z, root height
  int ric_begin = 0, ric_end = 0;
  int rot_begin = 0, rot_end = 0;
  int vel_begin = 0, vel_end = 0;
  int contact_begin = 0, contact_end = 0;
  int dim = 0;
};
FeatureLayout LayoutFor(int num_joints);

struct FeatureOptions {
  const SkeletonSpec* skeleton = nullptr;   // nullptr = HumanML3DSkeleton()
  // Target bone lengths (index = child joint, [0] unused); empty = the skeleton's own targets,
  // or, when it has none (KIT-ML), the clip's first-frame lengths.
  std::vector<double> target_bone_lengths;
  // Contact threshold on the squared per-frame foot displacement; < 0 = the skeleton's value.
  double foot_velocity_threshold = -1.0;
};

// The processed clip: features and the global joint positions they were computed from (after
// the uniform skeleton, the floor, the origin and the facing steps). JointsFromFeatures(features)
// reproduces global_positions' first T-1 frames.
struct ProcessedMotion {
  Features features;                // (T-1) x dim
  JointPositions global_positions;  // T x 3J
};

// Joint positions (Y-up, T x 3J, any placement, T >= 2) -> features. Throws InputError on a wrong
// width, fewer than 2 frames, non-finite values or a zero-length bone.
ProcessedMotion ProcessJoints(const JointPositions& joints, const FeatureOptions& options = {});
Features FeaturesFromJoints(const JointPositions& joints);
Features FeaturesFromJoints(const JointPositions& joints, const FeatureOptions& options);

// Features (263 -> 22 joints, 251 -> 21 joints) -> joint positions, one frame per row.
// `source` names the origin of the features in errors (a file name; may be empty). Throws
// InputError on any other width or on non-finite values.
JointPositions JointsFromFeatures(const Features& features, const std::string& source = "");

// Lengths of every bone at `frame` (index = child joint, [0] = 0): a dataset's target skeleton.
std::vector<double> BoneLengthsAt(const SkeletonSpec& skeleton, const JointPositions& joints, int frame = 0);

}  // namespace rfb::motion
