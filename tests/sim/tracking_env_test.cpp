// The tracking environment (sim/env/tracking_env.h) on the project G1: its config, references
// made by forward kinematics, the adaptive start sampler, the terms, and the episode loop's
// behaviour (reference-state starts, failures, determinism over seeds and thread counts).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

#include "sim/env/reference_clip.h"
#include "sim/env/start_sampler.h"
#include "sim/env/tracking_config.h"
#include "sim/env/tracking_env.h"
#include "sim/env/tracking_terms.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

const RobotModel& ProjectG1() {
  static const RobotModel model = LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  return model;
}

std::string ConfigPath() { return test::SourcePath("data/tracker/g1_tracking.toml"); }

VecX Standing() {
  for (const Keyframe& k : ProjectG1().keyframes)
    if (k.name == "stand") return k.qpos;
  ADD_FAILURE() << "no stand keyframe";
  return ProjectG1().ReferenceQpos();
}

// `seconds` of the standing pose at 50 fps, the pelvis moving forward at `speed` m/s.
ReferenceClip StandingClip(double seconds, double speed = 0.0) {
  const int T = static_cast<int>(std::lround(seconds * 50.0)) + 1;
  const VecX q = Standing();
  RowMatrix qpos(T, q.size());
  for (int t = 0; t < T; ++t) {
    qpos.row(t) = q.transpose();
    qpos(t, 0) += speed * t / 50.0;
  }
  ReferenceClip clip = ReferenceClipFromQpos(ProjectG1(), qpos, 50.0, "stand");
  clip.source = "stand.npz";
  return clip;
}

// A small arm wave: the left shoulder pitch swings 0.5 rad at 0.5 Hz.
ReferenceClip WaveClip(double seconds) {
  const int T = static_cast<int>(std::lround(seconds * 50.0)) + 1;
  const VecX q = Standing();
  const int shoulder = ProjectG1().joints[ProjectG1().FindJoint("left_shoulder_pitch_joint")].qpos_address;
  RowMatrix qpos(T, q.size());
  for (int t = 0; t < T; ++t) {
    qpos.row(t) = q.transpose();
    qpos(t, shoulder) += 0.5 * std::sin(2.0 * std::numbers::pi * 0.5 * t / 50.0);
  }
  ReferenceClip clip = ReferenceClipFromQpos(ProjectG1(), qpos, 50.0, "wave");
  clip.source = "wave.npz";
  return clip;
}

std::string ConfigText() {
  return "model = \"" + test::SourcePath("data/robots/g1/g1_29dof.xml") + "\"\n" + R"(
[bodies]
tracked = ["pelvis", "torso_link", "left_ankle_roll_link", "right_ankle_roll_link"]
end_effectors = ["left_ankle_roll_link", "right_ankle_roll_link"]
[[observation.policy]]
term = "reference_anchor_pos_b"
[[observation.critic]]
term = "body_pos_b"
[[reward]]
term = "body_pos"
weight = 1.0
)";
}

TEST(TrackingConfig, TheCommittedConfigParses) {
  const TrackingEnvConfig c = LoadTrackingEnvConfig(ConfigPath());
  EXPECT_EQ(c.tracked_bodies.size(), 14u);
  EXPECT_EQ(c.decimation, 4);
  EXPECT_EQ(c.rewards.size(), 9u);
  EXPECT_EQ(c.terminations.size(), 3u);
  EXPECT_EQ(c.events.size(), 5u);
  EXPECT_EQ(c.policy_observation.terms.size(), 9u);
  EXPECT_DOUBLE_EQ(c.policy_observation.noise[2], 0.25);
  EXPECT_EQ(c.events[1].mode, EventMode::kInterval);
  EXPECT_DOUBLE_EQ(c.events[1].interval_max_s, 3.0);
}

