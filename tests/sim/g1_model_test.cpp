// The project's own G1 (data/robots/g1/g1_29dof.xml): its layout, actuators, contact design and
// standing keyframe, and its agreement with the real rev_1_0 model (mjlab's capsule G1 in
// $RFB_EXTERNAL_DATA; those comparisons skip cleanly without it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "sim/kin/configuration_sampler.h"
#include "sim/kin/kinematics.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/model/robot_model.h"
#include "tests/test_support.h"

#ifdef RFB_WITH_MUJOCO
#include <mujoco/mujoco.h>
#endif

namespace rfb::sim {
namespace {

const char* const kOwnG1 = "data/robots/g1/g1_29dof.xml";
const char* const kReferenceG1 = "models/unitree_g1/g1_mjlab_capsules.xml";

// qpos order of the 29 actuated joints (REFERENCES.md section 3), after the floating base.
const std::vector<std::string> kActuatedJointOrder = {
    "left_hip_pitch_joint",      "left_hip_roll_joint",      "left_hip_yaw_joint",
    "left_knee_joint",           "left_ankle_pitch_joint",   "left_ankle_roll_joint",
    "right_hip_pitch_joint",     "right_hip_roll_joint",     "right_hip_yaw_joint",
    "right_knee_joint",          "right_ankle_pitch_joint",  "right_ankle_roll_joint",
    "waist_yaw_joint",           "waist_roll_joint",         "waist_pitch_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint",
    "left_elbow_joint",          "left_wrist_roll_joint",    "left_wrist_pitch_joint",
    "left_wrist_yaw_joint",      "right_shoulder_pitch_joint", "right_shoulder_roll_joint",
    "right_shoulder_yaw_joint",  "right_elbow_joint",        "right_wrist_roll_joint",
    "right_wrist_pitch_joint",   "right_wrist_yaw_joint"};

// Key-body sites the tracking metrics use (REFERENCES.md section 5), named after their body.
const std::vector<std::string> kKeyBodySites = {
    "pelvis",        "left_hip_roll",  "left_knee",           "left_ankle_roll",
    "right_hip_roll", "right_knee",    "right_ankle_roll",    "torso",
    "left_shoulder_roll", "left_elbow", "left_wrist_yaw",     "right_shoulder_roll",
    "right_elbow",   "right_wrist_yaw"};

// One Unitree motor type: rotor armature (mjlab, kg m^2) and peak torque (N m).
struct Motor {
  double armature;
  double effort;
};

// The motor driving a joint, from its name (REFERENCES.md section 3).
Motor MotorOf(const std::string& joint) {
  auto has = [&](const char* part) { return joint.find(part) != std::string::npos; };
  if (has("hip_pitch") || has("hip_yaw") || has("waist_yaw")) return {0.01017752004, 88.0};  // 7520-14
  if (has("hip_roll") || has("knee")) return {0.025101925, 139.0};                            // 7520-22
  if (has("ankle") || has("waist_roll") || has("waist_pitch")) return {0.00721945, 50.0};     // 2 x 5020
  if (has("wrist_pitch") || has("wrist_yaw")) return {0.00425, 5.0};                           // 4010
  if (has("shoulder") || has("elbow") || has("wrist_roll")) return {0.003609725, 25.0};       // 5020
  ADD_FAILURE() << "no motor known for " << joint;
  return {0.0, 0.0};
}

class G1ModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new RobotModel(LoadMjcf(test::SourcePath(kOwnG1))); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static const RobotModel& model() { return *model_; }

