// Parity of the project's importers + kinematics with MuJoCo 2.2.2's compiler, for every G1 file,
// Debian's humanoid and the project's own G1; that the checks fail when they should; and the
// 2.2.2-compatible conversion of MuJoCo 3 attributes.
#ifdef RFB_WITH_MUJOCO  // the whole file asks libmujoco
#include "sim/mujoco/parity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sim/model/load_model.h"
#include "sim/mujoco/mujoco222_compat.h"
#include "sim/mujoco/mujoco_model.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const CheckRow* FindRow(const CheckReport& report, const std::string& prefix) {
  for (const CheckRow& row : report.rows)
    if (row.quantity.rfind(prefix, 0) == 0) return &row;
  return nullptr;
}

void ExpectAllPass(const CheckReport& report) {
  ASSERT_FALSE(report.rows.empty());
  for (const CheckRow& row : report.rows) {
    EXPECT_TRUE(row.pass) << report.file << ": " << row.quantity << " = " << row.max_difference << " > "
                          << row.tolerance << " at " << row.worst;
    std::printf("  %-52s %-10.3g (tol %.0e) %s\n", row.quantity.c_str(), row.max_difference, row.tolerance,
                row.worst.c_str());
  }
  for (const std::string& note : report.notes)
    if (note.find("not built") != std::string::npos) ADD_FAILURE() << note;
}

CheckReport CheckFile(const std::string& path, bool floating_base = false) {
  LoadOptions load;
  load.urdf.floating_base = floating_base;
  const RobotModel model = LoadRobotModel(path, load);
  ModelParityOptions options;
  options.urdf_floating_base = floating_base;
  return CheckParityWithMujoco(model, path, options);
}

class UnitreeG1Parity : public ::testing::TestWithParam<const char*> {};

TEST_P(UnitreeG1Parity, MatchesMujoco) {
  RFB_REQUIRE_EXTERNAL(path, std::string("models/unitree_g1/") + GetParam());
  ExpectAllPass(CheckFile(path));
}

INSTANTIATE_TEST_SUITE_P(AllFiles, UnitreeG1Parity,
                         ::testing::Values("g1_23dof.xml", "g1_29dof.xml", "g1_29dof_rev_1_0.xml",
                                           "g1_mjlab_capsules.xml", "scene_23dof.xml", "scene_29dof.xml",
                                           "g1_29dof_rev_1_0.urdf"),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

TEST(Parity, UnitreeG1UrdfWithFloatingBase) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof_rev_1_0.urdf");
  const CheckReport report = CheckFile(path, /*floating_base=*/true);
  ExpectAllPass(report);
  EXPECT_EQ(FindRow(report, "nq")->worst, "36 vs 36");
}

TEST(Parity, DebianHumanoid) {
  const std::string path = "/usr/share/mujoco/model/humanoid/humanoid.xml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not installed (libmujoco-samples)";
  ExpectAllPass(CheckFile(path));
}

TEST(Parity, ProjectG1) {
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not written yet";
  ExpectAllPass(CheckFile(path));
}

TEST(Parity, ProjectG1AgainstMjlab) {
  const std::string path = test::SourcePath("data/robots/g1/g1_29dof.xml");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not written yet";
  RFB_REQUIRE_EXTERNAL(reference, "models/unitree_g1/g1_mjlab_capsules.xml");
  const CheckReport report = CompareWithReference(LoadRobotModel(path), LoadRobotModel(reference));
  ExpectAllPass(report);
}

TEST(Parity, OlderG1KinematicsFailAgainstRev10) {
  // Unitree's g1_29dof.xml predates rev_1_0 (other waist and torso): the comparison must see it.
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof.xml");
  RFB_REQUIRE_EXTERNAL(reference, "models/unitree_g1/g1_mjlab_capsules.xml");
  const CheckReport report = CompareWithReference(LoadRobotModel(path), LoadRobotModel(reference));
  EXPECT_FALSE(report.passed());
  EXPECT_TRUE(FindRow(report, "joint names")->pass);
  EXPECT_FALSE(FindRow(report, "total mass")->pass);
  EXPECT_FALSE(FindRow(report, "body positions")->pass);
}

