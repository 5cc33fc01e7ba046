// HumanML3D features on synthetic clips with known answers, and joints -> features -> joints.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "methods/motion/features.h"
#include "sim/util/error.h"
#include "tests/motion/features_test_clips.h"

namespace rfb::motion {
namespace {

using Vec3 = Eigen::Vector3d;

Vec3 At(const JointPositions& joints, int frame, int joint) { return joints.row(frame).segment<3>(3 * joint).transpose(); }

using test_clips::SyntheticClip;

TEST(FeaturesRoundTrip, SyntheticHumanML3DClipTurningPastHalfATurn) {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  // Turns by 1.5 turns in 120 frames: the heading crosses +-180 degrees several times.
  const JointPositions joints = SyntheticClip(skeleton, skeleton.target_bone_lengths, 120, 3 * M_PI, 0.03, 0.4);
  const ProcessedMotion processed = ProcessJoints(joints);
  ASSERT_EQ(processed.features.rows(), 119);
  ASSERT_EQ(processed.features.cols(), kHumanML3DFeatureDim);
  const JointPositions recovered = JointsFromFeatures(processed.features);
  ASSERT_EQ(recovered.rows(), 119);
  const double error = (recovered - processed.global_positions.topRows(119)).cwiseAbs().maxCoeff();
  EXPECT_LT(error, 1e-4);
  EXPECT_LT(error, 1e-9);  // double precision throughout: far below the requirement

  // The processed positions are the input moved rigidly (same target lengths => no rescale):
  // floor at y = 0, root at the xz origin in frame 0, inter-joint distances unchanged.
  const JointPositions& g = processed.global_positions;
  EXPECT_NEAR(g.col(0)(0), 0.0, 1e-12);
  EXPECT_NEAR(g.col(2)(0), 0.0, 1e-12);
  double lowest = 1e9;
  for (int t = 0; t < g.rows(); ++t)
    for (int j = 0; j < skeleton.num_joints; ++j) lowest = std::min(lowest, g(t, 3 * j + 1));
  EXPECT_NEAR(lowest, 0.0, 1e-12);
  for (int t : {0, 37, 119})
    for (int a : {0, 7, 15, 21})
      for (int b : {3, 10, 20})
        EXPECT_NEAR((At(g, t, a) - At(g, t, b)).norm(), (At(joints, t, a) - At(joints, t, b)).norm(), 1e-9);
  // Frame 0 faces +Z: the hips and shoulders point along -X (the body's right side).
  const Vec3 across = At(g, 0, kRightHip) - At(g, 0, kLeftHip) + At(g, 0, kRightShoulder) - At(g, 0, kLeftShoulder);
  EXPECT_NEAR(std::atan2(across.z(), -across.x()), 0.0, 1e-9);
}

TEST(FeaturesRoundTrip, SyntheticClipOnAnotherSkeletonIsRescaled) {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  std::vector<double> small = skeleton.target_bone_lengths;
  for (double& l : small) l *= 0.8;  // a smaller person: the uniform skeleton scales up by 1.25
  const JointPositions joints = SyntheticClip(skeleton, small, 60, 0.5, 0.02, 0.3);
  const ProcessedMotion processed = ProcessJoints(joints);
  const std::vector<double> lengths = BoneLengthsAt(skeleton, processed.global_positions, 30);
  for (int j = 1; j < skeleton.num_joints; ++j) EXPECT_NEAR(lengths[j], skeleton.target_bone_lengths[j], 1e-12);
  // A uniformly scaled body comes out as the same motion scaled by 1.25 about the floor origin.
  for (int a : {0, 10, 21}) EXPECT_NEAR((At(processed.global_positions, 50, a) - At(processed.global_positions, 5, a)).norm(),
                                        1.25 * (At(joints, 50, a) - At(joints, 5, a)).norm(), 1e-9);
  const JointPositions recovered = JointsFromFeatures(processed.features);
  EXPECT_LT((recovered - processed.global_positions.topRows(59)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(FeaturesRoundTrip, KitVariantHas251ColumnsAndRoundTrips) {
  const SkeletonSpec& kit = KitSkeleton();
  ASSERT_EQ(kit.FeatureDim(), kKitFeatureDim);
  std::vector<double> lengths(kit.num_joints, 0.0);
  for (int j = 1; j < kit.num_joints; ++j) lengths[j] = 100.0 + 10.0 * j;  // millimetres
  const JointPositions joints = SyntheticClip(kit, lengths, 50, 1.0, 20.0, 0.3);
  FeatureOptions options;
  options.skeleton = &kit;
  const ProcessedMotion processed = ProcessJoints(joints, options);
  ASSERT_EQ(processed.features.cols(), kKitFeatureDim);
  const JointPositions recovered = JointsFromFeatures(processed.features);
  ASSERT_EQ(recovered.cols(), 63);
  EXPECT_LT((recovered - processed.global_positions.topRows(49)).cwiseAbs().maxCoeff(), 1e-7);
  // Without a built-in target the clip keeps its own bone lengths.
  EXPECT_NEAR(BoneLengthsAt(kit, processed.global_positions, 10)[12], lengths[12], 1e-9);
}

// A rigid pose gliding along +Z at constant speed: every block has a closed-form value.
JointPositions GlidingRestPose(int frames, double speed_m_per_frame) {
  return test_clips::MovedRestPose(frames, [&](int t) { return Vec3(0, 0, speed_m_per_frame * t); });
}

TEST(FeaturesKnownAnswers, GlidingRestPose) {
  const FeatureLayout layout = LayoutFor(kNumJoints);
  for (double speed : {0.05, 0.04}) {  // squared step 0.0025 and 0.0016 m^2, threshold 0.002
    const Features f = FeaturesFromJoints(GlidingRestPose(30, speed));
    const auto rest = RestPose(HumanML3DSkeleton());
    double lowest = 1e9;
    for (int j = 0; j < kNumJoints; ++j) lowest = std::min(lowest, rest(3 * j + 1));
    for (int t = 0; t < f.rows(); ++t) {
      EXPECT_NEAR(f(t, 0), 0.0, 1e-12);
      EXPECT_NEAR(f(t, 1), 0.0, 1e-12);
      EXPECT_NEAR(f(t, 2), speed, 1e-12);
      EXPECT_NEAR(f(t, 3), rest(1) - lowest, 1e-12);
      for (int j = 1; j < kNumJoints; ++j) {
        const Vec3 ric = f.row(t).segment<3>(layout.ric_begin + 3 * (j - 1)).transpose();
        EXPECT_LT((ric - Vec3(rest(3 * j), rest(3 * j + 1) - lowest, rest(3 * j + 2))).norm(), 1e-12);
        // The rest pose: every bone along its rest direction, so every local rotation is the
        // identity: 6D = (1, 0, 0, 0, 1, 0).
        Eigen::Matrix<double, 1, 6> identity6;
        identity6 << 1, 0, 0, 0, 1, 0;
        EXPECT_LT((f.row(t).segment<6>(layout.rot_begin + 6 * (j - 1)) - identity6).norm(), 1e-12) << "joint " << j;
      }
      for (int j = 0; j < kNumJoints; ++j)
        EXPECT_LT((f.row(t).segment<3>(layout.vel_begin + 3 * j).transpose() - Vec3(0, 0, speed)).norm(), 1e-12);
      const double contact = speed * speed < 0.002 ? 1.0 : 0.0;
      for (int k = 0; k < 4; ++k) EXPECT_EQ(f(t, layout.contact_begin + k), contact);
    }
  }
}

TEST(FeaturesKnownAnswers, ConstantTurnGivesHalfTheYawRatePerFrame) {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  // No swing, a constant left turn (+yaw about +Y) of 0.05 rad per frame for 300 frames: away
  // from the ends (where the Gaussian smoothing of the heading sees repeated edge values) the
  // rotation velocity is minus the half angle. The sign: the heading maps world to body frame,
  // so it turns the other way.
  const JointPositions joints = SyntheticClip(skeleton, skeleton.target_bone_lengths, 300, 0.05 * 299, 0.0, 0.0);
  const Features f = FeaturesFromJoints(joints);
  for (int t = 90; t < 200; ++t) EXPECT_NEAR(f(t, 0), -0.025, 1e-9) << t;
}

TEST(FeaturesErrors, BadJointsAndWrongWidthsAreInputErrors) {
  const JointPositions good = GlidingRestPose(5, 0.01);
  EXPECT_THROW(FeaturesFromJoints(good.leftCols(63)), InputError);
  EXPECT_THROW(FeaturesFromJoints(good.topRows(1)), InputError);
  JointPositions nan = good;
  nan(2, 5) = std::nan("");
  EXPECT_THROW(FeaturesFromJoints(nan), InputError);
  JointPositions collapsed = good;
  collapsed.row(3).segment<3>(3 * kLeftKnee) = collapsed.row(3).segment<3>(3 * kLeftHip);
  try {
    FeaturesFromJoints(collapsed);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3: zero-length bone left_hip -> left_knee"), std::string::npos) << e.what();
  }
  try {
    JointsFromFeatures(Features::Zero(4, 262), "clip.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("clip.npy: feature width 262, expected 263 (HumanML3D) or 251 (KIT-ML)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace rfb::motion
