// The MuJoCo backend against closed-form physics and against its own interface contract.
#ifdef RFB_WITH_MUJOCO  // the whole file asks libmujoco
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "sim/mujoco/mjcf_writer.h"
#include "sim/mujoco/mujoco_simulator.h"
#include "sim/util/error.h"
#include "tests/sim/mujoco_test_models.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

using test::AddBody;
using test::AddGeom;
using test::AddJoint;

SimulatorOptions NoGround() {
  SimulatorOptions o;
  o.ground_plane = false;
  o.timestep = 0.0;  // the model's
  return o;
}

TEST(MujocoSimulator, FreeFallFollowsSemiImplicitEuler) {
  const RobotModel model = test::FreeBox(2.0, Vec3(0.1, 0.1, 0.1), 5.0);
  MujocoSimulator sim(model, NoGround());
  EXPECT_DOUBLE_EQ(sim.timestep(), 0.002);
  const int n = 500;
  ASSERT_EQ(sim.Step(n), StepStatus::kOk);
  // v_{k+1} = v_k - g dt, z_{k+1} = z_k + v_{k+1} dt  =>  z_n = z_0 - g dt^2 n (n+1) / 2
  const double dt = 0.002, g = 9.81;
  EXPECT_NEAR(sim.qpos()[2], 5.0 - g * dt * dt * n * (n + 1) / 2.0, 1e-9);
  EXPECT_NEAR(sim.qvel()[2], -g * dt * n, 1e-9);
  EXPECT_NEAR(sim.time(), n * dt, 1e-12);
  const BodyState s = sim.body_state(1);
  EXPECT_NEAR(s.pos.z(), sim.qpos()[2], 1e-12);
  EXPECT_NEAR(s.lin_vel.z(), sim.qvel()[2], 1e-9);
}

TEST(MujocoSimulator, BoxRestsOnGroundWithItsWeight) {
  const RobotModel model = test::FreeBox(3.0, Vec3(0.2, 0.15, 0.1), 0.1);
  SimulatorOptions options;
  options.timestep = 0.002;
  MujocoSimulator sim(model, options);
  ASSERT_EQ(sim.Step(1000), StepStatus::kOk);
  EXPECT_NEAR(sim.qpos()[2], 0.1, 2e-3);
  double total = 0.0;
  for (const GroundContact& c : sim.ground_contacts()) {
    EXPECT_EQ(c.body, 1);
    EXPECT_NEAR(c.pos.z(), 0.0, 2e-3);
    total += c.normal_force;
  }
  EXPECT_FALSE(sim.ground_contacts().empty());
  EXPECT_NEAR(total, 3.0 * 9.81, 0.02 * 3.0 * 9.81);
}

TEST(MujocoSimulator, NoGroundNoContacts) {
  const RobotModel model = test::FreeBox(3.0, Vec3(0.2, 0.15, 0.1), 0.05);
  MujocoSimulator sim(model, NoGround());
  ASSERT_EQ(sim.Step(50), StepStatus::kOk);
  EXPECT_TRUE(sim.ground_contacts().empty());
  EXPECT_LT(sim.qpos()[2], 0.0);
}

// Stopping distance of a sliding box: v0^2 / (2 mu g), with MuJoCo's friction combination.
double SlidingDistance(double geom_friction, int geom_priority, double ground_friction) {
  RobotModel model = test::FreeBox(1.0, Vec3(0.1, 0.1, 0.05), 0.05);
  model.geoms[0].friction = Vec3(geom_friction, 0.005, 0.0001);
  model.geoms[0].priority = geom_priority;
  SimulatorOptions options;
  options.timestep = 0.001;
  options.ground_friction = ground_friction;
  MujocoSimulator sim(model, options);
  VecX qvel = VecX::Zero(model.nv());
  qvel[0] = 2.0;
  VecX qpos = model.ReferenceQpos();
  qpos[2] = 0.0495;
  sim.Reset(qpos, qvel);
  EXPECT_EQ(sim.Step(3000), StepStatus::kOk);
  EXPECT_NEAR(sim.qvel()[0], 0.0, 1e-3);
  return sim.qpos()[0];
}

