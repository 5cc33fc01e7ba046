// sim/control: explicit PD torques, gain recipes, effort limits and decimation.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/control/pd_control.h"
#include "sim/util/error.h"
#include "tests/sim/mujoco_test_models.h"

namespace rfb::sim {
namespace {

// A chain of hinges with the G1's motor armatures (REFERENCES.md §3).
RobotModel ArmatureChain() {
  RobotModel model = test::EmptyModel("chain");
  const double armatures[5] = {0.01017752004, 0.025101925, 0.00721945, 0.003609725, 0.00425};
  int parent = 0;
  for (int i = 0; i < 5; ++i) {
    parent = test::AddBody(model, "b" + std::to_string(i), parent, Vec3(0, 0, -0.1), 0.5, Vec3::Constant(0.03));
    const int j = test::AddJoint(model, parent, JointType::kHinge, "j" + std::to_string(i));
    model.joints[j].armature = armatures[i];
    model.joints[j].actuator_force_limited = true;
    model.joints[j].actuator_force_range[0] = -50.0;
    model.joints[j].actuator_force_range[1] = 50.0;
  }
  model.Finalize();
  return model;
}

TEST(ControlPd, ArmatureRecipeGivesThePublishedG1Gains) {
  const PdGains gains = PdGainsFromArmature(ArmatureChain());  // 10 Hz, zeta 2
  ASSERT_EQ(gains.joints.size(), 5u);
  // mjlab's G1 actuators: 7520-14, 7520-22, 2x5020, 5020, 4010.
  const double kp[5] = {40.179239, 99.098428, 28.501246, 14.250623, 16.778327};
  const double kd[5] = {2.557890, 6.308802, 1.814446, 0.907223, 1.068142};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(gains.joints[i].kp, kp[i], 1e-5) << i;
    EXPECT_NEAR(gains.joints[i].kd, kd[i], 1e-5) << i;
    EXPECT_EQ(gains.joints[i].effort_max, 50.0);
    EXPECT_EQ(gains.joints[i].effort_min, -50.0);
  }
}

TEST(ControlPd, ArmatureRecipeNeedsArmature) {
  RobotModel model = ArmatureChain();
  model.joints[2].armature = 0.0;
  EXPECT_THROW(PdGainsFromArmature(model), InputError);
}

TEST(ControlPd, GainsFromPositionActuators) {
  const RobotModel model = test::MiniWalker();
  const PdGains gains = DefaultPdGains(model);
  ASSERT_EQ(gains.joints.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(gains.joints[i].joint, static_cast<int>(i) + 1);
    EXPECT_EQ(gains.joints[i].kp, 60.0);
    EXPECT_EQ(gains.joints[i].kd, 2.0);
    EXPECT_EQ(gains.joints[i].effort_max, 40.0);
  }
  RobotModel motors = model;
  motors.actuators[3].type = ActuatorType::kMotor;
  EXPECT_THROW(PdGainsFromPositionActuators(motors), InputError);
}

TEST(ControlPd, EffortRangePrecedence) {
  RobotModel model = test::MiniWalker();
  double lo, hi;
  ModelEffortRange(model, 1, &lo, &hi);
  EXPECT_EQ(hi, 40.0);
  model.actuators[0].force_limited = false;
  model.actuators[0].type = ActuatorType::kMotor;
  model.actuators[0].ctrl_limited = true;
  model.actuators[0].ctrl_range[0] = -2.0;
  model.actuators[0].ctrl_range[1] = 3.0;
  model.actuators[0].gear = 10.0;
  ModelEffortRange(model, 1, &lo, &hi);
  EXPECT_EQ(lo, -20.0);
  EXPECT_EQ(hi, 30.0);
  model.joints[1].actuator_force_limited = true;
  model.joints[1].actuator_force_range[0] = -25.0;
  model.joints[1].actuator_force_range[1] = 25.0;
  ModelEffortRange(model, 1, &lo, &hi);
  EXPECT_EQ(lo, -20.0);
  EXPECT_EQ(hi, 25.0);
  model.actuators.clear();
  model.joints[1].actuator_force_limited = false;
  ModelEffortRange(model, 1, &lo, &hi);
  EXPECT_TRUE(std::isinf(hi));
}

TEST(ControlPd, TorqueIsClampedPdOfTheCurrentState) {
  const RobotModel model = test::MiniWalker();
  PdGains gains = DefaultPdGains(model);
  PdController pd(model, gains);
  VecX qpos = model.keyframes[0].qpos, qvel = VecX::Zero(model.nv());
  VecX target = pd.TargetFromQpos(qpos);
  qpos[7] = 0.1;    // left hip: 0.1 rad ahead of its target 0
  qvel[6] = -0.5;   // moving back at 0.5 rad/s
  target[3] = 2.0;  // right hip asked 2 rad away: 120 N m requested, clamped to 40
  const VecX& tau = pd.ComputeTorques(qpos, qvel, target);
  ASSERT_EQ(tau.size(), model.nv());
  EXPECT_TRUE(tau.head<6>().isZero());  // nothing on the free joint
  EXPECT_DOUBLE_EQ(tau[6], 60.0 * (0.0 - 0.1) - 2.0 * (-0.5));
  EXPECT_DOUBLE_EQ(tau[9], 40.0);
  EXPECT_EQ(pd.statistics().steps, 1);
  EXPECT_EQ(pd.statistics().saturated_steps, 1);
  EXPECT_DOUBLE_EQ(pd.statistics().max_requested_ratio, 120.0 / 40.0);
  EXPECT_DOUBLE_EQ(pd.statistics().max_applied_ratio, 1.0);
}

TEST(ControlPd, RejectsBadGains) {
  const RobotModel model = test::MiniWalker();
  PdGains gains;
  gains.joints.push_back({0, 10.0, 1.0});  // the free joint
  EXPECT_THROW(PdController(model, gains), InputError);
  gains.joints = {{1, -1.0, 1.0}};
  EXPECT_THROW(PdController(model, gains), InputError);
  gains.joints = {{1, 1.0, 1.0, 5.0, 10.0}};  // a range without 0
  EXPECT_THROW(PdController(model, gains), InputError);
}

#ifdef RFB_WITH_MUJOCO
TEST(ControlPd, DecimationHoldsTheTargetAndRecomputesTorques) {
  const RobotModel model = test::Pendulum(1.0, 0.5);
  SimulatorOptions options;
  options.ground_plane = false;
  options.timestep = 0.001;
  PdGains gains;
  gains.joints.push_back({0, 50.0, 2.0, -5.0, 5.0});
  VecX target(1);
  target << 0.5;
  auto decimated = MakeSimulator(Engine::kMuJoCo, model, options);
  auto per_step = MakeSimulator(Engine::kMuJoCo, model, options);
  auto held_torque = MakeSimulator(Engine::kMuJoCo, model, options);
  PdController pd_a(model, gains), pd_b(model, gains), pd_c(model, gains);
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(StepWithPd(*decimated, pd_a, target, 4), StepStatus::kOk);
    for (int k = 0; k < 4; ++k) {  // the same loop by hand: torque from the state of each step
      per_step->SetJointTorques(pd_b.ComputeTorques(per_step->qpos(), per_step->qvel(), target));
      ASSERT_EQ(per_step->Step(1), StepStatus::kOk);
    }
    held_torque->SetJointTorques(pd_c.ComputeTorques(held_torque->qpos(), held_torque->qvel(), target));
    ASSERT_EQ(held_torque->Step(4), StepStatus::kOk);  // a zero-order hold of the torque instead
  }
  EXPECT_EQ(pd_a.statistics().steps, 400);
  EXPECT_NEAR(decimated->time(), 0.4, 1e-12);
  EXPECT_EQ(decimated->qpos()[0], per_step->qpos()[0]);
  EXPECT_EQ(decimated->qvel()[0], per_step->qvel()[0]);
  EXPECT_GT(std::abs(decimated->qpos()[0] - held_torque->qpos()[0]), 1e-6);
  for (int i = 0; i < 3000 / 4; ++i) ASSERT_EQ(StepWithPd(*decimated, pd_a, target, 4), StepStatus::kOk);
  // Steady state: kp (target - q) = m g l sin(q).
  const double q = decimated->qpos()[0];
  EXPECT_NEAR(50.0 * (0.5 - q), 1.0 * 9.81 * 0.5 * std::sin(q), 0.05);
  EXPECT_LE(pd_a.statistics().max_applied_ratio, 1.0);
}
#endif

}  // namespace
}  // namespace rfb::sim
