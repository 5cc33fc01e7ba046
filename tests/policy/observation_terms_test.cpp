// sim/env observation terms: each term against values computed by hand, scales, layout, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/env/observation_terms.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

// A floating base and two hinges: qpos = [x y z qw qx qy qz q1 q2], qvel = [v(world) w(body) dq1 dq2].
ObservationContext TwoJointContext() {
  ObservationContext c;
  c.qpos.resize(9);
  // The root rotated by 90 deg about z, then 30 deg about its own y (a pitched, yawed body).
  const Quat q = Quat(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(std::numbers::pi / 6, Vec3::UnitY()));
  c.qpos << 0.1, 0.2, 0.7, q.w(), q.x(), q.y(), q.z(), 0.4, -0.3;
  c.qvel.resize(8);
  c.qvel << 1.0, 2.0, 3.0, 0.5, -0.6, 0.7, 1.5, -2.5;
  c.time = 0.3;
  c.root_qpos = 0;
  c.root_dof = 0;
  c.joint_qpos = {8, 7};  // the policy's order differs from the model's
  c.joint_dof = {7, 6};
  c.default_joint_pos = VecX(2);
  c.default_joint_pos << -0.1, 0.25;
  c.last_action = VecX(2);
  c.last_action << 0.9, -0.8;
  c.velocity_command = Vec3(0.5, -0.2, 0.3);
  return c;
}

ObservationTermConfig Term(const std::string& name, std::vector<double> scale = {1.0}, TermParameters params = {}) {
  return {name, std::move(scale), std::move(params), "test.toml:1"};
}

VecX Compute(const std::vector<ObservationTermConfig>& terms, const ObservationContext& c, int joints = 2) {
  const ObservationBuilder builder(terms, joints, true, c.reference != nullptr);
  VecX obs;
  builder.Compute(c, &obs);
  EXPECT_EQ(obs.size(), builder.size());
  return obs;
}

TEST(ObservationTerms, RootTermsByHand) {
  const ObservationContext c = TwoJointContext();
  // Hand-computed: R = Rz(90) Ry(30); rows of R^T are the body axes in world.
  const double s = 0.5, k = std::sqrt(3.0) / 2;  // sin 30, cos 30
  Mat3 rz, ry;
  rz << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  ry << k, 0, s, 0, 1, 0, -s, 0, k;
  const Mat3 r = rz * ry;
  const Vec3 gravity = r.transpose() * Vec3(0, 0, -1);
  // unitree_rl_gym's get_gravity_orientation formula, written out from the quaternion.
  const double w = c.qpos[3], x = c.qpos[4], y = c.qpos[5], z = c.qpos[6];
  EXPECT_NEAR(gravity.x(), 2 * (-z * x + w * y), 1e-12);
  EXPECT_NEAR(gravity.y(), -2 * (z * y + w * x), 1e-12);
  EXPECT_NEAR(gravity.z(), 1 - 2 * (w * w + z * z), 1e-12);
  EXPECT_NEAR(gravity.x(), s, 1e-12);  // pitched forward by 30 deg: gravity has +x in the body frame
  EXPECT_NEAR(gravity.z(), -k, 1e-12);

  const VecX ang = Compute({Term("base_ang_vel", {0.25})}, c);
  EXPECT_DOUBLE_EQ(ang[0], 0.25 * 0.5);  // the free joint's angular velocity is already in the body frame
  EXPECT_DOUBLE_EQ(ang[1], 0.25 * -0.6);
  EXPECT_DOUBLE_EQ(ang[2], 0.25 * 0.7);

  const VecX g = Compute({Term("projected_gravity")}, c);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g[i], gravity[i], 1e-12) << i;

  const VecX lin = Compute({Term("base_lin_vel", {2.0})}, c);
  const Vec3 expected = 2.0 * (r.transpose() * Vec3(1.0, 2.0, 3.0));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(lin[i], expected[i], 1e-12) << i;
}

