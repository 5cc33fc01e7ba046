// Bullet backend: joint armature against MuJoCo (which has it natively), and against the usual
// stand-in of lumping the rotor inertia into the link's inertia about the joint axis.
//
// The G1, base fixed, no contact and no joint limits (so that only the joint-space dynamics
// differ), tracks 0.3 rad sinusoids on every joint with its tracking gains (explicit PD, 5 ms) for
// 5 s. Reported: the joint-angle RMSE between each Bullet variant and MuJoCo.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "sim/bullet/bullet_simulator.h"
#include "sim/control/pd_control.h"
#include "sim/env/simulator.h"
#include "sim/mjcf/mjcf_importer.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

std::vector<VecX> Track(Simulator& sim, const RobotModel& model, const VecX& start) {
  PdController pd(model, DefaultPdGains(model));
  sim.Reset(start, VecX());
  const VecX base = pd.TargetFromQpos(start);
  VecX target = base;
  std::vector<VecX> out;
  for (int i = 0; i < 1000; ++i) {
    const double t = i * sim.timestep();
    for (int k = 0; k < target.size(); ++k) target[k] = base[k] + 0.3 * std::sin(2 * std::numbers::pi * (0.5 + 0.1 * k) * t);
    sim.SetJointTorques(pd.ComputeTorques(sim.qpos(), sim.qvel(), target));
    if (sim.Step(1) != StepStatus::kOk) break;
    out.push_back(sim.qpos());
  }
  return out;
}

// RMSE over the hinge joints and time; infinity when a run ended early.
double Rmse(const std::vector<VecX>& a, const std::vector<VecX>& b, int joints) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i].tail(joints) - b[i].tail(joints)).squaredNorm();
  return std::sqrt(sum / (a.size() * joints));
}

void Compare(RobotModel model, const VecX& start, double exact_bound) {
  if (!EngineAvailable(Engine::kMuJoCo)) GTEST_SKIP() << "no MuJoCo backend in this build";
  for (Joint& j : model.joints) j.limited = false;
  SimulatorOptions options;
  options.timestep = 0.005;
  options.fixed_base = true;
  options.ground_plane = false;
  options.self_collision = false;
  const int joints = model.nv() - 6;
  auto mujoco = MakeSimulator(Engine::kMuJoCo, model, options);
  const std::vector<VecX> reference = Track(*mujoco, model, start);
  ASSERT_EQ(reference.size(), 1000u);

  auto exact = MakeBulletSimulator(model, options);
  const double exact_rmse = Rmse(Track(*exact, model, start), reference, joints);

  RobotModel lumped = model;
  for (Joint& j : lumped.joints) {
    if (j.type != JointType::kHinge) continue;
    const Vec3 u = j.axis.normalized();
    lumped.bodies[j.body].inertial.inertia += j.armature * u * u.transpose();
    j.armature = 0.0;
  }
  auto lumped_sim = MakeBulletSimulator(lumped, options);
  const double lumped_rmse = Rmse(Track(*lumped_sim, model, start), reference, joints);

  std::printf("%s: joint RMSE vs MuJoCo: exact armature %.4f rad, armature lumped into link inertia %.4f rad\n",
              model.name.c_str(), exact_rmse, lumped_rmse);
  EXPECT_LT(exact_rmse, exact_bound);
  EXPECT_GT(lumped_rmse, 3.0 * exact_rmse) << "the exact treatment should be clearly closer to MuJoCo";
}

VecX StandOf(const RobotModel& model) {
  const RobotModel project = LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  for (const Keyframe& k : project.keyframes)
    if (k.name == "stand" && k.qpos.size() == model.nq()) return k.qpos;
  return model.ReferenceQpos();
}

TEST(BulletArmature, ProjectG1MatchesMujoco) {
  const RobotModel model = LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  Compare(model, StandOf(model), 0.005);
}

TEST(BulletArmature, CapsuleG1MatchesMujoco) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  const RobotModel model = LoadMjcf(path);
  Compare(model, StandOf(model), 0.005);
}

}  // namespace
}  // namespace rfb::sim
