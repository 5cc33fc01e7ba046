// Tracking evaluation (methods/tracker/tracking_evaluation.h) with a policy whose answer is known:
// zero residual actions (the PD holds the reference with tracking gains, no balance). On a clip
// shorter than the fall it succeeds with small errors; on a long one the robot falls, a
// termination (or the PHC rule) fails it; MuJoCo at 2 ms x 10 keeps the 20 ms control step.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "methods/retarget/reference_library.h"
#include "methods/tracker/torchscript_policy.h"
#include "methods/tracker/tracking_evaluation.h"
#include "sim/env/tracking_config.h"
#include "sim/mjcf/mjcf_importer.h"
#include "tests/test_support.h"

namespace rfb::tracker {
namespace {

const sim::RobotModel& G1() {
  static const sim::RobotModel model = sim::LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  return model;
}

sim::ReferenceClip Standing(const std::string& name, double seconds, const std::string& category) {
  sim::VecX q = G1().ReferenceQpos();
  for (const sim::Keyframe& k : G1().keyframes)
    if (k.name == "stand") q = k.qpos;
  sim::RowMatrix qpos(static_cast<int>(seconds * 50) + 1, q.size());
  for (int t = 0; t < qpos.rows(); ++t) qpos.row(t) = q.transpose();
  sim::ReferenceClip clip = sim::ReferenceClipFromQpos(G1(), qpos, 50.0, name);
  clip.category = category;
  return clip;
}

std::string ZeroPolicy() {
  const std::string path = test::TempDir() + "/zero.pt";
  TorchScriptModuleSpec spec;
  spec.class_name = "ZeroActions";
  spec.source = "\ndef forward(self, obs):\n    return obs.narrow(-1, 0, 29) * 0.0\n";
  SaveTorchScriptModule(spec, path);
  return path;
}

TrackingEvalResult Evaluate(sim::Engine engine, double sim_dt) {
  const sim::TrackingEnvConfig config = sim::LoadTrackingEnvConfig(test::SourcePath("data/tracker/g1_tracking.toml"));
  const std::string policy = ZeroPolicy();
  TrackingEvalOptions o;
  o.engine = engine;
  o.sim_dt = sim_dt;
  return EvaluateTracker(config, G1(), {Standing("short", 0.3, "stand"), Standing("long", 6.0, "stand_long")},
                         [&] { return std::make_unique<TorchScriptPolicy>(policy); }, o);
}

void ExpectShortSucceedsLongFails(const TrackingEvalResult& r) {
  ASSERT_EQ(r.metrics.size(), 2u);
  EXPECT_TRUE(r.metrics[0].success);
  EXPECT_EQ(r.end_reasons[0], "clip_end");
  EXPECT_EQ(r.episodes[0].sim_joints.rows(), 16);  // the start frame and 15 control steps
  EXPECT_LT(r.metrics[0].e_mpkpe_m, 0.05);
  // Standing still for 0.3 s: the soles rest on the ground within the solver's slack, barely slide.
  ASSERT_EQ(r.feet[0].cols(), 6);  // 2 feet
  EXPECT_LT(r.artifacts[0].penetrate_mm, 5.0);
  EXPECT_LT(r.artifacts[0].float_mm, 5.0);
  EXPECT_LT(r.artifacts[0].skate_mm, 2.0);
  EXPECT_FALSE(r.metrics[1].success);
  EXPECT_NE(r.end_reasons[1], "clip_end");
  EXPECT_LT(r.episodes[1].sim_joints.rows(), 301);
  EXPECT_EQ(r.summary.successes, 1);
  ASSERT_EQ(r.by_category.size(), 2u);
  EXPECT_DOUBLE_EQ(r.by_category.at("stand").success_rate, 1.0);
  EXPECT_NE(TrackingEvalJson(r, "zero").find("\"end\": \"clip_end\""), std::string::npos);
  EXPECT_NE(TrackingEvalMarkdown(r, "zero").find("| stand_long | 1 | 0.000 |"), std::string::npos);
}

TEST(TrackingEvaluation, ZeroActionsHoldAShortClipAndFallOnALongOneInBullet) {
  ExpectShortSucceedsLongFails(Evaluate(sim::Engine::kBullet, 0.0));
}

TEST(TrackingEvaluation, MujocoAtTwoMillisecondsKeepsTheControlStep) {
  if (!sim::EngineAvailable(sim::Engine::kMuJoCo)) GTEST_SKIP() << "this build has no MuJoCo backend";
  const TrackingEvalResult r = Evaluate(sim::Engine::kMuJoCo, 0.002);
  EXPECT_EQ(r.decimation, 10);
  ExpectShortSucceedsLongFails(r);
}

// The deploy path: `rfb policy run` on a tracker's deploy file plays the clip through the same
// evaluation, writes the executed motion as a reference file and exits 0 only when it tracked.
TEST(TrackerDeploy, PolicyRunFollowsTheReferenceAndWritesTheExecutedMotion) {
  const std::string policy = ZeroPolicy();  // in the test's TempDir(), which each call starts afresh
  const std::string dir = std::filesystem::path(policy).parent_path().string() + "/tracker_deploy";
  std::filesystem::create_directories(dir);
  const std::string short_clip = dir + "/short.npz", long_clip = dir + "/long.npz", deploy = dir + "/deploy.toml";
  retarget::WriteReferenceClipNpz(short_clip, Standing("short", 0.3, "stand"));
  retarget::WriteReferenceClipNpz(long_clip, Standing("long", 6.0, "stand"));
  {
    std::ofstream out(deploy);
    out << sim::TrackingDeployText(deploy, test::SourcePath("data/tracker/g1_tracking.toml"), policy, short_clip);
  }
  const test::CliResult ok = test::RunCli("policy run " + deploy + " --out " + dir + "/short");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("16 of 16 frames, tracked (clip_end)"), std::string::npos) << ok.output;
  const sim::ReferenceClip executed = retarget::LoadReferenceNpz(dir + "/short/executed.npz", G1());
  EXPECT_EQ(executed.frames(), 16);
  EXPECT_NEAR(executed.fps, 50.0, 1e-9);
  std::ifstream summary(dir + "/short/summary.json");
  const std::string json((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"success\": true"), std::string::npos);
  std::ifstream preview(dir + "/short/preview.svg");
  const std::string svg((std::istreambuf_iterator<char>(preview)), std::istreambuf_iterator<char>());
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("ended 0.30 s: clip_end"), std::string::npos);

