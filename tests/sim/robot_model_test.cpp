#include "sim/model/robot_model.h"

#include <gtest/gtest.h>

#include "sim/util/error.h"

namespace rfb::sim {
namespace {

// world <- base (free joint) <- arm (hinge about y).
RobotModel TwoBodyModel() {
  RobotModel m;
  m.bodies.resize(3);
  m.bodies[0].name = "world";
  Body& base = m.bodies[1];
  base.name = "base";
  base.parent = 0;
  base.pos = Vec3(0, 0, 1);
  base.inertial.mass = 2.0;
  base.inertial.inertia = Mat3::Identity() * 0.1;
  Body& arm = m.bodies[2];
  arm.name = "arm";
  arm.parent = 1;
  arm.pos = Vec3(0.5, 0, 0);
  arm.inertial.mass = 1.0;
  arm.inertial.inertia = Mat3::Identity() * 0.01;
  m.joints.resize(2);
  m.joints[0].name = "root";
  m.joints[0].type = JointType::kFree;
  m.joints[0].body = 1;
  m.joints[1].name = "elbow";
  m.joints[1].type = JointType::kHinge;
  m.joints[1].axis = Vec3::UnitY();
  m.joints[1].body = 2;
  m.joints[1].ref = 0.25;
  base.joints = {0};
  arm.joints = {1};
  return m;
}

TEST(RobotModel, FinalizeAssignsAddressesInBodyOrder) {
  RobotModel m = TwoBodyModel();
  m.Finalize();
  EXPECT_EQ(m.nq(), 8);
  EXPECT_EQ(m.nv(), 7);
  EXPECT_EQ(m.joints[0].qpos_address, 0);
  EXPECT_EQ(m.joints[1].qpos_address, 7);
  EXPECT_EQ(m.joints[1].dof_address, 6);
  EXPECT_DOUBLE_EQ(m.TotalMass(), 3.0);
  VecX q0 = m.ReferenceQpos();
  EXPECT_DOUBLE_EQ(q0[2], 1.0);   // free joint starts at the body's position
  EXPECT_DOUBLE_EQ(q0[3], 1.0);   // identity quaternion, w first
  EXPECT_DOUBLE_EQ(q0[7], 0.25);  // hinge at ref
  EXPECT_EQ(m.FindJoint("elbow"), 1);
  EXPECT_EQ(m.FindBody("nope"), -1);
}

TEST(RobotModel, FinalizeRejectsZeroAxisAndMasslessMovingBody) {
  RobotModel zero_axis = TwoBodyModel();
  zero_axis.joints[1].axis = Vec3::Zero();
  zero_axis.joints[1].source = {"robot.xml", 12};
  try {
    zero_axis.Finalize();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("robot.xml:12"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("zero-length axis"), std::string::npos) << e.what();
  }
  RobotModel massless = TwoBodyModel();
  massless.bodies[2].inertial.mass = 0.0;
  EXPECT_THROW(massless.Finalize(), InputError);
}

}  // namespace
}  // namespace rfb::sim
