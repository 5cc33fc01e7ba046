// rfb policy run's parts end to end: TorchScript policies built in C++ (stateless, state in
// buffers, explicit state) run on the project G1 in both engines through sim/env's episode loop.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "methods/motion/npy.h"
#include "methods/tracker/policy_rollout_io.h"
#include "methods/tracker/torchscript_policy.h"
#include "sim/env/deploy_config.h"
#include "sim/env/policy_episode.h"
#include "sim/model/load_model.h"
#include "sim/util/error.h"
#include "tests/policy/policy_test_support.h"

namespace rfb {
namespace {

using sim::Engine;
using sim::VecX;
using tracker::ExamplePolicyKind;
using tracker::TorchScriptPolicy;

std::vector<Engine> Engines() {
  std::vector<Engine> engines;
  for (Engine e : {Engine::kBullet, Engine::kMuJoCo})
    if (sim::EngineAvailable(e)) engines.push_back(e);
  return engines;
}

struct Deployment {
  sim::DeployConfig config;
  sim::RobotModel model;
  sim::DeployPlan plan;
};

Deployment Plan(const std::string& deploy_text, const std::string& dir, const std::string& name = "deploy.toml") {
  Deployment s;
  s.config = sim::LoadDeployConfig(test::WriteText(dir, name, deploy_text));
  s.model = sim::LoadRobotModel(s.config.model_file);
  s.plan = sim::PlanDeployment(s.config, &s.model);
  return s;
}

bool Same(const VecX& a, const VecX& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

bool SameRows(const std::vector<VecX>& a, const std::vector<VecX>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!Same(a[i], b[i])) return false;
  return true;
}

VecX Obs(int n, double value) { return VecX::Constant(n, value); }

TEST(TorchScriptPolicy, StateConventionsAreRecognisedAndReset) {
  const std::string dir = test::TempDir();
  struct Case {
    ExamplePolicyKind kind;
    tracker::PolicyStateKind expected;
  };
  for (const Case& c : {Case{ExamplePolicyKind::kMlp, tracker::PolicyStateKind::kStateless},
                        Case{ExamplePolicyKind::kGru, tracker::PolicyStateKind::kModuleState},
                        Case{ExamplePolicyKind::kLstm, tracker::PolicyStateKind::kModuleState},
                        Case{ExamplePolicyKind::kGruExplicit, tracker::PolicyStateKind::kExplicitState}}) {
    const std::string name = std::string(tracker::ToString(c.kind));
    TorchScriptPolicy policy(test::SaveExample(c.kind, 5, 3, 1.0, dir, name + ".pt"));
    EXPECT_EQ(policy.state_kind(), c.expected) << name;
    VecX a1, a2, a3;
    policy.Act(Obs(5, 0.7), &a1);
    policy.Act(Obs(5, 0.7), &a2);
    ASSERT_EQ(a1.size(), 3) << name;
    EXPECT_GT(a1.cwiseAbs().maxCoeff(), 1e-4) << name;  // a real output, not zeros
    if (c.expected == tracker::PolicyStateKind::kStateless) {
      EXPECT_TRUE(Same(a1, a2)) << name;
    } else {
      EXPECT_GT((a1 - a2).cwiseAbs().maxCoeff(), 1e-6) << name << ": the state must carry over";
    }
    policy.Reset();
    policy.Act(Obs(5, 0.7), &a3);
    EXPECT_TRUE(Same(a1, a3)) << name << ": Reset must restore the initial state";
  }
}

TEST(TorchScriptPolicy, BuffersWithoutResetMemoryAreRestored) {
  const std::string dir = test::TempDir();
  tracker::TorchScriptModuleSpec spec;
  spec.class_name = "CountingPolicy";
  spec.buffers.push_back({"count", {1, 1}, {}});
  spec.source = R"(
def forward(self, obs):
    self.count.add_(1.0)
    return self.count * torch.ones(1, 2)
)";
  TorchScriptPolicy policy(test::SavePolicy(spec, dir, "count.pt"));
  EXPECT_EQ(policy.state_kind(), tracker::PolicyStateKind::kModuleState);
  VecX a;
  policy.Act(Obs(1, 0.0), &a);
  policy.Act(Obs(1, 0.0), &a);
  EXPECT_EQ(a[0], 2.0);
  policy.Reset();
  policy.Act(Obs(1, 0.0), &a);
  EXPECT_EQ(a[1], 1.0);
}

TEST(TorchScriptPolicy, ExplicitStateFromDeployShapes) {
  const std::string dir = test::TempDir();
  tracker::TorchScriptModuleSpec spec;
  spec.class_name = "TupleStatePolicy";  // an LSTM-like (h, c) state without initial_state()
  spec.source = R"(
def forward(self, obs, state: Tuple[Tensor, Tensor]):
    h = state[0] + obs[:, 0:2]
    c = state[1] + 1.0
    return h * c, (h, c)
)";
  const std::string path = test::SavePolicy(spec, dir, "tuple.pt");
  EXPECT_THROW(TorchScriptPolicy{path}, InputError);  // no initial_state(), no shapes
  tracker::TorchPolicyOptions options;
  options.state_shapes = {{1, 2}, {1, 2}};
  TorchScriptPolicy policy(path, options);
  EXPECT_EQ(policy.state_kind(), tracker::PolicyStateKind::kExplicitState);
  VecX a;
  policy.Act(Obs(3, 1.0), &a);  // h = 1, c = 1
  EXPECT_EQ(a[0], 1.0);
  policy.Act(Obs(3, 1.0), &a);  // h = 2, c = 2
  EXPECT_EQ(a[1], 4.0);
  policy.Reset();
  policy.Act(Obs(3, 0.5), &a);
  EXPECT_EQ(a[0], 0.5);
}

