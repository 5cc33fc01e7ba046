// CompareWithReference on models built in code.
#include "sim/kin/model_check.h"

#include <gtest/gtest.h>

namespace rfb::sim {
namespace {

RobotModel Arm(double link_length, double mass) {
  RobotModel m;
  m.source_file = "arm";
  m.bodies.resize(3);
  m.bodies[0].name = "world";
  for (int b = 1; b < 3; ++b) {
    m.bodies[b].name = "link" + std::to_string(b);
    m.bodies[b].parent = b - 1;
    m.bodies[b].inertial.mass = mass;
    m.bodies[b].inertial.inertia = Mat3::Identity() * 0.01;
    m.joints.emplace_back();
    m.joints.back().name = "joint" + std::to_string(b);
    m.joints.back().body = b;
    m.joints.back().axis = Vec3::UnitY();
    m.joints.back().limited = true;
    m.joints.back().range[0] = -1;
    m.joints.back().range[1] = 1;
    m.bodies[b].joints = {b - 1};
  }
  m.bodies[2].pos = Vec3(link_length, 0, 0);
  m.Finalize();
  return m;
}

TEST(KinModelCheck, IdenticalModelsPass) {
  const CheckReport report = CompareWithReference(Arm(0.5, 1.0), Arm(0.5, 1.0));
  EXPECT_TRUE(report.passed());
  for (const CheckRow& row : report.rows) EXPECT_EQ(row.max_difference, 0.0) << row.quantity;
}

TEST(KinModelCheck, DetectsGeometryMassAndNames) {
  // 2 mm longer: the tip body moves by up to 2 mm.
  const CheckReport longer = CompareWithReference(Arm(0.502, 1.0), Arm(0.5, 1.0));
  EXPECT_FALSE(longer.passed());
  EXPECT_NEAR(longer.rows.back().max_difference, 0.002, 1e-12);
  // 0.4% heavier passes the 0.5% rule; 1% does not.
  EXPECT_TRUE(CompareWithReference(Arm(0.5, 1.004), Arm(0.5, 1.0)).passed());
  EXPECT_FALSE(CompareWithReference(Arm(0.5, 1.01), Arm(0.5, 1.0)).passed());
  RobotModel renamed = Arm(0.5, 1.0);
  renamed.joints[1].name = "elbow";
  const CheckReport names = CompareWithReference(renamed, Arm(0.5, 1.0));
  EXPECT_FALSE(names.passed());
  EXPECT_EQ(names.rows[0].max_difference, 1);
}

}  // namespace
}  // namespace rfb::sim
