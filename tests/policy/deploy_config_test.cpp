// sim/env deploy files: parsing, resolution against the G1, and errors that name file, key and
// what was expected.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/env/deploy_config.h"
#include "sim/env/standing_pose.h"
#include "sim/model/load_model.h"
#include "sim/util/error.h"
#include "tests/policy/policy_test_support.h"

namespace rfb::sim {
namespace {

std::string ErrorOf(const std::string& text, const std::string& name = "bad.toml") {
  try {
    ParseDeployConfig(text, name);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string PlanErrorOf(const std::string& text) {
  try {
    const DeployConfig c = ParseDeployConfig(text, "plan.toml");
    RobotModel model = LoadRobotModel(c.model_file);
    PlanDeployment(c, &model);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

TEST(DeployConfig, TheCommittedExampleParsesAndResolves) {
  const std::string path = test::SourcePath("data/deploy/g1_stand.toml");
  const DeployConfig c = LoadDeployConfig(path);
  EXPECT_EQ(c.model_file, test::SourcePath("data/robots/g1/scene.xml"));
  EXPECT_EQ(c.sim_dt, 0.005);
  EXPECT_EQ(c.decimation, 4);
  ASSERT_EQ(c.joints.size(), 12u);
  EXPECT_EQ(c.joints[3], "left_knee_joint");
  EXPECT_EQ(c.default_joint_pos[3], 0.669);
  EXPECT_EQ(c.observation.size(), 7u);
  EXPECT_EQ(c.observation[2].scale, (std::vector<double>{2.0, 2.0, 0.25}));
  EXPECT_EQ(c.observation[6].parameters.at("period"), 0.8);

  RobotModel model = LoadRobotModel(c.model_file);
  const DeployPlan plan = PlanDeployment(c, &model);
  EXPECT_EQ(plan.observation.size(), 47);  // unitree_rl_gym's G1: 3 + 3 + 3 + 12 + 12 + 12 + 2
  EXPECT_EQ(plan.policy_joints.size(), 12u);
  EXPECT_EQ(plan.held_joints.size(), 17u);  // waist and arms
  EXPECT_EQ(plan.gains.joints.size(), 29u);
  // The scene's floor is replaced by the simulator's ground plane with the floor's friction.
  EXPECT_TRUE(plan.simulator.ground_plane);
  EXPECT_EQ(plan.simulator.ground_friction, 1.0);
  for (const Geom& g : model.geoms)
    if (g.type == GeomType::kPlane) {
      EXPECT_FALSE(g.collides());
    }
  // The armature recipe at 25 Hz, damping ratio 1, on the knee (7520-22, armature 0.025101925).
  const double w = 2 * M_PI * 25.0;
  EXPECT_NEAR(plan.gains.joints[3].kp, 0.025101925 * w * w, 1e-9);
  EXPECT_NEAR(plan.gains.joints[3].kd, 2 * 0.025101925 * w, 1e-9);
  EXPECT_EQ(plan.gains.joints[3].effort_max, 139.0);
  EXPECT_EQ(plan.fall_height, 0.5);
  EXPECT_EQ(plan.initial_qpos, model.keyframes[0].qpos);  // the defaults are the keyframe's angles
}

TEST(DeployConfig, GainOverridesAndDefaultsByJoint) {
  const std::string model = test::ProjectG1();
  std::string kp = "[";
  for (int i = 0; i < 12; ++i) kp += (i ? ", " : "") + std::to_string(100 + i);
  kp += "]";
  std::string text = test::G1DeployText(model, "", "default_joint_pos = [-0.1, 0, 0, 0.3, -0.2, 0, -0.1, 0, 0, 0.3, -0.2, 0]\n");
  text.replace(text.find("[pd]\n"), 5, "[pd]\nkp = " + kp + "\nkd = { left_knee_joint = 4.5 }\n");
  const DeployConfig c = ParseDeployConfig(text, "gains.toml");
  RobotModel m = LoadRobotModel(c.model_file);
  const DeployPlan plan = PlanDeployment(c, &m);
  EXPECT_EQ(plan.gains.joints[0].kp, 100.0);
  EXPECT_EQ(plan.gains.joints[11].kp, 111.0);
  EXPECT_EQ(plan.gains.joints[3].kd, 4.5);
  EXPECT_NEAR(plan.gains.joints[2].kd, 2 * 0.01017752004 * 2 * M_PI * 25.0, 1e-9);  // from the recipe
  EXPECT_EQ(plan.default_joint_pos[3], 0.3);
  EXPECT_EQ(plan.initial_qpos[m.joints[plan.policy_joints[3]].qpos_address], 0.3);
  // The start pose with the new angles is lifted (or lowered) onto the ground.
  EXPECT_NEAR(LowestCollisionPoint(m, plan.initial_qpos), 0.0, 1e-9);
  // "model": the position actuators' gains (the tracking gains of REFERENCES.md §4).
  std::string model_recipe = test::G1DeployText(model, "");
  model_recipe.replace(model_recipe.find("recipe = \"armature\""), 19, "recipe = \"model\"");
  const DeployConfig cm = ParseDeployConfig(model_recipe, "model.toml");
  RobotModel m2 = LoadRobotModel(cm.model_file);
  EXPECT_NEAR(PlanDeployment(cm, &m2).gains.joints[3].kp, 99.098428, 1e-6);
}

TEST(DeployConfig, SyntaxAndTypeErrorsNameFileLineKeyAndExpectation) {
  const std::string good = test::G1DeployText("m.xml", "p.pt");
  EXPECT_CONTAINS(ErrorOf("model = \"a.xml\"\n[control\n"), "bad.toml:2: not valid TOML");
  EXPECT_CONTAINS(ErrorOf("[control]\njoints = [\"a\"]\n"), "bad.toml: key 'model': expected the robot model file");
  EXPECT_CONTAINS(ErrorOf("model = \"m.xml\"\n"), "table [control]: expected");

  std::string t = good;
  t.replace(t.find("decimation = 4"), 14, "decimation = 0");
  EXPECT_CONTAINS(ErrorOf(t), "bad.toml:5: key 'control.decimation': expected an integer >= 1, found 0");
  t = good;
  t.replace(t.find("decimation = 4"), 14, "decimation = \"four\"");
  EXPECT_CONTAINS(ErrorOf(t), "key 'control.decimation': expected an integer, found a string");
  t = good;
  t.replace(t.find("sim_dt = 0.005"), 14, "sim_dt = -1.0");
  EXPECT_CONTAINS(ErrorOf(t), "key 'control.sim_dt': expected a number > 0");
  t = good;
  t.replace(t.find("action_scale = 0.25"), 19, "action_scale = [0.25, 0.5]");
  EXPECT_CONTAINS(ErrorOf(t), "key 'control.action_scale': expected 1 or 12 values (one per joint in control.joints), found 2");
  t = good;
  t.replace(t.find("[pd]\n"), 5, "[pd]\nkp_scale = 2.0\n");
  EXPECT_CONTAINS(ErrorOf(t), "key 'pd.kp_scale': unknown key (expected one of: recipe, natural_frequency_hz, damping_ratio, kp, kd)");
  t = good;
  t.replace(t.find("recipe = \"armature\""), 19, "recipe = \"stiff\"");
  EXPECT_CONTAINS(ErrorOf(t), "key 'pd.recipe': expected \"armature\"");
  t = good;
  t.replace(t.find("velocity = [0.5, -0.2, 0.3]"), 27, "velocity = [0.5, 0.0]");
  EXPECT_CONTAINS(ErrorOf(t), "key 'command.velocity': expected 3 numbers [vx, vy, yaw_rate], found 2");
  t = good;
  t.replace(t.find("period = 0.8"), 12, "period = \"long\"");
  EXPECT_CONTAINS(ErrorOf(t), "key 'observation[6].period': expected a number, found a string");
  t = good;
  t.replace(t.find("[[observation]]\nterm = \"base_ang_vel\""), 37, "[[observation]]\nname = \"base_ang_vel\"");
  EXPECT_CONTAINS(ErrorOf(t), "key 'observation[0].term': expected the term's name");
  t = good + "[policy_state]\nshapes = [[1, 0]]\n";
  EXPECT_CONTAINS(ErrorOf(t), "key 'policy_state.shapes': expected positive integer dimensions");
  t = "unknown_key = 1\n" + good;
  EXPECT_CONTAINS(ErrorOf(t), "bad.toml:1: key 'unknown_key': unknown key (expected one of: model, policy");
  t = good;
  t.replace(t.find("\"left_knee_joint\""), 17, "\"left_hip_pitch_joint\"");
  EXPECT_CONTAINS(ErrorOf(t), "key 'control.joints': joint 'left_hip_pitch_joint' appears twice");
}

TEST(DeployConfig, ModelErrorsNameTheKey) {
  const std::string model = test::ProjectG1();
  std::string t = test::G1DeployText(model, "");
  t.replace(t.find("\"left_knee_joint\""), 17, "\"left_knee\"");
  EXPECT_CONTAINS(PlanErrorOf(t), "plan.toml:6: key 'control.joints': joint 'left_knee' is not in the model");
  t = test::G1DeployText(model, "", "", "");
  t.replace(t.find("seconds = 2.0"), 13, "seconds = 2.0\nkeyframe = \"crouch\"");
  EXPECT_CONTAINS(PlanErrorOf(t), "key 'episode.keyframe': the model has no keyframe 'crouch' (it has: stand)");
  t = test::G1DeployText(model, "");
  t.replace(t.find("term = \"gait_phase\""), 19, "term = \"gait_phaze\"");
  EXPECT_CONTAINS(PlanErrorOf(t), "key 'observation[6].term': unknown observation term 'gait_phaze'");
  t = test::G1DeployText(model, "");
  t.replace(t.find("term = \"joint_vel\"\nscale = 0.05"), 31, "term = \"joint_vel\"\nscale = [0.05, 0.05]");
  EXPECT_CONTAINS(PlanErrorOf(t), "observation term 'joint_vel': scale has 2 values; expected 1 or 12");
  t = test::G1DeployText(model, "");
  t.replace(t.find("[pd]\n"), 5, "[pd]\nkd = { no_joint = 1.0 }\n");
  EXPECT_CONTAINS(PlanErrorOf(t), "key 'pd.kd': joint 'no_joint' is not in control.joints");
  EXPECT_CONTAINS([&] {
    try {
      LoadDeployConfig("/nonexistent/deploy.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  }(), "/nonexistent/deploy.toml: no such deploy file");
}

}  // namespace
}  // namespace rfb::sim
