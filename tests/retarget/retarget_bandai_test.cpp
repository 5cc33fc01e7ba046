// Retargeting real motion capture: the Bandai Namco BVH sample (RFB_EXTERNAL_DATA), imported
// with rfb motion import-bvh.
#include <gtest/gtest.h>

#include <cstdio>

#include "methods/motion/dataset.h"
#include "tests/retarget/retarget_test_support.h"

namespace rfb::retarget {
namespace {

TEST(RetargetBandai, FeetPelvisLimitsAndFeetArtifacts) {
  RFB_REQUIRE_EXTERNAL(bvh_dir, "data/bvh_bandai_sample");
  const std::string dataset = rfb::test::TempDir() + "/bandai";
  const rfb::test::CliResult imported = rfb::test::RunCli("motion import-bvh " + bvh_dir + " --out " + dataset);
  ASSERT_EQ(imported.exit_code, 0) << imported.output;
  motion::LoadOptions load;
  load.captions = false;
  const motion::Dataset data = motion::LoadHumanML3D(dataset, load);
  ASSERT_GT(data.clips.size(), 10u);
  const Retargeter retargeter(test::G1Options());
  std::vector<ClipQuality> qualities;
  for (const motion::MotionClip& clip : data.clips) {
    const ReferenceMotion reference = retargeter.Retarget(clip.joints, clip.id);
    qualities.push_back(EvaluateReference(clip.id, reference, clip.joints, 20.0, retargeter.model()));
  }
  const QualitySummary s = SummarizeQuality(qualities);
  std::printf("bandai: %d clips, %lld frames: feet %.4f m, pelvis %.4f m, all %.4f m; penetrate %.3f/%.3f, skate %.3f/%.3f\n",
              s.clips, s.frames, s.feet_mean_error_m, s.pelvis_mean_error_m, s.mean_error_m, s.robot.penetrate_mm,
              s.human.penetrate_mm, s.robot.skate_mm, s.human.skate_mm);
  EXPECT_EQ(s.joint_limit_violations, 0);
  EXPECT_LT(s.feet_mean_error_m, 0.05);
  EXPECT_LT(s.pelvis_mean_error_m, 0.05);
  EXPECT_LE(s.robot.penetrate_mm, s.human.penetrate_mm + 1e-6);
  EXPECT_LE(s.robot.skate_mm, s.human.skate_mm);
}

}  // namespace
}  // namespace rfb::retarget