TEST(TorchScriptPolicy, BadFilesAndShapesAreInputErrors) {
  const std::string dir = test::TempDir();
  EXPECT_THROW(TorchScriptPolicy{dir + "/missing.pt"}, InputError);
  EXPECT_THROW(TorchScriptPolicy{test::WriteText(dir, "junk.pt", "not a zip archive")}, InputError);
  TorchScriptPolicy policy(test::SaveExample(ExamplePolicyKind::kMlp, 47, 12, 0.0, dir, "mlp.pt"));
  VecX a;
  try {
    policy.Act(Obs(50, 0.0), &a);
    FAIL() << "no error for an observation of the wrong size";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mlp.pt: forward failed for an observation of size 50"), std::string::npos) << e.what();
  }
  tracker::TorchScriptModuleSpec broken;
  broken.source = "def forward(self, obs):\n    return undefined_name(obs)\n";
  EXPECT_THROW(tracker::SaveTorchScriptModule(broken, dir + "/broken.pt"), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir + "/broken.pt"));
}

// The zero-action policy on stiff PD: the G1 stands on its keyframe in both engines.
TEST(PolicyRun, ZeroActionPolicyStandsInBothEngines) {
  const std::string dir = test::TempDir();
  const std::string policy_path = test::SaveExample(ExamplePolicyKind::kMlp, 47, 12, 0.0, dir, "zero.pt");
  Deployment s = Plan(test::G1DeployText(test::ProjectG1(), policy_path), dir);
  TorchScriptPolicy policy(s.config.policy_file);
  for (Engine engine : Engines()) {
    const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, engine, policy);
    EXPECT_EQ(r.status, sim::EpisodeStatus::kCompleted) << sim::ToString(engine) << " " << r.status_detail;
    EXPECT_EQ(r.control_steps(), 100);  // 2 s at 50 Hz
    EXPECT_EQ(r.sim_steps, 400);
    EXPECT_FALSE(r.fell);
    EXPECT_GT(r.min_pelvis_height, 0.7) << sim::ToString(engine);
    EXPECT_LT(r.distance_travelled, 0.05) << sim::ToString(engine);
    for (const VecX& a : r.action) EXPECT_EQ(a.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LE(r.pd.max_applied_ratio, 1.0);
    // Both feet carry the robot at the end: ~33 kg on the ground.
    const double load = r.contact_force.back().sum();
    EXPECT_NEAR(load, s.model.TotalMass() * 9.81, 0.25 * s.model.TotalMass() * 9.81) << sim::ToString(engine);
  }
}

