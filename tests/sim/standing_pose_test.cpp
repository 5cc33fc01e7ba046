// The building blocks of scripted episodes (sim/env/standing_pose.h, sim/env/pd_episode.h): the
// standing pose, the standing gains, the centre of mass and angular momentum of a simulator.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/env/pd_episode.h"
#include "sim/env/standing_pose.h"
#include "tests/sim/mujoco_test_models.h"

namespace rfb::sim {
namespace {

TEST(StandingPose, FromKeyframeOrGround) {
  RobotModel model = test::MiniWalker();
  EXPECT_EQ(StandingQpos(model), model.keyframes[0].qpos);
  const double keyframe_low = LowestCollisionPoint(model, model.keyframes[0].qpos);
  EXPECT_NEAR(keyframe_low, 0.0, 1e-9);  // the keyframe was made with the feet on the ground
  model.keyframes.clear();
  const VecX q = StandingQpos(model);
  EXPECT_NEAR(LowestCollisionPoint(model, q), 0.0, 1e-12);
  EXPECT_NEAR(q[2], model.keyframes.empty() ? 0.655 : 0.0, 1e-9);
}

TEST(StandingPose, FallbackByJointName) {
  RobotModel model = test::MiniWalker();
  const std::map<std::string, double> angles = StandingJointAngles(model);
  EXPECT_EQ(angles.size(), 6u);
  model.keyframes.clear();
  const VecX q = StandingQpos(model, {{"left_knee", 0.4}, {"right_knee", 0.4}, {"no_such_joint", 1.0}});
  EXPECT_EQ(q[model.joints[model.FindJoint("left_knee")].qpos_address], 0.4);
  EXPECT_EQ(q[model.joints[model.FindJoint("left_hip_pitch")].qpos_address], 0.0);
  EXPECT_NEAR(LowestCollisionPoint(model, q), 0.0, 1e-12);  // lifted onto the ground, knees bent
}

TEST(StandingPose, GainsAreTheStiffArmatureRecipe) {
  const RobotModel model = test::MiniWalker();
  const PdGains g = StandingPdGains(model, 25.0, 1.0);
  const double w = 2 * M_PI * 25.0;
  EXPECT_NEAR(g.joints[0].kp, 0.01 * w * w, 1e-9);
  EXPECT_NEAR(g.joints[0].kd, 2 * 0.01 * w, 1e-9);
  EXPECT_EQ(g.joints[0].effort_max, 40.0);
}

TEST(PdEpisode, AngularMomentumOfARigidSpin) {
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

}  // namespace
}  // namespace rfb::sim
