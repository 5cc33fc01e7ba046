// Simulator::applied_joint_forces: what each engine applied, read back from it, and the
// AppliedEffortMonitor (sim/control) that checks it against the model's effort limits.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/control/pd_control.h"
#include "sim/env/simulator.h"
#include "tests/sim/mujoco_test_models.h"

namespace rfb::sim {
namespace {

std::vector<Engine> BuiltEngines() {
  std::vector<Engine> engines;
  for (Engine e : {Engine::kBullet, Engine::kMuJoCo})
    if (EngineAvailable(e)) engines.push_back(e);
  return engines;
}

// A command on every actuated joint of the mini walker, the first one 1.5 times its limit.
VecX Command(const RobotModel& model, const std::vector<int>& joints) {
  VecX tau = VecX::Zero(model.nv());
  for (size_t i = 0; i < joints.size(); ++i) {
    double lo, hi;
    ModelEffortRange(model, joints[i], &lo, &hi);
    tau[model.joints[joints[i]].dof_address] = (i == 0 ? 1.5 : 0.1 * static_cast<double>(i)) * (i % 2 ? lo : hi);
  }
  return tau;
}

// Read back after a step, with joint damping and a moving state (Bullet subtracts its passive
// terms from what the multibody holds): the command to rounding, in both integrators.
TEST(AppliedForces, AreTheCommandReadBackFromTheEngine) {
  for (Integrator integrator : {Integrator::kEuler, Integrator::kRK4}) {
    RobotModel model = test::MiniWalker();
    model.options.integrator = integrator;
    const std::vector<int> joints = ActuatedJoints(model);
    const VecX tau = Command(model, joints);
    VecX qvel = VecX::Zero(model.nv());
    for (int j : joints) qvel[model.joints[j].dof_address] = 0.7;  // damping 0.05: 0.035 N m passive
    for (Engine engine : BuiltEngines()) {
      SimulatorOptions options;
      options.fixed_base = true;
      options.ground_plane = false;
      auto sim = MakeSimulator(engine, model, options);
      sim->Reset(model.keyframes[0].qpos, qvel);
      EXPECT_TRUE(sim->applied_joint_forces().isZero(0.0)) << ToString(engine) << ": nothing applied before a step";
      sim->SetJointTorques(tau);
      ASSERT_EQ(sim->Step(1), StepStatus::kOk);
      const VecX applied = sim->applied_joint_forces();
      ASSERT_EQ(applied.size(), model.nv());
      EXPECT_LT((applied - tau).cwiseAbs().maxCoeff(), 1e-12) << ToString(engine) << " " << ToString(integrator) << "\n"
                                                             << applied.transpose() << "\n" << tau.transpose();
      sim->Reset(model.keyframes[0].qpos, VecX());
      EXPECT_TRUE(sim->applied_joint_forces().isZero(0.0)) << ToString(engine);
    }
  }
}

// The monitor counts what is over the limit: a check that fails when an engine applies more.
TEST(AppliedForces, MonitorFlagsTorquesAboveTheLimit) {
  const RobotModel model = test::MiniWalker();
  const std::vector<int> joints = ActuatedJoints(model);
  double lo, hi;
  ModelEffortRange(model, joints[0], &lo, &hi);
  ASSERT_TRUE(std::isfinite(hi));
  for (Engine engine : BuiltEngines()) {
    SimulatorOptions options;
    options.fixed_base = true;
    options.ground_plane = false;
    auto sim = MakeSimulator(engine, model, options);
    sim->Reset(model.keyframes[0].qpos, VecX());
    AppliedEffortMonitor monitor(model, joints);
    sim->SetJointTorques(Command(model, joints));  // unclamped: the first joint at 1.5 x its limit
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(sim->Step(1), StepStatus::kOk);
      monitor.Record(sim->applied_joint_forces());
    }
    const AppliedEffortStatistics& s = monitor.statistics();
    EXPECT_EQ(s.steps, 3);
    EXPECT_EQ(s.violations, 3) << ToString(engine);
    EXPECT_NEAR(s.max_over_limit, 1.5, 1e-12);
    EXPECT_EQ(s.worst_joint, joints[0]);
    EXPECT_NEAR(s.max_abs, 1.5 * hi, 1e-9);
    EXPECT_EQ(s.unactuated_nonzero, 0);
  }
  // A force on the free joint is flagged too (nothing may push the root).
  AppliedEffortMonitor monitor(model, joints);
  VecX pushed = VecX::Zero(model.nv());
  pushed[2] = 1.0;
  monitor.Record(pushed);
  EXPECT_EQ(monitor.statistics().unactuated_nonzero, 1);
  EXPECT_EQ(monitor.statistics().violations, 0);
}

}  // namespace
}  // namespace rfb::sim