// Observation assembly inside the loop, term by term, from the recorded states.
TEST(PolicyRun, ObservationsMatchTheRecordedStatesTermByTerm) {
  const std::string dir = test::TempDir();
  const std::string policy_path = test::SaveExample(ExamplePolicyKind::kGru, 47, 12, 0.3, dir, "gru.pt");
  Deployment s = Plan(test::G1DeployText(test::ProjectG1(), policy_path), dir);
  TorchScriptPolicy policy(s.config.policy_file);
  sim::PolicyRunOptions options;
  options.seconds = 0.5;
  const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, Engine::kBullet, policy, options);
  ASSERT_EQ(r.status, sim::EpisodeStatus::kCompleted) << r.status_detail;
  ASSERT_GE(r.control_steps(), 20);
  const int n = 12;
  std::vector<int> qadr, dadr;
  for (const std::string& j : test::G1LegJoints()) {
    qadr.push_back(s.model.joints[s.model.FindJoint(j)].qpos_address);
    dadr.push_back(s.model.joints[s.model.FindJoint(j)].dof_address);
  }
  for (int k = 0; k < r.control_steps(); ++k) {
    const VecX& q = k == 0 ? r.qpos0 : r.qpos[k - 1];
    const VecX& v = k == 0 ? r.qvel0 : r.qvel[k - 1];
    const double t = k * 0.02;
    const VecX& obs = r.observation[k];
    ASSERT_EQ(obs.size(), 47);
    const Eigen::Matrix3d rot = sim::Quat(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
    const Eigen::Vector3d g = rot.transpose() * Eigen::Vector3d(0, 0, -1);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(obs[i], 0.25 * v[3 + i], 1e-12) << k;        // base_ang_vel * 0.25
      EXPECT_NEAR(obs[3 + i], g[i], 1e-12) << k;               // projected_gravity
    }
    EXPECT_NEAR(obs[6], 2.0 * 0.5, 1e-15);                     // velocity_command * (2, 2, 0.25)
    EXPECT_NEAR(obs[7], 2.0 * -0.2, 1e-15);
    EXPECT_NEAR(obs[8], 0.25 * 0.3, 1e-15);
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(obs[9 + i], q[qadr[i]] - s.plan.default_joint_pos[i], 1e-12) << k;  // joint_pos_rel
      EXPECT_NEAR(obs[21 + i], 0.05 * v[dadr[i]], 1e-12) << k;                      // joint_vel * 0.05
      EXPECT_EQ(obs[33 + i], k == 0 ? 0.0 : r.action[k - 1][i]) << k;                // last_action
    }
    const double phase = std::fmod(t, 0.8) / 0.8;
    EXPECT_NEAR(obs[45], std::sin(2 * std::numbers::pi * phase), 1e-9) << k;  // gait_phase
    EXPECT_NEAR(obs[46], std::cos(2 * std::numbers::pi * phase), 1e-9) << k;
    // target = default + 0.25 * action; the held joints keep the keyframe.
    for (int i = 0; i < n; ++i) EXPECT_NEAR(r.target[k][i], s.plan.default_joint_pos[i] + 0.25 * r.action[k][i], 1e-15);
    for (int i = n; i < r.target[k].size(); ++i) EXPECT_EQ(r.target[k][i], s.plan.held_target[i - n]);
  }
  EXPECT_GT(r.action.back().cwiseAbs().maxCoeff(), 1e-3);  // the GRU does act
}

