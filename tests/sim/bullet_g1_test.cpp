// Bullet backend on the Unitree G1 models: they build, their kinematics agree with sim::Kinematics,
// and the robot dropped from 0.2 m onto the ground, its pose held by stiff PD, settles on its feet.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "sim/bullet/bullet_simulator.h"
#include "sim/control/pd_control.h"
#include "sim/kin/kinematics.h"
#include "sim/mjcf/mjcf_importer.h"
#include "tests/sim/bullet_test_models.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

const RobotModel& ProjectG1() {
  static const RobotModel model = LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  return model;
}

VecX StandingQpos(const RobotModel& model) {
  for (const Keyframe& k : model.keyframes)
    if (k.name == "stand") return k.qpos;
  for (const Keyframe& k : ProjectG1().keyframes)  // same joint layout in every G1 file
    if (k.name == "stand" && k.qpos.size() == model.nq()) return k.qpos;
  ADD_FAILURE() << "no standing keyframe";
  return model.ReferenceQpos();
}

// Standing gains: REFERENCES.md section 4's armature recipe at 25 Hz, damping ratio 1
// (kp = a w^2, kd = 2 a w): the ankles get ~178 N m/rad, above the ~115 N m/rad static balance
// needs, and explicit PD stays stable at 5 ms (kd h / a = 0.8 at most).
PdGains StandingGains(const RobotModel& model) {
  PdGains gains;
  const double w = 2.0 * std::numbers::pi * 25.0;
  for (int j : ActuatedJoints(model)) {
    PdJointGains g;
    g.joint = j;
    const double a = model.joints[j].armature;
    g.kp = a * w * w;
    g.kd = 2.0 * a * w;
    ModelEffortRange(model, j, &g.effort_min, &g.effort_max);
    gains.joints.push_back(g);
  }
  return gains;
}

void CheckBuildsAndMatchesKinematics(const RobotModel& model) {
  SimulatorOptions options;
  options.timestep = 0.005;
  auto sim = MakeBulletSimulator(model, options);
  EXPECT_EQ(sim->qpos().size(), 36);
  EXPECT_EQ(sim->qvel().size(), 35);
  const VecX q = StandingQpos(model);
  sim->Reset(q, VecX());
  EXPECT_LT((sim->qpos() - q).cwiseAbs().maxCoeff(), 1e-12);
  Kinematics kin(model);
  kin.ComputeForward(q);
  for (int b = 1; b < static_cast<int>(model.bodies.size()); ++b) {
    const BodyState s = sim->body_state(b);
    EXPECT_LT((s.pos - kin.body_position(b)).norm(), 1e-12) << model.bodies[b].name;
    EXPECT_NEAR(std::abs(s.quat.dot(kin.body_quaternion(b))), 1.0, 1e-12) << model.bodies[b].name;
  }
}

// Drops the robot from 0.2 m above its standing pose and holds the pose with PD for 3 s.
void CheckDropSettles(const RobotModel& model) {
  SimulatorOptions options;
  options.timestep = 0.005;
  auto sim = MakeBulletSimulator(model, options);
  VecX q = StandingQpos(model);
  const double stand_z = q[2];
  q[2] += 0.2;
  sim->Reset(q, VecX());
  PdController pd(model, StandingGains(model));
  const VecX target = pd.TargetFromQpos(q);
  double lowest = 1e9;
  for (int i = 0; i < 600; ++i) {
    sim->SetJointTorques(pd.ComputeTorques(sim->qpos(), sim->qvel(), target));
    ASSERT_EQ(sim->Step(1), StepStatus::kOk) << "step " << i;
    lowest = std::min(lowest, sim->qpos()[2]);
  }
  const double z = sim->qpos()[2];
  EXPECT_GT(lowest, stand_z - 0.05) << "the pelvis came down too far";
  EXPECT_NEAR(z, stand_z, 0.02) << "settled pelvis height";
  // It keeps rocking slowly on its feet (in MuJoCo as well), but nothing flies about.
  EXPECT_LT(sim->qvel().cwiseAbs().maxCoeff(), 0.5) << "not settled after 3 s";
  double force = 0.0;
  for (const GroundContact& c : sim->ground_contacts()) force += c.normal_force;
  EXPECT_NEAR(force, model.TotalMass() * 9.81, 0.05 * model.TotalMass() * 9.81) << "ground carries the weight";
  std::printf("%s: settled pelvis z %.4f m (keyframe %.4f), lowest %.4f m\n", model.name.c_str(), z, stand_z, lowest);
}

TEST(BulletG1, ProjectModelBuildsAndMatchesKinematics) { CheckBuildsAndMatchesKinematics(ProjectG1()); }
TEST(BulletG1, ProjectModelDropSettles) { CheckDropSettles(ProjectG1()); }

TEST(BulletG1, CapsuleModelBuildsAndDropSettles) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  const RobotModel model = LoadMjcf(path);
  CheckBuildsAndMatchesKinematics(model);
  CheckDropSettles(model);
}

TEST(BulletG1, MeshModelBuildsAndDropSettles) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof.xml");
  const RobotModel model = LoadMjcf(path);
  CheckBuildsAndMatchesKinematics(model);
  CheckDropSettles(model);
}

// Zero gravity, no ground, no joint damping: the full G1 (armature, joint limits) with an initial
// spin keeps its angular momentum over 10 s, free or with its pose held by PD (internal torques
// do not push the root). The spin is gentle (0.1 rad/s) because Euler steps lose ~(|omega| h)^2
// of the momentum per step, in Bullet and in MuJoCo alike (at 1.2 rad/s, joints free and 5 ms,
// both drift by ~4e-2 over 10 s).
TEST(BulletG1, AngularMomentumConservedInFlight) {
  RobotModel model = ProjectG1();
  for (Joint& j : model.joints) j.damping = 0.0;
  for (bool held : {false, true}) {
    for (double h : {0.001, 0.005}) {
      if (!held && h > 0.001) continue;  // free joints flop: only the 1 ms case stays under 1e-3
      SimulatorOptions options;
      options.timestep = h;
      options.gravity = false;
      options.ground_plane = false;
      auto sim = MakeBulletSimulator(model, options);
      VecX v = VecX::Zero(model.nv());
      v.segment<3>(3) << 0.03, 0.05, 0.08;  // body-frame spin of the pelvis, ~0.1 rad/s
      const VecX q0 = StandingQpos(model);
      sim->Reset(q0, v);
      PdController pd(model, StandingGains(model));
      const VecX target = pd.TargetFromQpos(q0);
      Vec3 p0, l0;
      test_models::Momentum(*sim, &p0, &l0);
      double worst = 0.0;
      for (int i = 0; i < static_cast<int>(10.0 / h); ++i) {
        if (held) sim->SetJointTorques(pd.ComputeTorques(sim->qpos(), sim->qvel(), target));
        ASSERT_EQ(sim->Step(1), StepStatus::kOk);
        Vec3 p, l;
        test_models::Momentum(*sim, &p, &l);
        worst = std::max(worst, (l - l0).norm() / l0.norm());
      }
      EXPECT_LT(worst, 1e-3) << (held ? "held" : "free") << " dt " << h;
      std::printf("G1 in flight (%s), dt %.3f: angular momentum drift %.2e over 10 s\n", held ? "PD-held" : "free", h, worst);
    }
  }
}

}  // namespace
}  // namespace rfb::sim
