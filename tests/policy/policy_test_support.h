// Shared pieces of the policy tests: deploy files for the project G1 and TorchScript policies
// built from C++ source (methods/tracker SaveTorchScriptModule, torch::jit::Module::define).
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "methods/tracker/torchscript_policy.h"
#include "tests/test_support.h"

namespace rfb::test {

inline const std::vector<std::string>& G1LegJoints() {
  static const std::vector<std::string> joints = {
      "left_hip_pitch_joint",  "left_hip_roll_joint",  "left_hip_yaw_joint",  "left_knee_joint",  "left_ankle_pitch_joint",
      "left_ankle_roll_joint", "right_hip_pitch_joint", "right_hip_roll_joint", "right_hip_yaw_joint", "right_knee_joint",
      "right_ankle_pitch_joint", "right_ankle_roll_joint"};
  return joints;
}

// The unitree_rl_gym observation (47 values for 12 joints), stiff standing gains, 50 Hz.
inline std::string G1DeployText(const std::string& model, const std::string& policy, const std::string& extra_control = "",
                                const std::string& extra = "", const std::vector<std::string>& joint_names = G1LegJoints()) {
  std::string joints;
  for (const std::string& j : joint_names) joints += (joints.empty() ? "\"" : ", \"") + j + "\"";
  return "model = \"" + model + "\"\n" + (policy.empty() ? "" : "policy = \"" + policy + "\"\n") +
         "[control]\nsim_dt = 0.005\ndecimation = 4\naction_scale = 0.25\njoints = [" + joints + "]\n" + extra_control +
         "[pd]\nrecipe = \"armature\"\nnatural_frequency_hz = 25.0\ndamping_ratio = 1.0\n"
         "[command]\nvelocity = [0.5, -0.2, 0.3]\n"
         "[[observation]]\nterm = \"base_ang_vel\"\nscale = 0.25\n"
         "[[observation]]\nterm = \"projected_gravity\"\n"
         "[[observation]]\nterm = \"velocity_command\"\nscale = [2.0, 2.0, 0.25]\n"
         "[[observation]]\nterm = \"joint_pos_rel\"\n"
         "[[observation]]\nterm = \"joint_vel\"\nscale = 0.05\n"
         "[[observation]]\nterm = \"last_action\"\n"
         "[[observation]]\nterm = \"gait_phase\"\nperiod = 0.8\n"
         "[episode]\nseconds = 2.0\nfall_height = 0.5\n" +
         extra;
}

inline std::string WriteText(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

inline std::string ProjectG1() { return SourcePath("data/robots/g1/g1_29dof.xml"); }

// A stateless policy that always outputs `values` (shape [1, n]).
inline tracker::TorchScriptModuleSpec ConstantPolicy(const std::vector<float>& values) {
  tracker::TorchScriptModuleSpec spec;
  spec.class_name = "ConstantPolicy";
  spec.parameters.push_back({"c", {1, static_cast<std::int64_t>(values.size())}, values});
  spec.source = R"(
def forward(self, obs):
    return self.c + 0.0 * obs[:, 0:1]
)";
  return spec;
}

inline std::string SavePolicy(const tracker::TorchScriptModuleSpec& spec, const std::string& dir, const std::string& name) {
  const std::string path = dir + "/" + name;
  tracker::SaveTorchScriptModule(spec, path);
  return path;
}

inline std::string SaveExample(tracker::ExamplePolicyKind kind, int obs, int act, double gain, const std::string& dir,
                               const std::string& name, std::uint64_t seed = 1) {
  tracker::ExamplePolicyOptions o;
  o.kind = kind;
  o.observation_size = obs;
  o.action_size = act;
  o.hidden = 32;
  o.seed = seed;
  o.output_gain = gain;
  return SavePolicy(tracker::ExamplePolicySpec(o), dir, name);
}

}  // namespace rfb::test
