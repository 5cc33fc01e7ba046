// sim::Kinematics against hand-computed cases and against libmujoco 2.2.2 (mj_kinematics,
// mj_jac, mj_fullM) on models compiled by MuJoCo itself, so that these tests do not depend on
// the project's importers.
#include "sim/kin/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sim/kin/configuration_sampler.h"
#ifdef RFB_WITH_MUJOCO
#include "sim/mujoco/mujoco_model.h"
#endif
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// world <- base (slide x) <- link (hinge z at the base origin), link COM 1 m along its x axis.
RobotModel SlideHingeModel() {
  RobotModel m;
  m.bodies.resize(3);
  m.bodies[0].name = "world";
  Body& base = m.bodies[1];
  base.name = "base";
  base.parent = 0;
  base.inertial.mass = 2.0;
  base.inertial.inertia = Mat3::Identity() * 0.1;
  Body& link = m.bodies[2];
  link.name = "link";
  link.parent = 1;
  link.pos = Vec3(0, 0, 0.5);
  link.inertial.mass = 3.0;
  link.inertial.com = Vec3(1, 0, 0);
  link.inertial.inertia = Vec3(0.01, 0.02, 0.03).asDiagonal();
  m.joints.resize(2);
  m.joints[0].name = "slide";
  m.joints[0].type = JointType::kSlide;
  m.joints[0].axis = Vec3::UnitX();
  m.joints[0].body = 1;
  m.joints[0].armature = 0.5;
  m.joints[1].name = "hinge";
  m.joints[1].type = JointType::kHinge;
  m.joints[1].axis = Vec3::UnitZ();
  m.joints[1].body = 2;
  m.joints[1].armature = 0.25;
  base.joints = {0};
  link.joints = {1};
  Site tip;
  tip.name = "tip";
  tip.body = 2;
  tip.pos = Vec3(2, 0, 0);
  m.sites.push_back(tip);
  link.sites = {0};
  m.Finalize();
  return m;
}

TEST(KinKinematics, HandComputedSlideHinge) {
  const RobotModel model = SlideHingeModel();
  Kinematics kin(model);
  VecX q(2);
  q << 0.3, kPi / 2;
  kin.ComputeForward(q);
  EXPECT_TRUE(kin.body_position(2).isApprox(Vec3(0.3, 0, 0.5), 1e-15));
  EXPECT_TRUE(kin.body_com(2).isApprox(Vec3(0.3, 1, 0.5), 1e-15));
  EXPECT_TRUE(kin.site_position(0).isApprox(Vec3(0.3, 2, 0.5), 1e-15));
  EXPECT_NEAR(kin.total_mass(), 5.0, 1e-15);
  EXPECT_TRUE(kin.CenterOfMass().isApprox(Vec3(0.3, 0.6, 0.3), 1e-15));

  Matrix3X jacp(3, 2), jacr(3, 2);
  kin.SiteJacobian(0, &jacp, &jacr);
  // Slide moves the tip along x; the hinge (z) moves the tip at (0, 2) from its axis along -x.
  Matrix3X expected_p(3, 2), expected_r(3, 2);
  expected_p << 1, -2, 0, 0, 0, 0;
  expected_r << 0, 0, 0, 0, 0, 1;
  EXPECT_TRUE(jacp.isApprox(expected_p, 1e-14)) << jacp;
  EXPECT_TRUE(jacr.isApprox(expected_r, 1e-14)) << jacr;

  // M = [m_total + a0, -m_link * r_y ; sym, I_zz + m_link * r^2 + a1] with the COM at (0, 1).
  MatX M;
  kin.ComputeMassMatrix(&M);
  MatX expected(2, 2);
  expected << 5.0 + 0.5, -3.0, -3.0, 0.03 + 3.0 + 0.25;
  EXPECT_TRUE(M.isApprox(expected, 1e-14)) << M;
}