  const test::CliResult fell = test::RunCli("policy run " + deploy + " --reference " + long_clip + " --out " + dir + "/long");
  EXPECT_EQ(fell.exit_code, 1) << fell.output;
  EXPECT_NE(fell.output.find("failed"), std::string::npos) << fell.output;

  // `rfb track eval --previews 1` draws the first clip of each category (both are "stand").
  const test::CliResult eval = test::RunCli("track eval --policy zero --config " + test::SourcePath("data/tracker/g1_tracking.toml") +
                                            " --refs " + dir + " --out " + dir + "/eval --previews 1 --threads 1");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_NE(eval.output.find("(1 pictures)"), std::string::npos) << eval.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/eval/previews/long.svg")) << eval.output;  // clips load in name order
  const test::CliResult no_out =
      test::RunCli("track eval --policy zero --config " + test::SourcePath("data/tracker/g1_tracking.toml") + " --refs " + dir + " --previews 1");
  EXPECT_EQ(no_out.exit_code, 2) << no_out.output;
  EXPECT_NE(no_out.output.find("--previews"), std::string::npos) << no_out.output;

  if (sim::EngineAvailable(sim::Engine::kMuJoCo)) {
    const test::CliResult mj = test::RunCli("policy run " + deploy + " --engine mujoco --sim-dt 0.002 --out " + dir + "/mj");
    EXPECT_EQ(mj.exit_code, 0) << mj.output;
    EXPECT_NE(mj.output.find("mujoco at dt 0.002 s x 10"), std::string::npos) << mj.output;
  }

  const std::string no_policy = dir + "/no_policy.toml";
  std::ofstream(no_policy) << "environment = \"" << test::SourcePath("data/tracker/g1_tracking.toml") << "\"\npolicy = \"missing.pt\"\n";
  const test::CliResult bad = test::RunCli("policy run " + no_policy + " --out " + dir + "/bad");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("no_policy.toml:2: key 'policy'"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad"));
}

}  // namespace
}  // namespace rfb::tracker
