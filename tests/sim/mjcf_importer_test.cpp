// The MJCF importer: defaults, orientations, fromto, inertia from geoms, joints, actuators,
// keyframes, includes and warnings, against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

RobotModel Parse(const std::string& xml) { return ParseMjcfString(xml, test::TempDir() + "/model.xml"); }

// A body with one geom, so that a joint may move it.
std::string Wrap(const std::string& worldbody, const std::string& extra = "") {
  return "<mujoco>" + extra + "<worldbody>" + worldbody + "</worldbody></mujoco>";
}

double QuatDistance(const Quat& a, const Quat& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

Quat AxisAngle(const Vec3& axis, double angle) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }

TEST(MjcfDefaults, NestedClassesInheritAndElementsOverride) {
  const RobotModel m = Parse(R"(<mujoco>
    <default>
      <joint damping="1" armature="0.1"/>
      <geom type="box" size="0.1 0.2 0.3" friction="0.5"/>
      <default class="a">
        <default class="b"><joint frictionloss="3"/></default>
        <joint damping="2"/>
        <geom friction="0.9 0.01"/>
      </default>
    </default>
    <worldbody>
      <body name="body">
        <joint name="main"/>
        <joint name="in_a" class="a"/>
        <joint name="in_b" class="b" damping="7"/>
        <geom name="g_main"/>
        <geom name="g_b" class="b" size="0.4"/>
      </body>
    </worldbody></mujoco>)");
  const Joint& main = m.joints[m.FindJoint("main")];
  EXPECT_DOUBLE_EQ(main.damping, 1);
  EXPECT_DOUBLE_EQ(main.armature, 0.1);
  const Joint& in_a = m.joints[m.FindJoint("in_a")];
  EXPECT_DOUBLE_EQ(in_a.damping, 2);
  EXPECT_DOUBLE_EQ(in_a.armature, 0.1);
  // b is nested in a: it sees a's own defaults even though they come after it in the file.
  const Joint& in_b = m.joints[m.FindJoint("in_b")];
  EXPECT_DOUBLE_EQ(in_b.damping, 7);
  EXPECT_DOUBLE_EQ(in_b.frictionloss, 3);
  const Geom& g_main = m.geoms[m.FindGeom("g_main")];
  EXPECT_EQ(g_main.type, GeomType::kBox);
  EXPECT_DOUBLE_EQ(g_main.friction[0], 0.5);
  EXPECT_DOUBLE_EQ(g_main.friction[1], 0.005);  // MuJoCo's default, not given
  const Geom& g_b = m.geoms[m.FindGeom("g_b")];
  EXPECT_DOUBLE_EQ(g_b.friction[0], 0.9);
  EXPECT_DOUBLE_EQ(g_b.friction[1], 0.01);
  EXPECT_DOUBLE_EQ(g_b.friction[2], 0.0001);
  // size="0.4" overrides only the first number (MuJoCo's rule for size).
  EXPECT_EQ(g_b.size, Vec3(0.4, 0.2, 0.3));
}

TEST(MjcfDefaults, ChildclassAppliesToTheBodyAndItsDescendants) {
  const RobotModel m = Parse(R"(<mujoco>
    <default>
      <default class="leg"><joint damping="5"/><geom type="capsule" size="0.05 0.2"/></default>
      <default class="arm"><joint damping="9"/></default>
    </default>
    <worldbody>
      <body name="hip" childclass="leg">
        <joint name="hip"/>
        <geom name="thigh"/>
        <body name="knee" pos="0 0 -0.4">
          <joint name="knee"/>
          <joint name="knee_arm" class="arm"/>
          <geom name="shin" type="sphere" size="0.1"/>
          <body name="elbow" childclass="arm"><joint name="elbow"/><geom size="0.1"/></body>
        </body>
      </body>
      <body name="free"><joint name="plain"/><geom size="0.1"/></body>
    </worldbody></mujoco>)");
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("hip")].damping, 5);
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("knee")].damping, 5);
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("knee_arm")].damping, 9);
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("elbow")].damping, 9);
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("plain")].damping, 0);
  EXPECT_EQ(m.geoms[m.FindGeom("thigh")].type, GeomType::kCapsule);
  EXPECT_EQ(m.geoms[m.FindGeom("shin")].type, GeomType::kSphere);
}