// A small model whose mass comes from geoms, with a free joint, offset hinges and a site.
constexpr const char* kSmallXml = R"(<mujoco model="small">
  <compiler angle="radian"/>
  <worldbody>
    <body name="torso" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.15 0.2"/>
      <body name="thigh" pos="0 0.1 -0.2">
        <joint name="hip" axis="0 1 0" pos="0 0 0.02" range="-1 1" armature="0.01" damping="0.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05"/>
        <site name="knee" pos="0 0 -0.4"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor name="hip" joint="hip" gear="2" ctrlrange="-1 1"/></actuator>
</mujoco>)";

TEST(Parity, ChecksFailWhenTheModelDiffers) {
  const std::string path = WriteFile(test::TempDir(), "small.xml", kSmallXml);
  const RobotModel original = LoadRobotModel(path);
  ExpectAllPass(CheckParityWithMujoco(original, path));
  struct Case {
    const char* row;
    std::function<void(RobotModel&)> change;
  };
  const std::vector<Case> cases = {
      {"body mass", [](RobotModel& m) { m.bodies[2].inertial.mass *= 1 + 1e-5; }},
      {"body COM", [](RobotModel& m) { m.bodies[2].inertial.com.x() += 1e-6; }},
      {"body inertia", [](RobotModel& m) { m.bodies[1].inertial.inertia(0, 1) += 1e-5 * m.bodies[1].inertial.inertia.norm(); }},
      {"FK body positions", [](RobotModel& m) { m.joints[1].axis = Vec3(1e-6, 1, 0).normalized(); }},
      {"joint armature", [](RobotModel& m) { m.joints[1].armature *= 1.001; }},
      {"actuator gear", [](RobotModel& m) { m.actuators[0].gear = 2.5; }},
      {"joint limited", [](RobotModel& m) { m.joints[1].limited = false; }},
      {"nsite", [](RobotModel& m) { m.sites.clear(); m.bodies[2].sites.clear(); }},
  };
  for (const Case& c : cases) {
    RobotModel changed = original;
    c.change(changed);
    const CheckReport report = CheckParityWithMujoco(changed, path);
    const CheckRow* row = FindRow(report, c.row);
    ASSERT_NE(row, nullptr) << c.row;
    EXPECT_FALSE(row->pass) << c.row << " should fail";
    EXPECT_FALSE(report.passed());
  }
}

// ------------------------------------------------------------------- 2.2.2-compatible files

constexpr const char* kMujoco3Xml = R"(<mujoco model="m3">
  <compiler angle="radian"/>
  <option timestep="0.004" integrator="implicitfast" ls_iterations="20"><flag eulerdamp="disable"/></option>
  <default>
    <default class="servo"><joint actuatorfrcrange="-10 10" armature="0.05"/></default>
  </default>
  <worldbody>
    <body name="arm" pos="0 0 1">
      <joint name="a" class="servo" axis="0 1 0" range="-1 2"/>
      <inertial pos="0.5 0 0" mass="2" diaginertia="0.1 0.2 0.3"/>
      <body name="fore" pos="1 0 0">
        <joint name="b" class="servo" axis="0 1 0" range="-0.5 0.5"/>
        <inertial pos="0.2 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="pa" joint="a" kp="100" dampratio="0.7" gear="2" inheritrange="0.5"/>
    <motor name="mb" joint="b" forcerange="-3 4"/>
  </actuator>
  <sensor><jointactuatorfrc name="fa" joint="a"/><jointpos name="qa" joint="a"/></sensor>
</mujoco>)";

