// Penetrate, Float, Skate and the PP-Opt reward terms on hand-made motion with known answers.
#include "bench/metrics/physics_artifacts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace rfb::metrics {
namespace {

constexpr int kPoints = 22;  // HumanML3D joint count; feet at 7, 8 (ankles) and 10, 11 (toes)
constexpr double kAnkleOffset = 0.045;

// A still body standing flat-footed on y = 0 (Y-up): toes on the floor, ankles 4.5 cm above,
// every other joint high up. `frames` frames.
PointTrajectories Standing(int frames) {
  PointTrajectories p = PointTrajectories::Zero(frames, 3 * kPoints);
  for (int t = 0; t < frames; ++t) {
    for (int j = 0; j < kPoints; ++j) p.row(t).segment<3>(3 * j) << 0.1 * (j % 3), 0.5 + 0.05 * j, 0.02 * j;
    p.row(t).segment<3>(3 * 7) << 0.1, kAnkleOffset, 0.0;    // left ankle
    p.row(t).segment<3>(3 * 10) << 0.1, 0.0, 0.14;           // left toe
    p.row(t).segment<3>(3 * 8) << -0.1, kAnkleOffset, 0.0;   // right ankle
    p.row(t).segment<3>(3 * 11) << -0.1, 0.0, 0.14;          // right toe
  }
  return p;
}

void AddHeight(PointTrajectories& p, int frame, int point, double dy) { p(frame, 3 * point + 1) += dy; }

// (x, y, z) Y-up -> (z, x, y) Z-up, the project's human-to-robot mapping.
PointTrajectories ToZUp(const PointTrajectories& y_up) {
  PointTrajectories z_up(y_up.rows(), y_up.cols());
  for (int t = 0; t < y_up.rows(); ++t)
    for (int j = 0; j < y_up.cols() / 3; ++j)
      z_up.row(t).segment<3>(3 * j) << y_up(t, 3 * j + 2), y_up(t, 3 * j), y_up(t, 3 * j + 1);
  return z_up;
}

PhysicsArtifactOptions ZUpOptions() {
  PhysicsArtifactOptions options;
  options.feet.up = UpAxis::kZ;
  return options;
}

TEST(PhysicsArtifacts, StandingStillIsClean) {
  const PhysicsArtifacts a = ComputePhysicsArtifacts(Standing(30));
  EXPECT_EQ(a.penetrate_mm, 0.0);
  EXPECT_EQ(a.float_mm, 0.0);
  EXPECT_EQ(a.skate_mm, 0.0);
}

TEST(PhysicsArtifacts, FootSunkTwoCentimetresForTenFrames) {
  PointTrajectories p = Standing(50);
  for (int t = 10; t < 20; ++t) {
    AddHeight(p, t, 7, -0.02);
    AddHeight(p, t, 10, -0.02);
  }
  // Depth 20 mm in 10 of 50 frames: 4 mm on average; nothing floats, the sunk foot is still.
  EXPECT_NEAR(PenetrateMm(p), 4.0, 1e-9);
  EXPECT_EQ(FloatMm(p), 0.0);
  // Entering and leaving the floor are vertical moves: no horizontal skate.
  EXPECT_EQ(SkateMm(p), 0.0);
  EXPECT_NEAR(PenetrateMm(ToZUp(p), ZUpOptions()), 4.0, 1e-9);
  // Round-off below 1 nm is not penetration; 1 micrometre is.
  PointTrajectories q = Standing(10);
  AddHeight(q, 3, 10, -1e-12);
  EXPECT_EQ(PenetrateMm(q), 0.0);
  AddHeight(q, 4, 10, -1e-6);
  EXPECT_NEAR(PenetrateMm(q), 1e-3 / 10, 1e-12);
}

TEST(PhysicsArtifacts, SlidingStanceFoot) {
  PointTrajectories p = Standing(50);
  for (int t = 0; t < 50; ++t) {  // the right foot slides 1 cm per frame along x, flat on the floor
    p(t, 3 * 8) += 0.01 * t;
    p(t, 3 * 11) += 0.01 * t;
  }
  // Every pair: 4 points in contact, two of them moved 10 mm: mean 5 mm per frame.
  EXPECT_NEAR(SkateMm(p), 5.0, 1e-9);
  EXPECT_EQ(PenetrateMm(p), 0.0);
  EXPECT_EQ(FloatMm(p), 0.0);
  EXPECT_NEAR(SkateMm(ToZUp(p), ZUpOptions()), 5.0, 1e-9);
  // A sliding foot lifted above the contact height is a swing foot, not a skate.
  PointTrajectories swing = p;
  for (int t = 0; t < 50; ++t) {
    AddHeight(swing, t, 8, 0.03);
    AddHeight(swing, t, 11, 0.03);
  }
  EXPECT_EQ(SkateMm(swing), 0.0);
}

TEST(PhysicsArtifacts, FloatingBody) {
  PointTrajectories p = Standing(20);
  for (int t = 0; t < 20; ++t)
    for (int j = 0; j < kPoints; ++j) AddHeight(p, t, j, 0.10);
  EXPECT_NEAR(FloatMm(p), 100.0, 1e-9);
  EXPECT_EQ(PenetrateMm(p), 0.0);
  EXPECT_EQ(SkateMm(p), 0.0);
  EXPECT_NEAR(FloatMm(ToZUp(p), ZUpOptions()), 100.0, 1e-9);
  // Half the frames at 4 mm (within the 5 mm tolerance) and half at 10 mm.
  PointTrajectories q = Standing(20);
  for (int t = 0; t < 20; ++t)
    for (int j = 0; j < kPoints; ++j) AddHeight(q, t, j, t < 10 ? 0.004 : 0.010);
  EXPECT_NEAR(FloatMm(q), 5.0, 1e-9);
  // The floor height and the sole offsets enter as stated.
  PhysicsArtifactOptions raised_floor;
  raised_floor.feet.floor_height_m = 0.10;
  EXPECT_NEAR(FloatMm(p, raised_floor), 0.0, 1e-9);
  PhysicsArtifactOptions no_offsets;
  for (auto& point : no_offsets.feet.points) point.sole_offset_m = 0.0;
  EXPECT_NEAR(FloatMm(p, no_offsets), 100.0, 1e-9);  // the toes are still the lowest
}

TEST(PhysicsArtifacts, CorruptedCopyScoresWorseOnEveryMetric) {
  const PointTrajectories clean = Standing(100);
  PointTrajectories corrupted = clean;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.005);  // 5 mm jitter
  for (int t = 0; t < 100; ++t) {
    for (int c = 0; c < corrupted.cols(); ++c) corrupted(t, c) += noise(rng);
    const double offset = t < 30 ? -0.015 : (t < 60 ? 0.0 : 0.03);  // sunk, then raised
    for (int j = 0; j < kPoints; ++j) AddHeight(corrupted, t, j, offset);
  }
  const PhysicsArtifacts a = ComputePhysicsArtifacts(clean);
  const PhysicsArtifacts b = ComputePhysicsArtifacts(corrupted);
  EXPECT_GT(b.penetrate_mm, a.penetrate_mm + 5.0);
  EXPECT_GT(b.float_mm, a.float_mm + 5.0);
  EXPECT_GT(b.skate_mm, a.skate_mm + 1.0);
}