TEST(MjcfOrientation, EulerInDegreesRadiansAndBothSequences) {
  // Default unit is degrees; eulerseq lower case = moving axes, upper case = fixed axes.
  const RobotModel deg = Parse(Wrap(R"(<body name="b" euler="90 45 0"><geom size="1"/></body>)"));
  const Quat intrinsic = AxisAngle(Vec3::UnitX(), kPi / 2) * AxisAngle(Vec3::UnitY(), kPi / 4);
  EXPECT_LT(QuatDistance(deg.bodies[1].quat, intrinsic), 1e-15);

  const RobotModel rad = Parse(Wrap(R"(<body name="b" euler="1.5707963267948966 0.7853981633974483 0"><geom size="1"/></body>)",
                                    R"(<compiler angle="radian"/>)"));
  EXPECT_LT(QuatDistance(rad.bodies[1].quat, intrinsic), 1e-15);

  const RobotModel fixed = Parse(Wrap(R"(<body name="b" euler="90 45 0"><geom size="1"/></body>)",
                                      R"(<compiler eulerseq="XYZ"/>)"));
  const Quat extrinsic = AxisAngle(Vec3::UnitY(), kPi / 4) * AxisAngle(Vec3::UnitX(), kPi / 2);
  EXPECT_LT(QuatDistance(fixed.bodies[1].quat, extrinsic), 1e-15);
  EXPECT_GT(QuatDistance(fixed.bodies[1].quat, intrinsic), 0.1);

  const RobotModel zyx = Parse(Wrap(R"(<body name="b" euler="30 20 10"><geom size="1"/></body>)",
                                    R"(<compiler eulerseq="zyx"/>)"));
  const Quat expected = AxisAngle(Vec3::UnitZ(), 30 * kDeg) * AxisAngle(Vec3::UnitY(), 20 * kDeg) *
                        AxisAngle(Vec3::UnitX(), 10 * kDeg);
  EXPECT_LT(QuatDistance(zyx.bodies[1].quat, expected), 1e-15);
}