 private:
  static RobotModel* model_;
};
RobotModel* G1ModelTest::model_ = nullptr;

// Lowest world z of a primitive collision geom on a body at world pose (pos, rot).
double LowestPointZ(const Geom& geom, const Vec3& body_pos, const Mat3& body_rot) {
  const Vec3 centre = body_pos + body_rot * geom.pos;
  const Mat3 rot = body_rot * geom.quat.toRotationMatrix();
  switch (geom.type) {
    case GeomType::kSphere:
      return centre.z() - geom.size[0];
    case GeomType::kCapsule:  // segment along local z, half-length size[1], radius size[0]
      return centre.z() - std::abs(rot(2, 2)) * geom.size[1] - geom.size[0];
    case GeomType::kBox:
      return centre.z() - (rot.row(2).cwiseAbs().transpose().cwiseProduct(geom.size)).sum();
    default:
      ADD_FAILURE() << "geom " << geom.name << " is not a primitive: " << ToString(geom.type);
      return 0.0;
  }
}

TEST_F(G1ModelTest, HasTheRev10Layout) {
  const RobotModel& m = model();
  EXPECT_EQ(m.nq(), 36);
  EXPECT_EQ(m.nv(), 35);
  EXPECT_EQ(m.nu(), 29);
  EXPECT_EQ(m.bodies.size(), 31u);  // world + 30 links
  for (const ImportWarning& w : m.warnings) ADD_FAILURE() << "import warning: " << w.message;

  ASSERT_EQ(m.joints.size(), kActuatedJointOrder.size() + 1);
  EXPECT_EQ(m.joints[0].type, JointType::kFree);
  EXPECT_EQ(m.joints[0].qpos_address, 0);
  EXPECT_EQ(m.bodies[m.joints[0].body].name, "pelvis");
  for (size_t i = 0; i < kActuatedJointOrder.size(); ++i) {
    const Joint& j = m.joints[i + 1];
    EXPECT_EQ(j.name, kActuatedJointOrder[i]);
    EXPECT_EQ(j.type, JointType::kHinge) << j.name;
    EXPECT_EQ(j.qpos_address, static_cast<int>(7 + i)) << j.name;
    EXPECT_TRUE(j.limited) << j.name;
    EXPECT_LT(j.range[0], j.range[1]) << j.name;
  }
}

TEST_F(G1ModelTest, ActuatorsArePdServosWithTheDefaultGainsAndTorqueLimits) {
  const RobotModel& m = model();
  const double omega = 2.0 * std::numbers::pi * 10.0;  // rad/s (REFERENCES.md section 4)
  const double zeta = 2.0;
  ASSERT_EQ(m.actuators.size(), kActuatedJointOrder.size());
  for (size_t i = 0; i < m.actuators.size(); ++i) {
    const Actuator& a = m.actuators[i];
    ASSERT_GE(a.joint, 0);
    const Joint& j = m.joints[a.joint];
    EXPECT_EQ(j.name, kActuatedJointOrder[i]) << "actuators follow the qpos order";
    EXPECT_EQ(a.name, j.name);
    const Motor motor = MotorOf(j.name);
    EXPECT_NEAR(j.armature, motor.armature, 1e-12) << j.name;
    EXPECT_EQ(a.type, ActuatorType::kPosition) << a.name;
    EXPECT_DOUBLE_EQ(a.gear, 1.0) << a.name;
    // Gains are written with 6 decimals.
    EXPECT_NEAR(a.kp, motor.armature * omega * omega, 1e-6) << a.name;
    EXPECT_NEAR(a.kv, 2.0 * zeta * motor.armature * omega, 1e-6) << a.name;
    EXPECT_TRUE(a.force_limited) << a.name;
    EXPECT_EQ(a.force_range[0], -motor.effort) << a.name;
    EXPECT_EQ(a.force_range[1], motor.effort) << a.name;
    EXPECT_TRUE(a.ctrl_limited) << a.name;
    EXPECT_EQ(a.ctrl_range[0], j.range[0]) << a.name;
    EXPECT_EQ(a.ctrl_range[1], j.range[1]) << a.name;
  }
}

TEST_F(G1ModelTest, TotalMassIsRev10s) {
  // Menagerie's rev_1_0 G1 sums to 33.341 kg (REFERENCES.md section 3).
  EXPECT_NEAR(model().TotalMass(), 33.341, 0.005 * 33.341);
}

TEST_F(G1ModelTest, CollisionGeometryIsPrimitiveAndFiltersAgreeAcrossEngines) {
  const RobotModel& m = model();
  EXPECT_TRUE(m.meshes.empty());
  int colliding = 0;
  for (const Geom& g : m.geoms) {
    EXPECT_TRUE(g.type == GeomType::kSphere || g.type == GeomType::kCapsule || g.type == GeomType::kBox)
        << g.name << " is " << ToString(g.type);
    if (!g.collides()) continue;
    ++colliding;
    EXPECT_EQ(g.friction[0], 1.0) << g.name;
    EXPECT_EQ(g.conaffinity & 1, 1) << g.name << " must touch the environment group";
  }
  EXPECT_GT(colliding, 20);
  // MuJoCo accepts a pair when (contype1 & conaffinity2) || (contype2 & conaffinity1), Bullet when
  // (group1 & mask2) && (group2 & mask1). The two agree on every pair only if the relation is
  // symmetric; check that it is.
  for (size_t a = 0; a < m.geoms.size(); ++a) {
    for (size_t b = a + 1; b < m.geoms.size(); ++b) {
      const Geom& g1 = m.geoms[a];
      const Geom& g2 = m.geoms[b];
      const bool one_way = (g1.contype & g2.conaffinity) != 0;
      const bool other_way = (g2.contype & g1.conaffinity) != 0;
      EXPECT_EQ(one_way, other_way) << g1.name << " / " << g2.name;
    }
  }
  // Four sphere contacts under each sole.
  for (const char* foot : {"left_ankle_roll_link", "right_ankle_roll_link"}) {
    const Body& body = m.bodies[m.FindBody(foot)];
    int spheres = 0;
    for (int g : body.geoms) spheres += m.geoms[g].type == GeomType::kSphere && m.geoms[g].collides();
    EXPECT_EQ(spheres, 4) << foot;
  }
}

TEST_F(G1ModelTest, KeyBodySitesSitAtTheirBodyOrigins) {
  const RobotModel& m = model();
  for (const std::string& name : kKeyBodySites) {
    const int site = m.FindSite(name);
    ASSERT_GE(site, 0) << "missing site " << name;
    const std::string body = name == "pelvis" ? "pelvis" : name + "_link";
    EXPECT_EQ(m.bodies[m.sites[site].body].name, body) << name;
    EXPECT_EQ(m.sites[site].pos, Vec3::Zero()) << name;
  }
  // Foot sites on the sole plane of the ankle roll frame (35 mm below it); the toe 10 cm ahead.
  for (const char* side : {"left", "right"}) {
    const std::string prefix = side;
    for (const char* part : {"_sole", "_heel", "_toe"}) {
      const int site = m.FindSite(prefix + part);
      ASSERT_GE(site, 0) << prefix + part;
      EXPECT_EQ(m.bodies[m.sites[site].body].name, prefix + "_ankle_roll_link");
      EXPECT_NEAR(m.sites[site].pos.z(), -0.035, 1e-12);
    }
    EXPECT_NEAR(m.sites[m.FindSite(prefix + "_toe")].pos.x(), 0.10, 1e-12);
  }
}

TEST_F(G1ModelTest, StandKeyframePutsTheSolesOnTheFloor) {
  const RobotModel& m = model();
  auto key = std::find_if(m.keyframes.begin(), m.keyframes.end(),
                          [](const Keyframe& k) { return k.name == "stand"; });
  ASSERT_NE(key, m.keyframes.end());
  ASSERT_EQ(key->qpos.size(), m.nq());
  ASSERT_EQ(key->ctrl.size(), m.nu());
  // The servos hold the keyframe's own pose.
  for (int i = 0; i < m.nu(); ++i)
    EXPECT_EQ(key->ctrl[i], key->qpos[m.joints[m.actuators[i].joint].qpos_address]) << i;
  // Soles level: hip pitch + knee + ankle pitch = 0 on both legs.
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    const auto q = [&](const std::string& joint) { return key->qpos[m.joints[m.FindJoint(joint)].qpos_address]; };
    EXPECT_NEAR(q(s + "_hip_pitch_joint") + q(s + "_knee_joint") + q(s + "_ankle_pitch_joint"), 0.0, 1e-12);
  }

