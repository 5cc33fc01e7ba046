// Physics artifact metrics and foot-contact helpers on dataset clips: the real HumanML3D sample
// and its corrupted copy.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bench/metrics/physics_artifacts.h"
#include "methods/motion/dataset.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

TEST(DatasetPhysics, RealSampleIsCleanerThanItsCorruptedCopy) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Dataset dataset = LoadHumanML3D(dir);
  const JointPositions& joints = dataset.clips.at(0).joints;
  const metrics::PhysicsArtifacts clean = metrics::ComputePhysicsArtifacts(joints);
  RecordProperty("penetrate_mm", std::to_string(clean.penetrate_mm));
  RecordProperty("float_mm", std::to_string(clean.float_mm));
  RecordProperty("skate_mm", std::to_string(clean.skate_mm));
  EXPECT_EQ(clean.penetrate_mm, 0.0);  // the floor is the clip's lowest joint, a toe
  // Measured: Float 13.1 mm (the planted toes sit 0-3 cm above the global minimum),
  // Skate 2.15 mm per frame.
  EXPECT_GT(clean.float_mm, 5.0);
  EXPECT_LT(clean.float_mm, 25.0);
  EXPECT_GT(clean.skate_mm, 0.5);
  EXPECT_LT(clean.skate_mm, 5.0);

  // Corruption: 1 cm Gaussian jitter on every coordinate, the body sunk by 5 cm for the first
  // third and lifted by 5 cm for the last third.
  JointPositions corrupted = joints;
  std::mt19937 rng(2024);
  std::normal_distribution<double> jitter(0.0, 0.01);
  const int frames = static_cast<int>(corrupted.rows());
  for (int t = 0; t < frames; ++t) {
    for (int c = 0; c < corrupted.cols(); ++c) corrupted(t, c) += jitter(rng);
    const double offset = t < frames / 3 ? -0.05 : (t >= 2 * frames / 3 ? 0.05 : 0.0);
    for (int j = 0; j < kNumJoints; ++j) corrupted(t, 3 * j + 1) += offset;
  }
  const metrics::PhysicsArtifacts worse = metrics::ComputePhysicsArtifacts(corrupted);
  EXPECT_GT(worse.penetrate_mm, clean.penetrate_mm + 5.0);
  EXPECT_GT(worse.float_mm, clean.float_mm + 5.0);
  EXPECT_GT(worse.skate_mm, clean.skate_mm + 2.0);
}

TEST(DatasetPhysics, VelocityContactsReproduceHumanML3DsFlags) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Dataset dataset = LoadHumanML3D(dir);
  const MotionClip& clip = dataset.clips.at(0);
  // HumanML3D: squared displacement to the next frame below 0.002 m^2, i.e. speed below
  // sqrt(0.002) * 20 fps; flags in the order left ankle, left toe, right ankle, right toe.
  metrics::FootModel feet;
  feet.points = {{kLeftAnkle, 0.0}, {kLeftFoot, 0.0}, {kRightAnkle, 0.0}, {kRightFoot, 0.0}};
  const metrics::ContactLabels labels = metrics::ContactByVelocity(clip.joints, feet, kHumanML3DFps, std::sqrt(0.002) * kHumanML3DFps);
  const FeatureLayout layout = LayoutFor(kNumJoints);
  // Row t of the stored flags is the step t -> t+1 of the original 171 frames; new_joints holds
  // frames 0..169, so rows 0..168 can be checked.
  int checked = 0, in_contact = 0;
  for (int t = 0; t + 1 < clip.joints.rows(); ++t)
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(labels(t, k), clip.features(t, layout.contact_begin + k) > 0.5) << "row " << t << " flag " << k;
      ++checked;
      in_contact += labels(t, k);
    }
  EXPECT_EQ(checked, 169 * 4);
  EXPECT_GT(in_contact, 100);
}

}  // namespace
}  // namespace rfb::motion
