// Retargeting the synthetic corpus to the G1: accuracy, joint limits, feet, stances, IK flags.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "methods/retarget/joint_speed_limits.h"
#include "sim/util/error.h"

#include "tests/retarget/retarget_test_support.h"

namespace rfb::retarget {
namespace {

using test::G1Options;

// One retargeting of 40 corpus clips shared by the tests below.
struct CorpusRun {
  std::vector<ClipQuality> qualities;
  std::vector<std::string> categories;
  QualitySummary summary;
};

const CorpusRun& Corpus() {
  static const CorpusRun run = [] {
    CorpusRun r;
    const Retargeter retargeter(G1Options());
    for (const motion::CorpusClip& clip : test::GroundedCorpusClips(40)) {
      const ReferenceMotion reference = retargeter.Retarget(clip.joints, clip.id);
      r.qualities.push_back(EvaluateReference(clip.id, reference, clip.joints, 20.0, retargeter.model()));
      r.categories.push_back(clip.category);
    }
    r.summary = SummarizeQuality(r.qualities);
    return r;
  }();
  return run;
}

TEST(RetargetCorpus, NoJointLimitViolations) {
  EXPECT_GT(Corpus().summary.clips, 30);
  EXPECT_EQ(Corpus().summary.joint_limit_violations, 0);
}

TEST(RetargetCorpus, FeetAndPelvisWithinFiveCentimetres) {
  const QualitySummary& s = Corpus().summary;
  RecordProperty("feet_mean_error_m", std::to_string(s.feet_mean_error_m));
  RecordProperty("pelvis_mean_error_m", std::to_string(s.pelvis_mean_error_m));
  EXPECT_LT(s.feet_mean_error_m, 0.05);
  EXPECT_LT(s.pelvis_mean_error_m, 0.05);
  EXPECT_GT(s.feet_mean_error_m, 0.0);  // the targets are not the robot's own positions
}

// The robot's Penetrate is 0 by construction (the ground alignment puts the lowest sole point of
// a clip on z = 0); what can move is how high the robot's sole is while the human foot is planted.
TEST(RetargetCorpus, PlantedHumanFeetKeepTheRobotSoleOnTheFloor) {
  const QualitySummary& s = Corpus().summary;
  RecordProperty("planted_float_fraction", std::to_string(s.planted_float_fraction));
  RecordProperty("planted_sole_height_mean_m", std::to_string(s.planted_sole_height_mean_m));
  EXPECT_EQ(s.robot.penetrate_mm, 0.0);  // by construction
  EXPECT_GT(s.planted_foot_frames, 1000);
  EXPECT_LT(s.planted_float_fraction, 0.01);  // measured 0
  EXPECT_LT(s.planted_sole_height_mean_m, 0.005);  // measured 0.0017 m
  EXPECT_LT(s.planted_sole_height_max_m, 0.10);
}

// The planted-foot quantities move with the robot's feet: a left foot raised 3 cm floats in every
// planted left-foot frame, a right foot untouched keeps its count.
TEST(RetargetCorpus, PlantedFloatCountsARaisedFoot) {
  const Retargeter retargeter(G1Options());
  const motion::CorpusClip clip = test::GroundedCorpusClips(40).front();
  ReferenceMotion ref = retargeter.Retarget(clip.joints, clip.id);
  const ClipQuality before = EvaluateReference(clip.id, ref, clip.joints, 20.0, retargeter.model());
  ASSERT_GT(before.planted_foot_frames, 0);
  for (int p = 0; p < 3; ++p) ref.sole_points.col(3 * p + 2).array() += 0.03;  // left heel, toe, sole
  const ClipQuality raised = EvaluateReference(clip.id, ref, clip.joints, 20.0, retargeter.model());
  EXPECT_EQ(raised.planted_foot_frames, before.planted_foot_frames);
  EXPECT_GT(raised.planted_float_frames, before.planted_float_frames);
  EXPECT_GE(raised.planted_sole_height_max_m, 0.03);
  EXPECT_GT(raised.planted_sole_height_mean_m, before.planted_sole_height_mean_m);
}

// How often the IK holds a joint at a bound of its range: a quantity that can move (the count of
// violations is 0 by construction).
TEST(RetargetCorpus, JointsAtTheirBoundsInFewFrames) {
  const QualitySummary& s = Corpus().summary;
  RecordProperty("joint_limit_active_fraction", std::to_string(s.joint_limit_active_fraction));
  EXPECT_LT(s.joint_limit_active_fraction, 0.4);  // measured 0.294
}

TEST(RetargetCorpus, PlantedHumanFeetKeepTheRobotFeetPlanted) {
  int walks = 0;
  for (std::size_t i = 0; i < Corpus().qualities.size(); ++i) {
    const ClipQuality& q = Corpus().qualities[i];
    if (Corpus().categories[i] != "walk" && Corpus().categories[i] != "march_in_place") continue;
    ++walks;
    EXPECT_GT(q.stances, 2) << q.id;
    EXPECT_EQ(q.stances_over_1cm, 0) << q.id;
    EXPECT_LT(q.max_stance_drift_m, 0.01) << q.id;
  }
  EXPECT_GT(walks, 0);
}

TEST(RetargetCorpus, IkConvergesOnCleanMotion) {
  // Clean synthetic motion at 50 Hz: nearly every frame converges within GMR's 10 iterations.
  const QualitySummary& s = Corpus().summary;
  EXPECT_LT(static_cast<double>(s.non_converged_frames), 1e-3 * static_cast<double>(s.frames));
}

TEST(RetargetCorpus, ReferenceFieldsAreConsistent) {
  const Retargeter retargeter(G1Options());
  const motion::CorpusClip clip = motion::GenerateCorpusClip(0, 9);
  const ReferenceMotion ref = retargeter.Retarget(clip.joints, clip.id);
  const int T = ref.num_frames();
  EXPECT_EQ(T, static_cast<int>(std::floor((clip.joints.rows() - 1) * 50.0 / 20.0 + 1e-9)) + 1);
  ASSERT_EQ(ref.joint_names.size(), 29u);
  ASSERT_EQ(ref.body_names.size(), 30u);
  EXPECT_EQ(ref.body_names[0], "pelvis");
  EXPECT_EQ(ref.joint_names[0], "left_hip_pitch_joint");
  EXPECT_EQ(ref.joint_pos.cols(), 29);
  EXPECT_EQ(ref.body_quat_w.cols(), 4 * 30);
  // The pelvis pose in body_pos_w / body_quat_w is the root of qpos.
  for (int t = 0; t < T; t += 17) {
    EXPECT_NEAR((ref.body_pos_w.row(t).head<3>() - ref.qpos.row(t).head<3>()).norm(), 0.0, 1e-12);
    const double dot = ref.body_quat_w.row(t).head<4>().dot(ref.qpos.row(t).segment<4>(3));
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-9);
  }
  // Velocities are the finite differences of the positions.
  const int t = T / 2;
  EXPECT_NEAR(ref.joint_vel(t, 3), (ref.joint_pos(t + 1, 3) - ref.joint_pos(t - 1, 3)) * 25.0, 1e-9);
  EXPECT_NEAR(ref.body_lin_vel_w(t, 2), (ref.body_pos_w(t + 1, 2) - ref.body_pos_w(t - 1, 2)) * 25.0, 1e-9);
  // Ground alignment from the feet: the lowest sole point of the clip (sole sites, or the points
  // 0.035 m below the ankle-roll sites) is on the floor.
  const double lowest_site = ref.sole_points(Eigen::all, Eigen::seq(2, Eigen::last, 3)).minCoeff();
  const double lowest_ankle = ref.ankle_points(Eigen::all, Eigen::seq(2, Eigen::last, 3)).minCoeff() - 0.035;
  EXPECT_NEAR(std::min(lowest_site, lowest_ankle), 0.0, 1e-12);
  EXPECT_GE(lowest_site, -1e-12);
  // A walking clip has both feet in contact at some time and each foot off the floor at some time.
  EXPECT_TRUE(ref.foot_contact.col(0).any() && ref.foot_contact.col(1).any());
  EXPECT_FALSE(ref.foot_contact.col(0).all() || ref.foot_contact.col(1).all());
}

TEST(RetargetCorpus, VelocityLimitBoundsEveryJointSpeed) {
  RetargetOptions options = G1Options();
  options.velocity_limit = true;
  const Retargeter retargeter(options);
  double unlimited_peak = 0.0, limited_peak = 0.0;
  for (int i : {4, 6}) {  // clips with fast arm motion
    const motion::CorpusClip clip = motion::GenerateCorpusClip(0, i);
    const ReferenceMotion limited = retargeter.Retarget(clip.joints, clip.id);
    limited_peak = std::max(limited_peak, limited.joint_vel.cwiseAbs().maxCoeff());
    const ReferenceMotion free = Retargeter(G1Options()).Retarget(clip.joints, clip.id);
    unlimited_peak = std::max(unlimited_peak, free.joint_vel.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(unlimited_peak, 3.0 * M_PI);  // the limit has something to do
  EXPECT_LE(limited_peak, 3.0 * M_PI + 1e-9);
}

TEST(RetargetCorpus, PerJointSpeedLimitsBoundEachJointToItsOwnLimit) {
  const Retargeter free(G1Options());
  const std::map<std::string, double> g1 =
      LoadJointSpeedLimits(rfb::test::SourcePath("data/robots/g1/joint_speed_limits.toml"), free.model());
  ASSERT_EQ(g1.size(), 29u);  // every hinge
  EXPECT_EQ(g1.at("left_knee_joint"), 20.0);
  EXPECT_EQ(g1.at("right_wrist_yaw_joint"), 22.0);
  // Limits tight enough to bind on a clip with fast arm motion: 3 rad/s, the left shoulder 1.
  RetargetOptions options = G1Options();
  options.velocity_limit = true;
  for (const auto& [name, speed] : g1) options.joint_speed_limits[name] = name == "left_shoulder_pitch_joint" ? 1.0 : 3.0;
  const motion::CorpusClip clip = motion::GenerateCorpusClip(0, 4);
  const ReferenceMotion limited = Retargeter(options).Retarget(clip.joints, clip.id);
  const ReferenceMotion unlimited = free.Retarget(clip.joints, clip.id);
  double others_peak = 0.0;
  for (size_t j = 0; j < limited.joint_names.size(); ++j) {
    const double limit = options.joint_speed_limits.at(limited.joint_names[j]);
    const double peak = limited.joint_vel.col(j).cwiseAbs().maxCoeff();
    EXPECT_LE(peak, limit + 1e-9) << limited.joint_names[j];
    if (limit == 3.0) others_peak = std::max(others_peak, peak);
  }
  EXPECT_GT(unlimited.joint_vel.cwiseAbs().maxCoeff(), 3.0);  // the limits have something to do
  EXPECT_GT(others_peak, 1.0 + 1e-6);                          // each joint has its own limit, not the smallest
  options.joint_speed_limits.erase("left_knee_joint");
  EXPECT_THROW(Retargeter{options}, InputError);

  const std::string bad = rfb::test::TempDir() + "/speed_limits.toml";
  auto expect_error = [&](const std::string& text, const std::string& message) {
    std::ofstream(bad) << text;
    try {
      LoadJointSpeedLimits(bad, free.model());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  std::string all;
  for (const auto& [name, speed] : g1) all += name + " = 30.0\n";
  expect_error("[joint_speed_limits]\n" + all + "left_toe_joint = 30.0\n", "speed_limits.toml:31: key 'joint_speed_limits.left_toe_joint': not a hinge joint");
  expect_error("[joint_speed_limits]\nleft_knee_joint = -1\n", "speed_limits.toml:2: key 'joint_speed_limits.left_knee_joint': expected a number > 0");
  expect_error("[joint_speed_limits]\nleft_knee_joint = 20\n", "no limit for joint 'left_ankle_pitch_joint'");
  expect_error("[limits]\n", "expected a [joint_speed_limits] table");
}

TEST(RetargetCorpus, NonConvergedFramesAreFlaggedNotHidden) {
  // One iteration per stage cannot converge on a moving clip: those frames must be flagged.
  RetargetOptions options = G1Options();
  options.max_iterations = 1;
  options.first_frame_iterations = 1;
  const Retargeter retargeter(options);
  const motion::CorpusClip clip = motion::GenerateCorpusClip(0, 10);
  const ReferenceMotion ref = retargeter.Retarget(clip.joints, clip.id);
  const ClipQuality q = EvaluateReference(clip.id, ref, clip.joints, 20.0, retargeter.model());
  int flagged = 0;
  for (const FrameDiagnostics& d : ref.frames) flagged += d.converged ? 0 : 1;
  EXPECT_GT(flagged, 0);
  EXPECT_EQ(static_cast<int>(q.non_converged_frames.size()), flagged);
  EXPECT_FALSE(ref.frames[q.non_converged_frames[0]].converged);
}

}  // namespace
}  // namespace rfb::retarget