TEST(Mujoco222Compat, TranslatesMujoco3Attributes) {
  const std::string path = WriteFile(test::TempDir(), "m3.xml", kMujoco3Xml);
  const CompatModel compat = MakeMujoco222Compatible(path);
  MjModelPtr m = CompileMujocoText(compat);
  ASSERT_EQ(m->nu, 2);
  EXPECT_EQ(m->opt.integrator, mjINT_IMPLICIT);
  EXPECT_EQ(m->nsensor, 1);  // jointactuatorfrc dropped, jointpos kept
  EXPECT_TRUE(m->jnt_limited[0]);  // autolimits made explicit
  // inheritrange 0.5 of [-1, 2]: centre 0.5, half width 0.75.
  EXPECT_NEAR(m->actuator_ctrlrange[0], -0.25, 1e-12);
  EXPECT_NEAR(m->actuator_ctrlrange[1], 1.25, 1e-12);
  // dampratio: kv = 0.7 * 2 * sqrt(kp * M0 / gear^2) with M0 = Iyy + m d^2 + armature of joint a at
  // qpos0 (the child body adds its own: 0.01 + 1 * 1.2^2).
  const double m0 = 0.2 + 2 * 0.25 + 0.05 + 0.01 + 1 * 1.2 * 1.2;
  EXPECT_NEAR(m->actuator_gainprm[0], 100, 1e-12);
  EXPECT_NEAR(m->actuator_biasprm[mjNBIAS * 0 + 1], -100, 1e-12);
  EXPECT_NEAR(-m->actuator_biasprm[mjNBIAS * 0 + 2], 0.7 * 2 * std::sqrt(100 * m0 / 4), 1e-9);
  // actuatorfrcrange -10..10 through gear 2 -> forcerange -5..5; with an own range -> intersection.
  EXPECT_TRUE(m->actuator_forcelimited[0]);
  EXPECT_NEAR(m->actuator_forcerange[0], -5, 1e-12);
  EXPECT_NEAR(m->actuator_forcerange[1], 5, 1e-12);
  EXPECT_NEAR(m->actuator_forcerange[2], -3, 1e-12);
  EXPECT_NEAR(m->actuator_forcerange[3], 4, 1e-12);
  bool noted_dampratio = false, noted_solver = false;
  for (const CompatChange& c : compat.changes) {
    noted_dampratio |= c.kind == "dampratio";
    noted_solver |= c.kind == "solver option";
  }
  EXPECT_TRUE(noted_dampratio);
  EXPECT_TRUE(noted_solver);
}

TEST(Mujoco222Compat, InlinesIncludesAndRejectsCycles) {
  const std::string dir = test::TempDir();
  WriteFile(dir, "part.xml", R"(<mujoco><worldbody><body name="b"><freejoint/><geom size="0.1"/></body></worldbody></mujoco>)");
  const std::string main = WriteFile(dir, "main.xml", R"(<mujoco>
  <include file="part.xml"/>
  <worldbody><geom name="floor" type="plane" size="1 1 0.1"/></worldbody>
</mujoco>)");
  MjModelPtr m = CompileMujocoText(MakeMujoco222Compatible(main));
  EXPECT_EQ(m->nbody, 2);
  EXPECT_EQ(m->ngeom, 2);
  WriteFile(dir, "a.xml", "<mujoco>\n<include file=\"b.xml\"/>\n</mujoco>");
  const std::string b = WriteFile(dir, "b.xml", "<mujoco>\n<include file=\"a.xml\"/>\n</mujoco>");
  try {
    MakeMujoco222Compatible(b);
    ADD_FAILURE() << "expected an include cycle error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("include cycle"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a.xml:2"), std::string::npos) << e.what();
  }
  const std::string missing = WriteFile(dir, "missing.xml", "<mujoco>\n<include file=\"nope.xml\"/>\n</mujoco>");
  EXPECT_THROW(MakeMujoco222Compatible(missing), InputError);
}

}  // namespace
}  // namespace rfb::sim
#endif  // RFB_WITH_MUJOCO
