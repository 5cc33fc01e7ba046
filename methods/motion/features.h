// The HumanML3D 263-d motion feature representation (and KIT-ML's 251-d variant), both ways.
// Layout and conventions: REFERENCES.md §8.
#pragma once

#include <Eigen/Core>

#include "methods/motion/skeleton.h"

namespace rfb::motion {

// Feature matrix: rows = frames - 1, columns = 263 (HumanML3D) or 251 (KIT-ML).
using Features = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kHumanML3DFeatureDim = 263;

// Joint positions (Y-up, 22 joints, any placement) -> 263-d features, following HumanML3D's
// processing: uniform skeleton, floor at y = 0, start at the origin facing +Z, then the feature
// blocks. Throws InputError on NaN, too few frames or zero-length bones.
Features FeaturesFromJoints(const JointPositions& joints);

// 263-d features -> joint positions (recovered from the root-relative joint positions, "ric").
JointPositions JointsFromFeatures(const Features& features);

}  // namespace rfb::motion
