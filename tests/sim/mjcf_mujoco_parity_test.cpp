// The MJCF importer against libmujoco 2.2.2's own compiler (mj_loadXML) on the same files:
// counts, per-body mass, centre of mass, inertia and frame, joints, geoms, actuators, keyframes.
// Inertia is compared to 1e-6 relative: mjModel stores it as principal moments and a quaternion
// from mju_eig3, whose eigenvectors are accurate to ~1e-7 only.
#ifdef RFB_WITH_MUJOCO

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "sim/mjcf/mjcf_importer.h"
#include "tests/sim/mesh_test_shapes.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;

MjModelPtr LoadWithMujoco(const std::string& path) {
  char error[1000] = "";
  MjModelPtr m(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  EXPECT_TRUE(m) << path << ": " << error;
  return m;
}

Vec3 V3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }
Quat Q4(const mjtNum* p) { return Quat(p[0], p[1], p[2], p[3]); }
double QuatDistance(const Quat& a, const Quat& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}
GeomType MujocoGeomType(int t) {
  switch (t) {
    case mjGEOM_PLANE: return GeomType::kPlane;
    case mjGEOM_SPHERE: return GeomType::kSphere;
    case mjGEOM_CAPSULE: return GeomType::kCapsule;
    case mjGEOM_ELLIPSOID: return GeomType::kEllipsoid;
    case mjGEOM_CYLINDER: return GeomType::kCylinder;
    case mjGEOM_BOX: return GeomType::kBox;
    default: return GeomType::kMesh;
  }
}
double Rel(double a, double b) { return a == b ? 0 : std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }

