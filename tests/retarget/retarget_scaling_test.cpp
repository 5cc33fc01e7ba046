// The height scaling of the retargeter (retarget.h, step 3): the human's straight-leg pelvis
// height maps onto leg_reach_fraction (0.96) of the G1's, so the pelvis target of an upright
// human stands at about that fraction of the G1's straight-leg pelvis height (pelvis site above the
// sole sites in the zero pose), measured here from the model itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "sim/kin/kinematics.h"
#include "tests/retarget/retarget_test_support.h"

namespace rfb::retarget {
namespace {

double G1StraightLegPelvisHeight(const sim::RobotModel& model) {
  sim::Kinematics kin(model);
  sim::VecX zero = model.ReferenceQpos();
  zero.segment<3>(0).setZero();
  kin.ComputeForward(zero);
  auto z = [&](const char* site) { return kin.site_position(model.FindSite(site)).z(); };
  return z("pelvis") - 0.5 * (z("left_sole") + z("right_sole"));
}

TEST(RetargetScaling, UprightPelvisTargetIsTheReachFractionOfTheG1s) {
  const Retargeter retargeter(test::G1Options());
  const double g1 = G1StraightLegPelvisHeight(retargeter.model());
  ASSERT_GT(g1, 0.5);
  // Per clip, the highest pelvis target (the human at its most upright), over the G1's height.
  std::vector<double> ratios;
  for (const motion::CorpusClip& clip : test::GroundedCorpusClips(40)) {
    const ReferenceMotion ref = retargeter.Retarget(clip.joints, clip.id);
    ratios.push_back(ref.keypoint_targets.col(2).maxCoeff() / g1);
  }
  std::sort(ratios.begin(), ratios.end());
  const double median = ratios[ratios.size() / 2];
  RecordProperty("median_upright_pelvis_ratio", std::to_string(median));
  // Measured 0.938: upright corpus humans stand a little below straight-legged. A scale 10 %
  // off either way (0.84 or 1.03) is far outside.
  const double reach = retargeter.options().leg_reach_fraction;
  EXPECT_GT(median, reach - 0.04) << "G1 straight-leg pelvis height " << g1 << " m";
  EXPECT_LT(median, reach + 0.01) << "G1 straight-leg pelvis height " << g1 << " m";
}

}  // namespace
}  // namespace rfb::retarget
