// Captions of imported BVH clips are worded by the corpus grammar, as an annotator describes the
// motion ("a person walks forward and then turns left."), not as the label's words tagged as
// nouns ("a person performs a walk turn left motion."); what the label leaves open (the side and
// size of a turn, the pace) is read from the motion.
#include <gtest/gtest.h>

#include <cmath>

#include "methods/motion/bvh_import.h"
#include "methods/motion/skeleton.h"

namespace rfb::motion {
namespace {

// 60 frames of a pelvis walking along +Z at `speed` m/s while the hip line turns by `turn_deg`
// (positive = to the left); only the pelvis and the hips are set.
JointPositions TurningWalk(double speed, double turn_deg) {
  JointPositions joints = JointPositions::Zero(60, 3 * kNumJoints);
  for (int f = 0; f < joints.rows(); ++f) {
    const double psi = turn_deg * M_PI / 180.0 * f / (joints.rows() - 1);
    const Eigen::Vector3d pelvis(0.0, 0.9, speed * f / kHumanML3DFps);
    const Eigen::Vector3d left(std::cos(psi), 0.0, -std::sin(psi));
    joints.row(f).segment<3>(3 * kPelvis) = pelvis.transpose();
    joints.row(f).segment<3>(3 * kLeftHip) = (pelvis + 0.1 * left).transpose();
    joints.row(f).segment<3>(3 * kRightHip) = (pelvis - 0.1 * left).transpose();
  }
  return joints;
}

bool AnyContains(const std::vector<Caption>& captions, const std::string& word) {
  for (const Caption& c : captions)
    if (c.text.find(word) != std::string::npos) return true;
  return false;
}

TEST(BvhCaptions, BandaiContentsAreWordedAsActionsNotLabelNouns) {
  for (const std::string content : {"walk", "walk-turn-left", "walk-turn-right", "run", "wave-both-hands", "wave-left-hand",
                                    "wave-right-hand", "raise-up-both-hands", "raise-up-left-hand", "raise-up-right-hand"}) {
    EXPECT_FALSE(ActionsForLabel(content).empty()) << content;
    const std::vector<Caption> captions = CaptionsForLabels({content, "normal"}, 7);
    ASSERT_EQ(captions.size(), 3u) << content;
    for (const Caption& caption : captions) {
      EXPECT_EQ(caption.text.find("motion"), std::string::npos) << caption.text;
      EXPECT_EQ(caption.text.find("movement"), std::string::npos) << caption.text;
      bool verb = false;
      for (const CaptionToken& token : caption.tokens) verb |= token.pos == "VERB";
      EXPECT_TRUE(verb) << caption.text;
    }
  }
  EXPECT_TRUE(AnyContains(CaptionsForLabels({"wave-left-hand", ""}, 1), "left"));
  EXPECT_TRUE(AnyContains(CaptionsForLabels({"raise-up-right-hand", ""}, 1), "right"));
  EXPECT_TRUE(ActionsForLabel("kick").empty());  // other labels keep their phrase table
}

TEST(BvhCaptions, TheTurnAndThePaceAreReadFromTheMotion) {
  // Labelled a left turn, but the hips turn right by 90 degrees: the caption follows the motion.
  const std::vector<corpus::ActionSpec> right = ActionsForLabel("walk-turn-left", TurningWalk(1.2, -90.0));
  ASSERT_EQ(right.size(), 2u);
  EXPECT_EQ(right[1].family, corpus::Family::kTurn);
  EXPECT_EQ(right[1].direction, corpus::Direction::kRight);
  EXPECT_NEAR(right[1].angle_deg, 90.0, 1.0);
  EXPECT_NEAR(right[0].speed, 1.2, 0.01);
  const std::vector<corpus::ActionSpec> left = ActionsForLabel("walk-turn-left", TurningWalk(1.2, 90.0));
  EXPECT_EQ(left[1].direction, corpus::Direction::kLeft);
  // A slow "run" is a jog; a fast one a run.
  EXPECT_EQ(ActionsForLabel("run", TurningWalk(2.0, 0.0)).front().family, corpus::Family::kJog);
  EXPECT_EQ(ActionsForLabel("run", TurningWalk(3.5, 0.0)).front().family, corpus::Family::kRun);
}

TEST(BvhCaptions, AStyleIsNamedInAsManyCaptionsAsAsked) {
  EXPECT_EQ(BvhDatasetOptions{}.styled_captions, 3);
  auto styled = [](int n) {
    int count = 0;
    for (const Caption& c : CaptionsForLabels({"walk", "feminine"}, 3, {}, n)) count += c.text.find("feminine") != std::string::npos;
    return count;
  };
  EXPECT_EQ(styled(0), 0);
  EXPECT_EQ(styled(1), 1);
  EXPECT_EQ(styled(3), 3);
  EXPECT_FALSE(AnyContains(CaptionsForLabels({"walk", "normal"}, 3, {}, 3), "normal"));
}

}  // namespace
}  // namespace rfb::motion