// Everything the importer and MuJoCo both define, compared field by field.
void ExpectSameAsMujoco(const RobotModel& ours, const mjModel* m) {
  ASSERT_EQ(ours.nq(), m->nq);
  ASSERT_EQ(ours.nv(), m->nv);
  ASSERT_EQ(ours.nu(), m->nu);
  ASSERT_EQ(static_cast<int>(ours.bodies.size()), m->nbody);
  ASSERT_EQ(static_cast<int>(ours.joints.size()), m->njnt);
  ASSERT_EQ(static_cast<int>(ours.geoms.size()), m->ngeom);
  ASSERT_EQ(static_cast<int>(ours.sites.size()), m->nsite);
  for (int i = 0; i < m->nbody; ++i) {
    const Body& b = ours.bodies[i];
    SCOPED_TRACE("body " + std::to_string(i) + " '" + b.name + "'");
    EXPECT_EQ(b.parent, i == 0 ? -1 : m->body_parentid[i]);
    EXPECT_LE(Rel(b.inertial.mass, m->body_mass[i]), 1e-9);
    EXPECT_LE((b.inertial.com - V3(m->body_ipos + 3 * i)).norm(), 1e-9);
    const Mat3 r = Q4(m->body_iquat + 4 * i).normalized().toRotationMatrix();
    const Mat3 mj_inertia = r * V3(m->body_inertia + 3 * i).asDiagonal() * r.transpose();
    const double scale = std::max(mj_inertia.norm(), 1e-300);
    EXPECT_LE((b.inertial.inertia - mj_inertia).norm() / scale, 1e-6);
    EXPECT_LE((b.pos - V3(m->body_pos + 3 * i)).norm(), 1e-12);
    EXPECT_LE(QuatDistance(b.quat, Q4(m->body_quat + 4 * i)), 1e-12);
  }
  static const JointType kTypes[4] = {JointType::kFree, JointType::kBall, JointType::kSlide, JointType::kHinge};
  for (int i = 0; i < m->njnt; ++i) {
    const Joint& j = ours.joints[i];
    SCOPED_TRACE("joint " + std::to_string(i) + " '" + j.name + "'");
    EXPECT_EQ(j.type, kTypes[m->jnt_type[i]]);
    EXPECT_EQ(j.body, m->jnt_bodyid[i]);
    EXPECT_EQ(j.qpos_address, m->jnt_qposadr[i]);
    EXPECT_EQ(j.dof_address, m->jnt_dofadr[i]);
    EXPECT_LE((j.axis - V3(m->jnt_axis + 3 * i)).norm(), 1e-15);
    EXPECT_LE((j.pos - V3(m->jnt_pos + 3 * i)).norm(), 1e-15);
    EXPECT_EQ(j.limited, m->jnt_limited[i] != 0);
    if (j.limited) {
      EXPECT_NEAR(j.range[0], m->jnt_range[2 * i], 1e-15);
      EXPECT_NEAR(j.range[1], m->jnt_range[2 * i + 1], 1e-15);
    }
    const int dof = m->jnt_dofadr[i];
    EXPECT_DOUBLE_EQ(j.armature, m->dof_armature[dof]);
    EXPECT_DOUBLE_EQ(j.damping, m->dof_damping[dof]);
    EXPECT_DOUBLE_EQ(j.frictionloss, m->dof_frictionloss[dof]);
    EXPECT_DOUBLE_EQ(j.stiffness, m->jnt_stiffness[i]);
    EXPECT_NEAR(j.solimp_limit[0], m->jnt_solimp[mjNIMP * i], 1e-15);
    EXPECT_NEAR(j.solref_limit[0], m->jnt_solref[mjNREF * i], 1e-15);
  }
  const VecX q0 = ours.ReferenceQpos();
  for (int i = 0; i < m->nq; ++i) EXPECT_NEAR(q0[i], m->qpos0[i], 1e-15) << "qpos0[" << i << "]";
  for (int i = 0; i < m->ngeom; ++i) {
    const Geom& g = ours.geoms[i];
    SCOPED_TRACE("geom " + std::to_string(i) + " '" + g.name + "'");
    EXPECT_EQ(g.type, MujocoGeomType(m->geom_type[i]));
    EXPECT_EQ(g.body, m->geom_bodyid[i]);
    EXPECT_LE((g.pos - V3(m->geom_pos + 3 * i)).norm(), 1e-9);
    const Vec3 mj_size = V3(m->geom_size + 3 * i);
    EXPECT_LE((g.size - mj_size).norm(), g.type == GeomType::kMesh ? 1e-7 : 1e-12);
    // Orientation up to the shape's symmetries (the principal axes of a mesh have no sign):
    // compare R diag(size^2) R^T, which does not change under them. Mesh axes come from
    // mju_eig3 in MuJoCo and are ill-conditioned when two principal moments almost agree.
    const Mat3 ours_r = g.quat.toRotationMatrix(), mj_r = Q4(m->geom_quat + 4 * i).toRotationMatrix();
    const Mat3 ours_shape = ours_r * g.size.cwiseAbs2().asDiagonal() * ours_r.transpose();
    const Mat3 mj_shape = mj_r * mj_size.cwiseAbs2().asDiagonal() * mj_r.transpose();
    const double shape_tolerance = g.type == GeomType::kMesh ? 1e-4 : 1e-6;
    EXPECT_LE((ours_shape - mj_shape).norm(), shape_tolerance * std::max(mj_shape.norm(), 1e-12));
    EXPECT_EQ(g.contype, m->geom_contype[i]);
    EXPECT_EQ(g.conaffinity, m->geom_conaffinity[i]);
    EXPECT_EQ(g.condim, m->geom_condim[i]);
    EXPECT_EQ(g.priority, m->geom_priority[i]);
    EXPECT_LE((g.friction - V3(m->geom_friction + 3 * i)).norm(), 1e-15);
    EXPECT_NEAR(g.solref[0], m->geom_solref[mjNREF * i], 1e-15);
    EXPECT_NEAR(g.solimp[1], m->geom_solimp[mjNIMP * i + 1], 1e-15);
  }
  for (int i = 0; i < m->nsite; ++i) {
    EXPECT_LE((ours.sites[i].pos - V3(m->site_pos + 3 * i)).norm(), 1e-12) << "site " << i;
    EXPECT_EQ(ours.sites[i].body, m->site_bodyid[i]);
  }
  for (int i = 0; i < m->nu; ++i) {
    const Actuator& a = ours.actuators[i];
    SCOPED_TRACE("actuator " + std::to_string(i) + " '" + a.name + "'");
    EXPECT_EQ(a.joint, m->actuator_trnid[2 * i]);
    EXPECT_DOUBLE_EQ(a.gear, m->actuator_gear[6 * i]);
    const mjtNum* gain = m->actuator_gainprm + mjNGAIN * i;
    const mjtNum* bias = m->actuator_biasprm + mjNBIAS * i;
    switch (a.type) {
      case ActuatorType::kMotor:
        EXPECT_EQ(m->actuator_biastype[i], mjBIAS_NONE);
        EXPECT_DOUBLE_EQ(gain[0], 1);
        break;
      case ActuatorType::kPosition:
        EXPECT_DOUBLE_EQ(gain[0], a.kp);
        EXPECT_DOUBLE_EQ(bias[1], -a.kp);
        EXPECT_DOUBLE_EQ(bias[2], -a.kv);
        break;
      case ActuatorType::kVelocity:
        EXPECT_DOUBLE_EQ(gain[0], a.kv);
        EXPECT_DOUBLE_EQ(bias[2], -a.kv);
        break;
    }
    EXPECT_EQ(a.ctrl_limited, m->actuator_ctrllimited[i] != 0);
    if (a.ctrl_limited) {
      EXPECT_DOUBLE_EQ(a.ctrl_range[1], m->actuator_ctrlrange[2 * i + 1]);
    }
    EXPECT_EQ(a.force_limited, m->actuator_forcelimited[i] != 0);
    if (a.force_limited) {
      EXPECT_DOUBLE_EQ(a.force_range[0], m->actuator_forcerange[2 * i]);
    }
  }
  ASSERT_EQ(static_cast<int>(ours.keyframes.size()), m->nkey);
  for (int k = 0; k < m->nkey; ++k) {
    EXPECT_DOUBLE_EQ(ours.keyframes[k].time, m->key_time[k]);
    for (int i = 0; i < m->nq; ++i) EXPECT_NEAR(ours.keyframes[k].qpos[i], m->key_qpos[k * m->nq + i], 1e-15);
    for (int i = 0; i < m->nu; ++i) EXPECT_DOUBLE_EQ(ours.keyframes[k].ctrl[i], m->key_ctrl[k * m->nu + i]);
  }
  EXPECT_DOUBLE_EQ(ours.options.timestep, m->opt.timestep);
  EXPECT_LE((ours.options.gravity - V3(m->opt.gravity)).norm(), 0.0);
}

