// Tracking metrics against hand-computed values: the PHC success rule, per-joint E_mpjpe,
// E_mpkpe on the re-anchored reference, global and root-relative errors, velocity and
// acceleration errors, and the summaries over all and over successful episodes.
#include "bench/metrics/tracking_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace rfb::metrics {
namespace {

// An episode of `frames` frames where the robot matches the reference exactly: 2 joints, 2 key
// bodies (the root at the anchor, one 1 m ahead along x), anchor at (0, 0, 1) with yaw 0.
TrackedEpisode Matched(int frames) {
  TrackedEpisode e;
  e.sim_joints = RowMatrix::Zero(frames, 2);
  e.sim_bodies.resize(frames, 6);
  e.sim_anchor.resize(frames, 3);
  for (int t = 0; t < frames; ++t) {
    e.sim_bodies.row(t) << 0, 0, 1, 1, 0, 1;
    e.sim_anchor.row(t) << 0, 0, 1;
  }
  e.sim_anchor_yaw = Eigen::VectorXd::Zero(frames);
  e.ref_joints = e.sim_joints;
  e.ref_bodies = e.sim_bodies;
  e.ref_anchor = e.sim_anchor;
  e.ref_anchor_yaw = e.sim_anchor_yaw;
  e.reference_frames = frames;
  return e;
}

TEST(TrackingMetrics, PerfectTrackingSucceedsWithZeroErrors) {
  const TrackingMetrics m = ComputeTrackingMetrics(Matched(10));
  EXPECT_TRUE(m.success);
  EXPECT_EQ(m.failed_at_frame, -1);
  EXPECT_EQ(m.e_mpjpe_rad, 0.0);
  EXPECT_EQ(m.e_mpkpe_m, 0.0);
  EXPECT_EQ(m.mpjpe_g_mm, 0.0);
  EXPECT_EQ(m.mpjpe_l_mm, 0.0);
  EXPECT_EQ(m.vel_error_mm_per_frame, 0.0);
  EXPECT_EQ(m.accel_error_mm_per_frame2, 0.0);
}

TEST(TrackingMetrics, EMpjpeIsThePerJointMeanAbsoluteError) {
  TrackedEpisode e = Matched(4);
  e.sim_joints.col(0).setConstant(0.1);
  e.sim_joints.col(1).setConstant(-0.3);
  EXPECT_NEAR(ComputeTrackingMetrics(e).e_mpjpe_rad, 0.2, 1e-15);  // (0.1 + 0.3) / 2, not the L2 norm 0.316
}

TEST(TrackingMetrics, EMpkpeReanchorsTheReferenceOntoTheRobot) {
  // The reference walks elsewhere (anchor at (5, 5), heading +90°) with the same posture: after
  // re-anchoring (robot anchor xy, reference anchor z, yaw turned onto the robot's) nothing is
  // left, while the global error is the whole displacement.
  TrackedEpisode e = Matched(3);
  for (int t = 0; t < 3; ++t) {
    e.ref_anchor.row(t) << 5, 5, 1;
    e.ref_bodies.row(t) << 5, 5, 1, 5, 6, 1;  // the second body 1 m ahead along the heading (+y)
  }
  e.ref_anchor_yaw.setConstant(std::numbers::pi / 2);
  const RowMatrix reanchored = ReanchoredReference(e);
  EXPECT_NEAR((reanchored - e.sim_bodies).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  TrackingMetrics m = ComputeTrackingMetrics(e);
  EXPECT_NEAR(m.e_mpkpe_m, 0.0, 1e-12);
  EXPECT_NEAR(m.mpjpe_g_mm, 1000.0 * 0.5 * (std::hypot(5.0, 5.0) + std::hypot(4.0, 6.0)), 1e-9);
  // The reference anchor's height is kept: a reference 10 cm higher than the robot shows.
  e.ref_anchor.col(2).array() += 0.1;
  for (int k = 0; k < 2; ++k) e.ref_bodies.col(3 * k + 2).array() += 0.1;
  m = ComputeTrackingMetrics(e);
  EXPECT_NEAR(m.e_mpkpe_m, 0.1, 1e-12);
  EXPECT_FALSE(m.success);  // 7 m apart globally: the PHC rule fails it after the grace frames
  EXPECT_EQ(m.failed_at_frame, 2);
}

TEST(TrackingMetrics, RootRelativeErrorIgnoresATranslationTheGlobalOneDoesNot) {
  TrackedEpisode e = Matched(5);
  for (int t = 0; t < 5; ++t) e.sim_bodies.row(t) << 0.3, 0.4, 1, 1.3, 0.4, 1;  // shifted by (0.3, 0.4, 0): 0.5 m
  const TrackingMetrics m = ComputeTrackingMetrics(e);
  EXPECT_NEAR(m.mpjpe_g_mm, 500.0, 1e-9);
  EXPECT_NEAR(m.mpjpe_l_mm, 0.0, 1e-9);
  EXPECT_TRUE(m.success);  // exactly 0.5 m is not "exceeds 0.5 m"
}

TEST(TrackingMetrics, PhcRuleFailsPastTheGraceFramesOnTerminationsAndOnEarlyEnds) {
  TrackedEpisode e = Matched(6);
  e.sim_bodies.row(1).array() += 2.0;  // far off within the first 2 frames: not a failure
  EXPECT_TRUE(ComputeTrackingMetrics(e).success);
  e.sim_bodies.row(4).array() += 2.0;
  TrackingMetrics m = ComputeTrackingMetrics(e);
  EXPECT_FALSE(m.success);
  EXPECT_EQ(m.failed_at_frame, 4);
  TrackedEpisode terminated = Matched(6);
  terminated.terminated = true;
  EXPECT_FALSE(ComputeTrackingMetrics(terminated).success);
  TrackedEpisode short_of_the_end = Matched(6);
  short_of_the_end.reference_frames = 8;
  EXPECT_FALSE(ComputeTrackingMetrics(short_of_the_end).success);
}

TEST(TrackingMetrics, VelocityAndAccelerationErrorsAreFiniteDifferencesInMillimetres) {
  // The robot drifts 2 mm per frame along x (both bodies): velocity error 2 mm/frame, no
  // acceleration error. Then a constant acceleration of 1 mm/frame^2.
  TrackedEpisode e = Matched(6);
  for (int t = 0; t < 6; ++t) {
    e.sim_bodies(t, 0) += 0.002 * t;
    e.sim_bodies(t, 3) += 0.002 * t;
  }
  TrackingMetrics m = ComputeTrackingMetrics(e);
  EXPECT_NEAR(m.vel_error_mm_per_frame, 2.0, 1e-9);
  EXPECT_NEAR(m.accel_error_mm_per_frame2, 0.0, 1e-9);
  e = Matched(6);
  for (int t = 0; t < 6; ++t) {
    e.sim_bodies(t, 0) += 0.0005 * t * t;
    e.sim_bodies(t, 3) += 0.0005 * t * t;
  }
  m = ComputeTrackingMetrics(e);
  EXPECT_NEAR(m.accel_error_mm_per_frame2, 1.0, 1e-9);
  EXPECT_NEAR(m.vel_error_mm_per_frame, 1000.0 * 0.0005 * (1 + 3 + 5 + 7 + 9) / 5, 1e-9);
  EXPECT_EQ(ComputeTrackingMetrics(Matched(1)).vel_error_mm_per_frame, 0.0);
}

TEST(TrackingMetrics, SummariesOverAllAndOverSuccessfulEpisodesAndPerCategory) {
  TrackedEpisode good = Matched(5), bad = Matched(5), offset = Matched(5);
  good.category = "walk";
  bad.category = "walk";
  bad.terminated = true;
  bad.sim_joints.setConstant(0.4);
  offset.category = "run";
  offset.sim_joints.setConstant(0.1);
  const std::vector<TrackedEpisode> episodes = {good, bad, offset};
  std::vector<TrackingMetrics> metrics;
  for (const auto& e : episodes) metrics.push_back(ComputeTrackingMetrics(e));
  const TrackingSummary s = SummariseTracking(metrics);
  EXPECT_EQ(s.episodes, 3);
  EXPECT_EQ(s.successes, 2);
  EXPECT_NEAR(s.success_rate, 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.all.e_mpjpe_rad, (0.0 + 0.4 + 0.1) / 3, 1e-15);
  ASSERT_TRUE(s.successful.has_value());
  EXPECT_NEAR(s.successful->e_mpjpe_rad, 0.05, 1e-15);
  const auto by_category = SummariseTrackingByCategory(episodes, metrics);
  ASSERT_EQ(by_category.size(), 2u);
  EXPECT_EQ(by_category.at("walk").episodes, 2);
  EXPECT_NEAR(by_category.at("walk").success_rate, 0.5, 1e-15);
  EXPECT_NEAR(by_category.at("run").all.e_mpjpe_rad, 0.1, 1e-15);
  EXPECT_FALSE(SummariseTracking({metrics[1]}).successful.has_value());
}

TEST(TrackingMetrics, BadEpisodesNameWhatIsWrong) {
  auto message = [](const TrackedEpisode& e) {
    try {
      ComputeTrackingMetrics(e);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  TrackedEpisode e = Matched(4);
  e.ref_joints = RowMatrix::Zero(3, 2);
  EXPECT_NE(message(e).find("ref_joints is 3 x 2, expected 4 x 2"), std::string::npos) << message(e);
  e = Matched(4);
  e.sim_bodies(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(e).find("sim_bodies has non-finite values"), std::string::npos) << message(e);
  e = Matched(4);
  e.reference_frames = 3;
  EXPECT_NE(message(e).find("more than the reference's 3"), std::string::npos) << message(e);
  EXPECT_NE(message(Matched(0)).find("without frames"), std::string::npos);
}

}  // namespace
}  // namespace rfb::metrics