TEST(PhysicsArtifacts, PoolingWeightsByFrames) {
  std::vector<ClipArtifacts> clips = {{{10.0, 0.0, 2.0}, 11}, {{0.0, 4.0, 0.0}, 31}};
  const PhysicsArtifacts pooled = PoolArtifacts(clips);
  EXPECT_NEAR(pooled.penetrate_mm, 10.0 * 11 / 42, 1e-12);
  EXPECT_NEAR(pooled.float_mm, 4.0 * 31 / 42, 1e-12);
  EXPECT_NEAR(pooled.skate_mm, 2.0 * 10 / 40, 1e-12);
}

TEST(FootContact, HeightAndVelocityLabels) {
  PointTrajectories p = Standing(6);
  for (int t = 3; t < 6; ++t) {
    AddHeight(p, t, 10, 0.06);              // left toe lifted 6 cm from frame 3
    p(t, 3 * 11) += 0.1 * (t - 2);          // right toe moves 10 cm per frame from frame 2 to 3
  }
  const FootModel feet = HumanML3DFeet();  // points 7, 8, 10, 11
  const ContactLabels by_height = ContactByHeight(p, feet, 0.02);
  EXPECT_TRUE(by_height(2, 2));
  EXPECT_FALSE(by_height(3, 2));
  EXPECT_TRUE(by_height(5, 3));
  // 20 fps, 1 m/s = 5 cm per frame: the right toe moves 10 cm per frame from frame 2 on.
  const ContactLabels by_velocity = ContactByVelocity(p, feet, 20.0, 1.0);
  EXPECT_TRUE(by_velocity(1, 3));
  EXPECT_FALSE(by_velocity(2, 3));
  EXPECT_FALSE(by_velocity(5, 3));  // the last frame repeats the last step
  EXPECT_FALSE(by_velocity(2, 2));  // the lift from frame 2 to 3 is 6 cm in one frame
  const ContactLabels both = ContactByHeightAndVelocity(p, feet, 0.02, 20.0, 1.0);
  EXPECT_TRUE(both(0, 0));
  EXPECT_FALSE(both(4, 2));
  const Eigen::MatrixXd heights = SoleHeights(p, feet);
  EXPECT_NEAR(heights(0, 0), 0.0, 1e-15);  // ankle: 0.045 joint height - 0.045 offset
  EXPECT_NEAR(heights(4, 2), 0.06, 1e-15);
  EXPECT_THROW(SoleHeights(p.leftCols(30), feet), std::invalid_argument);
}

