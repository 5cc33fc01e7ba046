// The URDF importer against MuJoCo 2.2.2's own URDF compiler, and its errors on bad input.
#include "sim/urdf/urdf_importer.h"

#include <gtest/gtest.h>

#include <fstream>

#ifdef RFB_WITH_MUJOCO
#include "sim/mujoco/mujoco_model.h"
#include "sim/mujoco/parity.h"
#endif
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

#ifdef RFB_WITH_MUJOCO
void ExpectParity(const std::string& path, const UrdfOptions& options = {}) {
  const RobotModel model = LoadUrdf(path, options);
  ModelParityOptions parity;
  parity.urdf_floating_base = options.floating_base;
  const CheckReport report = CheckParityWithMujoco(model, path, parity);
  for (const CheckRow& row : report.rows)
    EXPECT_TRUE(row.pass) << row.quantity << ": " << row.max_difference << " > " << row.tolerance << " at " << row.worst;
  for (const std::string& note : report.notes)
    if (note.find("not built") != std::string::npos) ADD_FAILURE() << note;
}
#endif  // RFB_WITH_MUJOCO

// Fixed joints at several depths (fused, mass merged or discarded at the world), a link without
// <inertial> whose mass comes from its collision primitives, continuous / prismatic / revolute
// joints (one with lower == upper: unlimited), damping and friction, rpy origins, a planar joint.
constexpr const char* kMixedUrdf = R"(<?xml version="1.0"?>
<robot name="mixed">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base">
    <inertial><origin xyz="0 0 0.1" rpy="0.1 0 0"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.04"/></inertial>
    <collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision>
  </link>
  <link name="base_cover">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="cover_fixed" type="fixed"><parent link="base"/><child link="base_cover"/><origin xyz="0 0 0.3"/></joint>
  <link name="upper">
    <inertial><origin xyz="0.1 0 0" rpy="0 0.3 0.2"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.02" iyz="0" izz="0.015"/></inertial>
    <visual><geometry><cylinder radius="0.05" length="0.3"/></geometry><material name="red"/></visual>
    <collision><origin xyz="0.15 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0.2 0.2" rpy="0.2 -0.1 0.3"/><axis xyz="0 1 1"/>
    <limit lower="-1" upper="1.5" effort="30" velocity="3"/><dynamics damping="0.3" friction="0.1"/></joint>
  <link name="hand_plate">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="plate_fixed" type="fixed"><parent link="upper"/><child link="hand_plate"/><origin xyz="0.3 0 0" rpy="0 0 0.5"/></joint>
  <link name="finger">
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
    <collision><origin xyz="0.05 0 0" rpy="0.3 0 0"/><geometry><box size="0.04 0.02 0.01"/></geometry></collision>
  </link>
  <joint name="finger_spin" type="continuous"><parent link="hand_plate"/><child link="finger"/><origin xyz="0 0 0.05"/><axis xyz="1 0 0"/></joint>
  <link name="slider">
    <inertial><mass value="0.2"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="slider"/><origin xyz="0 -0.2 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.2" effort="10" velocity="1"/></joint>
  <link name="stuck">
    <inertial><mass value="0.1"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="stuck_hinge" type="revolute"><parent link="slider"/><child link="stuck"/><axis xyz="0 0 1"/>
    <limit lower="0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <link name="puck">
    <inertial><mass value="0.2"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="table" type="planar"><parent link="base"/><child link="puck"/><origin xyz="0.3 0 0"/><axis xyz="0 0.6 0.8"/></joint>
</robot>
)";

#ifdef RFB_WITH_MUJOCO  // comparisons with MuJoCo's own URDF compiler
TEST(UrdfImporter, MixedModelMatchesMujoco) {
  const std::string path = WriteFile(test::TempDir(), "mixed.urdf", kMixedUrdf);
  ExpectParity(path);
  const RobotModel model = LoadUrdf(path);
  // base, base_cover are welded to the world (fused, their mass is lost); hand_plate is fused
  // into upper; the planar joint is three joints.
  EXPECT_EQ(model.FindBody("base"), -1);
  EXPECT_EQ(model.FindBody("hand_plate"), -1);
  EXPECT_EQ(model.joints.size(), 7u);
  EXPECT_GE(model.FindJoint("table_TX"), 0);
  const Joint& stuck = model.joints[model.FindJoint("stuck_hinge")];
  EXPECT_FALSE(stuck.limited);
  const Joint& shoulder = model.joints[model.FindJoint("shoulder")];
  EXPECT_TRUE(shoulder.limited);
  EXPECT_DOUBLE_EQ(shoulder.damping, 0.3);
  EXPECT_DOUBLE_EQ(shoulder.frictionloss, 0.1);
  EXPECT_TRUE(shoulder.actuator_force_limited);
  EXPECT_DOUBLE_EQ(shoulder.actuator_force_range[1], 30);
  const Body& upper = model.bodies[model.FindBody("upper")];
  EXPECT_NEAR(upper.inertial.mass, 1.8, 1e-12);  // 1.5 + the fused hand plate's 0.3
  const Body& finger = model.bodies[model.FindBody("finger")];
  EXPECT_GT(finger.inertial.mass, 0.0);          // from its collision sphere and box
}