TEST(ObservationTerms, JointTermsCommandAndPhaseByHand) {
  const ObservationContext c = TwoJointContext();
  const VecX obs = Compute({Term("velocity_command", {2.0, 2.0, 0.25}), Term("joint_pos_rel"), Term("joint_pos"),
                            Term("joint_vel", {0.05}), Term("last_action"), Term("gait_phase", {1.0}, {{"period", 0.8}})},
                           c);
  ASSERT_EQ(obs.size(), 3 + 2 + 2 + 2 + 2 + 2);
  const double expected[] = {1.0, -0.4, 0.075,          // command * (2, 2, 0.25)
                             -0.3 - -0.1, 0.4 - 0.25,   // policy order: joint 2, joint 1
                             -0.3, 0.4,
                             0.05 * -2.5, 0.05 * 1.5,
                             0.9, -0.8,
                             std::sin(2 * std::numbers::pi * 0.375), std::cos(2 * std::numbers::pi * 0.375)};  // 0.3 / 0.8
  for (int i = 0; i < obs.size(); ++i) EXPECT_NEAR(obs[i], expected[i], 1e-15) << i;

  ObservationContext later = c;
  later.time = 0.8 + 0.2;  // one period later, a quarter period in
  const VecX phase = Compute({Term("gait_phase", {1.0}, {{"period", 0.8}})}, later);
  EXPECT_NEAR(phase[0], 1.0, 1e-12);
  EXPECT_NEAR(phase[1], 0.0, 1e-12);
  const VecX other_period = Compute({Term("gait_phase", {1.0}, {{"period", 2.0}})}, later);
  EXPECT_NEAR(other_period[0], std::sin(std::numbers::pi), 1e-12);  // 1.0 / 2.0 = half a period
}

TEST(ObservationTerms, LayoutOffsetsAndClip) {
  const ObservationContext c = TwoJointContext();
  const ObservationBuilder builder({Term("base_ang_vel"), Term("joint_vel"), Term("gait_phase")}, 2, true, false, 1.0);
  ASSERT_EQ(builder.layout().size(), 3u);
  EXPECT_EQ(builder.layout()[1].term, "joint_vel");
  EXPECT_EQ(builder.layout()[1].offset, 3);
  EXPECT_EQ(builder.layout()[2].offset, 5);
  EXPECT_EQ(builder.size(), 7);
  VecX obs;
  builder.Compute(c, &obs);
  EXPECT_EQ(obs[3], -1.0);  // qvel[7] = -2.5 clipped (policy order: joint 2 first)
  EXPECT_EQ(obs[4], 1.0);   // qvel[6] = 1.5 clipped
  EXPECT_EQ(obs[0], 0.5);   // inside the clip
}

TEST(ObservationTerms, ReferenceTermsReadTheReferenceFrame) {
  ObservationContext c = TwoJointContext();
  EXPECT_THROW(ObservationBuilder({Term("reference_joint_pos")}, 2, true, false), InputError);
  ReferenceFrame frame;
  frame.joint_pos = VecX(2);
  frame.joint_pos << 0.11, 0.22;
  frame.joint_vel = VecX(2);
  frame.joint_vel << -1.0, 2.0;
  c.reference = &frame;
  const VecX obs = Compute({Term("reference_joint_pos"), Term("reference_joint_vel", {0.5})}, c);
  EXPECT_EQ(obs[0], 0.11);
  EXPECT_EQ(obs[1], 0.22);
  EXPECT_EQ(obs[2], -0.5);
  EXPECT_EQ(obs[3], 1.0);
}

TEST(ObservationTerms, ConfigurationErrorsNameTheTerm) {
  auto message = [](const std::vector<ObservationTermConfig>& terms, bool floating = true) {
    try {
      ObservationBuilder(terms, 2, floating, false);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({Term("base_angular_velocity")}).find("test.toml:1: unknown observation term 'base_angular_velocity'"), std::string::npos);
  EXPECT_NE(message({Term("joint_vel", {1.0, 2.0, 3.0})}).find("scale has 3 values; expected 1 or 2"), std::string::npos);
  EXPECT_NE(message({Term("gait_phase", {1.0}, {{"periode", 1.0}})}).find("has no parameter 'periode' (it takes: period)"), std::string::npos);
  EXPECT_NE(message({Term("gait_phase", {1.0}, {{"period", 0.0}})}).find("period must be > 0"), std::string::npos);
  EXPECT_NE(message({Term("projected_gravity")}, false).find("needs a floating base"), std::string::npos);
  EXPECT_NE(message({}).find("no terms"), std::string::npos);
}

TEST(ObservationTerms, RegisteredTermsComposeWithBuiltIns) {
  RegisterObservationTerm({"test_root_height", "root z", {{"offset", 0.0}}, true, false, [](int, int) { return 1; },
                           [](const ObservationContext& c, const TermParameters& p, double* out) {
                             out[0] = c.qpos[c.root_qpos + 2] - p.at("offset");
                           }});
  const VecX obs = Compute({Term("test_root_height", {10.0}, {{"offset", 0.5}}), Term("last_action")}, TwoJointContext());
  EXPECT_NEAR(obs[0], 10.0 * (0.7 - 0.5), 1e-12);
  EXPECT_EQ(obs[1], 0.9);
  EXPECT_NE(FindObservationTerm("test_root_height"), nullptr);
}

}  // namespace
}  // namespace rfb::sim