TEST(PolicyRun, SameRunTwiceIsBitIdenticalInEachEngine) {
  const std::string dir = test::TempDir();
  const std::string policy_path = test::SaveExample(ExamplePolicyKind::kGruExplicit, 47, 12, 0.5, dir, "gru_explicit.pt");
  Deployment s = Plan(test::G1DeployText(test::ProjectG1(), policy_path), dir);
  for (Engine engine : Engines()) {
    TorchScriptPolicy policy(s.config.policy_file);
    sim::PolicyRunOptions options;
    options.seconds = 1.0;
    const sim::PolicyRollout a = sim::RunPolicyEpisode(s.plan, s.model, engine, policy, options);
    const sim::PolicyRollout b = sim::RunPolicyEpisode(s.plan, s.model, engine, policy, options);  // same policy object: Reset
    TorchScriptPolicy fresh(s.config.policy_file);
    const sim::PolicyRollout c = sim::RunPolicyEpisode(s.plan, s.model, engine, fresh, options);
    const std::string e = sim::ToString(engine);
    ASSERT_EQ(a.control_steps(), 50) << e;
    EXPECT_GT(a.action.back().cwiseAbs().maxCoeff(), 1e-3) << e;
    for (const sim::PolicyRollout* other : {&b, &c}) {
      EXPECT_TRUE(SameRows(a.qpos, other->qpos)) << e;
      EXPECT_TRUE(SameRows(a.qvel, other->qvel)) << e;
      EXPECT_TRUE(SameRows(a.action, other->action)) << e;
      EXPECT_TRUE(SameRows(a.contact_force, other->contact_force)) << e;
    }
    // And through the rollout file.
    tracker::WritePolicyRollout(dir + "/a_" + e + ".npz", a);
    tracker::WritePolicyRollout(dir + "/c_" + e + ".npz", c);
    const auto fa = motion::ReadNpz(dir + "/a_" + e + ".npz");
    const auto fc = motion::ReadNpz(dir + "/c_" + e + ".npz");
    for (const char* key : {"qpos", "qvel", "action", "contact_force", "observation", "torque"}) {
      ASSERT_TRUE(fa.count(key)) << key;
      EXPECT_EQ(fa.at(key).floats, fc.at(key).floats) << key;
    }
  }
}

TEST(PolicyRun, RolloutFileHoldsEveryControlStep) {
  const std::string dir = test::TempDir();
  const std::string policy_path = test::SaveExample(ExamplePolicyKind::kLstm, 47, 12, 0.2, dir, "lstm.pt");
  Deployment s = Plan(test::G1DeployText(test::ProjectG1(), policy_path), dir);
  TorchScriptPolicy policy(s.config.policy_file);
  sim::PolicyRunOptions options;
  options.seconds = 0.4;
  const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, Engine::kMuJoCo, policy, options);
  tracker::WritePolicyRollout(dir + "/rollout.npz", r);
  const auto f = motion::ReadNpz(dir + "/rollout.npz");
  const std::int64_t T = r.control_steps();
  EXPECT_EQ(T, 20);
  EXPECT_EQ(f.at("qpos").shape, (std::vector<std::int64_t>{T, s.model.nq()}));
  EXPECT_EQ(f.at("qvel").shape, (std::vector<std::int64_t>{T, s.model.nv()}));
  EXPECT_EQ(f.at("action").shape, (std::vector<std::int64_t>{T, 12}));
  EXPECT_EQ(f.at("observation").shape, (std::vector<std::int64_t>{T, 47}));
  EXPECT_EQ(f.at("torque").shape, (std::vector<std::int64_t>{T, 29}));
  EXPECT_EQ(f.at("contact_force").shape, (std::vector<std::int64_t>{T, static_cast<std::int64_t>(s.model.bodies.size())}));
  EXPECT_EQ(f.at("time").floats.back(), r.time.back());
  EXPECT_EQ(f.at("qpos").floats[static_cast<size_t>((T - 1) * s.model.nq() + 2)], r.qpos.back()[2]);
  EXPECT_EQ(f.at("dt").floats[0], 0.005);
  EXPECT_EQ(f.at("decimation").ints[0], 4);

  const std::string summary = sim::PolicySummaryJson(r, s.plan, s.model, s.config, policy.Describe());
  const nlohmann::json j = nlohmann::json::parse(summary);
  EXPECT_EQ(j["engine"], "mujoco");
  EXPECT_EQ(j["status"], "completed");
  EXPECT_EQ(j["steps"], 20);
  EXPECT_EQ(j["fell"], false);
  EXPECT_EQ(j["pelvis_body"], "pelvis");
  EXPECT_DOUBLE_EQ(j["min_pelvis_height"].get<double>(), r.min_pelvis_height);
  EXPECT_DOUBLE_EQ(j["distance_travelled"].get<double>(), r.distance_travelled);
  EXPECT_EQ(j["observation"]["size"], 47);
  EXPECT_NE(j["policy"].get<std::string>().find("module_state"), std::string::npos);
  // What the engine applied (read back), every simulation step: 20 control steps x decimation 4.
  EXPECT_EQ(j["pd"]["engine_applied"]["steps"], 80);
  EXPECT_EQ(j["pd"]["engine_applied"]["limit_violations"], 0);
  EXPECT_EQ(j["pd"]["engine_applied"]["unactuated_force_steps"], 0);
  EXPECT_DOUBLE_EQ(j["pd"]["engine_applied"]["max_over_limit"].get<double>(), r.applied.max_over_limit);
}