  Kinematics kin(m);
  kin.ComputeForward(key->qpos);
  double lowest = 1e9;
  std::string lowest_geom;
  std::vector<double> foot_bottoms;
  for (const Geom& g : m.geoms) {
    if (!g.collides()) continue;
    const double z = LowestPointZ(g, kin.body_position(g.body), kin.body_rotation(g.body));
    if (z < lowest) {
      lowest = z;
      lowest_geom = g.name;
    }
    const std::string& body = m.bodies[g.body].name;
    if (body == "left_ankle_roll_link" || body == "right_ankle_roll_link") foot_bottoms.push_back(z);
  }
  EXPECT_NEAR(lowest, 0.0, 1e-3) << "lowest point is on " << lowest_geom;
  ASSERT_EQ(foot_bottoms.size(), 8u);
  for (double z : foot_bottoms) EXPECT_NEAR(z, lowest, 1e-6) << "all eight sole points touch";
  // Nothing but the feet within 3 cm of the floor.
  for (const Geom& g : m.geoms) {
    const std::string& body = m.bodies[g.body].name;
    if (!g.collides() || body == "left_ankle_roll_link" || body == "right_ankle_roll_link") continue;
    EXPECT_GT(LowestPointZ(g, kin.body_position(g.body), kin.body_rotation(g.body)), 0.03) << g.name;
  }
  // The centre of mass lies over the support polygon (between heels and toes, between the feet).
  const Vec3 com = kin.CenterOfMass();
  const Vec3 left_heel = kin.site_position(m.FindSite("left_heel"));
  const Vec3 left_toe = kin.site_position(m.FindSite("left_toe"));
  const Vec3 right_heel = kin.site_position(m.FindSite("right_heel"));
  EXPECT_GT(com.x(), left_heel.x());
  EXPECT_LT(com.x(), left_toe.x());
  EXPECT_LT(com.y(), left_heel.y());
  EXPECT_GT(com.y(), right_heel.y());
}

