// Tracking evaluation (methods/tracker/tracking_evaluation.h) with a policy whose answer is known:
// zero residual actions (the PD holds the reference with tracking gains, no balance). On a clip
// shorter than the fall it succeeds with small errors; on a long one the robot falls, a
// termination (or the PHC rule) fails it; MuJoCo at 2 ms x 10 keeps the 20 ms control step.
#include <gtest/gtest.h>

#include <fstream>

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

}  // namespace
}  // namespace rfb::tracker