// A policy that asks for far more than the motors give: torques clamped at every step, the robot
// falls, and the episode says so.
TEST(PolicyRun, SaturatingPolicyIsClampedAndTheFallIsReported) {
  const std::string dir = test::TempDir();
  std::vector<float> big(12, 40.0f);  // 40 * 0.25 = 10 rad offsets
  for (size_t i = 0; i < big.size(); i += 2) big[i] = -40.0f;
  Deployment s = Plan(test::G1DeployText(test::ProjectG1(), test::SavePolicy(test::ConstantPolicy(big), dir, "big.pt")), dir);
  for (Engine engine : Engines()) {
    TorchScriptPolicy policy(s.config.policy_file);
    const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, engine, policy);
    const std::string e = sim::ToString(engine);
    EXPECT_GT(r.pd.max_requested_ratio, 1.0) << e;
    EXPECT_LE(r.pd.max_applied_ratio, 1.0) << e;
    EXPECT_GT(r.pd.saturated_steps, 0) << e;
    // The engine applied the limit, never more (read back from it at every simulation step).
    EXPECT_EQ(r.applied.steps, r.sim_steps) << e;
    EXPECT_EQ(r.applied.violations, 0) << e;
    EXPECT_NEAR(r.applied.max_over_limit, 1.0, 1e-9) << e;
    for (const VecX& tau : r.torque)
      for (int i = 0; i < tau.size(); ++i) {
        const sim::PdJointGains& g = s.plan.gains.joints[static_cast<size_t>(i)];
        EXPECT_GE(tau[i], g.effort_min) << e;
        EXPECT_LE(tau[i], g.effort_max) << e;
      }
    EXPECT_TRUE(r.fell) << e;
    EXPECT_EQ(r.status, sim::EpisodeStatus::kFell) << e;
    EXPECT_LT(r.min_pelvis_height, 0.5) << e;
    EXPECT_LT(r.control_steps(), 100) << e;  // stopped early
  }
}

TEST(PolicyRun, NonFiniteActionsAndWrongSizesEndCleanly) {
  const std::string dir = test::TempDir();
  tracker::TorchScriptModuleSpec nan_spec;
  nan_spec.class_name = "NanPolicy";
  nan_spec.source = R"(
def forward(self, obs):
    return obs[:, 0:12] * float('nan')
)";
  Deployment s = Plan(test::G1DeployText(test::ProjectG1(), test::SavePolicy(nan_spec, dir, "nan.pt")), dir);
  for (Engine engine : Engines()) {
    TorchScriptPolicy policy(s.config.policy_file);
    const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, engine, policy);
    EXPECT_EQ(r.status, sim::EpisodeStatus::kPolicyNonFinite);
    EXPECT_EQ(r.control_steps(), 0);
    EXPECT_NE(r.status_detail.find("non-finite action at control step 0"), std::string::npos);
  }
  Deployment wrong = Plan(test::G1DeployText(test::ProjectG1(), test::SavePolicy(test::ConstantPolicy({0.f, 0.f}), dir, "two.pt")), dir, "two.toml");
  TorchScriptPolicy two(wrong.config.policy_file);
  try {
    sim::RunPolicyEpisode(wrong.plan, wrong.model, Engine::kBullet, two);
    FAIL() << "no error for 2 actions on 12 joints";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the policy outputs 2 values; the deploy file names 12 joints"), std::string::npos) << e.what();
  }
}