// --- Against the real rev_1_0 model (needs RFB_EXTERNAL_DATA) ---------------------------------

TEST_F(G1ModelTest, JointNamesAndOrderMatchTheReference) {
  RFB_REQUIRE_EXTERNAL(reference_path, kReferenceG1);
  const RobotModel reference = LoadMjcf(reference_path);
  const RobotModel& m = model();
  ASSERT_EQ(m.joints.size(), reference.joints.size());
  for (size_t i = 0; i < m.joints.size(); ++i) {
    EXPECT_EQ(m.joints[i].name, reference.joints[i].name);
    EXPECT_EQ(m.joints[i].type, reference.joints[i].type) << m.joints[i].name;
    EXPECT_EQ(m.joints[i].qpos_address, reference.joints[i].qpos_address) << m.joints[i].name;
    EXPECT_EQ(m.joints[i].axis, reference.joints[i].axis) << m.joints[i].name;
    EXPECT_EQ(m.joints[i].range[0], reference.joints[i].range[0]) << m.joints[i].name;
    EXPECT_EQ(m.joints[i].range[1], reference.joints[i].range[1]) << m.joints[i].name;
    EXPECT_EQ(m.joints[i].armature, reference.joints[i].armature) << m.joints[i].name;
    EXPECT_EQ(m.bodies[m.joints[i].body].name, reference.bodies[reference.joints[i].body].name);
  }
  EXPECT_EQ(m.nq(), reference.nq());
  EXPECT_EQ(m.nv(), reference.nv());
  EXPECT_EQ(m.nu(), reference.nu());
}

TEST_F(G1ModelTest, BodyPositionsMatchTheReferenceAtRandomConfigurations) {
  RFB_REQUIRE_EXTERNAL(reference_path, kReferenceG1);
  const RobotModel reference = LoadMjcf(reference_path);
  const RobotModel& m = model();
  ASSERT_EQ(m.nq(), reference.nq());
  std::vector<int> reference_body(m.bodies.size());
  for (size_t b = 1; b < m.bodies.size(); ++b) {
    reference_body[b] = reference.FindBody(m.bodies[b].name);
    ASSERT_GE(reference_body[b], 0) << m.bodies[b].name;
  }
  Kinematics own_kin(m);
  Kinematics reference_kin(reference);
  ConfigurationSampler sampler(m, /*seed=*/20240611);
  double max_error = 0.0;
  for (int sample = 0; sample < 100; ++sample) {
    const VecX qpos = sampler.Sample();
    own_kin.ComputeForward(qpos);
    reference_kin.ComputeForward(qpos);
    for (size_t b = 1; b < m.bodies.size(); ++b) {
      const double error = (own_kin.body_position(b) - reference_kin.body_position(reference_body[b])).norm();
      max_error = std::max(max_error, error);
      EXPECT_LT(error, 1e-3) << m.bodies[b].name << " at sample " << sample;
    }
  }
  RecordProperty("max_body_position_error_m", std::to_string(max_error));
}