TEST(TrackingConfig, ATrainingConfigMayNameItsEnvironmentFile) {
  const TrackingEnvConfig c = LoadTrackingEnvConfig(test::SourcePath("data/tracker/full_synthetic.toml"), {"ppo", "references"});
  EXPECT_EQ(c.file, test::SourcePath("data/tracker/g1_tracking.toml"));
  EXPECT_EQ(c.rewards.size(), 9u);
  EXPECT_THROW(LoadTrackingEnvConfig(test::SourcePath("data/tracker/full_synthetic.toml")), InputError);  // [ppo] unknown there

  // It may add reward terms to the environment's (kept with --environment's replacement file too),
  // but not one the environment already has.
  const std::string dir = test::TempDir();
  const std::string env = test::SourcePath("data/tracker/g1_tracking.toml");
  std::ofstream(dir + "/added.toml") << "environment = \"" << env << "\"\n[ppo]\n[[reward]]\nterm = \"alive\"\nweight = 0.5\n"
                                     << "[[termination]]\nterm = \"body_position_error\"\nthreshold = 0.4\n";
  for (const std::string& replacement : {std::string(), env}) {
    const TrackingEnvConfig added = LoadTrackingEnvConfig(dir + "/added.toml", {"ppo"}, replacement);
    ASSERT_EQ(added.rewards.size(), 10u);
    EXPECT_EQ(added.rewards.back().term, "alive");
    EXPECT_EQ(added.rewards.back().weight, 0.5);
    ASSERT_EQ(added.terminations.size(), 4u);
    EXPECT_EQ(added.terminations.back().term, "body_position_error");
    EXPECT_EQ(added.terminations.back().parameters.at("threshold"), 0.4);
  }
  // Its [sampling] keys replace the environment's.
  std::ofstream(dir + "/shares.toml") << "environment = \"" << env << "\"\n[sampling]\nalpha = 0.01\n"
                                      << "category_share = { walk = 0.25, walk-turn-left = 0.125 }\nclip_start_share = 0.25\n";
  const TrackingEnvConfig shares = LoadTrackingEnvConfig(dir + "/shares.toml");
  EXPECT_EQ(shares.sampling_alpha, 0.01);
  EXPECT_EQ(shares.sampling_clip_start_share, 0.25);
  EXPECT_EQ(shares.sampling_uniform_ratio, 0.1);  // the environment's
  EXPECT_EQ(shares.sampling_category_share, (std::map<std::string, double>{{"walk", 0.25}, {"walk-turn-left", 0.125}}));
  // Errors name the training config's line.
  auto expect_error = [&](const std::string& name, const std::string& tables, const std::vector<std::string>& messages) {
    std::ofstream(dir + "/" + name) << "environment = \"" << env << "\"\n" << tables;
    try {
      LoadTrackingEnvConfig(dir + "/" + name);
      ADD_FAILURE() << "accepted " << name;
    } catch (const InputError& e) {
      for (const std::string& m : messages) EXPECT_NE(std::string(e.what()).find(m), std::string::npos) << e.what();
    }
  };
  expect_error("over.toml", "[sampling]\ncategory_share = { walk = 0.75, run = 0.5 }\n",
               {"over.toml:3: key 'sampling.category_share': the shares sum to 1.25"});
  expect_error("twice_termination.toml", "[[termination]]\nterm = \"anchor_height\"\n",
               {"twice_termination.toml:2: key 'termination[0].term'", "already a term of the environment"});
  expect_error("twice.toml", "[[reward]]\nterm = \"body_pos\"\nweight = 2.0\n",
               {"twice.toml:2: key 'reward[0].term'", "already a term of the environment"});
}

