// Bullet backend: determinism, save/restore, bad input and failure states.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "sim/bullet/bullet_simulator.h"
#include "sim/util/error.h"
#include "tests/sim/bullet_test_models.h"

namespace rfb::sim {
namespace {

using namespace test_models;

// A box with a hinged capsule arm and a ball-jointed sphere: dropped tumbling onto the ground,
// it makes and breaks contacts, and the arm can hit the box (self-collision).
RobotModel Tumbler() {
  RobotModel m;
  const Vec3 half(0.1, 0.07, 0.05);
  const int box = AddBody(m, "box", 0, Vec3(0, 0, 0.3), 2.0, Vec3(0.01, 0, 0), BoxInertia(2.0, half),
                          Quat(Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized())));
  AddJoint(m, box, JointType::kFree);
  AddGeom(m, box, GeomType::kBox, half);
  const int arm = AddBody(m, "arm", box, Vec3(0.1, 0, 0.05), 0.4, Vec3(0.1, 0, 0), Mat3::Identity() * 5e-4);
  const int hinge = AddJoint(m, arm, JointType::kHinge, Vec3::UnitY());
  m.joints[hinge].armature = 0.01;
  m.joints[hinge].damping = 0.05;
  m.joints[hinge].limited = true;
  m.joints[hinge].range[0] = -1.5;
  m.joints[hinge].range[1] = 1.5;
  AddGeom(m, arm, GeomType::kCapsule, Vec3(0.02, 0.08, 0), Vec3(0.1, 0, 0),
          Quat(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitY())));
  const int head = AddBody(m, "head", arm, Vec3(0.2, 0, 0), 0.3, Vec3::Zero(), Mat3::Identity() * 3e-4);
  const int ball = AddJoint(m, head, JointType::kBall);
  m.joints[ball].frictionloss = 0.01;
  AddGeom(m, head, GeomType::kSphere, Vec3(0.04, 0, 0));
  m.Finalize();
  return m;
}

VecX TumblerVelocity(const RobotModel& m) {
  VecX v = VecX::Zero(m.nv());
  v.head<6>() << 0.3, -0.2, 0.0, 2.0, -3.0, 1.0;
  v[6] = 4.0;
  v.tail<3>() << 1.0, 2.0, -1.0;
  return v;
}