TEST(MjcfOrientation, AlternativesAndQuaternionNormalisation) {
  const RobotModel m = Parse(Wrap(R"(
      <body name="quat" quat="2 0 0 2"><geom size="1"/></body>
      <body name="axisangle" axisangle="0 0 2 90"><geom size="1"/></body>
      <body name="xyaxes" xyaxes="0 1 0 -1 0 0"><geom size="1"/></body>
      <body name="zaxis" zaxis="1 0 0"><geom size="1"/></body>)"));
  const Quat z90 = AxisAngle(Vec3::UnitZ(), kPi / 2);
  EXPECT_LT(QuatDistance(m.bodies[m.FindBody("quat")].quat, z90), 1e-15);
  EXPECT_LT(QuatDistance(m.bodies[m.FindBody("axisangle")].quat, z90), 1e-15);
  EXPECT_LT(QuatDistance(m.bodies[m.FindBody("xyaxes")].quat, z90), 1e-15);
  // zaxis: the shortest rotation taking +z to +x.
  EXPECT_LT((m.bodies[m.FindBody("zaxis")].quat * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-15);
  EXPECT_LT(QuatDistance(m.bodies[m.FindBody("zaxis")].quat, AxisAngle(Vec3::UnitY(), kPi / 2)), 1e-15);
  EXPECT_THROW(Parse(Wrap(R"(<body quat="1 0 0 0" euler="0 0 1"><geom size="1"/></body>)")), InputError);
}

TEST(MjcfGeom, FromtoGivesPositionOrientationAndHalfLength) {
  const RobotModel m = Parse(Wrap(R"(<body name="b">
      <geom name="down" type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04"/>
      <geom name="along_x" type="cylinder" fromto="0.1 0 0 0.5 0 0" size="0.02"/>
      <geom name="box" type="box" fromto="0 0 0 0 0.2 0" size="0.03"/>
      <geom name="ell" type="ellipsoid" fromto="0 0 0 0 0 0.1" size="0.01 9 9"/></body>)"));
  const Geom& down = m.geoms[m.FindGeom("down")];
  EXPECT_LT((down.pos - Vec3(0, 0, -0.15)).norm(), 1e-16);
  EXPECT_LT((down.size - Vec3(0.04, 0.15, 0)).norm(), 1e-16);
  // The geom's z axis points from the second point to the first (MuJoCo's convention).
  EXPECT_LT((down.quat * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 1e-15);
  const Geom& x = m.geoms[m.FindGeom("along_x")];
  EXPECT_LT((x.pos - Vec3(0.3, 0, 0)).norm(), 1e-16);
  EXPECT_NEAR(x.size[1], 0.2, 1e-16);
  EXPECT_LT((x.quat * Vec3::UnitZ() + Vec3::UnitX()).norm(), 1e-15);
  // Boxes and ellipsoids: (radius, radius, half length).
  EXPECT_LT((m.geoms[m.FindGeom("box")].size - Vec3(0.03, 0.03, 0.1)).norm(), 1e-16);
  EXPECT_LT((m.geoms[m.FindGeom("ell")].size - Vec3(0.01, 0.01, 0.05)).norm(), 1e-16);
  EXPECT_THROW(Parse(Wrap(R"(<body><geom type="sphere" fromto="0 0 0 0 0 1" size="0.1"/></body>)")), InputError);
  EXPECT_THROW(Parse(Wrap(R"(<body><geom type="capsule" pos="1 0 0" fromto="0 0 0 0 0 1" size="0.1"/></body>)")), InputError);
}

TEST(MjcfInertia, FromGeomsMatchesHandComputedValues) {
  // A sphere at the origin and a box off to the side, different densities.
  const RobotModel m = Parse(Wrap(R"(<body name="b"><joint axis="0 1 0"/>
      <geom type="sphere" size="0.1" density="1000"/>
      <geom type="box" size="0.1 0.2 0.3" pos="0.5 0 0" density="500"/></body>)"));
  const double ms = 1000 * 4.0 / 3.0 * kPi * 0.001, mb = 500 * 8 * 0.1 * 0.2 * 0.3;
  const Inertial& in = m.bodies[1].inertial;
  EXPECT_NEAR(in.mass, ms + mb, 1e-12);
  const double cx = mb * 0.5 / (ms + mb);
  EXPECT_LT((in.com - Vec3(cx, 0, 0)).norm(), 1e-15);
  const double is = 0.4 * ms * 0.01;
  Mat3 expected = Mat3::Zero();
  expected(0, 0) = is + mb / 3 * (0.04 + 0.09);
  expected(1, 1) = is + mb / 3 * (0.01 + 0.09) + ms * cx * cx + mb * (0.5 - cx) * (0.5 - cx);
  expected(2, 2) = is + mb / 3 * (0.01 + 0.04) + ms * cx * cx + mb * (0.5 - cx) * (0.5 - cx);
  EXPECT_LT((in.inertia - expected).norm() / expected.norm(), 1e-14);
}

TEST(MjcfInertia, CapsuleCylinderEllipsoidAndExplicitMass) {
  const double r = 0.05, h = 0.1, rho = 800;
  const RobotModel m = Parse(Wrap(R"(
      <body name="capsule"><joint/><geom type="capsule" size="0.05 0.1" density="800"/></body>
      <body name="cylinder"><joint/><geom type="cylinder" size="0.05 0.1" mass="2"/></body>
      <body name="ellipsoid"><joint/><geom type="ellipsoid" size="0.1 0.2 0.3" density="100"/></body>)"));
  // Capsule: a cylinder of height 2h and two hemispherical caps.
  const double H = 2 * h, mc = rho * kPi * r * r * H, mcaps = rho * 4.0 / 3.0 * kPi * r * r * r;
  const Inertial& cap = m.bodies[m.FindBody("capsule")].inertial;
  EXPECT_NEAR(cap.mass, mc + mcaps, 1e-12);
  const double ixx = mc * (3 * r * r + H * H) / 12 + mcaps * (0.4 * r * r + 0.375 * H * r + 0.25 * H * H);
  const double izz = mc * r * r / 2 + 0.4 * mcaps * r * r;
  EXPECT_NEAR(cap.inertia(0, 0), ixx, 1e-15);
  EXPECT_NEAR(cap.inertia(1, 1), ixx, 1e-15);
  EXPECT_NEAR(cap.inertia(2, 2), izz, 1e-15);
  // Given mass wins over density.
  const Inertial& cyl = m.bodies[m.FindBody("cylinder")].inertial;
  EXPECT_DOUBLE_EQ(cyl.mass, 2);
  EXPECT_NEAR(cyl.inertia(2, 2), 2 * r * r / 2, 1e-15);
  EXPECT_NEAR(cyl.inertia(0, 0), 2 * (3 * r * r + H * H) / 12, 1e-15);
  const Inertial& ell = m.bodies[m.FindBody("ellipsoid")].inertial;
  const double me = 100 * 4.0 / 3.0 * kPi * 0.1 * 0.2 * 0.3;
  EXPECT_NEAR(ell.mass, me, 1e-12);
  EXPECT_NEAR(ell.inertia(0, 0), me * (0.04 + 0.09) / 5, 1e-15);
}

TEST(MjcfInertia, ExplicitInertialAndInertiafromgeom) {
  const std::string bodies = R"(<body name="b"><joint/>
      <inertial pos="0.1 0 0" quat="0.7071067811865476 0 0 0.7071067811865476" mass="3" diaginertia="0.1 0.2 0.3"/>
      <geom type="sphere" size="0.1"/></body>
    <body name="full"><joint/><inertial pos="0 0 0" mass="1" fullinertia="0.3 0.2 0.25 0.01 0.02 0.03"/></body>)";
  const RobotModel autom = Parse(Wrap(bodies));
  const Inertial& in = autom.bodies[1].inertial;
  EXPECT_DOUBLE_EQ(in.mass, 3);
  EXPECT_EQ(in.com, Vec3(0.1, 0, 0));
  // A quarter turn about z swaps the x and y moments.
  EXPECT_NEAR(in.inertia(0, 0), 0.2, 1e-15);
  EXPECT_NEAR(in.inertia(1, 1), 0.1, 1e-15);
  EXPECT_NEAR(in.inertia(2, 2), 0.3, 1e-15);
  Mat3 full;
  full << 0.3, 0.01, 0.02, 0.01, 0.2, 0.03, 0.02, 0.03, 0.25;
  EXPECT_LT((autom.bodies[2].inertial.inertia - full).norm(), 1e-15);
  // inertiafromgeom="true": the geoms replace the explicit inertial.
  const RobotModel geoms = Parse(Wrap(bodies, R"(<compiler inertiafromgeom="true"/>)"));
  EXPECT_NEAR(geoms.bodies[1].inertial.mass, 1000 * 4.0 / 3.0 * kPi * 0.001, 1e-12);
  EXPECT_EQ(geoms.bodies[1].inertial.com, Vec3::Zero());
  // inertiafromgeom="false": no inertial means no mass, which a joint cannot move.
  EXPECT_THROW(Parse(Wrap(R"(<body><joint/><geom size="0.1"/></body>)", R"(<compiler inertiafromgeom="false"/>)")),
               InputError);
  // Bounds.
  const RobotModel bounded = Parse(Wrap(R"(<body><joint/><geom size="0.001" density="1"/></body>)",
                                        R"(<compiler boundmass="0.5" boundinertia="0.01"/>)"));
  EXPECT_DOUBLE_EQ(bounded.bodies[1].inertial.mass, 0.5);
  EXPECT_NEAR(bounded.bodies[1].inertial.inertia(1, 1), 0.01, 1e-15);
}

TEST(MjcfJoint, RangesRefsLimitsAndAutolimits) {
  const RobotModel m = Parse(Wrap(R"(<body name="b"><geom size="0.1"/>
      <joint name="hinge" range="-30 60" ref="10" springref="5" stiffness="2"/>
      <joint name="slide" type="slide" axis="0 0 2" range="-0.1 0.2" limited="false"/>
      <joint name="frc" axis="1 1 0" actuatorfrcrange="-5 5"/></body>
      <body name="c"><geom size="0.1"/><joint name="ball" type="ball" range="0 45"/></body>)"));
  const Joint& hinge = m.joints[m.FindJoint("hinge")];
  EXPECT_TRUE(hinge.limited);  // autolimits: a range implies limited
  EXPECT_NEAR(hinge.range[0], -30 * kDeg, 1e-15);
  EXPECT_NEAR(hinge.range[1], 60 * kDeg, 1e-15);
  EXPECT_NEAR(hinge.ref, 10 * kDeg, 1e-15);
  EXPECT_NEAR(hinge.springref, 5 * kDeg, 1e-15);
  const Joint& slide = m.joints[m.FindJoint("slide")];
  EXPECT_FALSE(slide.limited);
  EXPECT_EQ(slide.axis, Vec3::UnitZ());  // normalised
  const Joint& frc = m.joints[m.FindJoint("frc")];
  EXPECT_TRUE(frc.actuator_force_limited);
  EXPECT_DOUBLE_EQ(frc.actuator_force_range[1], 5);
  EXPECT_LT((frc.axis - Vec3(1, 1, 0) / std::sqrt(2.0)).norm(), 1e-15);
  EXPECT_NEAR(m.joints[m.FindJoint("ball")].range[1], kPi / 4, 1e-15);
  const VecX q0 = m.ReferenceQpos();
  EXPECT_NEAR(q0[hinge.qpos_address], 10 * kDeg, 1e-15);
  // MuJoCo 2.2.2's own rule when autolimits is off.
  EXPECT_THROW(Parse(Wrap(R"(<body><geom size="0.1"/><joint range="-1 1"/></body>)", R"(<compiler autolimits="false"/>)")),
               InputError);
  EXPECT_THROW(Parse(Wrap(R"(<body><geom size="0.1"/><joint range="1 -1"/></body>)")), InputError);
}

TEST(MjcfJoint, FreejointIgnoresDefaultsAndImplicitHinge) {
  const RobotModel m = Parse(R"(<mujoco><default><joint damping="4" axis="1 0 0"/></default><worldbody>
      <body name="root" pos="0 0 1"><freejoint name="root"/><geom size="0.1"/>
        <body name="link"><joint name="hinge"/><geom size="0.1"/></body></body></worldbody></mujoco>)");
  const Joint& root = m.joints[m.FindJoint("root")];
  EXPECT_EQ(root.type, JointType::kFree);
  EXPECT_DOUBLE_EQ(root.damping, 0);
  const Joint& hinge = m.joints[m.FindJoint("hinge")];
  EXPECT_EQ(hinge.type, JointType::kHinge);
  EXPECT_DOUBLE_EQ(hinge.damping, 4);
  EXPECT_EQ(hinge.axis, Vec3::UnitX());
  EXPECT_EQ(m.nq(), 8);
  EXPECT_EQ(m.nv(), 7);
  EXPECT_THROW(Parse(Wrap(R"(<body><geom size="0.1"/><body><freejoint/><geom size="0.1"/></body></body>)")), InputError);
}

TEST(MjcfActuator, MotorPositionVelocityGeneralAndInheritance) {
  const RobotModel m = Parse(R"(<mujoco>
    <default><motor ctrlrange="-2 2" gear="3"/><default class="servo"><position kp="40" kv="2"/></default></default>
    <worldbody><body><geom size="0.1"/><joint name="j" range="-1 1"/></body></worldbody>
    <actuator>
      <motor name="m" joint="j"/>
      <position name="p" joint="j" class="servo" forcerange="-10 10"/>
      <position name="p_kp" joint="j" class="servo" kp="60"/>
      <velocity name="v" joint="j" kv="5"/>
      <general name="pd" joint="j" gainprm="12" biastype="affine" biasprm="0 -12 -1.5"/>
      <position name="inherit" joint="j" kp="1" ctrlrange="0 0" inheritrange="0.5"/>
    </actuator></mujoco>)");
  ASSERT_EQ(m.nu(), 6);
  const Actuator& motor = m.actuators[m.FindActuator("m")];
  EXPECT_EQ(motor.type, ActuatorType::kMotor);
  EXPECT_DOUBLE_EQ(motor.gear, 3);
  EXPECT_TRUE(motor.ctrl_limited);
  EXPECT_DOUBLE_EQ(motor.ctrl_range[0], -2);
  const Actuator& p = m.actuators[m.FindActuator("p")];
  EXPECT_EQ(p.type, ActuatorType::kPosition);
  EXPECT_DOUBLE_EQ(p.kp, 40);
  EXPECT_DOUBLE_EQ(p.kv, 2);
  EXPECT_DOUBLE_EQ(p.gear, 3);  // the main default is shared by all actuator kinds
  EXPECT_TRUE(p.force_limited);
  EXPECT_DOUBLE_EQ(m.actuators[m.FindActuator("p_kp")].kp, 60);
  EXPECT_DOUBLE_EQ(m.actuators[m.FindActuator("p_kp")].kv, 2);
  const Actuator& v = m.actuators[m.FindActuator("v")];
  EXPECT_EQ(v.type, ActuatorType::kVelocity);
  EXPECT_DOUBLE_EQ(v.kv, 5);
  const Actuator& pd = m.actuators[m.FindActuator("pd")];
  EXPECT_EQ(pd.type, ActuatorType::kPosition);
  EXPECT_DOUBLE_EQ(pd.kp, 12);
  EXPECT_DOUBLE_EQ(pd.kv, 1.5);
  const Actuator& inherit = m.actuators[m.FindActuator("inherit")];
  EXPECT_TRUE(inherit.ctrl_limited);
  EXPECT_NEAR(inherit.ctrl_range[0], -0.5 * kDeg, 1e-15);
  EXPECT_NEAR(inherit.ctrl_range[1], 0.5 * kDeg, 1e-15);
  EXPECT_THROW(Parse(R"(<mujoco><worldbody><body><geom size="0.1"/><joint name="j"/></body></worldbody>
      <actuator><general joint="j" gainprm="1" biastype="affine" biasprm="1 0 0"/></actuator></mujoco>)"),
               InputError);
  EXPECT_THROW(Parse(R"(<mujoco><worldbody><body><geom size="0.1"/><joint name="j"/></body></worldbody>
      <actuator><muscle joint="j"/></actuator></mujoco>)"),
               InputError);
}

TEST(MjcfActuator, DampratioUsesTheJointSpaceInertia) {
  // Hinge about z at the body origin; the subtree is a point-like body at 0.2 m plus a child.
  const RobotModel m = Parse(R"(<mujoco><compiler angle="radian"/><worldbody>
      <body name="arm"><joint name="j" armature="0.01"/>
        <inertial pos="0.2 0 0" mass="2" diaginertia="0.001 0.002 0.003"/>
        <body name="tip" pos="0.4 0 0"><inertial pos="0 0.1 0" mass="1" diaginertia="0.004 0.004 0.004"/></body>
      </body></worldbody>
      <actuator><position joint="j" kp="100" dampratio="0.5" gear="2"/></actuator></mujoco>)");
  const double inertia_z = 0.003 + 2 * 0.04 + 0.004 + 1 * (0.16 + 0.01) + 0.01;
  EXPECT_NEAR(m.actuators[0].kv, 0.5 * 2 * std::sqrt(100 * inertia_z / 4), 1e-12);
}

TEST(MjcfKeyframe, MissingQposIsTheReferenceAndSizesAreChecked) {
  const std::string body = R"(<body name="root" pos="0 0 1"><freejoint/><geom size="0.1"/>
      <body><joint name="j" ref="30"/><geom size="0.1"/></body></body>)";
  const RobotModel m = Parse("<mujoco><worldbody>" + body + R"(</worldbody><keyframe>
        <key name="stand" time="1.5" qpos="0 0 0.8 1 0 0 0 0.25" ctrl=""/><key name="default"/></keyframe></mujoco>)");
  ASSERT_EQ(m.keyframes.size(), 2u);
  EXPECT_EQ(m.keyframes[0].name, "stand");
  EXPECT_DOUBLE_EQ(m.keyframes[0].time, 1.5);
  EXPECT_DOUBLE_EQ(m.keyframes[0].qpos[2], 0.8);
  EXPECT_DOUBLE_EQ(m.keyframes[0].qpos[7], 0.25);
  EXPECT_EQ(m.keyframes[1].qpos, m.ReferenceQpos());
  EXPECT_NEAR(m.keyframes[1].qpos[7], 30 * kDeg, 1e-15);
  EXPECT_EQ(m.keyframes[1].qvel.size(), 7);
  try {
    Parse("<mujoco><worldbody>" + body + "</worldbody><keyframe>\n<key qpos=\"1 2 3\"/></keyframe></mujoco>");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model.xml:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected 8 numbers, got 3"), std::string::npos) << e.what();
  }
}

TEST(MjcfModel, OptionsExcludesFramesAndSites) {
  const RobotModel m = Parse(R"(<mujoco model="m">
    <option timestep="0.005" gravity="0 0 -9.8" integrator="implicitfast" iterations="7" cone="elliptic" impratio="10"/>
    <worldbody>
      <body name="a"><freejoint/><geom size="0.1"/>
        <frame pos="0 0 1" euler="0 0 90">
          <site name="s" pos="1 0 0"/>
          <body name="b" pos="1 0 0"><joint/><geom size="0.1"/></body>
        </frame>
      </body>
    </worldbody>
    <contact><exclude body1="a" body2="b"/></contact></mujoco>)");
  EXPECT_EQ(m.name, "m");
  EXPECT_DOUBLE_EQ(m.options.timestep, 0.005);
  EXPECT_EQ(m.options.gravity, Vec3(0, 0, -9.8));
  EXPECT_EQ(m.options.integrator, Integrator::kImplicitFast);
  EXPECT_EQ(m.options.iterations, 7);
  EXPECT_EQ(m.options.cone, FrictionCone::kElliptic);
  EXPECT_DOUBLE_EQ(m.options.impratio, 10);
  ASSERT_EQ(m.contact_excludes.size(), 1u);
  EXPECT_EQ(m.contact_excludes[0].body2, m.FindBody("b"));
  // A frame moves what it holds: (1,0,0) turned a quarter about z, lifted by 1.
  EXPECT_LT((m.sites[m.FindSite("s")].pos - Vec3(0, 1, 1)).norm(), 1e-15);
  EXPECT_LT((m.bodies[m.FindBody("b")].pos - Vec3(0, 1, 1)).norm(), 1e-15);
  EXPECT_EQ(m.bodies[m.FindBody("b")].parent, m.FindBody("a"));
}

TEST(MjcfModel, BodiesAreNumberedDepthFirstAndGeomsByBody) {
  const RobotModel m = Parse(Wrap(R"(
      <body name="a"><geom name="a1" size="0.1"/><joint/>
        <body name="a_child"><joint/><geom name="c1" size="0.1"/></body>
        <geom name="a2" size="0.1"/></body>
      <body name="b"><joint/><geom name="b1" size="0.1"/></body>)"));
  ASSERT_EQ(m.bodies.size(), 4u);
  EXPECT_EQ(m.bodies[1].name, "a");
  EXPECT_EQ(m.bodies[2].name, "a_child");
  EXPECT_EQ(m.bodies[3].name, "b");
  EXPECT_EQ(m.FindGeom("a1"), 0);
  EXPECT_EQ(m.FindGeom("a2"), 1);  // geoms of a body stay together, before its children's
  EXPECT_EQ(m.FindGeom("c1"), 2);
}

TEST(MjcfModel, DiscardvisualAndFusestatic) {
  const RobotModel m = Parse(Wrap(R"(<body name="a"><joint/><geom size="0.1"/>
        <geom size="0.2" contype="0" conaffinity="0"/>
        <body name="static" pos="1 0 0"><geom size="0.1"/></body></body>)",
                                  R"(<compiler discardvisual="true" fusestatic="true"/>)"));
  ASSERT_EQ(m.bodies.size(), 2u);
  ASSERT_EQ(m.geoms.size(), 2u);
  EXPECT_LT((m.geoms[1].pos - Vec3(1, 0, 0)).norm(), 1e-15);
  const double ms = 1000 * 4.0 / 3.0 * kPi * 0.001;
  EXPECT_NEAR(m.bodies[1].inertial.mass, 2 * ms, 1e-12);
  EXPECT_LT((m.bodies[1].inertial.com - Vec3(0.5, 0, 0)).norm(), 1e-15);
}

TEST(MjcfWarnings, UnknownThingsWarnWithFileAndLine) {
  const RobotModel m = Parse("<mujoco>\n<worldbody>\n<body name=\"b\" colour=\"red\">\n<geom size=\"0.1\"/>\n"
                             "<gizmo/>\n</body>\n</worldbody>\n<sensor><jointpos joint=\"x\"/></sensor>\n</mujoco>");
  ASSERT_EQ(m.warnings.size(), 3u);
  auto find = [&](const std::string& words) -> const ImportWarning* {
    for (const ImportWarning& w : m.warnings)
      if (w.message.find(words) != std::string::npos) return &w;
    return nullptr;
  };
  const ImportWarning* colour = find("unknown attribute 'colour'");
  ASSERT_NE(colour, nullptr);
  EXPECT_NE(colour->source.ToString().find("model.xml:3"), std::string::npos);
  const ImportWarning* gizmo = find("<gizmo>");
  ASSERT_NE(gizmo, nullptr);
  EXPECT_EQ(gizmo->source.line, 5);
  const ImportWarning* sensor = find("sensor");
  ASSERT_NE(sensor, nullptr);
  EXPECT_EQ(sensor->source.line, 8);
}

TEST(MjcfWarnings, PhysicsThatIsNotUnderstoodIsAnError) {
  for (const std::string& xml : {
           Wrap(R"(<body><joint/><geom size="0.1" fluidshape="ellipsoid"/></body>)"),
           Wrap(R"(<body><joint springdamper="1 1"/><geom size="0.1"/></body>)"),
           Wrap(R"(<body><joint/><geom size="0.1"/></body>)", R"(<option density="1.2"/>)"),
           std::string(R"(<mujoco><worldbody><body name="a"><joint name="j"/><geom size="0.1"/></body></worldbody><equality><joint joint1="j"/></equality></mujoco>)"),
           Wrap(R"(<body><joint/><geom size="0.1"/></body>)", R"(<option><flag gravity="disable"/></option>)"),
           Wrap(R"(<geom type="hfield" size="1 1 1"/>)"),
       }) {
    EXPECT_THROW(Parse(xml), InputError) << xml;
  }
  // Defaults of those values are fine.
  EXPECT_NO_THROW(Parse(Wrap(R"(<body><joint springdamper="0 0"/><geom size="0.1" fluidshape="none"/></body>)",
                             R"(<option density="0"><flag gravity="enable"/></option>)")));
}

TEST(MjcfModel, NamesAreUniquePerKindAsInMujoco) {
  EXPECT_THROW(Parse(Wrap(R"(<body name="a"><joint name="j"/><geom size="1"/></body>
                             <body name="b"><joint name="j"/><geom size="1"/></body>)")),
               InputError);
  // The same name for a body and a geom is fine.
  EXPECT_NO_THROW(Parse(Wrap(R"(<body name="a"><joint/><geom name="a" size="1"/></body>)")));
}

TEST(MjcfModel, DefaultAlternativesOverrideAnElementQuatLikeMujoco) {
  // MuJoCo applies the orientation alternatives after quat, the last kind defined winning, and
  // one inherited from a default counts: here the default's euler wins over both.
  const RobotModel m = Parse(R"(<mujoco><default><geom type="box" size="0.1 0.2 0.3" euler="0 0 90"/></default>
      <worldbody><body><freejoint/><geom name="q" quat="0 1 0 0"/><geom name="aa" axisangle="1 0 0 90"/></body>
      </worldbody></mujoco>)");
  const Quat z90(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  EXPECT_LT(QuatDistance(m.geoms[m.FindGeom("q")].quat, z90), 1e-15);
  EXPECT_LT(QuatDistance(m.geoms[m.FindGeom("aa")].quat, z90), 1e-15);
}

TEST(MjcfInclude, RelativeToTheMainFileAndNested) {
  const RobotModel m = LoadMjcf(test::SourcePath("tests/data/mjcf/include_main.xml"));
  EXPECT_GE(m.FindBody("included_arm"), 0);
  EXPECT_GE(m.FindBody("nested_hand"), 0);
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("included_joint")].damping, 0.7);  // default from an include
  const Body& arm = m.bodies[m.FindBody("included_arm")];
  EXPECT_NE(arm.source.file.find("include_arm.xml"), std::string::npos);
  EXPECT_EQ(arm.source.line, 3);
}

// ------------------------------------------------------------------------- the Unitree G1 files

// Sum of the mass attributes of all <inertial> elements: an independent total for files whose
// bodies all have explicit inertials.
double SumOfInertialMasses(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const std::regex inertial(R"(<inertial\b[^>]*\bmass="([^"]+)\")");
  double total = 0;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), inertial); it != std::sregex_iterator(); ++it)
    total += std::stod((*it)[1]);
  return total;
}

void ExpectG1(const RobotModel& m, const std::string& path) {
  EXPECT_EQ(m.nq(), 36);
  EXPECT_EQ(m.nv(), 35);
  EXPECT_EQ(m.nu(), 29);
  EXPECT_EQ(m.joints[0].type, JointType::kFree);
  EXPECT_EQ(m.joints[1].name, "left_hip_pitch_joint");
  EXPECT_EQ(m.joints[29].name, "right_wrist_yaw_joint");
  EXPECT_NEAR(m.TotalMass(), SumOfInertialMasses(path), 1e-9);
  for (const Joint& j : m.joints) {
    if (j.type == JointType::kHinge) {
      EXPECT_TRUE(j.limited) << j.name;
    }
  }
}

TEST(MjcfG1, UnitreeG129dofLoads) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof.xml");
  const RobotModel m = LoadMjcf(path);
  ExpectG1(m, path);
  EXPECT_NEAR(m.TotalMass(), 35.112142, 1e-6);
  const Joint& knee = m.joints[m.FindJoint("left_knee_joint")];
  EXPECT_TRUE(knee.actuator_force_limited);
  EXPECT_DOUBLE_EQ(knee.actuator_force_range[1], 139);
  EXPECT_DOUBLE_EQ(knee.armature, 0.01);  // from class leg_motor
  EXPECT_EQ(m.actuators[0].type, ActuatorType::kMotor);
  EXPECT_EQ(m.meshes.size(), 36u);
}

TEST(MjcfG1, MjlabCapsuleG1Loads) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_mjlab_capsules.xml");
  const RobotModel m = LoadMjcf(path);
  ExpectG1(m, path);
  EXPECT_NEAR(m.TotalMass(), 33.341142, 1e-6);
  EXPECT_EQ(m.options.integrator, Integrator::kImplicitFast);
  EXPECT_DOUBLE_EQ(m.options.timestep, 0.005);
  const Actuator& knee = m.actuators[m.FindActuator("left_knee_joint")];
  EXPECT_EQ(knee.type, ActuatorType::kPosition);
  EXPECT_DOUBLE_EQ(knee.kp, 99.098428);
  EXPECT_DOUBLE_EQ(knee.kv, 6.308802);
  EXPECT_TRUE(knee.force_limited);
  EXPECT_DOUBLE_EQ(knee.force_range[1], 139);
  const Geom& foot = m.geoms[m.FindGeom("left_foot1_collision")];
  EXPECT_EQ(foot.type, GeomType::kCapsule);
  EXPECT_EQ(foot.priority, 1);
  EXPECT_EQ(foot.condim, 3);
  EXPECT_DOUBLE_EQ(foot.friction[0], 0.6);
  EXPECT_DOUBLE_EQ(foot.size[0], 0.01);
  EXPECT_EQ(m.contact_excludes.size(), 4u);
  EXPECT_DOUBLE_EQ(m.joints[m.FindJoint("left_knee_joint")].armature, 0.025101925);
}

TEST(MjcfHumanoid, DebianHumanoidLoads) {
  const std::string path = "/usr/share/mujoco/model/humanoid/humanoid.xml";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " missing (Debian package libmujoco-samples)";
  const RobotModel m = LoadMjcf(path);
  EXPECT_EQ(m.nq(), 28);
  EXPECT_EQ(m.nv(), 27);
  EXPECT_EQ(m.nu(), 21);
  EXPECT_DOUBLE_EQ(m.options.timestep, 0.005);
  const Joint& knee = m.joints[m.FindJoint("right_knee")];
  EXPECT_NEAR(knee.range[0], -160 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(knee.solimp_limit[0], 0);
  EXPECT_DOUBLE_EQ(m.geoms[m.FindGeom("torso")].solref[0], 0.015);
  EXPECT_TRUE(m.warnings.empty()) << m.warnings[0].message;
}

}  // namespace
}  // namespace rfb::sim