TEST(UrdfImporter, MixedModelWithFloatingBaseMatchesMujoco) {
  const std::string path = WriteFile(test::TempDir(), "mixed.urdf", kMixedUrdf);
  UrdfOptions options;
  options.floating_base = true;
  ExpectParity(path, options);
  const RobotModel model = LoadUrdf(path, options);
  ASSERT_GE(model.FindBody("base"), 0);
  EXPECT_EQ(model.joints[model.bodies[model.FindBody("base")].joints[0]].type, JointType::kFree);
  EXPECT_NEAR(model.bodies[model.FindBody("base")].inertial.mass, 2.5, 1e-12);  // cover fused in
}

TEST(UrdfImporter, WorldLinkIsTheWorldBody) {
  const std::string dir = test::TempDir();
  const std::string path = WriteFile(dir, "world.urdf", R"(<robot name="w">
  <link name="world"/>
  <link name="cart"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="float" type="floating"><parent link="world"/><child link="cart"/><origin xyz="0 0 1"/></joint>
  <link name="pole"><inertial><origin xyz="0 0 0.5"/><mass value="0.5"/><inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.001"/></inertial></link>
  <joint name="hinge" type="continuous"><parent link="cart"/><child link="pole"/><axis xyz="0 1 0"/></joint>
</robot>)");
  ExpectParity(path);
  const RobotModel model = LoadUrdf(path);
  EXPECT_EQ(model.nq(), 8);
  EXPECT_EQ(model.bodies.size(), 3u);
}

TEST(UrdfImporter, UnitreeG1MatchesMujocoFixedBase) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof_rev_1_0.urdf");
  const RobotModel model = LoadUrdf(path);
  EXPECT_EQ(model.nq(), 29);
  EXPECT_EQ(model.bodies.size(), 30u);
  EXPECT_NEAR(model.TotalMass(), 29.527142, 1e-6);  // pelvis and its contour welded to the world
  MjModelPtr mj = CompileMujocoFile(path);
  EXPECT_NEAR(model.TotalMass(), mj_getTotalmass(mj.get()), 1e-12);
  EXPECT_EQ(static_cast<int>(model.geoms.size()), mj->ngeom);
  for (const Geom& g : model.geoms)
    if (g.type == GeomType::kMesh) {
      EXPECT_FALSE(model.meshes[g.mesh].vertices.empty());
    }
}

#endif  // RFB_WITH_MUJOCO

TEST(UrdfImporter, UnitreeG1FloatingBase) {
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof_rev_1_0.urdf");
  UrdfOptions options;
  options.floating_base = true;
  const RobotModel model = LoadUrdf(path, options);
  EXPECT_EQ(model.nq(), 36);
  EXPECT_EQ(model.nv(), 35);
  EXPECT_NEAR(model.TotalMass(), 33.341142, 1e-6);
  EXPECT_EQ(model.joints[0].name, "floating_base_joint");
}

void ExpectError(const std::string& xml, const std::string& where, const std::string& what) {
  const std::string path = WriteFile(test::TempDir(), "bad.urdf", xml);
  try {
    LoadUrdf(path);
    ADD_FAILURE() << "expected InputError containing '" << what << "'";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path + ":" + where), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  }
}

constexpr const char* kLink = R"(<link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>)";
TEST(UrdfImporter, BadInputNamesFileAndLine) {
  ExpectError("<robot name=\"r\">\n<link name=\"a\">\n</robot>\n", "2", "malformed XML");  // tinyxml2: the unclosed element
  ExpectError(std::string("<robot name=\"r\">\n") + kLink + "\n<link name=\"b\"/>\n"
              "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>\n"
              "<axis xyz=\"0 0 0\"/><limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n</robot>",
              "5", "zero-length axis");
  ExpectError(std::string("<robot name=\"r\">\n") + kLink + "\n<joint name=\"j\" type=\"fixed\">\n"
              "<parent link=\"a\"/><child link=\"nope\"/></joint>\n</robot>",
              "4", "no link named 'nope'");
  ExpectError(std::string("<robot name=\"r\">\n") + kLink + "\n<link name=\"b\">\n"
              "<inertial><mass value=\"nan\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n</robot>",
              "4", "not a finite number");
  ExpectError(std::string("<robot name=\"r\">\n") + kLink + "\n<link name=\"b\"/>\n"
              "<joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>",
              "3", "no mass");
  ExpectError(std::string("<robot name=\"r\">\n") + kLink + "\n<link name=\"b\">\n"
              "<collision><geometry><torus r=\"1\"/></geometry></collision></link>\n</robot>",
              "4", "unknown geometry");
  ExpectError(std::string("<robot name=\"r\">\n") + kLink + "\n<link name=\"b\">\n"
              "<collision><geometry><mesh filename=\"missing.stl\"/></geometry></collision></link>\n"
              "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>",
              "4", "missing.stl");
}

}  // namespace
}  // namespace rfb::sim