TEST(PolicyRun, DivergingStateEndsWithAStatus) {
  const std::string dir = test::TempDir();
  // Huge, undamped gains: explicit PD at 5 ms blows up; the engine's StepStatus ends the episode.
  std::string text = test::G1DeployText(test::ProjectG1(), test::SavePolicy(test::ConstantPolicy(std::vector<float>(12, 4.0f)), dir, "c.pt"));
  text.replace(text.find("[pd]\n"), 5, "[pd]\nkp = 1e7\nkd = 0.0\n");
  text.replace(text.find("fall_height = 0.5"), 17, "fall_height = 0.01\nstop_on_fall = false");
  Deployment s = Plan(text, dir);
  for (sim::PdJointGains& g : s.plan.gains.joints) {  // no effort limit either (the loop still clamps to these)
    g.effort_min = -std::numeric_limits<double>::infinity();
    g.effort_max = std::numeric_limits<double>::infinity();
  }
  for (Engine engine : Engines()) {
    TorchScriptPolicy policy(s.config.policy_file);
    const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, engine, policy);
    EXPECT_TRUE(r.status == sim::EpisodeStatus::kDiverged || r.status == sim::EpisodeStatus::kNonFinite) << sim::ToString(engine) << " "
                                                                                                        << sim::ToString(r.status);
    EXPECT_LT(r.control_steps(), 100);
  }
}

// A tracker's reference terms through the loop, with a plain C++ policy (no torch).
class HoldPolicy : public sim::Policy {
 public:
  void Reset() override { ++resets; }
  void Act(const VecX& observation, VecX* action) override {
    observations.push_back(observation);
    *action = VecX::Zero(12);
  }
  int resets = 0;
  std::vector<VecX> observations;
};

TEST(PolicyRun, ReferenceTermsComeFromTheRunnersReference) {
  const std::string dir = test::TempDir();
  std::string text = test::G1DeployText(test::ProjectG1(), "");
  text += "[[observation]]\nterm = \"reference_joint_pos\"\n[[observation]]\nterm = \"reference_joint_vel\"\nscale = 0.5\n";
  const sim::DeployConfig config = sim::ParseDeployConfig(text, dir + "/ref.toml");
  sim::RobotModel model = sim::LoadRobotModel(config.model_file);
  EXPECT_THROW(sim::PlanDeployment(config, &model), InputError);  // no reference for `rfb policy run`
  const sim::DeployPlan plan = sim::PlanDeployment(config, &model, /*have_reference=*/true);
  ASSERT_EQ(plan.observation.size(), 47 + 24);
  HoldPolicy policy;
  sim::PolicyRunOptions options;
  options.seconds = 0.2;
  options.reference = [](double t, sim::ReferenceFrame* frame) {
    frame->joint_pos = VecX::Constant(12, t);
    frame->joint_vel = VecX::Constant(12, 1.0);
  };
  const sim::PolicyRollout r = sim::RunPolicyEpisode(plan, model, Engine::kBullet, policy, options);
  ASSERT_EQ(r.control_steps(), 10);
  EXPECT_EQ(policy.resets, 1);
  ASSERT_EQ(policy.observations.size(), 10u);
  for (size_t k = 0; k < 10; ++k) {
    EXPECT_NEAR(policy.observations[k][47], 0.02 * static_cast<double>(k), 1e-12) << k;
    EXPECT_EQ(policy.observations[k][47 + 12], 0.5) << k;
    EXPECT_TRUE(Same(policy.observations[k], r.observation[k])) << k;
  }
}

