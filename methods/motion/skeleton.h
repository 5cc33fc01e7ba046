// The 22-joint SMPL skeleton used by HumanML3D (REFERENCES.md §8), and the motion clip type.
//
// Human motion space convention (the only one in methods/motion): Y-up, metres, 20 fps,
// floor at y = 0. Conversion to the robot's Z-up world happens in exactly one place
// (ToRobotWorld in this header's .cpp), never ad hoc.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace rfb::motion {

constexpr int kNumJoints = 22;
constexpr double kHumanML3DFps = 20.0;

enum Joint : int {
  kPelvis = 0, kLeftHip, kRightHip, kSpine1, kLeftKnee, kRightKnee, kSpine2, kLeftAnkle,
  kRightAnkle, kSpine3, kLeftFoot, kRightFoot, kNeck, kLeftCollar, kRightCollar, kHead,
  kLeftShoulder, kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist
};

// Parent of each joint (-1 for the root).
constexpr std::array<int, kNumJoints> kParents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7,
                                                  8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

const std::array<std::string, kNumJoints>& JointNames();

// Joint positions of one clip: frames x 22 joints x 3, stored row-major as frames x 66.
// Row t holds joint j at columns 3j..3j+2.
using JointPositions = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline Eigen::Vector3d JointAt(const JointPositions& joints, int frame, int joint) {
  return joints.row(frame).segment<3>(3 * joint).transpose();
}

// A skeleton as HumanML3D's feature processing sees it (its paramUtil tables and the settings of
// its motion_representation script). Two exist: HumanML3DSkeleton() (22 SMPL joints, 263-d, 20 fps)
// and KitSkeleton() (21 joints, 251-d, 12.5 fps).
struct SkeletonSpec {
  std::string name;                                 // "humanml3d" or "kit"
  int num_joints = 0;
  std::vector<int> parents;                         // -1 for the root; parent < child throughout
  std::vector<std::vector<int>> kinematic_chains;   // root-to-leaf chains, as in paramUtil
  std::vector<Eigen::Vector3d> raw_offsets;         // rest-pose unit direction of each bone (parent -> joint)
  std::vector<std::string> joint_names;
  // Joints that define the facing direction: right hip, left hip, right shoulder, left shoulder.
  std::array<int, 4> face_joints{};
  std::array<int, 2> left_foot_joints{};             // ankle, toe (foot contacts: first two flags)
  std::array<int, 2> right_foot_joints{};            // ankle, toe (last two flags)
  // The two lower-leg bones whose summed length sets the root scale in the uniform skeleton.
  std::array<int, 2> leg_scale_joints{};
  double fps = 0.0;
  // Foot contact: squared per-frame displacement of a foot joint below this (units^2 / frame^2).
  double foot_velocity_threshold = 0.0;
  // Bone lengths of the target ("uniform") skeleton, index = child joint, [0] unused. Empty when
  // the skeleton has no built-in target (KIT-ML): then a clip keeps its own first-frame lengths.
  std::vector<double> target_bone_lengths;
  std::string length_unit;                          // "m" (HumanML3D) or "mm" (KIT-ML)

  // 4 root + 3(J-1) ric + 6(J-1) rotations + 3J velocities + 4 contacts: 263 for 22 joints.
  int FeatureDim() const { return 4 + 9 * (num_joints - 1) + 3 * num_joints + 4; }
};

// The project's default target skeleton for HumanML3D features (metres, index = child joint).
// HumanML3D takes its target from the first frame of clip 000021, which is not available here;
// see skeleton.cpp for how these lengths were chosen. A dataset's own lengths can be measured
// with BoneLengthsAt() (features.h) and passed in FeatureOptions instead.
std::vector<double> HumanML3DTargetBoneLengths();

const SkeletonSpec& HumanML3DSkeleton();
const SkeletonSpec& KitSkeleton();
// The skeleton whose feature width is `feature_dim` (263 or 251), nullptr for any other width.
const SkeletonSpec* SkeletonForFeatureDim(int feature_dim);

// Joint positions of the rest pose (one frame, J x 3 in a row) with the given bone lengths
// (empty = the skeleton's target lengths): root at `root`, each joint at parent + length *
// raw_offset. HumanML3D's rest pose stands facing +Z with the arms hanging down.
Eigen::Matrix<double, 1, Eigen::Dynamic> RestPose(const SkeletonSpec& skeleton, const std::vector<double>& bone_lengths = {},
                                                  const Eigen::Vector3d& root = Eigen::Vector3d::Zero());

// Human (Y-up) to robot world (Z-up): (x, y, z)_human -> (z, x, y)_robot, i.e. the human's
// facing direction +Z maps to the robot's +X, up maps to up. The one place where frames change.
Eigen::Vector3d ToRobotWorld(const Eigen::Vector3d& human);
Eigen::Vector3d FromRobotWorld(const Eigen::Vector3d& robot);
// The same conversion for every joint of every frame (any joint count: columns = 3 * joints).
JointPositions ToRobotWorld(const JointPositions& human);

}  // namespace rfb::motion
