// The engine-parity scenarios of `rfb sim parity` (bench/parity/engine_parity.h): on a small
// model built in code, and on the project's and the real G1 files when present. Every test that
// compares the engines skips on a build with one engine (RFB_WITH_MUJOCO=OFF): there is nothing
// to compare, and a pass would claim parity that was not checked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "bench/parity/engine_parity.h"
#include "sim/env/standing_pose.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/sim/mujoco_test_models.h"
#include "tests/test_support.h"

namespace rfb::parity {
namespace {

using namespace rfb::sim;

bool BothEnginesBuilt() { return EngineAvailable(Engine::kBullet) && EngineAvailable(Engine::kMuJoCo); }

#define RFB_REQUIRE_BOTH_ENGINES()                                                                             \
  if (!BothEnginesBuilt())                                                                                     \
  GTEST_SKIP() << "one-engine build (Bullet " << EngineAvailable(Engine::kBullet) << ", MuJoCo "               \
               << EngineAvailable(Engine::kMuJoCo) << "): engine parity needs both engines, nothing to compare"

EngineParityOptions ShortOptions() {
  EngineParityOptions p;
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

double Metric(const ScenarioResult& r, const std::string& name) {
  const ParityMetric* m = r.Find(name);
  EXPECT_NE(m, nullptr) << name << " missing\n" << Describe(r);
  return m ? m->value : std::nan("");
}

void ExpectPasses(const ScenarioResult& r, const std::string& context = "") {
  EXPECT_TRUE(r.passed) << context << Describe(r);
  EXPECT_TRUE(r.cross_engine_evaluated) << context << Describe(r);
}

class ParityOnMiniWalker : public ::testing::TestWithParam<std::string> {};

TEST_P(ParityOnMiniWalker, Passes) {
  RFB_REQUIRE_BOTH_ENGINES();
  const ScenarioResult r = RunEngineParityScenario(GetParam(), test::MiniWalker(), ShortOptions());
  ExpectPasses(r);
  EXPECT_FALSE(r.metrics.empty());
}

INSTANTIATE_TEST_SUITE_P(All, ParityOnMiniWalker, ::testing::ValuesIn(EngineParityScenarioIds()));

TEST(EngineParity, OneEngineIsNotParity) {
  EngineParityOptions p = ShortOptions();
  p.engines = {EngineAvailable(Engine::kMuJoCo) ? Engine::kMuJoCo : Engine::kBullet};
  for (const std::string id : {"tracking", "spin"}) {
    const ScenarioResult r = RunEngineParityScenario(id, test::MiniWalker(), p);
    EXPECT_FALSE(r.cross_engine_evaluated) << Describe(r);
  }
}

TEST(EngineParity, FailuresAreDetected) {
  if (!EngineAvailable(Engine::kMuJoCo)) GTEST_SKIP() << "no MuJoCo backend";
  EngineParityOptions p = ShortOptions();
  p.engines = {Engine::kMuJoCo};
  // A standing test whose threshold is above the robot: must fail, not pass vacuously.
  p.stand_min_height = 0.7;
  EXPECT_FALSE(RunEngineParityScenario("stand", test::MiniWalker(), p).passed);
  // Gains too soft to stand: the walker folds.
  p.stand_min_height = 0.45;
  p.standing_frequency_hz = 1.0;
  EXPECT_FALSE(RunEngineParityScenario("stand", test::MiniWalker(), p).passed);
  // A first-order drift bound far below what Euler does: the spin fails on it.
  p = ShortOptions();
  p.engines = {Engine::kMuJoCo};
  p.euler_momentum_drift_max = 1e-12;
  EXPECT_FALSE(RunEngineParityScenario("spin", test::MiniWalker(), p).passed);
  EXPECT_THROW(RunEngineParityScenario("nonsense", test::MiniWalker(), p), InputError);
  // A fixed-base model cannot drop.
  EXPECT_THROW(RunEngineParityScenario("drop", test::Pendulum(1.0, 0.3), p), InputError);
}

// `limits` reads back what each engine applied: the largest applied torque is at the limit (to
// 1e-9) and never above it, in both engines.
TEST(EngineParity, LimitsReadsTheAppliedTorquesBack) {
  RFB_REQUIRE_BOTH_ENGINES();
  const ScenarioResult r = RunEngineParityScenario("limits", test::MiniWalker(), ShortOptions());
  ExpectPasses(r);
  for (const char* e : {"bullet.", "mujoco."}) {
    EXPECT_EQ(Metric(r, std::string(e) + "limit_violations"), 0.0);
    EXPECT_EQ(Metric(r, std::string(e) + "unactuated_force_steps"), 0.0);
    EXPECT_NEAR(Metric(r, std::string(e) + "max_applied_over_limit"), 1.0, 1e-9);
    EXPECT_GT(Metric(r, std::string(e) + "max_requested_over_limit"), 1.0);
  }
}

// The real models, short horizons (the CLI runs the full ones).
void RunOnFile(const std::string& path, const std::vector<std::string>& ids = EngineParityScenarioIds()) {
  const RobotModel model = LoadMjcf(path);
  EngineParityOptions p;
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
    const ScenarioResult r = RunEngineParityScenario(id, model, p);
    ExpectPasses(r, path + "\n");
  }
}

TEST(EngineParityCli, JsonReportAndExitCodes) {
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const test::CliResult run = test::RunCli("sim parity --quick --json --scenario limits --scenario determinism --model " + path);
  const auto report = nlohmann::json::parse(run.output.substr(run.output.find('{')));
  ASSERT_EQ(report["scenarios"].size(), 2u);
  EXPECT_EQ(report["scenarios"][0]["id"], "limits");
  for (Engine e : {Engine::kBullet, Engine::kMuJoCo})
    EXPECT_EQ(report["scenarios"][0]["metrics"].contains(std::string(ToString(e)) + ".max_applied_over_limit"), EngineAvailable(e));
  EXPECT_EQ(run.exit_code, report["passed"].get<bool>() ? 0 : 1) << run.output;
  if (!BothEnginesBuilt()) {
    EXPECT_FALSE(report["passed"].get<bool>());
    EXPECT_FALSE(report["scenarios"][0]["cross_engine_evaluated"].get<bool>());
  }
  EXPECT_EQ(test::RunCli("sim parity --model /no/such/model.xml").exit_code, 2);
  EXPECT_EQ(test::RunCli("sim parity --scenario nonsense --model " + path).exit_code, 2);
}

TEST(EngineParity, ProjectG1) {
  RFB_REQUIRE_BOTH_ENGINES();
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  RunOnFile(path);
}

// The full 10 s stand horizon (the default options, as `rfb sim parity` runs it), both engines.
TEST(EngineParity, ProjectG1StandsTheFull10SecondsInBothEngines) {
  RFB_REQUIRE_BOTH_ENGINES();
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const EngineParityOptions p;
  ASSERT_EQ(p.stand_seconds, 10.0);
  const ScenarioResult r = RunEngineParityScenario("stand", LoadMjcf(path), p);
  ExpectPasses(r);
  for (const char* e : {"bullet.", "mujoco."}) {
    EXPECT_NEAR(Metric(r, std::string(e) + "seconds_simulated"), 10.0, 1e-9);
    EXPECT_GT(Metric(r, std::string(e) + "min_pelvis_z"), p.stand_min_height);
  }
}

// The first-order path of `spin` on the project G1 at 1 and 5 ms: the drifts measured, inside
// the bounds, and first order (the 5 ms drift several times the 1 ms one).
TEST(EngineParity, ProjectG1SpinFirstOrderDrift) {
  RFB_REQUIRE_BOTH_ENGINES();
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  EngineParityOptions p;
  p.spin_seconds = 2.0;
  const RobotModel model = LoadMjcf(path);
  const ScenarioResult r = RunEngineParityScenario("spin", model, p);
  ExpectPasses(r);
  const std::string integrator = ToString(model.options.integrator);
  for (const std::string e : {"bullet.", "mujoco."}) {
    const double fine = Metric(r, e + "dt1ms." + integrator + ".angular_momentum_drift");
    const double coarse = Metric(r, e + "dt5ms." + integrator + ".angular_momentum_drift");
    EXPECT_GT(coarse, 2.0 * fine) << e << Describe(r);
  }
}

TEST(EngineParity, MjlabCapsuleG1) {
  RFB_REQUIRE_BOTH_ENGINES();
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  RunOnFile(path);
}

TEST(EngineParity, UnitreeMeshG1) {
  RFB_REQUIRE_BOTH_ENGINES();
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof.xml");
  // The scenarios with ground contact: what the mesh collisions (convex hulls) change. The others
  // run without contact, where this model differs from the capsule one only in its parameters.
  RunOnFile(path, {"drop", "stand", "determinism"});
}

}  // namespace
}  // namespace rfb::parity