TEST(PolicyRun, MjlabCapsuleG1StandsInBothEngines) {
  RFB_REQUIRE_EXTERNAL(capsules, "models/unitree_g1/g1_mjlab_capsules.xml");
  const std::string dir = test::TempDir();
  // The mjlab file has no keyframe: a 29-joint policy whose default angles are the project G1's
  // standing keyframe (arms away from the body), zero actions.
  const sim::RobotModel project = sim::LoadRobotModel(test::ProjectG1());
  std::vector<std::string> joints;
  std::string defaults = "default_joint_pos = [";
  for (const sim::Joint& j : project.joints) {
    if (j.type != sim::JointType::kHinge) continue;
    joints.push_back(j.name);
    defaults += (joints.size() > 1 ? ", " : "") + std::to_string(project.keyframes[0].qpos[j.qpos_address]);
  }
  defaults += "]\n";
  ASSERT_EQ(joints.size(), 29u);
  const std::string policy_path = test::SaveExample(ExamplePolicyKind::kGru, 98, 29, 0.0, dir, "zero_gru.pt");
  Deployment s = Plan(test::G1DeployText(capsules, policy_path, defaults, "", joints), dir);
  EXPECT_TRUE(s.plan.held_joints.empty());
  for (Engine engine : Engines()) {
    TorchScriptPolicy policy(s.config.policy_file);
    const sim::PolicyRollout r = sim::RunPolicyEpisode(s.plan, s.model, engine, policy);
    EXPECT_EQ(r.status, sim::EpisodeStatus::kCompleted) << sim::ToString(engine) << " " << r.status_detail;
    EXPECT_GT(r.min_pelvis_height, 0.6) << sim::ToString(engine);
  }
}

TEST(PolicyCli, MakeExampleThenRunEndToEnd) {
  const std::string dir = test::TempDir();
  const std::string deploy = test::WriteText(dir, "deploy.toml", test::G1DeployText(test::ProjectG1(), "gru.pt"));
  test::CliResult made = test::RunCli("policy make-example --kind gru --deploy " + deploy + " --out " + dir + "/gru.pt");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  EXPECT_NE(made.output.find("obs 47 -> 12 actions"), std::string::npos) << made.output;
  for (const char* engine : {"bullet", "mujoco"}) {
    if (!sim::EngineAvailable(sim::ParseEngine(engine))) continue;
    const std::string out = dir + "/run_" + engine;
    test::CliResult run = test::RunCli("policy run " + deploy + " --engine " + engine + " --seconds 1 --out " + out);
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NE(run.output.find("policy run: step 50/50"), std::string::npos) << run.output;  // progress on stderr
    std::ifstream in(out + "/summary.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["engine"], engine);
    EXPECT_EQ(j["status"], "completed");
    EXPECT_EQ(j["steps"], 50);
    EXPECT_TRUE(std::filesystem::exists(out + "/rollout.npz"));
  }
  // The committed example deploy file resolves its model through its own folder.
  test::CliResult example = test::RunCli("policy make-example --kind mlp --deploy " + test::SourcePath("data/deploy/g1_stand.toml") +
                                         " --out " + dir + "/example.pt");
  EXPECT_EQ(example.exit_code, 0) << example.output;
  test::CliResult stand = test::RunCli("policy run " + test::SourcePath("data/deploy/g1_stand.toml") + " --policy " + dir +
                                       "/example.pt --seconds 1 --out " + dir + "/stand");
  EXPECT_EQ(stand.exit_code, 0) << stand.output;
}

TEST(PolicyCli, BadDeployFileExitsWithCodeTwoAndNamesTheKey) {
  const std::string dir = test::TempDir();
  std::string text = test::G1DeployText(test::ProjectG1(), "p.pt");
  text.replace(text.find("decimation = 4"), 14, "decimation = 2.5");
  const std::string deploy = test::WriteText(dir, "bad.toml", text);
  test::CliResult r = test::RunCli("policy run " + deploy + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.toml:5: key 'control.decimation': expected an integer, found a float"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/summary.json"));
  test::CliResult missing = test::RunCli("policy run " + test::WriteText(dir, "ok.toml", test::G1DeployText(test::ProjectG1(), "none.pt")) +
                                         " --out " + dir + "/out");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("none.pt: no such policy file"), std::string::npos) << missing.output;
  test::CliResult engine = test::RunCli("policy run " + deploy + " --engine physx --out " + dir + "/out");
  EXPECT_EQ(engine.exit_code, 2) << engine.output;
}

}  // namespace
}  // namespace rfb
