#include "methods/motion/skeleton.h"

#include <stdexcept>

namespace rfb::motion {

const std::array<std::string, kNumJoints>& JointNames() {
  static const std::array<std::string, kNumJoints> names = {
      "pelvis",     "left_hip",       "right_hip",      "spine1",     "left_knee",   "right_knee",
      "spine2",     "left_ankle",     "right_ankle",    "spine3",     "left_foot",   "right_foot",
      "neck",       "left_collar",    "right_collar",   "head",       "left_shoulder", "right_shoulder",
      "left_elbow", "right_elbow",    "left_wrist",     "right_wrist"};
  return names;
}

std::vector<double> HumanML3DTargetBoneLengths() {
  // HumanML3D's target is the first frame of its clip 000021 (one subject, slightly asymmetric),
  // which is not distributed. These are our own round, left-right symmetric lengths of roughly
  // SMPL-neutral proportions (standing height about 1.6 m from the toe joints to the head
  // joint). tests/motion/features_sample_test.cpp checks that each lies within 15% of the
  // lengths measured on the real sample; pass a dataset's own lengths (BoneLengthsAt) in
  // FeatureOptions to reproduce its features exactly.
  return {0.0,
          0.11,  0.11,   // pelvis -> left / right hip
          0.12,          // pelvis -> spine1
          0.38,  0.38,   // hip -> knee
          0.14,          // spine1 -> spine2
          0.41,  0.41,   // knee -> ankle
          0.055,         // spine2 -> spine3
          0.14,  0.14,   // ankle -> foot (toe joint)
          0.22,          // spine3 -> neck
          0.14,  0.14,   // spine3 -> left / right collar
          0.10,          // neck -> head
          0.12,  0.12,   // collar -> shoulder
          0.26,  0.26,   // shoulder -> elbow
          0.26,  0.26};  // elbow -> wrist
}

namespace {

std::vector<int> ParentsFromChains(int num_joints, const std::vector<std::vector<int>>& chains) {
  std::vector<int> parents(num_joints, -1);
  for (const auto& chain : chains)
    for (std::size_t i = 1; i < chain.size(); ++i) parents[chain[i]] = chain[i - 1];
  return parents;
}

SkeletonSpec MakeHumanML3D() {
  SkeletonSpec s;
  s.name = "humanml3d";
  s.num_joints = kNumJoints;
  // paramUtil.t2m_kinematic_chain: right leg, left leg, spine to head, right arm, left arm.
  s.kinematic_chains = {{0, 2, 5, 8, 11}, {0, 1, 4, 7, 10}, {0, 3, 6, 9, 12, 15}, {9, 14, 17, 19, 21}, {9, 13, 16, 18, 20}};
  s.parents = ParentsFromChains(s.num_joints, s.kinematic_chains);
  // paramUtil.t2m_raw_offsets.
  const int raw[kNumJoints][3] = {{0, 0, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, -1, 0},
                                  {0, 1, 0},  {0, -1, 0}, {0, -1, 0}, {0, 1, 0},  {0, 0, 1},  {0, 0, 1},
                                  {0, 1, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 0, 1},  {0, -1, 0}, {0, -1, 0},
                                  {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}};
  for (const auto& r : raw) s.raw_offsets.emplace_back(r[0], r[1], r[2]);
  s.joint_names.assign(JointNames().begin(), JointNames().end());
  s.face_joints = {kRightHip, kLeftHip, kRightShoulder, kLeftShoulder};
  s.left_foot_joints = {kLeftAnkle, kLeftFoot};
  s.right_foot_joints = {kRightAnkle, kRightFoot};
  s.leg_scale_joints = {kRightKnee, kRightAnkle};  // bones right hip->knee and knee->ankle
  s.fps = kHumanML3DFps;
  s.foot_velocity_threshold = 0.002;  // m^2 per frame^2, as HumanML3D's process_file(…, 0.002)
  s.target_bone_lengths = HumanML3DTargetBoneLengths();
  s.length_unit = "m";
  return s;
}

SkeletonSpec MakeKit() {
  SkeletonSpec s;
  s.name = "kit";
  s.num_joints = 21;
  // paramUtil.kit_kinematic_chain: right leg, left leg, spine to head, right arm, left arm.
  s.kinematic_chains = {{0, 11, 12, 13, 14, 15}, {0, 16, 17, 18, 19, 20}, {0, 1, 2, 3, 4}, {3, 5, 6, 7}, {3, 8, 9, 10}};
  s.parents = ParentsFromChains(s.num_joints, s.kinematic_chains);
  // paramUtil.kit_raw_offsets.
  const int raw[21][3] = {{0, 0, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0}, {0, 1, 0},  {1, 0, 0}, {0, -1, 0},
                          {0, -1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {1, 0, 0}, {0, -1, 0}, {0, -1, 0},
                          {0, 0, 1},  {0, 0, 1},  {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, 1}};
  for (const auto& r : raw) s.raw_offsets.emplace_back(r[0], r[1], r[2]);
  // Names by role, following the chains above and HumanML3D's KIT settings (face joints
  // [11, 16, 5, 8] = right hip, left hip, right shoulder, left shoulder).
  s.joint_names = {"root",        "spine_1",      "spine_2",     "neck",       "head",        "right_shoulder",
                   "right_elbow", "right_wrist",  "left_shoulder", "left_elbow", "left_wrist",  "right_hip",
                   "right_knee",  "right_ankle",  "right_foot_1", "right_foot_2", "left_hip",  "left_knee",
                   "left_ankle",  "left_foot_1",  "left_foot_2"};
  s.face_joints = {11, 16, 5, 8};
  s.left_foot_joints = {19, 20};
  s.right_foot_joints = {14, 15};
  s.leg_scale_joints = {17, 18};
  s.fps = 12.5;
  s.foot_velocity_threshold = 0.002;  // the script's value; KIT-ML joints are in millimetres
  s.length_unit = "mm";
  return s;
}

}  // namespace

const SkeletonSpec& HumanML3DSkeleton() {
  static const SkeletonSpec spec = MakeHumanML3D();
  return spec;
}

const SkeletonSpec& KitSkeleton() {
  static const SkeletonSpec spec = MakeKit();
  return spec;
}

const SkeletonSpec* SkeletonForFeatureDim(int feature_dim) {
  if (feature_dim == HumanML3DSkeleton().FeatureDim()) return &HumanML3DSkeleton();
  if (feature_dim == KitSkeleton().FeatureDim()) return &KitSkeleton();
  return nullptr;
}

Eigen::Matrix<double, 1, Eigen::Dynamic> RestPose(const SkeletonSpec& skeleton, const std::vector<double>& bone_lengths,
                                                  const Eigen::Vector3d& root) {
  const std::vector<double>& lengths = bone_lengths.empty() ? skeleton.target_bone_lengths : bone_lengths;
  if (static_cast<int>(lengths.size()) != skeleton.num_joints)
    throw std::invalid_argument("RestPose: " + std::to_string(lengths.size()) + " bone lengths for " +
                                std::to_string(skeleton.num_joints) + " joints");
  Eigen::Matrix<double, 1, Eigen::Dynamic> pose(3 * skeleton.num_joints);
  pose.segment<3>(0) = root.transpose();
  for (int j = 1; j < skeleton.num_joints; ++j)
    pose.segment<3>(3 * j) = pose.segment<3>(3 * skeleton.parents[j]) + lengths[j] * skeleton.raw_offsets[j].transpose();
  return pose;
}

Eigen::Vector3d ToRobotWorld(const Eigen::Vector3d& h) { return {h.z(), h.x(), h.y()}; }
Eigen::Vector3d FromRobotWorld(const Eigen::Vector3d& r) { return {r.y(), r.z(), r.x()}; }

JointPositions ToRobotWorld(const JointPositions& human) {
  if (human.cols() % 3 != 0) throw std::invalid_argument("ToRobotWorld: columns must be 3 per joint");
  JointPositions robot(human.rows(), human.cols());
  for (Eigen::Index t = 0; t < human.rows(); ++t)
    for (Eigen::Index c = 0; c < human.cols(); c += 3)
      robot.row(t).segment<3>(c) = ToRobotWorld(Eigen::Vector3d(human.row(t).segment<3>(c).transpose())).transpose();
  return robot;
}

}  // namespace rfb::motion