void ExpectSameAsMujoco(const std::string& path) {
  SCOPED_TRACE(path);
  const RobotModel ours = LoadMjcf(path);
  MjModelPtr m = LoadWithMujoco(path);
  if (m) ExpectSameAsMujoco(ours, m.get());
}

std::string WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

TEST(MjcfMujocoParity, PrimitivesDefaultsOrientationsActuatorsKeys) {
  const std::string dir = test::TempDir();
  ExpectSameAsMujoco(WriteFile(dir + "/features.xml", R"(<mujoco model="features">
  <compiler angle="degree" eulerseq="zyx" autolimits="true" boundinertia="1e-5"/>
  <option timestep="0.004" gravity="0 0.1 -9.7"/>
  <default>
    <joint damping="0.5" armature="0.01" solimplimit="0.8 0.9 0.01"/>
    <geom density="800" friction="0.7" solref="0.01 0.9"/>
    <motor ctrlrange="-1 1"/>
    <default class="leg">
      <joint damping="2" range="-30 60"/>
      <geom type="capsule" size="0.04"/>
      <default class="shin">
        <joint stiffness="3" ref="10" springref="5"/>
        <geom type="box" size="0.02 0.03 0.04" condim="4" priority="2"/>
        <position kp="50"/>
      </default>
    </default>
    <default class="heavy"><geom density="3000" contype="2" conaffinity="3"/></default>
  </default>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <site name="origin"/>
    <body name="root" pos="0 0 1" euler="10 20 30">
      <freejoint name="root"/>
      <geom type="sphere" size="0.1" pos="0.01 0.02 0.03"/>
      <geom type="ellipsoid" size="0.05 0.06 0.07" xyaxes="1 1 0 -1 1 0.2" pos="0.1 0 0"/>
      <geom type="cylinder" size="0.03 0.1" axisangle="1 1 0 45" pos="0 0.1 0" mass="0.3"/>
      <body name="thigh" pos="0 0.1 -0.1" childclass="leg" zaxis="0.1 0.2 1">
        <joint name="hip" axis="1 0 0"/>
        <joint name="hip2" axis="0 1 1" pos="0.01 0 0"/>
        <geom fromto="0 0 0 0.01 0.02 -0.3"/>
        <geom class="heavy" type="box" fromto="0 0 0 0 0.02 -0.2" size="0.03"/>
        <body name="shin" pos="0 0 -0.35" quat="0.9 0.1 0.2 0.1">
          <joint name="knee" class="shin" axis="0 1 0"/>
          <geom class="shin" euler="10 0 0"/>
          <geom class="shin" type="ellipsoid" fromto="0 0 0 0.1 0 -0.1" size="0.02"/>
          <geom class="shin" type="cylinder" fromto="0 0 0 0 0 -0.1" size="0.02"/>
          <site name="ankle" pos="0 0 -0.2" euler="90 0 0"/>
          <body name="foot" pos="0 0 -0.3">
            <joint name="ankle" type="ball" range="0 45"/>
            <inertial pos="0.01 0 0" mass="0.5" fullinertia="0.002 0.003 0.004 0.0001 0.0002 0.0003"/>
            <geom type="sphere" size="0.05"/>
          </body>
        </body>
      </body>
      <body name="arm" pos="0.2 0 0" axisangle="0 0 1 90">
        <joint name="slide" type="slide" axis="1 0 0" range="-0.1 0.1"/>
        <inertial pos="0 0 0.1" quat="1 0.2 0 0" mass="1.5" diaginertia="0.01 0.02 0.015"/>
        <geom type="sphere" size="0.03"/>
      </body>
      <body name="tiny" pos="0 0 0.3">
        <joint name="tinyj" axis="0 0 1"/>
        <geom type="sphere" size="0.001" density="1"/>
      </body>
    </body>
    <body name="static" pos="2 0 0"><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>
  <actuator>
    <motor joint="hip" gear="30"/>
    <position joint="knee" class="shin" forcerange="-20 20"/>
    <velocity joint="slide" kv="4"/>
    <general joint="hip2" gainprm="12" biastype="affine" biasprm="0 -12 -1.5"/>
  </actuator>
  <keyframe>
    <key name="a" time="0.5" qpos="0 0 1 1 0 0 0 0.1 0.2 0.3 1 0 0 0 0.05 0.1" ctrl="0.1 0.2 0.3 0.4"/>
    <key name="b"/>
  </keyframe>
</mujoco>)"));
}

TEST(MjcfMujocoParity, MeshesScalesFramesFitsAndFusion) {
  const std::string dir = test::TempDir();
  test::WriteBinaryStl(dir + "/l.stl", test::VoxelSurface(test::LShape(), Vec3(0.1, 0.05, 0.08), Vec3(0.03, -0.02, 0.01)));
  test::WriteBinaryStl(dir + "/ring.stl", test::VoxelSurface(test::Ring(), Vec3(0.1, 0.1, 0.05), Vec3::Zero()));
  const std::string parts = R"(
  <asset>
    <mesh name="L" file="l.stl"/>
    <mesh name="Lm" class="mirror" file="l.stl"/>
    <mesh name="Lr" file="l.stl" refpos="0.01 0.02 0.03" refquat="0.9 0.1 0 0.2"/>
    <mesh name="ring" file="ring.stl" scale="1 1 1"/>
  </asset>
  <worldbody>
    <body name="a" pos="0 0 1" euler="0.1 0.2 0.3">
      <freejoint/>
      <geom type="mesh" mesh="L" euler="0.3 0.2 0.1"/>
      <geom type="mesh" mesh="Lm" pos="0.1 0 0"/>
      <geom type="mesh" mesh="Lr" pos="0 0.1 0" quat="0 1 0 0" mass="2"/>
      <geom type="box" mesh="ring" pos="0 0 0.2"/>
      <geom type="capsule" mesh="L" pos="0 0 -0.2" fitscale="1.2"/>
      <body name="static1" pos="0.3 0 0" quat="0.7 0 0.7 0">
        <geom type="sphere" size="0.05"/>
        <site name="s1" pos="0.1 0 0"/>
        <body name="moving" pos="0 0 0.1"><joint axis="0 1 0"/><geom type="capsule" size="0.02 0.1"/></body>
      </body>
      <body name="ring_body" pos="0 0.3 0"><joint type="slide"/><geom type="mesh" mesh="ring"/></body>
    </body>
    <body name="static_top" pos="1 1 0"><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>)";
  const std::string defaults = R"(<default><mesh scale="0.9 1.1 1"/><default class="mirror"><mesh scale="-1 1 1"/></default></default>)";
  ExpectSameAsMujoco(WriteFile(dir + "/legacy.xml", "<mujoco><compiler angle=\"radian\" eulerseq=\"XYZ\"/>" + defaults + parts + "</mujoco>"));
  ExpectSameAsMujoco(WriteFile(dir + "/fused.xml", "<mujoco><compiler angle=\"radian\" fusestatic=\"true\" inertiafromgeom=\"true\" "
                                                   "boundmass=\"0.01\" settotalmass=\"20\"/>" + defaults + parts + "</mujoco>"));
  ExpectSameAsMujoco(WriteFile(dir + "/exact.xml", "<mujoco><compiler angle=\"radian\" exactmeshinertia=\"true\"/>" + defaults + parts + "</mujoco>"));
}

