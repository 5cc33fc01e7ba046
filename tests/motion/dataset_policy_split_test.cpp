// The paper's policy-training split: index-0 clips, no mirrors, flat-ground filters, 8:2
// stratified by category, seeded.
#include <gtest/gtest.h>

#include <algorithm>

#include "methods/motion/dataset.h"
#include "tests/motion/features_test_clips.h"

namespace rfb::motion {
namespace {

using Vec3 = Eigen::Vector3d;

// A clip as the loader would give it: features and new_joints from synthetic joints.
MotionClip ClipFrom(const std::string& id, const JointPositions& joints, const std::string& caption, const std::string& category) {
  const ProcessedMotion processed = ProcessJoints(joints);
  MotionClip clip;
  clip.id = id;
  clip.features = processed.features;
  clip.joints = processed.global_positions.topRows(processed.features.rows());
  Caption c;
  c.text = caption;
  clip.captions = {c};
  clip.category = category;
  return clip;
}

JointPositions Walk(int i) {
  const SkeletonSpec& s = HumanML3DSkeleton();
  return test_clips::SyntheticClip(s, s.target_bone_lengths, 60, 0.1 * i, 0.03, 0.25);
}

Dataset MakeDataset() {
  Dataset d;
  d.skeleton = &HumanML3DSkeleton();
  for (int i = 0; i < 10; ++i) d.clips.push_back(ClipFrom("w" + std::to_string(i) + "_0", Walk(i), "a person walks", "walk"));
  for (int i = 0; i < 5; ++i) d.clips.push_back(ClipFrom("t" + std::to_string(i), Walk(20 + i), "a person turns around", "turn"));
  d.clips.push_back(ClipFrom("w0_1", Walk(0), "a person walks", "walk"));     // not index 0
  d.clips.push_back(ClipFrom("Mw1_0", Walk(1), "a person walks", "walk"));    // mirror of w1_0
  d.clips.push_back(ClipFrom("M012345", Walk(2), "a person walks", "walk"));  // HumanML3D-style mirror
  d.clips.push_back(ClipFrom("violin", Walk(3), "someone plays the Violin while standing", "music"));
  d.clips.push_back(ClipFrom("boxing", Walk(4), "a person is boxing", "walk"));  // "boxing" is not "box"
  // Stairs: standing still on steps 0.2 m higher every 20 frames (contacts at rising heights).
  d.clips.push_back(ClipFrom("stairs", test_clips::MovedRestPose(60, [](int t) { return Vec3(0, 0.2 * (t / 20), 0.0); }),
                             "a person goes up", "walk"));
  // Airborne: a short stand, then moving fast 0.5 m up (no velocity contacts in the air).
  d.clips.push_back(ClipFrom("flying", test_clips::MovedRestPose(60, [](int t) {
                               return Vec3(0, t < 10 ? 0.0 : 0.5, t < 10 ? 0.0 : 0.06 * t);
                             }),
                             "a person glides", "walk"));
  // Lying: the rest pose turned 90 degrees about x, at floor level.
  JointPositions lying = test_clips::MovedRestPose(40, [](int t) { return Vec3(0.0, 0.0, 0.001 * t); });
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
  for (int t = 0; t < lying.rows(); ++t)
    for (int j = 0; j < kNumJoints; ++j) lying.row(t).segment<3>(3 * j) = (tilt * lying.row(t).segment<3>(3 * j).transpose()).transpose();
  d.clips.push_back(ClipFrom("lying", lying, "a person lies on the floor", "rest"));
  // Too fast: 0.3 m per frame = 6 m/s.
  d.clips.push_back(ClipFrom("sprint", test_clips::SyntheticClip(*d.skeleton, d.skeleton->target_bone_lengths, 40, 0.0, 0.3, 0.2),
                             "a person sprints", "walk"));
  std::sort(d.clips.begin(), d.clips.end(), [](const MotionClip& a, const MotionClip& b) { return a.id < b.id; });
  return d;
}

std::string ReasonFor(const PolicySplit& split, const std::string& id) {
  for (const auto& [excluded, reason] : split.excluded)
    if (excluded == id) return reason;
  return "";
}

TEST(PolicySplit, FiltersAndStratifies) {
  const Dataset dataset = MakeDataset();
  const PolicySplit split = MakePolicySplit(dataset);
  EXPECT_NE(ReasonFor(split, "w0_1").find("not the index-0 clip"), std::string::npos);
  PolicySplitOptions every_take;  // a suffix that counts takes (Bandai-2): each take is a motion of its own
  every_take.index_zero_only = false;
  EXPECT_EQ(ReasonFor(MakePolicySplit(dataset, every_take), "w0_1"), "");
  EXPECT_EQ(ReasonFor(split, "Mw1_0"), "mirrored clip");
  EXPECT_EQ(ReasonFor(split, "M012345"), "mirrored clip");
  EXPECT_NE(ReasonFor(split, "violin").find("'violin'"), std::string::npos);
  EXPECT_EQ(ReasonFor(split, "boxing"), "");
  EXPECT_NE(ReasonFor(split, "stairs").find("not flat ground"), std::string::npos) << ReasonFor(split, "stairs");
  EXPECT_NE(ReasonFor(split, "flying").find("not grounded"), std::string::npos) << ReasonFor(split, "flying");
  EXPECT_NE(ReasonFor(split, "lying").find("not upright"), std::string::npos) << ReasonFor(split, "lying");
  EXPECT_NE(ReasonFor(split, "sprint").find("too fast"), std::string::npos) << ReasonFor(split, "sprint");

  // Kept: 10 w*_0 + boxing = 11 "walk", 5 "turn". Test per category: round(0.2 * 11) = 2, round(0.2 * 5) = 1.
  EXPECT_EQ(split.train.size() + split.test.size(), 16u);
  EXPECT_EQ(split.test.size(), 3u);
  int turn_in_test = 0;
  for (const std::string& id : split.test) turn_in_test += id[0] == 't';
  EXPECT_EQ(turn_in_test, 1);
  EXPECT_TRUE(std::is_sorted(split.train.begin(), split.train.end()));

  // Seeded: the same seed gives the same split, some other seed a different one.
  EXPECT_EQ(MakePolicySplit(dataset).test, split.test);
  bool differs = false;
  for (std::uint64_t seed = 1; seed < 20 && !differs; ++seed) {
    PolicySplitOptions options;
    options.seed = seed;
    differs = MakePolicySplit(dataset, options).test != split.test;
  }
  EXPECT_TRUE(differs);
}

TEST(PolicySplit, WalkingClipsAreInsideTheSetting) {
  const MotionClip clip = ClipFrom("w", Walk(3), "a person walks forward", "walk");
  EXPECT_EQ(PolicyExclusionReason(clip, HumanML3DSkeleton(), PolicySplitOptions{}), "");
}

}  // namespace
}  // namespace rfb::motion
