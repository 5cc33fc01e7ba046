// The real HumanML3D sample (clip 012314, under $RFB_EXTERNAL_DATA/data/humanml3d_sample).
//
// How the sample was made (HumanML3D's motion_representation.py): process_file(joints of T = 171
// frames) gave the 170 feature rows in new_joint_vecs/, and new_joints/ holds
// recover_from_ric(features), i.e. the processed global positions of frames 0..169. So:
//   * joints recovered from the features must equal new_joints (float32 round-off only);
//   * features recomputed from new_joints (170 frames -> 169 rows) can only match the stored rows
//     where the heading smoothing does not see the end of the clip: the Gaussian (sigma 20,
//     radius 80 frames) repeats the last frame, which is frame 170 for the stored features and
//     frame 169 for ours. Rows t <= 169 - 81 = 88 see identical inputs and must match to
//     float32 precision; later rows differ by a small heading offset (below 1 degree at the
//     very end), which moves every heading-dependent block.
#include <gtest/gtest.h>

#include "methods/motion/features.h"
#include "methods/motion/npy.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

struct Sample {
  Features features;
  JointPositions joints;
};

Sample LoadSample(const std::string& dir) {
  Sample s;
  s.features = MatrixFromNpy(ReadNpy(dir + "/new_joint_vecs/012314.npy"));
  s.joints = MatrixFromNpy(ReadNpy(dir + "/new_joints/012314.npy"));
  return s;
}

double MaxAbs(const Eigen::MatrixXd& m) { return m.size() == 0 ? 0.0 : m.cwiseAbs().maxCoeff(); }

TEST(HumanML3DSample, JointsRecoveredFromFeaturesMatchStoredJoints) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Sample s = LoadSample(dir);
  ASSERT_EQ(s.features.rows(), 170);
  ASSERT_EQ(s.features.cols(), 263);
  ASSERT_EQ(s.joints.cols(), 66);
  const JointPositions recovered = JointsFromFeatures(s.features);
  ASSERT_EQ(recovered.rows(), s.joints.rows());
  const double error = MaxAbs(recovered - s.joints);
  RecordProperty("max_abs_error_m", std::to_string(error));
  EXPECT_LT(error, 1e-5);  // measured: 2.1e-7 (float32 storage)
}

// Per-block tolerances for features recomputed from the stored joints (with the sample's own
// bone lengths as the target skeleton). Measured maxima are in the comments.
struct BlockTolerance {
  const char* name;
  int begin, end;
  double early_rows;  // rows whose smoothing window does not reach the clip end
  double all_rows;    // every row
};

TEST(HumanML3DSample, FeaturesFromStoredJointsMatchStoredFeatures) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Sample s = LoadSample(dir);
  FeatureOptions options;
  options.target_bone_lengths = BoneLengthsAt(HumanML3DSkeleton(), s.joints, 0);
  const Features ours = FeaturesFromJoints(s.joints, options);
  ASSERT_EQ(ours.rows(), 169);
  const Features stored = s.features.topRows(169);
  const FeatureLayout l = LayoutFor(kNumJoints);
  const BlockTolerance blocks[] = {
      {"root rotation velocity", 0, 1, 1e-6, 1e-3},       // 3.6e-7 | 3.0e-4
      {"root linear velocity", 1, 3, 1e-6, 1e-3},         // 6.8e-8 | 1.4e-4
      {"root height", 3, 4, 1e-6, 1e-6},                  // 3.4e-7 | 3.4e-7
      {"ric", l.ric_begin, l.ric_end, 1e-5, 1e-2},        // 1.1e-6 | 6.8e-3 m
      {"rot6d", l.rot_begin, l.rot_end, 5e-5, 2e-2},      // 7.8e-6 | 1.3e-2
      {"local velocity", l.vel_begin, l.vel_end, 1e-5, 1e-3},  // 1.9e-6 | 4.1e-4 m/frame
      {"foot contacts", l.contact_begin, l.contact_end, 0.0, 0.0},  // exact
  };
  const int early = 169 - 81;  // rows 0..88
  for (const auto& b : blocks) {
    const double early_error = MaxAbs((ours - stored).block(0, b.begin, early + 1, b.end - b.begin));
    const double all_error = MaxAbs((ours - stored).middleCols(b.begin, b.end - b.begin));
    RecordProperty(std::string(b.name) + " early/all", std::to_string(early_error) + " / " + std::to_string(all_error));
    EXPECT_LE(early_error, b.early_rows) << b.name;
    EXPECT_LE(all_error, b.all_rows) << b.name;
  }
}

TEST(HumanML3DSample, JointsFeaturesJointsRoundTrip) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Sample s = LoadSample(dir);
  FeatureOptions options;
  options.target_bone_lengths = BoneLengthsAt(HumanML3DSkeleton(), s.joints, 0);
  const ProcessedMotion processed = ProcessJoints(s.joints, options);
  const JointPositions recovered = JointsFromFeatures(processed.features);
  EXPECT_LT(MaxAbs(recovered - processed.global_positions.topRows(recovered.rows())), 1e-4);
  // The stored joints are already processed: the processing leaves them where they are.
  EXPECT_LT(MaxAbs(recovered - s.joints.topRows(recovered.rows())), 1e-5);  // measured 1.1e-6
  // With the project's default target skeleton the clip is rescaled, and still round-trips.
  const ProcessedMotion rescaled = ProcessJoints(s.joints);
  EXPECT_LT(MaxAbs(JointsFromFeatures(rescaled.features) - rescaled.global_positions.topRows(169)), 1e-4);
}

TEST(HumanML3DSample, DefaultTargetBonesAreCloseToHumanML3Ds) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Sample s = LoadSample(dir);
  const std::vector<double> measured = BoneLengthsAt(HumanML3DSkeleton(), s.joints, 0);
  const std::vector<double> ours = HumanML3DTargetBoneLengths();
  for (int j = 1; j < kNumJoints; ++j) EXPECT_NEAR(ours[j] / measured[j], 1.0, 0.15) << JointNames()[j];
  // Every frame of the sample has the same bone lengths (the target skeleton), to float32 noise.
  for (int t = 0; t < s.joints.rows(); t += 17) {
    const std::vector<double> at_t = BoneLengthsAt(HumanML3DSkeleton(), s.joints, t);
    for (int j = 1; j < kNumJoints; ++j) EXPECT_NEAR(at_t[j], measured[j], 1e-5);
  }
}

}  // namespace
}  // namespace rfb::motion