TEST(MujocoSimulator, FrictionTakesTheLargerOrThePriorityCoefficient) {
  const double g = 9.81, v0 = 2.0;
  EXPECT_NEAR(SlidingDistance(0.3, 0, 0.5), v0 * v0 / (2 * 0.5 * g), 0.02);  // max(0.3, 0.5)
  EXPECT_NEAR(SlidingDistance(0.5, 0, 0.3), v0 * v0 / (2 * 0.5 * g), 0.02);
  EXPECT_NEAR(SlidingDistance(0.3, 1, 0.5), v0 * v0 / (2 * 0.3 * g), 0.02);  // higher priority wins
}

TEST(MujocoSimulator, ArmatureAddsToTheJointInertia) {
  RobotModel model = test::Pendulum(2.0, 0.5);
  model.joints[0].armature = 0.3;
  SimulatorOptions options = NoGround();
  options.gravity = false;
  MujocoSimulator sim(model, options);
  VecX tau(1);
  tau << 1.5;
  sim.SetJointTorques(tau);
  ASSERT_EQ(sim.Step(1), StepStatus::kOk);
  const double inertia = 2.0 * 0.25 + model.bodies[1].inertial.inertia(1, 1) + 0.3;
  EXPECT_NEAR(sim.qvel()[0], 1.5 / inertia * 0.001, 1e-12);
}

TEST(MujocoSimulator, FrictionlossHoldsAgainstASmallTorque) {
  RobotModel model = test::Pendulum(1.0, 0.3);
  model.joints[0].frictionloss = 0.5;
  SimulatorOptions options = NoGround();
  options.gravity = false;
  MujocoSimulator sim(model, options);
  VecX tau(1);
  tau << 0.3;  // below the Coulomb friction; without it the joint would turn 0.3/I t^2/2 > 1 rad
  sim.SetJointTorques(tau);
  ASSERT_EQ(sim.Step(1000), StepStatus::kOk);
  EXPECT_LT(std::abs(sim.qpos()[0]), 1e-2);  // MuJoCo's friction is soft: it creeps a little
  tau << 1.0;  // above it: accelerates with (1.0 - 0.5) / I
  sim.SetJointTorques(tau);
  ASSERT_EQ(sim.Step(1000), StepStatus::kOk);
  EXPECT_GT(sim.qpos()[0], 0.1);
}

TEST(MujocoSimulator, JointLimitStopsTheJoint) {
  RobotModel model = test::Pendulum(1.0, 0.3);
  model.joints[0].limited = true;
  model.joints[0].range[0] = -0.5;
  model.joints[0].range[1] = 0.5;
  SimulatorOptions options = NoGround();
  options.gravity = false;
  MujocoSimulator sim(model, options);
  VecX tau(1);
  tau << 0.5;
  sim.SetJointTorques(tau);
  ASSERT_EQ(sim.Step(2000), StepStatus::kOk);
  EXPECT_NEAR(sim.qpos()[0], 0.5, 0.02);
}

TEST(MujocoSimulator, PendulumEnergyIsConservedWithRk4AndLostWithDamping) {
  RobotModel model = test::Pendulum(1.0, 0.4);
  model.options.integrator = Integrator::kRK4;
  MujocoSimulator sim(model, NoGround());
  VecX q(1);
  q << 1.0;
  sim.Reset(q, VecX());
  const double e0 = sim.mechanical_energy();
  // Potential about z = 0: the bob hangs at -0.4 cos(1.0).
  EXPECT_NEAR(e0, -1.0 * 9.81 * 0.4 * std::cos(1.0), 1e-9);
  ASSERT_EQ(sim.Step(2000), StepStatus::kOk);
  EXPECT_NEAR(sim.mechanical_energy(), e0, 1e-6);

  model.joints[0].damping = 0.05;
  MujocoSimulator damped(model, NoGround());
  damped.Reset(q, VecX());
  ASSERT_EQ(damped.Step(2000), StepStatus::kOk);
  EXPECT_LT(damped.mechanical_energy(), e0 - 0.05);
}