TEST(MjcfMujocoParity, ObjMeshes) {
  const std::string dir = test::TempDir();
  test::WriteObj(dir + "/l.obj", test::VoxelSurface(test::LShape(), Vec3(0.1, 0.05, 0.08), Vec3(0.03, -0.02, 0.01)));
  for (const char* compiler : {"", R"(<compiler exactmeshinertia="true"/>)"}) {
    ExpectSameAsMujoco(WriteFile(dir + "/obj.xml", std::string("<mujoco>") + compiler + R"(
      <asset><mesh name="L" file="l.obj" scale="1 2 1"/></asset>
      <worldbody><body name="a"><freejoint/><geom type="mesh" mesh="L" density="500"/>
        <geom type="mesh" mesh="L" pos="0.3 0 0"/></body></worldbody></mujoco>)"));
  }
}

TEST(MjcfMujocoParity, DebianHumanoid) {
  const std::string path = "/usr/share/mujoco/model/humanoid/humanoid.xml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " missing (Debian package libmujoco-samples)";
  ExpectSameAsMujoco(path);
}

// A MuJoCo 2.2.2-loadable copy of a Unitree G1 file, written for MuJoCo 3: drops what 2.2.2
// rejects and means nothing for the compared quantities (joint actuator force ranges, solver
// options, sensors), keeps autolimits' MuJoCo 3 meaning, and turns position actuators with kv
// into the equivalent general actuators.
std::string Mujoco222Copy(const std::string& path, const std::string& dir) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  s = std::regex_replace(s, std::regex(R"re(\s(actuatorfrcrange|actuatorfrclimited|ls_iterations)="[^"]*")re"), "");
  s = std::regex_replace(s, std::regex(R"(integrator="implicitfast")"), R"(integrator="implicit")");
  s = std::regex_replace(s, std::regex(R"(<flag eulerdamp="disable"\s*/>)"), "");
  s = std::regex_replace(s, std::regex(R"(<sensor>[\s\S]*?</sensor>)"), "");
  const std::string meshdir = (std::filesystem::path(path).parent_path() / "meshes").string();
  s = std::regex_replace(s, std::regex(R"(meshdir="meshes")"), "meshdir=\"" + meshdir + "\"");
  if (s.find("autolimits") == std::string::npos) s = std::regex_replace(s, std::regex("<compiler "), R"(<compiler autolimits="true" )");
  const std::regex position(R"re(<position([^>]*)\skp="([^"]*)"([^>]*)\skv="([^"]*)"([^>]*)/>)re");
  s = std::regex_replace(s, position, R"(<general$1$3$5 biastype="affine" gainprm="$2" biasprm="0 -$2 -$4"/>)");
  const std::string out = dir + "/" + std::filesystem::path(path).filename().string();
  std::ofstream(out) << s;
  // Scene files include a robot file: give the copy a copy of it.
  std::smatch include;
  if (std::regex_search(s, include, std::regex(R"re(<include file="([^"]+)")re")))
    Mujoco222Copy((std::filesystem::path(path).parent_path() / include[1].str()).string(), dir);
  return out;
}

class MjcfMujocoParityG1 : public ::testing::TestWithParam<const char*> {};

TEST_P(MjcfMujocoParityG1, SameAsLibmujoco) {
  RFB_REQUIRE_EXTERNAL(path, std::string("models/unitree_g1/") + GetParam());
  const std::string dir = test::TempDir();
  const RobotModel ours = LoadMjcf(path);
  MjModelPtr m = LoadWithMujoco(Mujoco222Copy(path, dir));
  if (m) ExpectSameAsMujoco(ours, m.get());
}

INSTANTIATE_TEST_SUITE_P(UnitreeFiles, MjcfMujocoParityG1,
                         ::testing::Values("g1_29dof.xml", "g1_23dof.xml", "g1_29dof_rev_1_0.xml",
                                           "g1_mjlab_capsules.xml", "scene_29dof.xml", "scene_23dof.xml"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
}  // namespace rfb::sim

#endif  // RFB_WITH_MUJOCO
