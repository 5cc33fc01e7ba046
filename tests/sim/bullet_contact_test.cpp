// Bullet backend: contacts, friction, collision filtering, joint limits.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/bullet/bullet_simulator.h"
#include "tests/sim/bullet_test_models.h"

namespace rfb::sim {
namespace {

using namespace test_models;

SimulatorOptions Options(double dt, bool ground = true) {
  SimulatorOptions o;
  o.timestep = dt;
  o.ground_plane = ground;
  return o;
}

double TotalNormalForce(const Simulator& sim) {
  double f = 0.0;
  for (const GroundContact& c : sim.ground_contacts()) f += c.normal_force;
  return f;
}

TEST(BulletContact, BoxRestsWithItsWeightAsNormalForce) {
  const Vec3 half(0.1, 0.15, 0.05);
  const double mass = 2.5;
  const RobotModel m = FreeBox(half, mass, 0.06);
  auto sim = MakeBulletSimulator(m, Options(0.005));
  ASSERT_EQ(sim->Step(400), StepStatus::kOk);
  const double g = -m.options.gravity.z();
  EXPECT_NEAR(TotalNormalForce(*sim), mass * g, 1e-3 * mass * g);
  EXPECT_NEAR(sim->qpos()[2], half.z(), 1e-3);
  EXPECT_LT(sim->qvel().norm(), 1e-4);  // at rest (20 solver sweeps leave ~5e-6 m/s)
  const auto contacts = sim->ground_contacts();
  EXPECT_EQ(contacts.size(), 4u);  // the four bottom corners
  for (const GroundContact& c : contacts) {
    EXPECT_EQ(c.body, 1);
    EXPECT_NEAR(c.pos.z(), 0.0, 1e-3);
  }
}

// Each primitive comes to rest on the ground at its own height.
TEST(BulletContact, PrimitivesRestAtTheirHeight) {
  struct Case {
    GeomType type;
    Vec3 size;
    Quat quat;
    double rest_z;
  };
  const Quat lying(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitX()));
  const std::vector<Case> cases = {
      {GeomType::kSphere, Vec3(0.07, 0, 0), Quat::Identity(), 0.07},
      {GeomType::kCapsule, Vec3(0.03, 0.1, 0), lying, 0.03},        // lying on its side
      {GeomType::kCylinder, Vec3(0.05, 0.08, 0), Quat::Identity(), 0.08},  // standing
      {GeomType::kCylinder, Vec3(0.05, 0.08, 0), lying, 0.05},      // lying
      {GeomType::kEllipsoid, Vec3(0.1, 0.06, 0.04), Quat::Identity(), 0.04},
      {GeomType::kMesh, Vec3::Zero(), Quat::Identity(), 0.05},
  };
  for (const Case& c : cases) {
    RobotModel m;
    const int b = AddBody(m, "thing", 0, Vec3(0, 0, c.rest_z + 0.02), 1.0, Vec3::Zero(), Mat3::Identity() * 2e-3);
    AddJoint(m, b, JointType::kFree);
    const int g = AddGeom(m, b, c.type, c.size, Vec3::Zero(), c.quat);
    if (c.type == GeomType::kMesh) {  // a 0.1 m cube as a mesh, 8 vertices
      Mesh mesh;
      mesh.name = "cube";
      for (int i = 0; i < 8; ++i)
        mesh.vertices.emplace_back((i & 1) ? 0.05f : -0.05f, (i & 2) ? 0.05f : -0.05f, (i & 4) ? 0.05f : -0.05f);
      m.meshes.push_back(mesh);
      m.geoms[g].mesh = 0;
    }
    m.Finalize();
    auto sim = MakeBulletSimulator(m, Options(0.002));
    ASSERT_EQ(sim->Step(1000), StepStatus::kOk) << ToString(c.type);
    EXPECT_NEAR(sim->qpos()[2], c.rest_z, 1.5e-3) << ToString(c.type);
    EXPECT_NEAR(TotalNormalForce(*sim), 9.81, 0.01) << ToString(c.type);
    EXPECT_LT(sim->qvel().norm(), 1e-3) << ToString(c.type);
  }
}

// A box on a plane tilted by theta: with mu > tan(theta) it sticks; below, it slides with
// acceleration g (sin(theta) - mu cos(theta)). MuJoCo combines the two geoms' friction by the
// maximum, so a slippery box on a rough slope sticks (Bullet's product would let it slide).
TEST(BulletContact, BoxOnASlopeSticksOrSlidesPerFriction) {
  const double theta = 0.35;  // tan = 0.365
  const Quat tilt(Eigen::AngleAxisd(theta, Vec3::UnitY()));
  struct Case {
    double box_mu, slope_mu;
    bool sticks;
  };
  for (const Case& c : {Case{0.5, 0.1, true}, Case{0.2, 0.2, false}, Case{0.1, 0.6, true}}) {
    RobotModel m;
    AddBody(m, "unused", 0, Vec3::Zero(), 0.0);  // a world-welded body is allowed
    const Vec3 half(0.1, 0.1, 0.05);
    const Vec3 start = tilt * Vec3(0, 0, half.z());
    const int b = AddBody(m, "box", 0, start, 1.0, Vec3::Zero(), BoxInertia(1.0, half), tilt);
    AddJoint(m, b, JointType::kFree);
    AddGeom(m, b, GeomType::kBox, half, Vec3::Zero(), Quat::Identity(), c.box_mu);
    AddGeom(m, 0, GeomType::kPlane, Vec3(5, 5, 0.1), Vec3::Zero(), tilt, c.slope_mu);
    m.Finalize();
    auto sim = MakeBulletSimulator(m, Options(0.002, /*ground=*/false));
    ASSERT_EQ(sim->Step(100), StepStatus::kOk);  // settle into contact
    const Vec3 down_slope = tilt * Vec3(1, 0, 0);  // the tilted plane's x axis points downhill
    const double x0 = sim->qpos().head<3>().dot(down_slope);
    const double v0 = sim->qvel().head<3>().dot(down_slope);
    const double t = 0.5;
    ASSERT_EQ(sim->Step(static_cast<int>(t / 0.002)), StepStatus::kOk);
    const double x1 = sim->qpos().head<3>().dot(down_slope);
    const double mu = std::max(c.box_mu, c.slope_mu);
    if (c.sticks) {
      EXPECT_LT(std::abs(x1 - x0), 1e-4) << "mu " << mu;
    } else {
      const double a = 9.81 * (std::sin(theta) - mu * std::cos(theta));
      EXPECT_NEAR(x1 - x0, v0 * t + 0.5 * a * t * t, 0.01 * (0.5 * a * t * t)) << "mu " << mu;
    }
  }
}

// Priority: the higher-priority geom's friction is used, whatever the other side says.
TEST(BulletContact, PriorityDecidesFriction) {
  const double theta = 0.35;
  const Quat tilt(Eigen::AngleAxisd(theta, Vec3::UnitY()));
  RobotModel m;
  const Vec3 half(0.1, 0.1, 0.05);
  const int b = AddBody(m, "box", 0, tilt * Vec3(0, 0, half.z()), 1.0, Vec3::Zero(), BoxInertia(1.0, half), tilt);
  AddJoint(m, b, JointType::kFree);
  const int g = AddGeom(m, b, GeomType::kBox, half, Vec3::Zero(), Quat::Identity(), 0.1);
  m.geoms[g].priority = 1;  // slippery, and it wins over the rough slope
  AddGeom(m, 0, GeomType::kPlane, Vec3(5, 5, 0.1), Vec3::Zero(), tilt, 0.9);
  m.Finalize();
  auto sim = MakeBulletSimulator(m, Options(0.002, false));
  ASSERT_EQ(sim->Step(300), StepStatus::kOk);
  EXPECT_GT(sim->qvel().head<3>().norm(), 0.3);  // sliding
}

TEST(BulletContact, ContypeAndConaffinityFilterContacts) {
  // contype 2 / conaffinity 2 against the ground's 1/1: (2 & 1) || (1 & 2) = 0, no contact.
  RobotModel m = FreeBox(Vec3(0.05, 0.05, 0.05), 1.0, 0.2);
  m.geoms[0].contype = 2;
  m.geoms[0].conaffinity = 2;
  auto sim = MakeBulletSimulator(m, Options(0.005));
  ASSERT_EQ(sim->Step(200), StepStatus::kOk);
  EXPECT_LT(sim->qpos()[2], -0.5);  // fell through
  // contype 2 / conaffinity 1 collides: (1 & 1) = 1.
  m.geoms[0].conaffinity = 1;
  sim = MakeBulletSimulator(m, Options(0.005));
  ASSERT_EQ(sim->Step(200), StepStatus::kOk);
  EXPECT_NEAR(sim->qpos()[2], 0.05, 1e-3);
}

// MuJoCo never lets a body touch its parent; it lets it touch its grandparent.
TEST(BulletContact, SelfCollisionSkipsParentChildPairs) {
  RobotModel m;
  const int base = AddBody(m, "base", 0, Vec3(0, 0, 1), 1.0);
  AddJoint(m, base, JointType::kFree);  // a jointless base would be welded to the world: weld 0 is not filtered
  // arm hangs from the base; both have spheres that overlap: the parent-child pair must not push.
  const int arm = AddBody(m, "arm", base, Vec3(0, 0, -0.05), 0.5, Vec3(0, 0, -0.05));
  AddJoint(m, arm, JointType::kHinge, Vec3::UnitY());
  AddGeom(m, base, GeomType::kSphere, Vec3(0.05, 0, 0));
  AddGeom(m, arm, GeomType::kSphere, Vec3(0.05, 0, 0), Vec3(0, 0, -0.02));
  m.Finalize();
  SimulatorOptions o = Options(0.005, false);
  o.gravity = false;
  auto sim = MakeBulletSimulator(m, o);
  ASSERT_EQ(sim->Step(100), StepStatus::kOk);
  EXPECT_LT(sim->qvel().norm(), 1e-9);  // nothing pushed the overlapping pair apart
}

// A pendulum released against its lower limit stops there, under gravity.
TEST(BulletContact, JointLimitsHold) {
  RobotModel m;
  const int b = AddBody(m, "bob", 0, Vec3::Zero(), 1.0, Vec3(0.5, 0, 0), Mat3::Identity() * 1e-3);
  const int j = AddJoint(m, b, JointType::kHinge, Vec3::UnitY());
  m.joints[j].limited = true;
  m.joints[j].range[0] = -0.3;
  m.joints[j].range[1] = 0.4;
  m.joints[j].armature = 0.01;
  m.Finalize();
  // Gravity pulls the bob (at +x) down: positive rotation about y. It swings to the upper limit.
  auto sim = MakeBulletSimulator(m, Options(0.005, false));
  double highest = -1.0;
  for (int i = 0; i < 600; ++i) {
    ASSERT_EQ(sim->Step(1), StepStatus::kOk);
    highest = std::max(highest, sim->qpos()[0]);
  }
  EXPECT_LT(highest, 0.4 + 2e-3);
  EXPECT_NEAR(sim->qpos()[0], 0.4, 1e-3);
  // Driven hard the other way, it stops at the lower limit.
  VecX tau(1);
  tau << -50.0;
  sim->SetJointTorques(tau);
  double lowest = 1.0;
  for (int i = 0; i < 600; ++i) {
    ASSERT_EQ(sim->Step(1), StepStatus::kOk);
    lowest = std::min(lowest, sim->qpos()[0]);
  }
  EXPECT_GT(lowest, -0.3 - 5e-3);
  EXPECT_NEAR(sim->qpos()[0], -0.3, 1e-3);
}

}  // namespace
}  // namespace rfb::sim