TEST_F(G1ModelTest, MassMatchesTheReference) {
  RFB_REQUIRE_EXTERNAL(reference_path, kReferenceG1);
  const RobotModel reference = LoadMjcf(reference_path);
  const RobotModel& m = model();
  EXPECT_NEAR(m.TotalMass(), reference.TotalMass(), 0.005 * reference.TotalMass());
  // The inertials are rev_1_0's, body by body.
  for (size_t b = 1; b < m.bodies.size(); ++b) {
    const Body& ref = reference.bodies[reference.FindBody(m.bodies[b].name)];
    EXPECT_NEAR(m.bodies[b].inertial.mass, ref.inertial.mass, 1e-9) << m.bodies[b].name;
    EXPECT_LT((m.bodies[b].inertial.com - ref.inertial.com).norm(), 1e-9) << m.bodies[b].name;
    EXPECT_LT((m.bodies[b].inertial.inertia - ref.inertial.inertia).norm(), 1e-9) << m.bodies[b].name;
  }
}

#ifdef RFB_WITH_MUJOCO
// The file is written for libmujoco 2.2.2 as it is (no MuJoCo 3-only attributes), and MuJoCo
// reads the same model from it as the project's importer does.
TEST_F(G1ModelTest, LibMujocoLoadsTheFileAsWritten) {
  char error[1000] = "";
  mjModel* mj = mj_loadXML(test::SourcePath(kOwnG1).c_str(), nullptr, error, sizeof(error));
  ASSERT_NE(mj, nullptr) << error;
  const RobotModel& m = model();
  EXPECT_EQ(mj->nq, m.nq());
  EXPECT_EQ(mj->nv, m.nv());
  EXPECT_EQ(mj->nu, m.nu());
  for (int j = 0; j < mj->njnt; ++j) {
    EXPECT_EQ(mj_id2name(mj, mjOBJ_JOINT, j), m.joints[j].name);
    if (mj->jnt_type[j] == mjJNT_HINGE) {
      EXPECT_EQ(mj->jnt_limited[j], 1) << m.joints[j].name;
    }
  }
  double mass = 0.0;
  for (int b = 0; b < mj->nbody; ++b) mass += mj->body_mass[b];
  EXPECT_NEAR(mass, m.TotalMass(), 1e-9);
  for (int a = 0; a < mj->nu; ++a) {  // position servo: gain kp, bias (0, -kp, -kv)
    const Actuator& actuator = m.actuators[a];
    EXPECT_NEAR(mj->actuator_gainprm[a * mjNGAIN], actuator.kp, 1e-9) << actuator.name;
    EXPECT_NEAR(mj->actuator_biasprm[a * mjNBIAS + 1], -actuator.kp, 1e-9) << actuator.name;
    EXPECT_NEAR(mj->actuator_biasprm[a * mjNBIAS + 2], -actuator.kv, 1e-9) << actuator.name;
    EXPECT_EQ(mj->actuator_forcelimited[a], 1) << actuator.name;
    EXPECT_EQ(mj->actuator_forcerange[2 * a + 1], actuator.force_range[1]) << actuator.name;
  }
  // Standing keyframe: MuJoCo's own FK and collision put the soles on the floor of scene.xml.
  mjModel* scene = mj_loadXML(test::SourcePath("data/robots/g1/scene.xml").c_str(), nullptr, error, sizeof(error));
  ASSERT_NE(scene, nullptr) << error;
  mjData* data = mj_makeData(scene);
  mj_resetDataKeyframe(scene, data, mj_name2id(scene, mjOBJ_KEY, "stand"));
  for (int g = 0; g < scene->ngeom; ++g) scene->geom_margin[g] = 0.01;  // report pairs within 1 cm
  mj_forward(scene, data);
  const int floor = mj_name2id(scene, mjOBJ_GEOM, "floor");
  int sole_contacts = 0;
  for (int c = 0; c < data->ncon; ++c) {
    const mjContact& contact = data->contact[c];
    ASSERT_TRUE(contact.geom1 == floor || contact.geom2 == floor)
        << "self-contact " << mj_id2name(scene, mjOBJ_GEOM, contact.geom1) << " / "
        << mj_id2name(scene, mjOBJ_GEOM, contact.geom2);
    EXPECT_NEAR(contact.dist, 0.0, 1e-3);
    ++sole_contacts;
  }
  EXPECT_EQ(sole_contacts, 8);
  mj_deleteData(data);
  mj_deleteModel(scene);
  mj_deleteModel(mj);
}
#endif

}  // namespace
}  // namespace rfb::sim