TEST(MujocoSimulator, BodyVelocitiesAreWorldFrameAtTheBodyOrigin) {
  // A box spinning about a tilted axis, its COM off the body origin, no gravity.
  RobotModel model = test::FreeBox(2.0, Vec3(0.3, 0.1, 0.05), 1.0);
  model.bodies[1].inertial.com = Vec3(0.1, -0.05, 0.02);
  model.bodies[1].quat = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  model.Finalize();
  SimulatorOptions options = NoGround();
  options.gravity = false;
  MujocoSimulator sim(model, options);
  VecX qvel = VecX::Zero(6);
  qvel << 0.2, -0.1, 0.3, 1.0, -2.0, 0.5;  // linear (world), angular (body)
  sim.Reset(model.ReferenceQpos(), qvel);
  ASSERT_EQ(sim.Step(100), StepStatus::kOk);
  const BodyState a = sim.body_state(1);
  const VecX v = sim.qvel();
  EXPECT_TRUE(a.ang_vel.isApprox(a.quat * Vec3(v[3], v[4], v[5]), 1e-12));
  const double dt = sim.timestep();
  ASSERT_EQ(sim.Step(1), StepStatus::kOk);
  const BodyState b = sim.body_state(1);
  // Central difference is not available after one step; the origin's velocity at the midpoint
  // is within O(dt) of the average of the two reported velocities.
  const Vec3 fd = (b.pos - a.pos) / dt;
  EXPECT_LT((fd - 0.5 * (a.lin_vel + b.lin_vel)).norm(), 1e-3);
  // Kinetic energy from the body state: 0.5 m |v_com|^2 + 0.5 w' I w.
  const Vec3 r = b.quat * model.bodies[1].inertial.com;
  const Vec3 v_com = b.lin_vel + b.ang_vel.cross(r);
  const Mat3 I = b.quat.toRotationMatrix() * model.bodies[1].inertial.inertia * b.quat.toRotationMatrix().transpose();
  const double kinetic = 0.5 * 2.0 * v_com.squaredNorm() + 0.5 * b.ang_vel.dot(I * b.ang_vel);
  EXPECT_NEAR(sim.mechanical_energy(), kinetic, 1e-9);
}

TEST(MujocoSimulator, SelfCollisionCanBeSwitchedOff) {
  // Two free boxes (two roots) stacked: the upper one rests on the lower one, or falls through it.
  RobotModel model = test::EmptyModel("stack");
  for (int i = 0; i < 2; ++i) {
    const int b = AddBody(model, "box" + std::to_string(i), 0, Vec3(0, 0, 0.1 + 0.25 * i), 1.0, Vec3(0.1, 0.1, 0.1));
    AddJoint(model, b, JointType::kFree, "free" + std::to_string(i));
    AddGeom(model, b, GeomType::kBox, Vec3(0.1, 0.1, 0.1));
  }
  model.Finalize();
  SimulatorOptions options;
  options.timestep = 0.002;
  MujocoSimulator with(model, options);
  ASSERT_EQ(with.Step(1000), StepStatus::kOk);
  EXPECT_NEAR(with.qpos()[9], 0.3, 5e-3);
  options.self_collision = false;
  MujocoSimulator without(model, options);
  ASSERT_EQ(without.Step(1000), StepStatus::kOk);
  EXPECT_NEAR(without.qpos()[9], 0.1, 5e-3);  // through the other box, onto the ground
  EXPECT_NEAR(without.qpos()[2], 0.1, 5e-3);
}

TEST(MujocoSimulator, MeshGeomRestsOnItsLowestVertex) {
  RobotModel model = test::FreeBox(1.0, Vec3(0.1, 0.1, 0.1), 0.3);
  Mesh cube;
  cube.name = "cube";
  for (int i = 0; i < 8; ++i)
    cube.vertices.emplace_back(i & 1 ? 0.1f : -0.1f, i & 2 ? 0.1f : -0.1f, i & 4 ? 0.15f : -0.05f);
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& f : faces) cube.faces.emplace_back(f[0], f[1], f[2]);
  model.meshes.push_back(cube);
  model.geoms[0].type = GeomType::kMesh;
  model.geoms[0].mesh = 0;
  model.geoms[0].pos = Vec3(0, 0, -0.02);  // the mesh's lowest point is 0.07 below the body
  SimulatorOptions options;
  options.timestep = 0.002;
  MujocoSimulator sim(model, options);
  ASSERT_EQ(sim.document().assets.size(), 1u);
  ASSERT_EQ(sim.Step(1000), StepStatus::kOk);
  EXPECT_NEAR(sim.qpos()[2], 0.07, 2e-3);
}

