// Bullet backend: joint-space dynamics against closed forms and against sim::Kinematics.
#include <gtest/gtest.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "sim/bullet/bullet_simulator.h"
#include "sim/bullet/joint_space_inertia.h"
#include "sim/kin/kinematics.h"
#include "tests/sim/bullet_test_models.h"

namespace rfb::sim {
namespace {

using namespace test_models;

SimulatorOptions Options(double dt, bool gravity = true, bool ground = false) {
  SimulatorOptions o;
  o.timestep = dt;
  o.gravity = gravity;
  o.ground_plane = ground;
  return o;
}

// A point-like bob at distance L below a hinge about y at the world origin.
RobotModel Pendulum(double length, double mass, double armature) {
  RobotModel m;
  const int b = AddBody(m, "bob", 0, Vec3::Zero(), mass, Vec3(0, 0, -length), Mat3::Identity() * 1e-4);
  const int j = AddJoint(m, b, JointType::kHinge, Vec3::UnitY());
  m.joints[j].armature = armature;
  m.Finalize();
  return m;
}

// Mean period of q(t) from its downward zero crossings.
double MeasuredPeriod(Simulator& sim, double duration) {
  std::vector<double> crossings;
  double prev = sim.qpos()[0];
  const int steps = static_cast<int>(duration / sim.timestep());
  for (int i = 0; i < steps; ++i) {
    EXPECT_EQ(sim.Step(1), StepStatus::kOk);
    const double q = sim.qpos()[0];
    if (prev > 0.0 && q <= 0.0) crossings.push_back(sim.time() - sim.timestep() * q / (q - prev));
    prev = q;
  }
  EXPECT_GE(crossings.size(), 3u);
  if (crossings.size() < 2) return 0.0;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

TEST(BulletDynamics, PendulumMatchesAnalyticPeriod) {
  const double length = 0.8, mass = 1.5, theta0 = 0.05, g = 9.81;
  for (double armature : {0.0, 0.4}) {
    RobotModel m = Pendulum(length, mass, armature);
    auto sim = MakeBulletSimulator(m, Options(1e-3));
    VecX q(1);
    q << theta0;
    sim->Reset(q, VecX());
    const double inertia = 1e-4 + mass * length * length + armature;
    const double small = 2 * std::numbers::pi * std::sqrt(inertia / (mass * g * length));
    const double expected = small * (1 + theta0 * theta0 / 16 + 11 * std::pow(theta0, 4) / 3072);
    EXPECT_NEAR(MeasuredPeriod(*sim, 8.0), expected, 1e-3 * expected) << "armature " << armature;
  }
}

// A wheel on a vertical hinge: (I + A) dw/dt = -d w. MuJoCo's Euler step treats the damping
// implicitly, w_{n+1} = w_n (I + A) / (I + A + h d); the backend must reproduce it exactly.
TEST(BulletDynamics, ImplicitDampingWithArmatureMatchesTheDiscreteSolution) {
  const double inertia = 0.02, armature = 0.01, damping = 0.3, h = 0.01, w0 = 2.0;
  RobotModel m;
  Mat3 I = Vec3(0.05, 0.04, inertia).asDiagonal();
  const int b = AddBody(m, "wheel", 0, Vec3::Zero(), 2.0, Vec3::Zero(), I);
  const int j = AddJoint(m, b, JointType::kHinge, Vec3::UnitZ());
  m.joints[j].armature = armature;
  m.joints[j].damping = damping;
  m.Finalize();
  auto sim = MakeBulletSimulator(m, Options(h, false));
  VecX v(1);
  v << w0;
  sim->Reset(VecX::Zero(1), v);
  const double factor = (inertia + armature) / (inertia + armature + h * damping);
  for (int n = 1; n <= 50; ++n) {
    ASSERT_EQ(sim->Step(1), StepStatus::kOk);
    EXPECT_NEAR(sim->qvel()[0], w0 * std::pow(factor, n), 1e-12) << "step " << n;
  }
}

// Coulomb joint friction: constant deceleration f / (I + A) until the joint stops, then rest.
TEST(BulletDynamics, FrictionlossDeceleratesAndHolds) {
  const double inertia = 0.02, armature = 0.03, friction = 0.05, h = 0.005, w0 = 1.0;
  RobotModel m;
  const int b = AddBody(m, "wheel", 0, Vec3::Zero(), 2.0, Vec3::Zero(), Mat3(Vec3(0.05, 0.04, inertia).asDiagonal()));
  const int j = AddJoint(m, b, JointType::kHinge, Vec3::UnitZ());
  m.joints[j].armature = armature;
  m.joints[j].frictionloss = friction;
  m.Finalize();
  auto sim = MakeBulletSimulator(m, Options(h, false));
  VecX v(1);
  v << w0;
  sim->Reset(VecX::Zero(1), v);
  const double decel = friction / (inertia + armature);
  for (int n = 1; n <= 200; ++n) {
    ASSERT_EQ(sim->Step(1), StepStatus::kOk);
    EXPECT_NEAR(sim->qvel()[0], std::max(0.0, w0 - n * h * decel), 1e-9) << "step " << n;
  }
  // A torque below the friction level does not move it.
  VecX tau(1);
  tau << 0.9 * friction;
  sim->SetJointTorques(tau);
  ASSERT_EQ(sim->Step(100), StepStatus::kOk);
  EXPECT_NEAR(sim->qvel()[0], 0.0, 1e-9);
}

// A box with an offset, rotated inertial, thrown and spinning: its centre of mass follows the
// semi-implicit Euler parabola c_n = c_0 + n h v_0 + h^2 g n (n + 1) / 2 exactly.
TEST(BulletDynamics, FreeFallIsBallistic) {
  RobotModel m;
  const Quat tilt = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  const Mat3 r = tilt.toRotationMatrix();
  const Mat3 inertia = r * Vec3(0.02, 0.05, 0.08).asDiagonal() * r.transpose();
  const Vec3 com(0.1, 0.05, -0.02);
  const int b = AddBody(m, "box", 0, Vec3(0, 0, 2), 3.0, com, inertia);
  AddJoint(m, b, JointType::kFree);
  m.Finalize();
  const double h = 1e-3;
  auto sim = MakeBulletSimulator(m, Options(h));
  VecX qpos = m.ReferenceQpos();
  VecX qvel(6);
  qvel << 1.0, 0.0, 2.0, 0.3, -1.0, 2.0;
  sim->Reset(qpos, qvel);
  auto com_of = [&](const BodyState& s) { return Vec3(s.pos + s.quat * com); };
  const BodyState s0 = sim->body_state(b);
  const Vec3 c0 = com_of(s0);
  const Vec3 v0 = s0.lin_vel + s0.ang_vel.cross(s0.quat * com);
  const Vec3 g = m.options.gravity;
  Vec3 p0, l0;
  Momentum(*sim, &p0, &l0);
  const Vec3 spin0 = l0 - 3.0 * c0.cross(v0);  // about the COM
  const int n = 1000;
  ASSERT_EQ(sim->Step(n), StepStatus::kOk);
  const BodyState s = sim->body_state(b);
  const Vec3 expected = c0 + n * h * v0 + h * h * g * n * (n + 1) / 2.0;
  EXPECT_LT((com_of(s) - expected).norm(), 1e-9);
  Vec3 p, l;
  Momentum(*sim, &p, &l);
  const Vec3 v = s.lin_vel + s.ang_vel.cross(s.quat * com);
  const Vec3 spin = l - 3.0 * com_of(s).cross(v);
  EXPECT_LT((spin - spin0).norm() / spin0.norm(), 1e-2) << "spin angular momentum drift";
}

// A model that exercises every frame conversion: free base with an offset rotated inertial,
// a body with two hinges, a ball joint, a slide, a welded child and hinge refs.
RobotModel Gadget() {
  RobotModel m;
  auto rot = [](double a, Vec3 axis) { return Quat(Eigen::AngleAxisd(a, axis.normalized())); };
  auto full_inertia = [&](Vec3 d, Quat q) {
    const Mat3 r = q.toRotationMatrix();
    return Mat3(r * d.asDiagonal() * r.transpose());
  };
  const int base = AddBody(m, "base", 0, Vec3(0.1, -0.2, 1.0), 4.0, Vec3(0.02, -0.01, 0.03),
                           full_inertia(Vec3(0.05, 0.07, 0.09), rot(0.4, Vec3(1, 1, 0))), rot(0.3, Vec3(0, 0, 1)));
  AddJoint(m, base, JointType::kFree);
  const int arm = AddBody(m, "arm", base, Vec3(0.2, 0.0, 0.1), 1.0, Vec3(0.1, 0.01, 0.0),
                          full_inertia(Vec3(0.002, 0.01, 0.011), rot(0.2, Vec3(0, 1, 1))), rot(0.5, Vec3(1, 0, 0)));
  const int j1 = AddJoint(m, arm, JointType::kHinge, Vec3(0, 1, 0), Vec3(0.01, 0.02, 0.0));
  const int j2 = AddJoint(m, arm, JointType::kHinge, Vec3(1, 0, 1).normalized(), Vec3(0.03, 0.0, 0.01));
  m.joints[j1].ref = 0.2;
  m.joints[j2].armature = 0.01;
  const int hand = AddBody(m, "hand", arm, Vec3(0.25, 0.0, 0.0), 0.5, Vec3(0.03, 0.0, 0.01),
                           full_inertia(Vec3(0.001, 0.002, 0.0025), rot(0.7, Vec3(1, 2, 3))), rot(-0.3, Vec3(0, 0, 1)));
  const int ball = AddJoint(m, hand, JointType::kBall, Vec3::UnitZ(), Vec3(-0.02, 0.0, 0.0));
  m.joints[ball].armature = 0.005;
  const int finger = AddBody(m, "finger", hand, Vec3(0.06, 0.01, 0.0), 0.1, Vec3(0.01, 0, 0), Mat3::Identity() * 1e-5,
                             rot(0.2, Vec3(0, 1, 0)));  // welded to the hand
  (void)finger;
  const int slider = AddBody(m, "slider", base, Vec3(-0.1, 0.1, -0.1), 0.7, Vec3(0.0, 0.02, -0.01),
                             full_inertia(Vec3(0.003, 0.004, 0.005), rot(0.1, Vec3(1, 0, 0))));
  const int s = AddJoint(m, slider, JointType::kSlide, Vec3(0, 0.6, 0.8));
  m.joints[s].ref = 0.05;
  m.joints[s].armature = 0.2;
  m.Finalize();
  return m;
}

VecX RandomState(const RobotModel& m, std::mt19937& rng, VecX* qvel) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VecX q = m.ReferenceQpos();
  for (const Joint& j : m.joints) {
    const int a = j.qpos_address;
    if (j.type == JointType::kFree) {
      q.segment<3>(a) += Vec3(u(rng), u(rng), u(rng)) * 0.3;
      Eigen::Vector4d w(u(rng), u(rng), u(rng), u(rng));
      q.segment<4>(a + 3) = w.normalized();
    } else if (j.type == JointType::kBall) {
      Eigen::Vector4d w(1.0 + u(rng), u(rng), u(rng), u(rng));
      q.segment<4>(a) = w.normalized();
    } else {
      q[a] += u(rng);
    }
  }
  *qvel = VecX::NullaryExpr(m.nv(), [&] { return 2.0 * u(rng); });
  return q;
}

TEST(BulletDynamics, StateRoundTripAndBodyStatesMatchKinematics) {
  const RobotModel m = Gadget();
  auto sim = MakeBulletSimulator(m, Options(1e-3));
  Kinematics kin(m);
  std::mt19937 rng(7);
  Matrix3X jacp(3, m.nv()), jacr(3, m.nv());
  MatX mass;
  for (int trial = 0; trial < 5; ++trial) {
    VecX qvel;
    const VecX qpos = RandomState(m, rng, &qvel);
    sim->Reset(qpos, qvel);
    EXPECT_LT((sim->qpos() - qpos).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((sim->qvel() - qvel).cwiseAbs().maxCoeff(), 1e-12);
    kin.ComputeForward(qpos);
    for (int b = 1; b < static_cast<int>(m.bodies.size()); ++b) {
      const BodyState s = sim->body_state(b);
      EXPECT_LT((s.pos - kin.body_position(b)).norm(), 1e-12) << m.bodies[b].name;
      EXPECT_NEAR(std::abs(s.quat.dot(kin.body_quaternion(b))), 1.0, 1e-12) << m.bodies[b].name;
      kin.BodyJacobian(b, &jacp, &jacr);
      EXPECT_LT((s.lin_vel - jacp * qvel).norm(), 1e-11) << m.bodies[b].name;
      EXPECT_LT((s.ang_vel - jacr * qvel).norm(), 1e-11) << m.bodies[b].name;
    }
    // Energy: 1/2 v'Mv with MuJoCo's mass matrix (armature included) plus gravity.
    kin.ComputeMassMatrix(&mass);
    double potential = 0.0;
    for (int b = 1; b < static_cast<int>(m.bodies.size()); ++b)
      potential -= m.bodies[b].inertial.mass * m.options.gravity.dot(kin.body_com(b));
    EXPECT_NEAR(sim->mechanical_energy(), 0.5 * qvel.dot(mass * qvel) + potential, 1e-10);
  }
}

// The backend's joint-space inertia solve (no armature) equals Bullet's own response to unit
// generalized impulses (btMultiBody::calcAccelerationDeltasMultiDof).
TEST(BulletDynamics, JointSpaceSolveMatchesBulletResponse) {
  for (bool fixed : {false, true}) {
    btMultiBody mb(3, 2.0, btVector3(0.1, 0.2, 0.3), fixed, false);
    mb.setupRevolute(0, 1.0, btVector3(0.01, 0.02, 0.03), -1, btQuaternion(btVector3(1, 0, 0), 0.3),
                     btVector3(0, 1, 0), btVector3(0.1, 0.0, 0.2), btVector3(0.0, 0.05, -0.1), false);
    mb.setupSpherical(1, 0.5, btVector3(0.002, 0.003, 0.004), 0, btQuaternion(btVector3(0, 0, 1), -0.4),
                      btVector3(0.0, 0.1, -0.2), btVector3(0.05, 0.0, 0.0), false);
    mb.setupPrismatic(2, 0.3, btVector3(0.001, 0.001, 0.002), 1, btQuaternion(btVector3(0, 1, 0), 0.2),
                      btVector3(0.6, 0.8, 0.0), btVector3(0.02, 0.0, 0.1), btVector3(0.0, 0.0, 0.05), false);
    mb.finalizeMultiDof();
    mb.setBasePos(btVector3(0.1, 0.2, 0.3));
    mb.setWorldToBaseRot(btQuaternion(btVector3(1, 2, 3).normalized(), 0.8));
    const double q0 = 0.4, q2 = 0.07;
    const btQuaternion ball(btVector3(0, 1, 1).normalized(), 0.6);
    const double q1[4] = {ball.x(), ball.y(), ball.z(), ball.w()};
    mb.setJointPosMultiDof(0, &q0);
    mb.setJointPosMultiDof(1, q1);
    mb.setJointPosMultiDof(2, &q2);
    btAlignedObjectArray<btScalar> r;
    btAlignedObjectArray<btVector3> v;
    btAlignedObjectArray<btMatrix3x3> mats;
    btAlignedObjectArray<btQuaternion> wq;
    mb.forwardKinematics(wq, v);
    mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, r, v, mats, false, false, false);
    bullet::JointSpaceInertia inertia(mb);
    ASSERT_TRUE(inertia.Compute(mb, VecX::Zero(mb.getNumDofs())));
    const int n = 6 + mb.getNumDofs();
    for (int k = fixed ? 6 : 0; k < n; ++k) {
      std::vector<btScalar> force(n, 0.0), out(n, 0.0);
      force[k] = 1.0;
      mb.calcAccelerationDeltasMultiDof(force.data(), out.data(), r, v);
      inertia.SolveInPlace(force.data());
      for (int i = 0; i < n; ++i) EXPECT_NEAR(force[i], out[i], 1e-10) << "fixed " << fixed << " col " << k;
    }
  }
}

// Bullet's explicit step (its articulated-body algorithm: joint torques, link forces, gravity,
// velocity-product terms) equals v + h M^-1 Q with the backend's Newton-Euler generalized force Q
// and its own inertia solve, on a moving chain with hinge, ball and slide joints.
TEST(BulletDynamics, GeneralizedForceMatchesBulletExplicitStep) {
  for (bool fixed : {false, true}) {
    btMultiBody mb(3, 2.0, btVector3(0.1, 0.2, 0.3), fixed, false);
    mb.setupRevolute(0, 1.0, btVector3(0.01, 0.02, 0.03), -1, btQuaternion(btVector3(1, 0, 0), 0.3),
                     btVector3(0, 1, 0), btVector3(0.1, 0.0, 0.2), btVector3(0.0, 0.05, -0.1), false);
    mb.setupSpherical(1, 0.5, btVector3(0.002, 0.003, 0.004), 0, btQuaternion(btVector3(0, 0, 1), -0.4),
                      btVector3(0.0, 0.1, -0.2), btVector3(0.05, 0.0, 0.0), false);
    mb.setupPrismatic(2, 0.3, btVector3(0.001, 0.001, 0.002), 1, btQuaternion(btVector3(0, 1, 0), 0.2),
                      btVector3(0.6, 0.8, 0.0), btVector3(0.02, 0.0, 0.1), btVector3(0.0, 0.0, 0.05), false);
    mb.finalizeMultiDof();
    mb.setLinearDamping(0);
    mb.setAngularDamping(0);
    mb.setMaxCoordinateVelocity(BT_LARGE_FLOAT);
    mb.setUseGyroTerm(true);
    mb.setBasePos(btVector3(0.1, 0.2, 0.3));
    mb.setWorldToBaseRot(btQuaternion(btVector3(1, 2, 3).normalized(), 0.8));
    const double q0 = 0.4, q2 = 0.07;
    const btQuaternion ball(btVector3(0, 1, 1).normalized(), 0.6);
    const double q1[4] = {ball.x(), ball.y(), ball.z(), ball.w()};
    mb.setJointPosMultiDof(0, &q0);
    mb.setJointPosMultiDof(1, q1);
    mb.setJointPosMultiDof(2, &q2);
    const int n = 6 + mb.getNumDofs();
    std::vector<double> v0(n);
    for (int k = 0; k < n; ++k) v0[k] = fixed && k < 6 ? 0.0 : 0.7 * std::sin(1.3 * k + 0.2);
    const double dt = 0.01;
    const btVector3 gravity(0.3, -0.2, -9.81);
    auto load = [&] {
      mb.clearForcesAndTorques();
      mb.addBaseForce(gravity * mb.getBaseMass() + btVector3(0.5, 0.0, 0.1));
      mb.addBaseTorque(btVector3(0.0, 0.02, -0.01));
      for (int i = 0; i < mb.getNumLinks(); ++i) {
        mb.addLinkForce(i, gravity * mb.getLinkMass(i) + btVector3(0.0, 0.1 * i, 0.0));
        mb.addLinkTorque(i, btVector3(0.01 * i, 0.0, 0.003));
        for (int d = 0; d < mb.getLink(i).m_dofCount; ++d) mb.addJointTorqueMultiDof(i, d, 0.05 * (i + 1) - 0.02 * d);
      }
    };
    btAlignedObjectArray<btScalar> r;
    btAlignedObjectArray<btVector3> v;
    btAlignedObjectArray<btMatrix3x3> mats;
    btAlignedObjectArray<btQuaternion> wq;
    mb.forwardKinematics(wq, v);
    bullet::JointSpaceInertia inertia(mb);
    ASSERT_TRUE(inertia.Compute(mb, VecX::Zero(mb.getNumDofs())));
    for (int k = 0; k < n; ++k) const_cast<btScalar*>(mb.getVelocityVector())[k] = v0[k];
    load();
    std::vector<double> expected(n);
    inertia.GeneralizedForce(mb, expected.data());
    inertia.SolveInPlace(expected.data());
    for (int k = 0; k < n; ++k) expected[k] = v0[k] + dt * expected[k];
    mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(dt, r, v, mats, false, false, false);
    for (int k = fixed ? 6 : 0; k < n; ++k)
      EXPECT_NEAR(mb.getVelocityVector()[k], expected[k], 1e-10) << "fixed " << fixed << " dof " << k;
  }
}

// No gravity, no contact, no damping: a floating chain with armature, spun up, keeps its
// momentum, with and without internal joint torques (nothing pushes the root). Both engines
// integrate with first-order steps whose momentum error per step is ~(|omega| h)^2, so the
// motion here is gentle (|omega| ~ 0.1-0.3 rad/s); the drift must also shrink with h.
// (MuJoCo 2.2.2's Euler integrator drifts by about the same amounts on this model: 4.0e-4 and
// 5.0e-3 at 5 ms without and with the torques.)
TEST(BulletDynamics, FloatingChainConservesMomentum) {
  const RobotModel m = Gadget();
  for (bool torques : {false, true}) {
    double drift[2] = {0.0, 0.0};
    int index = 0;
    for (double h : {5e-3, 1e-3}) {
      auto sim = MakeBulletSimulator(m, Options(h, false));
      VecX qvel = VecX::Zero(m.nv());
      qvel.segment<3>(3) << 0.05, 0.1, -0.03;  // body-frame spin
      qvel.tail(m.nv() - 6).setConstant(0.1);
      sim->Reset(m.ReferenceQpos(), qvel);
      Vec3 p0, l0;
      Momentum(*sim, &p0, &l0);
      const double e0 = sim->mechanical_energy();
      const int steps = static_cast<int>(10.0 / h);
      double worst = 0.0, worst_linear = 0.0, worst_energy = 0.0;
      VecX tau = VecX::Zero(m.nv());
      for (int i = 0; i < steps; ++i) {
        if (torques)
          for (int k = 6; k < m.nv(); ++k) tau[k] = 0.01 * std::sin(3.0 * sim->time() + k);
        sim->SetJointTorques(tau);
        ASSERT_EQ(sim->Step(1), StepStatus::kOk);
        Vec3 p, l;
        Momentum(*sim, &p, &l);
        worst = std::max(worst, (l - l0).norm() / l0.norm());
        worst_linear = std::max(worst_linear, (p - p0).norm() / p0.norm());
        worst_energy = std::max(worst_energy, std::abs(sim->mechanical_energy() - e0) / e0);
      }
      // With torques the joints speed up (to ~1 rad/s), and so does the integration error.
      const double bound = torques ? 1e-2 : 1e-3;
      EXPECT_LT(worst, bound) << "dt " << h << " torques " << torques;
      EXPECT_LT(worst_linear, bound) << "dt " << h << " torques " << torques;
      drift[index++] = worst;
      std::printf("floating chain, dt %.3f, torques %d: max relative drift over 10 s: angular %.2e, linear %.2e%s\n",
                  h, torques, worst, worst_linear,
                  torques ? "" : (", energy " + std::to_string(worst_energy)).c_str());
    }
    EXPECT_LT(drift[1], 0.5 * drift[0]) << "the drift is the integrator's: it shrinks with the step";
  }
}

// With integrator="RK4" in the model the smooth dynamics are integrated by classical RK4: the
// momentum of a briskly spinning, flailing chain is kept to high order.
TEST(BulletDynamics, Rk4KeepsMomentumOfAFastSpin) {
  RobotModel m = Gadget();
  m.options.integrator = Integrator::kRK4;
  for (double h : {5e-3, 1e-3}) {
    auto sim = MakeBulletSimulator(m, Options(h, false));
    VecX qvel = VecX::Zero(m.nv());
    qvel.segment<3>(3) << 0.3, -0.5, 1.0;
    for (int k = 6; k < m.nv(); ++k) qvel[k] = 0.5 * std::sin(1.0 + k);
    sim->Reset(m.ReferenceQpos(), qvel);
    Vec3 p0, l0;
    Momentum(*sim, &p0, &l0);
    const double e0 = sim->mechanical_energy();
    double worst = 0.0;
    for (int i = 0; i < static_cast<int>(10.0 / h); ++i) {
      ASSERT_EQ(sim->Step(1), StepStatus::kOk);
      Vec3 p, l;
      Momentum(*sim, &p, &l);
      worst = std::max(worst, (l - l0).norm() / l0.norm());
    }
    EXPECT_LT(worst, 1e-5) << "dt " << h;
    EXPECT_NEAR(sim->mechanical_energy(), e0, 1e-4 * std::abs(e0)) << "dt " << h;
    std::printf("RK4 chain, dt %.3f: angular momentum drift %.2e, energy drift %.2e over 10 s\n", h, worst,
                (sim->mechanical_energy() - e0) / e0);
  }
}

// RK4 with contact: a box still comes to rest carrying its weight.
TEST(BulletDynamics, Rk4WithContacts) {
  RobotModel m = FreeBox(Vec3(0.1, 0.1, 0.05), 2.0, 0.1);
  m.options.integrator = Integrator::kRK4;
  auto sim = MakeBulletSimulator(m, Options(0.005, true, true));
  ASSERT_EQ(sim->Step(400), StepStatus::kOk);
  double f = 0.0;
  for (const GroundContact& c : sim->ground_contacts()) f += c.normal_force;
  EXPECT_NEAR(f, 2.0 * 9.81, 0.02);
  EXPECT_NEAR(sim->qpos()[2], 0.05, 1e-3);
}

}  // namespace
}  // namespace rfb::sim