TEST(PlausibilityReward, TermsHaveTheirClosedForms) {
  FootPositions previous(2, 3), current(2, 3);
  previous << 0, 0, 0, 1, 0, 0;
  current << 0.1, 0, 0, 1.5, 0, 0;
  FootFlags both(2), first_only(2);
  both << true, true;
  first_only << true, false;
  // Foot 0 in contact in both frames moved 0.1 m; foot 1 moved 0.5 m but lifted: not counted.
  EXPECT_NEAR(SkateReward(previous, current, both, first_only), std::exp(-0.01), 1e-15);
  EXPECT_NEAR(SkateReward(previous, current, both, both), std::exp(-0.26), 1e-15);
  EXPECT_NEAR(SkateReward(previous, current, both, both, 0.1), std::exp(-26.0), 1e-12);

  Eigen::VectorXd heights(2);
  heights << 0.05, -0.01;  // foot 0 above the ground, foot 1 below it
  EXPECT_NEAR(FloatReward(heights, both), std::exp(-0.0025), 1e-15);
  EXPECT_NEAR(FloatReward(heights, FootFlags::Constant(2, false)), 1.0, 0.0);  // not expected in contact
  EXPECT_NEAR(PenetrationReward(heights), std::exp(-0.0001), 1e-15);
  EXPECT_NEAR(PenetrationReward(heights, 0.05), std::exp(-0.04), 1e-15);
  const PlausibilityTerms terms = PlausibilityReward(previous, current, both, first_only, heights, both);
  EXPECT_NEAR(terms.Total(), std::exp(-0.01) + std::exp(-0.0025) + std::exp(-0.0001), 1e-15);
  // Perfect feet score 3, the maximum of J_t.
  const PlausibilityTerms perfect = PlausibilityReward(previous, previous, both, both, Eigen::VectorXd::Zero(2), both);
  EXPECT_EQ(perfect.Total(), 3.0);
  EXPECT_THROW(FloatReward(heights, FootFlags::Constant(3, true)), std::invalid_argument);
}

}  // namespace
}  // namespace rfb::metrics