TEST(KinKinematics, FreeJointUsesWorldLinearAndBodyAngularVelocity) {
  RobotModel m;
  m.bodies.resize(2);
  m.bodies[0].name = "world";
  m.bodies[1].name = "box";
  m.bodies[1].parent = 0;
  m.bodies[1].pos = Vec3(0, 0, 1);
  m.bodies[1].inertial.mass = 1.0;
  m.bodies[1].inertial.inertia = Mat3::Identity();
  m.joints.resize(1);
  m.joints[0].type = JointType::kFree;
  m.joints[0].body = 1;
  m.bodies[1].joints = {0};
  m.Finalize();
  Kinematics kin(m);
  VecX q(7);
  // Rotated 90 degrees about world z.
  q << 1, 2, 3, std::cos(kPi / 4), 0, 0, std::sin(kPi / 4);
  kin.ComputeForward(q);
  EXPECT_TRUE(kin.body_position(1).isApprox(Vec3(1, 2, 3)));
  Matrix3X jacp(3, 6), jacr(3, 6);
  kin.PointJacobian(1, Vec3(2, 2, 3), &jacp, &jacr);  // a point 1 m along world x
  EXPECT_TRUE(jacp.leftCols<3>().isApprox(Mat3::Identity()));
  // Angular dofs are the body axes: body x = world y, body y = world -x, body z = world z.
  Mat3 body_axes;
  body_axes << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_TRUE(jacr.rightCols<3>().isApprox(body_axes, 1e-15));
  // Rotation about body y (= world -x) does not move a point on the world x axis through the
  // origin; rotation about body x (world y) moves it along -z; about z (world z) along +y.
  Matrix3X expected_rot(3, 3);
  expected_rot << 0, 0, 0, 0, 0, 1, -1, 0, 0;
  EXPECT_TRUE(jacp.rightCols<3>().isApprox(expected_rot, 1e-15)) << jacp;
}

#ifdef RFB_WITH_MUJOCO
// Maximum absolute difference between our results and libmujoco's at random configurations.
struct MujocoComparison {
  double body_position = 0, body_rotation = 0, site_position = 0, com = 0;
  double jacobian = 0, mass_matrix = 0;
};

MujocoComparison CompareWithMujoco(const mjModel& mj, int configurations) {
  const RobotModel model = RobotModelFromMujoco(mj);
  Kinematics kin(model);
  MjDataPtr data(mj_makeData(&mj));
  ConfigurationSampler sampler(model, 7);
  MujocoComparison worst;
  const int nv = mj.nv;
  std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv), full(nv * nv);
  Matrix3X our_jacp(3, nv), our_jacr(3, nv);
  MatX our_mass;
  for (int c = 0; c < configurations; ++c) {
    const VecX q = sampler.Sample();
    for (int i = 0; i < mj.nq; ++i) data->qpos[i] = q[i];
    mj_kinematics(&mj, data.get());
    mj_comPos(&mj, data.get());
    mj_crb(&mj, data.get());
    kin.ComputeForward(q);
    for (int b = 0; b < mj.nbody; ++b) {
      const Vec3 mj_pos(data->xpos[3 * b], data->xpos[3 * b + 1], data->xpos[3 * b + 2]);
      worst.body_position = std::max(worst.body_position, (kin.body_position(b) - mj_pos).norm());
      Mat3 mj_rot = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->xmat + 9 * b);
      worst.body_rotation = std::max(worst.body_rotation, (kin.body_rotation(b) - mj_rot).cwiseAbs().maxCoeff());
      mj_jacBodyCom(&mj, data.get(), jacp.data(), jacr.data(), b);
      kin.BodyComJacobian(b, &our_jacp, &our_jacr);
      for (int r = 0; r < 3; ++r)
        for (int d = 0; d < nv; ++d) {
          worst.jacobian = std::max(worst.jacobian, std::abs(our_jacp(r, d) - jacp[r * nv + d]));
          worst.jacobian = std::max(worst.jacobian, std::abs(our_jacr(r, d) - jacr[r * nv + d]));
        }
    }
    for (int s = 0; s < mj.nsite; ++s) {
      const Vec3 mj_pos(data->site_xpos[3 * s], data->site_xpos[3 * s + 1], data->site_xpos[3 * s + 2]);
      worst.site_position = std::max(worst.site_position, (kin.site_position(s) - mj_pos).norm());
    }
    const Vec3 mj_com(data->subtree_com[0], data->subtree_com[1], data->subtree_com[2]);
    worst.com = std::max(worst.com, (kin.CenterOfMass() - mj_com).norm());
    mj_fullM(&mj, full.data(), data->qM);
    kin.ComputeMassMatrix(&our_mass);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j)
        worst.mass_matrix = std::max(worst.mass_matrix, std::abs(our_mass(i, j) - full[i * nv + j]));
  }
  return worst;
}

