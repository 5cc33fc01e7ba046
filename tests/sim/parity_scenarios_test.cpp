// The parity scenarios of `rfb sim parity`, on short horizons: on a small model built in code in
// every engine this build has, and on the project's and the real G1 files when present.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "sim/env/parity_scenarios.h"
#include "sim/util/error.h"
#include "tests/sim/mujoco_test_models.h"
#include "tests/test_support.h"

#if __has_include("sim/mjcf/mjcf_importer.h")
#include "sim/mjcf/mjcf_importer.h"
#endif

namespace rfb::sim {
namespace {

std::vector<Engine> BuiltEngines() {
  std::vector<Engine> engines;
  for (Engine e : {Engine::kBullet, Engine::kMuJoCo})
    if (EngineAvailable(e)) engines.push_back(e);
  return engines;
}

ParityOptions ShortOptions() {
  ParityOptions p;
  p.engines = BuiltEngines();
  p.tracking_seconds = 1.0;
  p.drop_seconds = 1.5;
  p.stand_seconds = 2.0;
  p.stand_min_height = 0.45;  // the mini walker's torso stands at 0.655 m
  p.spin_seconds = 1.0;
  p.limits_seconds = 1.0;
  p.determinism_seconds = 0.5;
  return p;
}

std::string Describe(const ScenarioResult& r) {
  std::string text = r.id + (r.passed ? " PASS" : " FAIL") + "\n";
  for (const ParityMetric& m : r.metrics) text += "  " + m.name + " = " + std::to_string(m.value) + " " + m.unit + "\n";
  for (const std::string& n : r.notes) text += "  note: " + n + "\n";
  return text;
}

// A scenario passes, `spin` included: it runs RK4 in both engines (the Bullet backend integrates
// the smooth dynamics with RK4 when the model asks for it); over 10 s on the project G1 the angular
// momentum drifts 2.6e-7 (Bullet) and 1.7e-7 (MuJoCo) at 1 ms, 6.6e-6 and 4.0e-6 at 5 ms, far
// inside the 1e-3.
void ExpectPasses(const ScenarioResult& r, const std::string& context = "") {
  EXPECT_TRUE(r.passed) << context << Describe(r);
}

TEST(ParityScenarios, StandingPoseFromKeyframeOrGround) {
  RobotModel model = test::MiniWalker();
  EXPECT_EQ(StandingQpos(model), model.keyframes[0].qpos);
  const double keyframe_low = LowestCollisionPoint(model, model.keyframes[0].qpos);
  EXPECT_NEAR(keyframe_low, 0.0, 1e-9);  // the keyframe was made with the feet on the ground
  model.keyframes.clear();
  const VecX q = StandingQpos(model);
  EXPECT_NEAR(LowestCollisionPoint(model, q), 0.0, 1e-12);
  EXPECT_NEAR(q[2], model.keyframes.empty() ? 0.655 : 0.0, 1e-9);
}

TEST(ParityScenarios, StandingPoseFallbackByJointName) {
  RobotModel model = test::MiniWalker();
  const std::map<std::string, double> angles = StandingJointAngles(model);
  EXPECT_EQ(angles.size(), 6u);
  model.keyframes.clear();
  const VecX q = StandingQpos(model, {{"left_knee", 0.4}, {"right_knee", 0.4}, {"no_such_joint", 1.0}});
  EXPECT_EQ(q[model.joints[model.FindJoint("left_knee")].qpos_address], 0.4);
  EXPECT_EQ(q[model.joints[model.FindJoint("left_hip_pitch")].qpos_address], 0.0);
  EXPECT_NEAR(LowestCollisionPoint(model, q), 0.0, 1e-12);  // lifted onto the ground, knees bent
}

TEST(ParityScenarios, StandingGainsAreTheStiffArmatureRecipe) {
  const RobotModel model = test::MiniWalker();
  const PdGains g = StandingPdGains(model, 25.0, 1.0);
  const double w = 2 * M_PI * 25.0;
  EXPECT_NEAR(g.joints[0].kp, 0.01 * w * w, 1e-9);
  EXPECT_NEAR(g.joints[0].kd, 2 * 0.01 * w, 1e-9);
  EXPECT_EQ(g.joints[0].effort_max, 40.0);
}

TEST(ParityScenarios, AngularMomentumOfARigidSpin) {
  if (!EngineAvailable(Engine::kMuJoCo)) GTEST_SKIP() << "no MuJoCo backend";
  const RobotModel model = test::FreeBox(2.0, Vec3(0.3, 0.2, 0.1), 1.0);
  SimulatorOptions o;
  o.gravity = false;
  o.ground_plane = false;
  auto sim = MakeSimulator(Engine::kMuJoCo, model, o);
  VecX qvel = VecX::Zero(6);
  qvel << 1.0, 0, 0, 0.0, 0.0, 2.0;  // translating and spinning about the body z axis
  sim->Reset(model.ReferenceQpos(), qvel);
  const Vec3 l = AngularMomentumAboutCom(*sim);
  EXPECT_NEAR(l.z(), model.bodies[1].inertial.inertia(2, 2) * 2.0, 1e-12);  // translation adds nothing
  EXPECT_NEAR(l.head<2>().norm(), 0.0, 1e-12);
  EXPECT_TRUE(CenterOfMass(*sim).isApprox(Vec3(0, 0, 1), 1e-12));
}

class ParityOnMiniWalker : public ::testing::TestWithParam<std::string> {};

TEST_P(ParityOnMiniWalker, Passes) {
  const ParityOptions p = ShortOptions();
  if (p.engines.empty()) GTEST_SKIP() << "no engine built";
  const ScenarioResult r = RunParityScenario(GetParam(), test::MiniWalker(), p);
  ExpectPasses(r);
  EXPECT_FALSE(r.metrics.empty());
}

INSTANTIATE_TEST_SUITE_P(All, ParityOnMiniWalker, ::testing::ValuesIn(ParityScenarioIds()));

TEST(ParityScenarios, FailuresAreDetected) {
  if (!EngineAvailable(Engine::kMuJoCo)) GTEST_SKIP() << "no MuJoCo backend";
  ParityOptions p = ShortOptions();
  p.engines = {Engine::kMuJoCo};
  // A standing test whose threshold is above the robot: must fail, not pass vacuously.
  p.stand_min_height = 0.7;
  EXPECT_FALSE(RunParityScenario("stand", test::MiniWalker(), p).passed);
  // Gains too soft to stand: the walker folds.
  p.stand_min_height = 0.45;
  p.standing_frequency_hz = 1.0;
  EXPECT_FALSE(RunParityScenario("stand", test::MiniWalker(), p).passed);
  EXPECT_THROW(RunParityScenario("nonsense", test::MiniWalker(), p), InputError);
  // A fixed-base model cannot drop.
  EXPECT_THROW(RunParityScenario("drop", test::Pendulum(1.0, 0.3), p), InputError);
}

#if __has_include("sim/mjcf/mjcf_importer.h")
// The real models, short horizons (the CLI runs the full ones).
void RunOnFile(const std::string& path, const std::vector<std::string>& ids = ParityScenarioIds()) {
  const RobotModel model = LoadMjcf(path);
  ParityOptions p;
  p.engines = BuiltEngines();
  const std::string project_g1 = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (model.keyframes.empty() && std::filesystem::exists(project_g1))
    p.standing_pose_fallback = StandingJointAngles(LoadMjcf(project_g1));
  p.tracking_seconds = 0.5;
  p.drop_seconds = 1.0;
  p.settle_window_seconds = 0.2;
  p.stand_seconds = 1.5;
  p.spin_seconds = 0.25;
  p.spin_dts = {0.005};
  p.limits_seconds = 0.5;
  p.determinism_seconds = 0.3;
  for (const std::string& id : ids) {
    const ScenarioResult r = RunParityScenario(id, model, p);
    ExpectPasses(r, path + "\n");
  }
}

TEST(ParityCli, JsonReportAndExitCodes) {
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const test::CliResult run = test::RunCli("sim parity --quick --json --scenario limits --scenario determinism --model " + path);
  const auto report = nlohmann::json::parse(run.output.substr(run.output.find('{')));
  ASSERT_EQ(report["scenarios"].size(), 2u);
  EXPECT_EQ(report["scenarios"][0]["id"], "limits");
  EXPECT_TRUE(report["scenarios"][0]["metrics"].contains("mujoco.limit_violations"));
  const bool all_built = EngineAvailable(Engine::kBullet) && EngineAvailable(Engine::kMuJoCo);
  EXPECT_EQ(run.exit_code, report["passed"].get<bool>() ? 0 : 1) << run.output;
  if (!all_built) {
    EXPECT_FALSE(report["passed"].get<bool>());
  }
  EXPECT_EQ(test::RunCli("sim parity --model /no/such/model.xml").exit_code, 2);
  EXPECT_EQ(test::RunCli("sim parity --scenario nonsense --model " + path).exit_code, 2);
}

TEST(ParityScenarios, ProjectG1) {
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  RunOnFile(path);
}

TEST(ParityScenarios, MjlabCapsuleG1) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  RunOnFile(path);
}

TEST(ParityScenarios, UnitreeMeshG1) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof.xml");
  // The scenarios with ground contact: what the mesh collisions (convex hulls) change. The others
  // run without contact, where this model differs from the capsule one only in its parameters.
  RunOnFile(path, {"drop", "stand", "determinism"});
}
#endif

}  // namespace
}  // namespace rfb::sim