TEST(MujocoSimulator, FixedBaseWeldsTheRootWhereResetPutsIt) {
  const RobotModel model = test::MiniWalker();
  SimulatorOptions options;
  options.fixed_base = true;
  options.ground_plane = false;
  MujocoSimulator sim(model, options);
  EXPECT_EQ(sim.mj_model()->nq, model.nq() - 7);
  VecX q = model.keyframes[0].qpos;
  q[2] = 1.5;
  q[3] = std::cos(0.2);
  q[6] = std::sin(0.2);  // yaw 0.4 rad
  sim.Reset(q, VecX());
  ASSERT_EQ(sim.Step(200), StepStatus::kOk);
  const VecX now = sim.qpos();
  EXPECT_TRUE(now.head<7>().isApprox(q.head<7>(), 1e-12));
  EXPECT_TRUE(sim.qvel().head<6>().isZero());
  EXPECT_NEAR(sim.body_state(1).pos.z(), 1.5, 1e-12);
  EXPECT_GT(std::abs(now[7] - q[7]) + std::abs(now[8] - q[8]), 1e-3);  // the legs swing under gravity
}

TEST(MujocoSimulator, QposLayoutFollowsTheModelWhateverTheBodyOrder) {
  // Bodies in breadth-first order: world, a, b, a_child, b_child. MuJoCo numbers them depth first.
  RobotModel model = test::EmptyModel("bfs");
  const int a = AddBody(model, "a", 0, Vec3(0, 0.5, 1), 1.0, Vec3::Constant(0.05), Vec3(0, 0, -0.1));
  const int b = AddBody(model, "b", 0, Vec3(0, -0.5, 1), 1.0, Vec3::Constant(0.05), Vec3(0, 0, -0.1));
  const int ac = AddBody(model, "a_child", a, Vec3(0, 0, -0.2), 1.0, Vec3::Constant(0.05), Vec3(0, 0, -0.1));
  const int bc = AddBody(model, "b_child", b, Vec3(0, 0, -0.2), 1.0, Vec3::Constant(0.05), Vec3(0, 0, -0.1));
  for (int body : {a, b, ac, bc}) AddJoint(model, body, JointType::kHinge, model.bodies[body].name + "_j");
  model.Finalize();
  MujocoSimulator sim(model, NoGround());
  const mjModel* m = sim.mj_model();
  for (int jm = 0; jm < m->njnt; ++jm)
    EXPECT_EQ(std::string(m->names + m->name_jntadr[jm]), model.joints[sim.document().joint_of_mj_joint[jm]].name);
  VecX q(4);
  q << 0.1, 0.2, 0.3, 0.4;  // a, b, a_child, b_child in the RobotModel's layout
  sim.Reset(q, VecX());
  EXPECT_EQ(sim.qpos(), q);
  // b_child's orientation is the sum of b's and its own hinge angles (both about y).
  const Quat expected(Eigen::AngleAxisd(0.2 + 0.4, Vec3::UnitY()));
  EXPECT_TRUE(sim.body_state(bc).quat.isApprox(expected, 1e-12));
  EXPECT_TRUE(sim.body_state(ac).quat.isApprox(Quat(Eigen::AngleAxisd(0.4, Vec3::UnitY())), 1e-12));
}

TEST(MujocoSimulator, SaveRestoreReplaysBitForBit) {
  const RobotModel model = test::MiniWalker();
  SimulatorOptions options;
  MujocoSimulator sim(model, options);
  VecX q = model.keyframes[0].qpos;
  q[2] += 0.1;
  sim.Reset(q, VecX());
  VecX tau = VecX::Zero(model.nv());
  tau.tail(6).setConstant(3.0);
  sim.SetJointTorques(tau);
  ASSERT_EQ(sim.Step(150), StepStatus::kOk);  // mid-landing: contacts and warm start matter
  const SimState saved = sim.SaveState();
  ASSERT_EQ(sim.Step(200), StepStatus::kOk);
  const VecX q1 = sim.qpos(), v1 = sim.qvel();
  sim.RestoreState(saved);
  EXPECT_EQ(sim.time(), saved.time);
  ASSERT_EQ(sim.Step(200), StepStatus::kOk);
  EXPECT_EQ(0, std::memcmp(q1.data(), sim.qpos().data(), sizeof(double) * q1.size()));
  EXPECT_EQ(0, std::memcmp(v1.data(), sim.qvel().data(), sizeof(double) * v1.size()));

  MujocoSimulator fresh(model, options);  // and into another instance
  fresh.RestoreState(saved);
  ASSERT_EQ(fresh.Step(200), StepStatus::kOk);
  EXPECT_EQ(0, std::memcmp(q1.data(), fresh.qpos().data(), sizeof(double) * q1.size()));
}