void ExpectMatchesMujoco(const mjModel& mj) {
  const MujocoComparison worst = CompareWithMujoco(mj, 100);
  std::printf("max |difference| over 100 configurations: body pos %.3g m, body rot %.3g, site pos %.3g m, "
              "com %.3g m, jacobian %.3g, mass matrix %.3g\n",
              worst.body_position, worst.body_rotation, worst.site_position, worst.com, worst.jacobian,
              worst.mass_matrix);
  EXPECT_LT(worst.body_position, 1e-12);
  EXPECT_LT(worst.body_rotation, 1e-12);
  EXPECT_LT(worst.site_position, 1e-12);
  EXPECT_LT(worst.com, 1e-12);
  EXPECT_LT(worst.jacobian, 1e-12);
  EXPECT_LT(worst.mass_matrix, 1e-10);
}

// Hinges with offset anchors, several joints in one body, a ball joint, a slide, a non-zero ref,
// sites and armature: the cases the G1 files do not exercise.
constexpr const char* kMixedJointsXml = R"(
<mujoco>
  <compiler angle="radian"/>
  <worldbody>
    <body name="root" pos="0.1 0.2 1" quat="0.9 0.1 0.3 0.2">
      <freejoint/>
      <geom type="box" size="0.1 0.2 0.3" mass="4"/>
      <body name="a" pos="0.3 0 0" euler="0.2 0.4 0.1">
        <joint name="a1" type="hinge" axis="0 1 1" pos="0.05 0 0" ref="0.3" armature="0.02"/>
        <joint name="a2" type="hinge" axis="1 0 0" pos="0 0.1 0" armature="0.01"/>
        <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.05"/>
        <site name="a_tip" pos="0.4 0 0" quat="0.7 0.7 0 0"/>
        <body name="b" pos="0.4 0 0">
          <joint name="b_ball" type="ball" pos="0 0 0.02" armature="0.005"/>
          <geom type="ellipsoid" size="0.1 0.05 0.2" pos="0 0.1 0"/>
          <body name="c" pos="0 0.2 0">
            <joint name="c_slide" type="slide" axis="0.2 1 0" ref="0.1"/>
            <joint name="c_hinge" type="hinge" axis="0 0 1" pos="0.1 0 0"/>
            <geom type="sphere" size="0.07" pos="0.1 0.1 0"/>
            <site name="c_site" pos="0.2 0 0.1"/>
          </body>
        </body>
      </body>
      <body name="fixed" pos="0 0 -0.3">
        <geom type="cylinder" size="0.05 0.1" pos="0.02 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>)";

TEST(KinKinematics, MatchesMujocoOnMixedJoints) {
  MjModelPtr mj = CompileMujocoText(kMixedJointsXml, "mixed_joints.xml");
  ASSERT_EQ(mj->nv, 6 + 2 + 3 + 2);
  ExpectMatchesMujoco(*mj);
}

TEST(KinKinematics, MatchesMujocoOnHumanoid) {
  const std::string path = "/usr/share/mujoco/model/humanoid/humanoid.xml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not installed (libmujoco-samples)";
  MjModelPtr mj = CompileMujocoFile(path);
  ExpectMatchesMujoco(*mj);
}

TEST(KinKinematics, MatchesMujocoOnG1Urdf) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof_rev_1_0.urdf");
  MjModelPtr mj = CompileMujocoFile(path);
  ASSERT_EQ(mj->nbody, 30);
  ExpectMatchesMujoco(*mj);
}

TEST(KinKinematics, MatchesMujocoOnG1Mjlab) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  MjModelPtr mj = CompileMujocoText(MakeMujoco222Compatible(path));
  ASSERT_EQ(mj->nq, 36);
  ExpectMatchesMujoco(*mj);
}
#endif  // RFB_WITH_MUJOCO

TEST(KinKinematics, SamplerIsDeterministicAndInRange) {
  const RobotModel model = SlideHingeModel();
  ConfigurationSampler a(model, 42), b(model, 42), c(model, 43);
  const VecX qa = a.Sample(), qb = b.Sample(), qc = c.Sample();
  EXPECT_EQ(qa, qb);
  EXPECT_NE(qa, qc);
  RobotModel limited = model;
  limited.joints[1].limited = true;
  limited.joints[1].range[0] = -0.1;
  limited.joints[1].range[1] = 0.2;
  ConfigurationSampler sampler(limited, 1);
  for (int i = 0; i < 200; ++i) {
    const VecX q = sampler.Sample();
    EXPECT_GE(q[1], -0.1);
    EXPECT_LE(q[1], 0.2);
  }
}

}  // namespace
}  // namespace rfb::sim