void ExpectConfigError(const std::string& extra, const std::string& message) {
  try {
    ParseTrackingEnvConfig(ConfigText() + extra, "bad.toml");
    ADD_FAILURE() << "accepted: " << extra;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(TrackingConfig, BadEntriesNameTheLineAndWhatWasExpected) {
  ExpectConfigError("[[reward]]\nterm = \"body_poz\"\nweight = 1\n", "bad.toml:14: key 'reward[1].term': unknown term 'body_poz'");
  ExpectConfigError("[[reward]]\nterm = \"body_pos\"\nsigmaa = 1\nweight = 1\n", "has no parameter 'sigmaa' (it takes: sigma)");
  ExpectConfigError("[[reward]]\nterm = \"alive\"\n", "expected weight = <number> for reward 'alive'");
  ExpectConfigError("[[event]]\nterm = \"push\"\nmode = \"startup\"\n", "event 'push' runs in mode interval, reset, not \"startup\"");
  ExpectConfigError("[[event]]\nterm = \"push\"\nmode = \"interval\"\ninterval_s = [3, 1]\n", "expected [min, max] seconds");
  ExpectConfigError("[ppo]\nlr = 1\n", "key 'ppo': unknown key");
  ExpectConfigError("[env]\ndecimation = 0\n", "key 'env.decimation': expected an integer >= 1");
  ExpectConfigError("[sampling]\ncategory_share = { walk = 0 }\n", "bad.toml:14: key 'sampling.category_share.walk': expected a share in (0, 1]");
  ExpectConfigError("[sampling]\nclip_start_share = 1.5\n", "bad.toml:14: key 'sampling.clip_start_share': expected a share in [0, 1]");
  ExpectConfigError("[sampling]\nfailure_weight = \"often\"\n", "bad.toml:14: key 'sampling.failure_weight': expected \"count\"");
  ExpectConfigError("[sampling]\ncategory_share = { walk = \"half\" }\n", "key 'sampling.category_share.walk': expected a number");
  EXPECT_NO_THROW(ParseTrackingEnvConfig(ConfigText() + "[ppo]\nlr = 1\n", "ok.toml", {"ppo"}));
}

TEST(ReferenceClip, ForwardKinematicsAndDifferencesGiveBodyPosesAndVelocities) {
  const ReferenceClip clip = StandingClip(1.0, 0.4);
  ValidateReferenceClip(clip);
  ASSERT_EQ(clip.joint_names.size(), 29u);
  ASSERT_EQ(clip.body_names.size(), ProjectG1().bodies.size() - 1);
  const int pelvis = clip.FindBody("pelvis");
  const int torso = clip.FindBody("torso_link");
  EXPECT_NEAR(clip.body_pos_w(10, 3 * pelvis) - clip.body_pos_w(0, 3 * pelvis), 0.4 * 10 / 50.0, 1e-12);
  EXPECT_NEAR(clip.body_lin_vel_w(10, 3 * torso), 0.4, 1e-9);  // every body moves with the pelvis
  EXPECT_NEAR(clip.body_ang_vel_w.cwiseAbs().maxCoeff(), 0.0, 1e-9);
  EXPECT_NEAR(clip.joint_vel.cwiseAbs().maxCoeff(), 0.0, 1e-12);

  const ReferenceClip wave = WaveClip(2.0);
  const int shoulder = wave.FindJoint("left_shoulder_pitch_joint");
  const double expected = 0.5 * 2.0 * std::numbers::pi * 0.5;  // peak joint speed at t = 0
  EXPECT_NEAR(wave.joint_vel(1, shoulder), expected, 0.01 * expected);
  // The upper arm turns about the shoulder pitch axis at the joint speed.
  const int arm = wave.FindBody("left_shoulder_roll_link");
  EXPECT_NEAR(wave.body_ang_vel_w.row(1).segment<3>(3 * arm).norm(), std::abs(wave.joint_vel(1, shoulder)), 1e-3);
  const JointSpeedPeak peak = PeakJointSpeed(wave);
  EXPECT_EQ(peak.joint, shoulder);
  EXPECT_NEAR(peak.speed, expected, 0.01 * expected);
}

TEST(ReferenceClip, SamplingInterpolatesBetweenFrames) {
  const ReferenceClip clip = StandingClip(1.0, 0.5);
  ReferenceSample s;
  SampleReferenceClip(clip, 0.51 / 50.0 * 50.0 / 50.0, {0}, &s);  // between frames 0 and 1 (t = 0.0102 s)
  EXPECT_NEAR(s.body_pos[0].x() - clip.body_pos_w(0, 0), 0.5 * 0.0102, 1e-12);
  SampleReferenceClip(clip, 5.0, {0}, &s);  // clamped to the end
  EXPECT_DOUBLE_EQ(s.body_pos[0].x(), clip.body_pos_w(clip.frames() - 1, 0));
  EXPECT_NEAR(s.body_quat[0].norm(), 1.0, 1e-12);
}

TEST(StartSampler, FailuresDrawStartsTowardsTheirBins) {
  StartSampler sampler({2.5, 1.0}, 1.0, 0.5, 0.1);
  ASSERT_EQ(sampler.bins(), 4);  // 3 bins for 2.5 s, 1 for 1 s
  for (double p : sampler.Probabilities()) EXPECT_DOUBLE_EQ(p, 0.25);
  sampler.RecordFailure(0, 1.5);
  sampler.EndStep();
  const std::vector<double> p = sampler.Probabilities();
  // level 0.5 in bin 1, floor 0.1 / 4 everywhere: p = (0.025, 0.525, 0.025, 0.025) / 0.6
  EXPECT_NEAR(p[1], 0.525 / 0.6, 1e-12);
  EXPECT_NEAR(p[3], 0.025 / 0.6, 1e-12);
  const std::vector<double> per_clip = sampler.ClipProbabilities();  // clip 0: bins 0-2
  ASSERT_EQ(per_clip.size(), 2u);
  EXPECT_NEAR(per_clip[0], 0.575 / 0.6, 1e-12);
  EXPECT_NEAR(per_clip[1], 0.025 / 0.6, 1e-12);
  SplitMix64Stream rng(3);
  int in_bin = 0;
  for (int i = 0; i < 2000; ++i) {
    const StartSampler::Start s = sampler.Draw(rng);
    ASSERT_GE(s.time, 0.0);
    ASSERT_LE(s.time, s.clip == 0 ? 2.5 : 1.0);
    if (s.clip == 0 && s.time >= 1.0 && s.time < 2.0) ++in_bin;
  }
  EXPECT_NEAR(in_bin / 2000.0, 0.525 / 0.6, 0.03);
  sampler.EndStep();  // no failure in this step: the level halves
  EXPECT_NEAR(sampler.ClipFailureLevels()[0], 0.25, 1e-12);
}

TEST(StartSampler, ACategoryShareKeepsThatShareOfTheStartsWhereverTheFailuresAre) {
  // Clips: walk (2 bins), wave (1 bin), wave (1 bin); a third of the starts is kept on the walk.
  StartSampler sampler({2.0, 1.0, 1.0}, 1.0, 1.0, 0.0, {"walk", "wave", "wave"}, {{"walk", 1.0 / 3.0}});
  for (double p : sampler.Probabilities()) EXPECT_NEAR(p, 0.25, 1e-12);  // no failure yet: uniform
  sampler.RecordFailure(2, 0.5);
  sampler.EndStep();
  // The rule alone puts every start in the failing wave bin; the walk keeps 1/3, uniform over its
  // bins while it has no failure of its own.
  std::vector<double> p = sampler.Probabilities();
  EXPECT_NEAR(p[0], 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(p[1], 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(p[2], 0.0, 1e-12);
  EXPECT_NEAR(p[3], 2.0 / 3.0, 1e-12);
  sampler.RecordFailure(0, 1.5);  // a walk failure in its second bin: the walk's share follows it
  sampler.RecordFailure(2, 0.5);  // (alpha 1: a level is this step's failures)
  sampler.EndStep();
  p = sampler.Probabilities();
  EXPECT_NEAR(p[0], 0.0, 1e-12);
  EXPECT_NEAR(p[1], 1.0 / 3.0 + 2.0 / 3.0 * 0.5, 1e-12);
  EXPECT_NEAR(p[3], 2.0 / 3.0 * 0.5, 1e-12);
  SplitMix64Stream rng(5);
  int walk = 0;
  for (int i = 0; i < 3000; ++i) walk += sampler.Draw(rng).clip == 0;
  EXPECT_NEAR(walk / 3000.0, 2.0 / 3.0, 0.03);

  EXPECT_THROW(StartSampler({1.0}, 1.0, 0.5, 0.1, {"walk"}, {{"run", 0.2}}), std::invalid_argument);
  EXPECT_THROW(StartSampler({1.0, 1.0}, 1.0, 0.5, 0.1, {"walk", "run"}, {{"run", 0.6}, {"walk", 0.6}}), std::invalid_argument);
  EXPECT_THROW(StartSampler({1.0}, 1.0, 0.5, 0.1, {}, {{"walk", 0.2}}), std::invalid_argument);
}

TEST(StartSampler, ARateWeightDrawsTowardsBinsThatFailOftenPerStepSpentInThem) {
  // Clip 0 is drawn often and fails 2 of its 10 steps; clip 1 is drawn once and fails on it.
  // Clip 2 is never visited. alpha 1: the levels are this step's counts.
  auto visit = [](StartSampler& s) {
    for (int k = 0; k < 10; ++k) s.RecordVisit(0, 0.5);
    s.RecordVisit(1, 0.5);
    s.RecordFailure(0, 0.5);
    s.RecordFailure(0, 0.5);
    s.RecordFailure(1, 0.5);
    s.EndStep();
  };
  StartSampler count({1.0, 1.0, 1.0}, 1.0, 1.0, 0.0);
  visit(count);
  std::vector<double> p = count.Probabilities();
  EXPECT_NEAR(p[0], 2.0 / 3.0, 1e-12);  // BeyondMimic's counts: the often-drawn clip gets more
  EXPECT_NEAR(p[2], 0.0, 1e-12);

  StartSampler rate({1.0, 1.0, 1.0}, 1.0, 1.0, 0.0, {}, {}, FailureWeight::kRate);
  visit(rate);
  // F = 3 failures, V = 11 visits over n = 3 bins: h = (f + 1) / (v + 11/3), and the unvisited
  // bin sits at the mean rate F / V.
  const double h0 = 3.0 / (10.0 + 11.0 / 3.0), h1 = 2.0 / (1.0 + 11.0 / 3.0), h2 = 1.0 / (11.0 / 3.0);
  p = rate.Probabilities();
  EXPECT_NEAR(p[0], h0 / (h0 + h1 + h2), 1e-12);
  EXPECT_NEAR(p[1], h1 / (h0 + h1 + h2), 1e-12);
  EXPECT_NEAR(p[2], h2 / (h0 + h1 + h2), 1e-12);
  EXPECT_GT(p[1], p[0]);
  EXPECT_NEAR(h2, 3.0 / 11.0, 1e-12);

  // The rate's levels travel with a saved state, and a count state does not fit a rate sampler.
  StartSampler restored({1.0, 1.0, 1.0}, 1.0, 1.0, 0.0, {}, {}, FailureWeight::kRate);
  restored.set_levels(rate.levels());
  EXPECT_EQ(restored.Probabilities(), rate.Probabilities());
  EXPECT_THROW(restored.set_levels(count.levels()), std::invalid_argument);
  // Without a failure yet the rate rule is the uniform floor, as the count rule is.
  StartSampler fresh({1.0, 1.0}, 1.0, 0.5, 0.1, {}, {}, FailureWeight::kRate);
  fresh.RecordVisit(0, 0.2);
  fresh.EndStep();
  for (double x : fresh.Probabilities()) EXPECT_DOUBLE_EQ(x, 0.5);
}

TEST(TrackingTerms, ReanchoringMovesTheReferenceOntoTheRobotAnchor) {
  TrackingFrame f;
  f.anchor = 0;
  const Quat robot(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  f.robot_pos = {Vec3(1.0, 2.0, 0.7), Vec3(1.0, 2.0, 0.1)};
  f.robot_quat = {robot, robot};
  f.ref_pos = {Vec3(0.0, 0.0, 0.8), Vec3(0.3, 0.0, 0.1)};
  f.ref_quat = {Quat::Identity(), Quat::Identity()};
  ReanchorReference(&f);
  EXPECT_TRUE(f.ref_pos_anchored[0].isApprox(Vec3(1.0, 2.0, 0.8)));  // robot xy, reference height
  EXPECT_TRUE(f.ref_pos_anchored[1].isApprox(Vec3(1.0 + 0.3 * std::cos(0.5), 2.0 + 0.3 * std::sin(0.5), 0.1)));
  EXPECT_NEAR(OrientationError(f.ref_quat_anchored[1], robot), 0.0, 1e-9);
  EXPECT_NEAR(OrientationError(Quat::Identity(), robot), 0.5, 1e-12);
}

TrackingEnvConfig QuietConfig() {
  TrackingEnvConfig c = LoadTrackingEnvConfig(ConfigPath());
  return c;
}

TEST(TrackingEnv, StartsOnTheReferenceAndScoresFullRewardThere) {
  TrackingEnvOptions o;
  o.num_envs = 2;
  o.randomize = false;
  TrackingEnvConfig c = QuietConfig();
  c.events.clear();  // no start noise
  TrackingEnv env(c, ProjectG1(), {StandingClip(3.0)}, o);
  EXPECT_EQ(env.action_size(), 29);
  EXPECT_EQ(env.policy_observation_size(), 29 * 5 + 3 + 6 + 3 + 3);
  EXPECT_EQ(env.critic_observation_size(), env.policy_observation_size() + 14 * 9);
  TrackingStep step;
  env.Reset(&step);
  ASSERT_EQ(step.policy_observation.rows(), 2);
  // reference_anchor_pos_b and reference_anchor_ori_b: zero offset, identity rotation.
  const auto anchor = step.policy_observation.row(0).segment(58, 9);
  EXPECT_NEAR(anchor.head(3).norm(), 0.0, 1e-9);
  EXPECT_NEAR(anchor[3] - 1.0, 0.0, 1e-9);  // R(0,0)
  EXPECT_NEAR(anchor[6] - 1.0, 0.0, 1e-9);  // R(1,1)
  env.Step(RowMatrix::Zero(2, 29), &step);
  // One step from the reference: the pose rewards are near their maximum of weight * dt.
  const double dt = env.control_dt();
  EXPECT_GT(step.reward_terms(0, 2), 0.95 * dt);  // body_pos
  EXPECT_GT(step.reward_terms(0, 0), 0.45 * dt);  // anchor_pos, weight 0.5
  EXPECT_LE(step.reward_terms(0, 6), 0.0);        // action rate penalty
  EXPECT_FALSE(step.terminated[0]);
}

// One world, no events or noise, and a policy observation of just these terms.
TrackingEnvConfig ObservingOnly(const std::vector<ObservationTermConfig>& terms, TrackingEnvOptions* o) {
  o->num_envs = 1;
  o->randomize = false;
  TrackingEnvConfig c = QuietConfig();
  c.events.clear();
  c.policy_observation.terms = terms;
  c.policy_observation.noise.assign(terms.size(), 0.0);
  return c;
}

TEST(TrackingEnv, TheReferenceAnchorVelocityIsSeenInTheRobotAnchorFrame) {
  ObservationTermConfig lin, ang;
  lin.term = "reference_anchor_lin_vel_b";
  ang.term = "reference_anchor_ang_vel_b";
  TrackingEnvOptions o;
  const TrackingEnvConfig c = ObservingOnly({lin, ang}, &o);
  // The reference walks along world +x at 0.4 m/s; the robot starts on it, so it sees about
  // (0.4, 0, 0) in its torso frame (the standing torso is nearly level) and no turning.
  TrackingEnv env(c, ProjectG1(), {StandingClip(3.0, 0.4)}, o);
  ASSERT_EQ(env.policy_observation_size(), 6);
  TrackingStep step;
  env.Reset(&step);
  const auto v = step.policy_observation.row(0);
  EXPECT_NEAR(std::hypot(v[0], v[2]), 0.4, 1e-6);  // a level-ish torso: speed in its x-z plane
  EXPECT_GT(v[0], 0.39);
  EXPECT_NEAR(v[1], 0.0, 1e-6);
  EXPECT_NEAR(Eigen::Vector3d(v[3], v[4], v[5]).norm(), 0.0, 1e-6);
  // A standing reference: no velocity at all.
  TrackingEnv still(c, ProjectG1(), {StandingClip(3.0)}, o);
  still.Reset(&step);
  EXPECT_NEAR(step.policy_observation.row(0).norm(), 0.0, 1e-6);
}

TEST(TrackingEnv, TheReferenceAheadIsTheClipsJointAnglesThatFarOnClampedAtItsEnd) {
  ObservationTermConfig ahead;
  ahead.term = "reference_joint_pos_ahead";
  ahead.parameters["seconds"] = 0.2;
  TrackingEnvOptions o;
  TrackingEnvConfig c = ObservingOnly({ahead}, &o);
  TrackingEnv env(c, ProjectG1(), {WaveClip(4.0)}, o);  // shoulder 0.5 sin(pi t)
  ASSERT_EQ(env.policy_observation_size(), 29);
  const auto names = env.joint_names();
  const long shoulder = std::find(names.begin(), names.end(), "left_shoulder_pitch_joint") - names.begin();
  TrackingStep step;
  env.Reset(&step);
  auto wave = [](double t) { return 0.5 * std::sin(std::numbers::pi * t); };
  env.StartEpisode(0, 0, 1.0, false, &step);
  const double at_one = step.policy_observation(0, shoulder);
  EXPECT_NEAR(at_one, wave(1.2) - wave(1.0), 1e-9);
  EXPECT_NEAR(step.policy_observation.row(0).norm(), std::abs(at_one), 1e-9);  // nothing else moves
  env.StartEpisode(0, 0, 3.95, false, &step);  // 0.2 s ahead is past the end: the last frame
  EXPECT_NEAR(step.policy_observation(0, shoulder), wave(4.0) - wave(3.95), 1e-3);
  // A look-ahead of zero or less is a config error.
  c.policy_observation.terms[0].parameters["seconds"] = 0.0;
  c.policy_observation.terms[0].where = "env.toml:7";
  try {
    TrackingEnv bad(c, ProjectG1(), {WaveClip(4.0)}, o);
    ADD_FAILURE() << "seconds = 0 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("env.toml:7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("seconds must be > 0"), std::string::npos) << e.what();
  }
}

TEST(TrackingEnv, ZeroActionsOnTheTrackingGainsFallAndTheFailureIsSampledMore) {
  TrackingEnvOptions o;
  o.num_envs = 4;
  o.threads = 2;
  TrackingEnv env(QuietConfig(), ProjectG1(), {StandingClip(8.0)}, o);
  TrackingStep step;
  env.Reset(&step);
  int failures = 0, steps = 0;
  std::string reason;
  while (failures == 0 && steps < 400) {
    env.Step(RowMatrix::Zero(4, 29), &step);
    ++steps;
    for (const EpisodeEnd& e : step.episodes)
      if (e.failed) {
        ++failures;
        reason = e.reason;
        EXPECT_GT(e.steps, 5);
      }
  }
  // Tracking gains (~28 N m/rad at the ankles) cannot hold the pose without a balancing policy
  // (REFERENCES.md §12), so a world falls and a height or orientation termination ends it.
  ASSERT_GT(failures, 0) << "no world fell in " << steps << " steps";
  EXPECT_TRUE(reason == "anchor_height" || reason == "anchor_orientation" || reason == "end_effector_height") << reason;
  double level = 0.0;
  for (double l : env.sampler().ClipFailureLevels()) level += l;
  EXPECT_GT(level, 0.0);
}

RowMatrix Actions(int n, int step) {
  RowMatrix a(n, 29);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 29; ++j) a(i, j) = 0.3 * std::sin(0.1 * step + 0.7 * j + i);
  return a;
}

RowMatrix Rollout(int threads, std::uint64_t seed, VecX* rewards) {
  TrackingEnvOptions o;
  o.num_envs = 3;
  o.threads = threads;
  o.seed = seed;
  TrackingEnv env(QuietConfig(), ProjectG1(), {StandingClip(2.0), WaveClip(2.0)}, o);
  TrackingStep step;
  env.Reset(&step);
  *rewards = VecX::Zero(3);
  for (int k = 0; k < 60; ++k) {
    env.Step(Actions(3, k), &step);
    *rewards += step.reward;
  }
  return step.policy_observation;
}

TEST(TrackingEnv, ACategoryShareOfOneStartsEveryWorldOnThatCategory) {
  ReferenceClip stand = StandingClip(2.0), wave = WaveClip(2.0);
  stand.category = "stand";
  wave.category = "wave";
  TrackingEnvOptions o;
  o.num_envs = 16;
  o.randomize = false;
  TrackingEnvConfig c = QuietConfig();
  auto clips_started = [&](const TrackingEnvConfig& config) {
    TrackingEnv env(config, ProjectG1(), {stand, wave}, o);
    TrackingStep step;
    env.Reset(&step);
    std::vector<int> count(2, 0);
    for (int i = 0; i < o.num_envs; ++i) ++count[env.clip(i)];
    return count;
  };
  EXPECT_GT(clips_started(c)[1], 0);  // without a share both clips are drawn
  c.sampling_category_share = {{"wave", 1.0}};
  EXPECT_EQ(clips_started(c), (std::vector<int>{0, 16}));
}

TEST(TrackingEnv, AClipStartShareStartsThatShareOfTheWorldsAtTheirClipsFirstFrame) {
  TrackingEnvOptions o;
  o.num_envs = 32;
  o.randomize = false;
  TrackingEnvConfig c = QuietConfig();
  auto starts_at_zero = [&](double share) {
    c.sampling_clip_start_share = share;
    TrackingEnv env(c, ProjectG1(), {StandingClip(4.0), WaveClip(4.0)}, o);
    TrackingStep step;
    env.Reset(&step);
    int zero = 0;
    for (int i = 0; i < o.num_envs; ++i) zero += env.clip_time(i) == 0.0 ? 1 : 0;
    return zero;
  };
  EXPECT_EQ(starts_at_zero(0.0), 0);  // times drawn inside the bins
  EXPECT_EQ(starts_at_zero(1.0), 32);
  const int half = starts_at_zero(0.5);
  EXPECT_GT(half, 8);
  EXPECT_LT(half, 24);
}

TEST(TrackingEnv, SameSeedSameResultsWhateverTheThreadCount) {
  VecX r1, r2, r3;
  const RowMatrix a = Rollout(1, 7, &r1);
  const RowMatrix b = Rollout(2, 7, &r2);
  const RowMatrix c = Rollout(1, 8, &r3);
  EXPECT_EQ(a, b);
  EXPECT_EQ(r1, r2);
  EXPECT_NE(a, c);  // the seed matters (noise, starts, randomisation)
}

TEST(TrackingEnv, ASavedStateContinuesBitIdenticallyInAFreshEnvironment) {
  TrackingEnvOptions o;
  o.num_envs = 3;
  o.threads = 2;
  o.seed = 11;
  const std::vector<ReferenceClip> clips = {StandingClip(2.0), WaveClip(2.0)};
  TrackingEnvConfig rate = QuietConfig();
  rate.sampling_failure_weight = "rate";
  std::string saved_count;
  for (const TrackingEnvConfig& config : {QuietConfig(), rate}) {
    TrackingEnv a(config, ProjectG1(), clips, o);
    TrackingStep step_a;
    a.Reset(&step_a);
    for (int k = 0; k < 40; ++k) a.Step(Actions(3, k), &step_a);
    const std::string saved = a.SaveState();
    TrackingStep step_b = step_a;
    for (int k = 40; k < 100; ++k) a.Step(Actions(3, k), &step_a);

    TrackingEnv b(config, ProjectG1(), clips, o);
    b.RestoreState(saved);
    for (int k = 40; k < 100; ++k) b.Step(Actions(3, k), &step_b);
    EXPECT_EQ(step_a.policy_observation, step_b.policy_observation);
    EXPECT_EQ(step_a.reward, step_b.reward);
    EXPECT_EQ(a.sampler().Probabilities(), b.sampler().Probabilities());
    EXPECT_THROW(b.RestoreState(saved.substr(0, saved.size() / 2)), InputError);
    TrackingEnvOptions other = o;
    other.num_envs = 2;
    TrackingEnv c(config, ProjectG1(), clips, other);
    EXPECT_THROW(c.RestoreState(saved), InputError);
    if (config.sampling_failure_weight == "count") {
      saved_count = saved;
      EXPECT_TRUE(a.sampler().levels().visit_level.empty());
    } else {
      EXPECT_THROW(b.RestoreState(saved_count), InputError);  // a count-weighted run's state
      // Every world's every step is a visit: with alpha 0.001 the visit levels sum to
      // 3 (1 - 0.999^100) after 100 steps of 3 worlds.
      double visits = 0.0;
      for (double v : a.sampler().levels().visit_level) visits += v;
      EXPECT_NEAR(visits, 3.0 * (1.0 - std::pow(0.999, 100)), 1e-9);
    }
  }
}

TEST(TrackingEnv, WithoutAutoResetAFinishedWorldStopsAndAClipEndIsATruncation) {
  TrackingEnvOptions o;
  o.auto_reset = false;
  o.randomize = false;
  TrackingEnvConfig c = QuietConfig();
  c.events.clear();
  c.terminations.clear();  // nothing fails: the clip's end finishes the episode
  TrackingEnv env(c, ProjectG1(), {StandingClip(0.5)}, o);
  TrackingStep step;
  env.StartEpisode(0, 0, 0.0, false, &step);
  int k = 0;
  while (env.active(0) && k < 100) {
    env.Step(RowMatrix::Zero(1, 29), &step);
    ++k;
  }
  EXPECT_EQ(k, 25);  // 0.5 s at 50 Hz
  EXPECT_TRUE(step.truncated[0]);
  EXPECT_FALSE(step.terminated[0]);
  ASSERT_EQ(step.episodes.size(), 1u);
  EXPECT_EQ(step.episodes[0].reason, "clip_end");
  EXPECT_GT(step.final_critic_observation.row(0).norm(), 0.0);
}

TEST(TrackingEnv, ConfigEntriesTheModelOrClipsCannotServeAreInputErrors) {
  TrackingEnvConfig c = QuietConfig();
  c.tracked_bodies.push_back("tail_link");
  EXPECT_THROW(TrackingEnv(c, ProjectG1(), {StandingClip(1.0)}, {}), InputError);
  ReferenceClip clip = StandingClip(1.0);
  clip.joint_names[3] = "renamed";
  EXPECT_THROW(TrackingEnv(QuietConfig(), ProjectG1(), {clip}, {}), InputError);
  EXPECT_THROW(TrackingEnv(QuietConfig(), ProjectG1(), {}, {}), InputError);
  c = QuietConfig();
  c.sampling_category_share = {{"run", 0.5}};
  try {
    ReferenceClip wave = WaveClip(1.0);
    wave.category = "wave";
    TrackingEnv(c, ProjectG1(), {StandingClip(1.0), wave}, {});
    ADD_FAILURE() << "accepted a share for a category no clip has";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'sampling.category_share.run': no reference clip has this category (the clips' categories: (none), wave)"),
              std::string::npos)
        << e.what();
  }
  TrackingEnvOptions evaluation;  // an evaluation or a deployment draws no starts: its clips need no such category
  evaluation.adaptive_sampling = false;
  EXPECT_NO_THROW(TrackingEnv(c, ProjectG1(), {StandingClip(1.0)}, evaluation));
}

}  // namespace
}  // namespace rfb::sim
