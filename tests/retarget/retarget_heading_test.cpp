// A clip turned about the vertical retargets to the same motion turned (GMR's known failure at
// 180 degrees of heading).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/retarget/retarget_test_support.h"

namespace rfb::retarget {
namespace {

void ExpectSameMotionTurned(const ReferenceMotion& a, const ReferenceMotion& b, double angle_rad) {
  ASSERT_EQ(a.num_frames(), b.num_frames());
  EXPECT_LT((a.joint_pos - b.joint_pos).cwiseAbs().maxCoeff(), 1e-6);
  // Robot world: the human's turn about Y is a turn about Z.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  double worst = 0.0;
  for (int t = 0; t < a.num_frames(); ++t)
    for (Eigen::Index c = 0; c < a.body_pos_w.cols(); c += 3)
      worst = std::max(worst, (R * a.body_pos_w.row(t).segment<3>(c).transpose() - b.body_pos_w.row(t).segment<3>(c).transpose()).norm());
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT((a.foot_contact != b.foot_contact).count(), 1);
}

TEST(RetargetHeading, TurnedBy180DegreesGivesTheSameMotionTurned) {
  const Retargeter retargeter(test::G1Options());
  for (int index : {9, 10, 0}) {  // walk, jog, a composite with turns
    const motion::CorpusClip clip = motion::GenerateCorpusClip(0, index);
    const ReferenceMotion original = retargeter.Retarget(clip.joints, clip.id);
    const ReferenceMotion turned = retargeter.Retarget(test::TurnedAboutUp(clip.joints, M_PI), clip.id);
    SCOPED_TRACE(clip.id);
    ExpectSameMotionTurned(original, turned, M_PI);
  }
}

TEST(RetargetHeading, AnyHeading) {
  const Retargeter retargeter(test::G1Options());
  const motion::CorpusClip clip = motion::GenerateCorpusClip(0, 9);
  const ReferenceMotion original = retargeter.Retarget(clip.joints, clip.id);
  for (double degrees : {90.0, -135.0, 179.9}) {
    const double angle = degrees * M_PI / 180.0;
    SCOPED_TRACE(degrees);
    ExpectSameMotionTurned(original, retargeter.Retarget(test::TurnedAboutUp(clip.joints, angle), clip.id), angle);
  }
}

}  // namespace
}  // namespace rfb::retarget