TEST(MujocoSimulator, TwoInstancesAreBitIdentical) {
  const RobotModel model = test::MiniWalker();
  SimulatorOptions options;
  MujocoSimulator a(model, options), b(model, options);
  VecX q = model.keyframes[0].qpos;
  q[2] += 0.2;
  a.Reset(q, VecX());
  b.Reset(q, VecX());
  for (int i = 0; i < 300; ++i) {
    if (i % 7 == 0) (void)a.body_state(3);  // queries must not perturb the rollout
    ASSERT_EQ(a.Step(1), StepStatus::kOk);
    ASSERT_EQ(b.Step(1), StepStatus::kOk);
  }
  EXPECT_EQ(0, std::memcmp(a.qpos().data(), b.qpos().data(), sizeof(double) * model.nq()));
  EXPECT_EQ(0, std::memcmp(a.qvel().data(), b.qvel().data(), sizeof(double) * model.nv()));
}

TEST(MujocoSimulator, NonFiniteAndExplodingStatesEndTheEpisode) {
  const RobotModel model = test::MiniWalker();
  MujocoSimulator sim(model, SimulatorOptions());
  VecX qvel = VecX::Zero(model.nv());
  qvel[7] = std::nan("");
  sim.Reset(model.keyframes[0].qpos, qvel);
  EXPECT_EQ(sim.Step(10), StepStatus::kNonFinite);

  sim.Reset(model.keyframes[0].qpos, VecX());
  VecX tau = VecX::Zero(model.nv());
  tau[6] = 1e9;  // nothing limits this torque: the hip spins up beyond 1e4 rad/s
  sim.SetJointTorques(tau);
  const StepStatus status = sim.Step(100);
  EXPECT_NE(status, StepStatus::kOk) << ToString(status);
}

TEST(MujocoSimulator, RejectsRootForcesAndBadSizes) {
  const RobotModel model = test::MiniWalker();
  MujocoSimulator sim(model, SimulatorOptions());
  VecX tau = VecX::Zero(model.nv());
  tau[2] = 10.0;  // a push on the free joint
  EXPECT_THROW(sim.SetJointTorques(tau), std::invalid_argument);
  EXPECT_THROW(sim.SetJointTorques(VecX::Zero(3)), std::invalid_argument);
  EXPECT_THROW(sim.Reset(VecX::Zero(3), VecX()), std::invalid_argument);
  SimState bad;
  bad.qpos = model.ReferenceQpos();
  bad.qvel = VecX::Zero(model.nv());
  EXPECT_THROW(sim.RestoreState(bad), std::invalid_argument);
}

TEST(MujocoSimulator, MakeSimulatorDispatches) {
  const RobotModel model = test::MiniWalker();
  auto sim = MakeSimulator(Engine::kMuJoCo, model, SimulatorOptions());
  EXPECT_EQ(sim->engine(), Engine::kMuJoCo);
  EXPECT_EQ(ParseEngine("mujoco"), Engine::kMuJoCo);
  EXPECT_EQ(ParseEngine("bullet"), Engine::kBullet);
  EXPECT_THROW(ParseEngine("physx"), InputError);
  EXPECT_STREQ(ToString(Engine::kMuJoCo), "mujoco");
  EXPECT_TRUE(EngineAvailable(Engine::kMuJoCo));
}

TEST(MujocoSimulator, RejectedModelIsAnInputError) {
  RobotModel model = test::FreeBox(1.0, Vec3(0.1, 0.1, 0.1), 1.0);
  model.bodies[1].inertial.inertia(0, 0) = 1e3;  // violates the triangle inequality of inertia
  try {
    MujocoSimulator sim(model, SimulatorOptions());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("MuJoCo 2.2.2 rejected"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfb::sim
#endif  // RFB_WITH_MUJOCO