bool BitwiseEqual(const VecX& a, const VecX& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

struct Trace {
  std::vector<VecX> qpos, qvel;
  std::vector<double> force;
};

Trace RunTrace(Simulator& sim, int steps) {
  Trace t;
  const int nv = sim.model().nv();
  for (int i = 0; i < steps; ++i) {
    VecX tau = VecX::Zero(nv);
    tau[6] = 2.0 * std::sin(0.01 * i);  // a time-varying torque on the arm
    sim.SetJointTorques(tau);
    EXPECT_EQ(sim.Step(1), StepStatus::kOk);
    t.qpos.push_back(sim.qpos());
    t.qvel.push_back(sim.qvel());
    double f = 0.0;
    for (const GroundContact& c : sim.ground_contacts()) f += c.normal_force;
    t.force.push_back(f);
  }
  return t;
}

void ExpectSameTrace(const Trace& a, const Trace& b) {
  ASSERT_EQ(a.qpos.size(), b.qpos.size());
  for (size_t i = 0; i < a.qpos.size(); ++i) {
    ASSERT_TRUE(BitwiseEqual(a.qpos[i], b.qpos[i])) << "qpos differs at step " << i;
    ASSERT_TRUE(BitwiseEqual(a.qvel[i], b.qvel[i])) << "qvel differs at step " << i;
    ASSERT_EQ(std::memcmp(&a.force[i], &b.force[i], sizeof(double)), 0) << "contact force differs at step " << i;
  }
}

SimulatorOptions Options() {
  SimulatorOptions o;
  o.timestep = 0.005;
  return o;
}

TEST(BulletState, SameInputsGiveBitIdenticalRollouts) {
  const RobotModel m = Tumbler();
  Trace traces[2];
  for (Trace& trace : traces) {
    auto sim = MakeBulletSimulator(m, Options());
    sim->Reset(m.ReferenceQpos(), TumblerVelocity(m));
    trace = RunTrace(*sim, 600);
  }
  ExpectSameTrace(traces[0], traces[1]);
  double max_force = 0.0;
  for (double f : traces[0].force) max_force = std::max(max_force, f);
  EXPECT_GT(max_force, 0.0) << "the scenario should touch the ground";
}

TEST(BulletState, SaveRestoreContinuesBitIdentically) {
  const RobotModel m = Tumbler();
  auto sim = MakeBulletSimulator(m, Options());
  sim->Reset(m.ReferenceQpos(), TumblerVelocity(m));
  RunTrace(*sim, 150);  // mid-tumble, in contact
  const SimState saved = sim->SaveState();
  const Trace original = RunTrace(*sim, 300);
  // Back in the same simulator.
  sim->RestoreState(saved);
  EXPECT_EQ(sim->time(), saved.time);
  ExpectSameTrace(original, RunTrace(*sim, 300));
  // In a fresh simulator of the same model.
  auto fresh = MakeBulletSimulator(m, Options());
  fresh->RestoreState(saved);
  ExpectSameTrace(original, RunTrace(*fresh, 300));
  // A state without engine data (e.g. from the other engine) is taken as qpos/qvel.
  SimState plain = saved;
  plain.engine_data.clear();
  fresh->RestoreState(plain);
  EXPECT_LT((fresh->qpos() - saved.qpos).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((fresh->qvel() - saved.qvel).cwiseAbs().maxCoeff(), 1e-12);
  // Engine data of the wrong size is bad input.
  plain.engine_data.assign(3, 0.0);
  EXPECT_THROW(fresh->RestoreState(plain), InputError);
}

TEST(BulletState, NonFiniteTorqueEndsTheEpisodeWithoutCrashing) {
  const RobotModel m = Tumbler();
  auto sim = MakeBulletSimulator(m, Options());
  ASSERT_EQ(sim->Step(10), StepStatus::kOk);
  const VecX before = sim->qpos();
  VecX tau = VecX::Zero(m.nv());
  tau[6] = std::numeric_limits<double>::quiet_NaN();
  sim->SetJointTorques(tau);
  EXPECT_EQ(sim->Step(5), StepStatus::kNonFinite);
  EXPECT_TRUE(BitwiseEqual(sim->qpos(), before)) << "a NaN command must not reach the state";
  tau[6] = 0.0;
  sim->SetJointTorques(tau);
  EXPECT_EQ(sim->Step(1), StepStatus::kNonFinite) << "the episode stays ended until Reset";
  sim->Reset(m.ReferenceQpos(), VecX());
  EXPECT_EQ(sim->Step(10), StepStatus::kOk);
  // A non-finite state given to Reset is reported at the next step, not stepped.
  VecX q = m.ReferenceQpos();
  q[7 + 0] = std::numeric_limits<double>::infinity();
  sim->Reset(q, VecX());
  EXPECT_EQ(sim->Step(1), StepStatus::kNonFinite);
}

TEST(BulletState, ExplodingStateIsReportedAsDiverged) {
  const RobotModel m = Tumbler();
  SimulatorOptions o = Options();
  o.ground_plane = false;
  auto sim = MakeBulletSimulator(m, o);
  VecX tau = VecX::Zero(m.nv());
  tau.tail<3>().setConstant(1e9);  // absurd torque on the free-spinning ball joint
  sim->SetJointTorques(tau);
  StepStatus status = StepStatus::kOk;
  for (int i = 0; i < 100 && status == StepStatus::kOk; ++i) status = sim->Step(1);
  EXPECT_EQ(status, StepStatus::kDiverged);
}

TEST(BulletState, NothingPushesTheRoot) {
  const RobotModel m = Tumbler();
  auto sim = MakeBulletSimulator(m, Options());
  VecX tau = VecX::Zero(m.nv());
  tau[2] = 100.0;  // a vertical force on the free joint
  EXPECT_THROW(sim->SetJointTorques(tau), std::invalid_argument);
  EXPECT_THROW(sim->SetJointTorques(VecX::Zero(3)), InputError);
}

TEST(BulletState, ResetChecksSizes) {
  const RobotModel m = Tumbler();
  auto sim = MakeBulletSimulator(m, Options());
  EXPECT_THROW(sim->Reset(VecX::Zero(2), VecX()), InputError);
  EXPECT_THROW(sim->Reset(m.ReferenceQpos(), VecX::Zero(2)), InputError);
  EXPECT_THROW(sim->body_state(99), std::out_of_range);
}

}  // namespace
}  // namespace rfb::sim
