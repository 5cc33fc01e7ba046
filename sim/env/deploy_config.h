// The deploy file of `rfb policy run`: a TOML file that says how an externally trained policy
// drives a robot model. Paths are relative to the deploy file. The full format (keys, defaults)
// is documented in README.md ("Running a policy"); in short:
//
//   model  = "../robots/g1/g1_29dof.xml"     # robot MJCF
//   policy = "g1_policy.pt"                  # TorchScript module
//   [control]  sim_dt, decimation, action_scale (1 or one per joint), action_clip,
//              joints (the policy's joint order, by model joint name), default_joint_pos
//   [pd]       recipe = "armature" (kp = a w^2, kd = 2 zeta a w; REFERENCES.md §4) | "model"
//              (the model's position actuators); natural_frequency_hz, damping_ratio;
//              kp / kd overrides: one number, one per policy joint, or a table by joint name
//   [command]  velocity = [vx, vy, yaw_rate]
//   [[observation]]  term = "...", scale = 1 or [...], plus the term's parameters
//   [observation_options] clip
//   [episode]  seconds, keyframe, fall_height, stop_on_fall
//   [policy_state] shapes (zero initial state of a policy that takes its state explicitly)
//
// Every error is an InputError "deploy.toml:LINE: key 'control.decimation': expected ...".
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "sim/control/pd_control.h"
#include "sim/env/observation_terms.h"
#include "sim/env/simulator.h"

namespace rfb::sim {

// A value given per joint: either one for all, per policy joint in order, or by joint name.
struct PerJointValues {
  std::vector<double> list;            // empty, 1 value, or one per policy joint
  std::map<std::string, double> by_name;
  std::string where;                   // "file:line: key 'pd.kp'" for errors
  bool empty() const { return list.empty() && by_name.empty(); }
};

struct DeployConfig {
  std::string file;                    // the deploy file itself
  std::string model_file;              // resolved against the deploy file's folder
  std::string policy_file;             // resolved; empty when the file names none

  double sim_dt = 0.005;               // s
  int decimation = 4;                  // sim steps per policy step
  std::vector<std::string> joints;     // the policy's joint order
  std::vector<double> default_joint_pos;  // policy order; empty: the initial keyframe's angles
  std::vector<double> action_scale = {0.25};  // 1 value or one per joint
  double action_clip = std::numeric_limits<double>::infinity();

  std::string pd_recipe = "armature";  // "armature" | "model"
  double natural_frequency_hz = 10.0;  // armature recipe
  double damping_ratio = 2.0;
  PerJointValues kp, kd;               // overrides

  Vec3 velocity_command = Vec3::Zero();
  std::vector<ObservationTermConfig> observation;
  double observation_clip = std::numeric_limits<double>::infinity();

  double seconds = 10.0;               // episode length
  std::string keyframe;                // initial pose; empty: "stand", "home" or the first one
  double fall_height = 0.0;            // m; the root below it counts as a fall. 0: half the start height
  bool stop_on_fall = true;

  std::vector<std::vector<std::int64_t>> state_shapes;  // explicit-state policies

  // "file:line" of each key given, for errors found later (e.g. against the model).
  std::map<std::string, std::string> where;
  std::string Where(const std::string& key) const;  // "file:line: key 'key'" (or "file: key 'key'")
};

// Parses a deploy file. Throws InputError naming the file, the line, the key and what was
// expected; unknown keys are errors too (a typo must not silently fall back to a default).
DeployConfig LoadDeployConfig(const std::string& path);
DeployConfig ParseDeployConfig(const std::string& text, const std::string& path);

// A deploy file resolved against its model: everything the episode loop needs.
struct DeployPlan {
  std::vector<int> policy_joints;      // RobotModel joint per policy joint
  std::vector<int> held_joints;        // actuated joints the policy does not drive (held at the start pose)
  PdGains gains;                       // policy joints first (policy order), then the held joints
  VecX default_joint_pos;              // policy order
  VecX held_target;                    // held joints' targets
  VecX action_scale;                   // per policy joint
  double action_clip = std::numeric_limits<double>::infinity();
  VecX initial_qpos;                   // the start state (velocities zero)
  std::string initial_pose;            // where it came from, in words
  ObservationBuilder observation;
  Vec3 velocity_command = Vec3::Zero();
  int root_body = -1, root_qpos = -1, root_dof = -1;
  double fall_height = 0.0;
  bool stop_on_fall = true;
  double seconds = 0.0;
  int decimation = 1;
  SimulatorOptions simulator;          // dt, ground (a scene file's floor becomes the ground plane)
};

// Throws InputError (naming the deploy file's key) for joints the model lacks or does not
// actuate, sizes that do not match the joint count, a missing keyframe, bad gains.
// `model` may be modified: a flat floor plane in the file (a scene file) is switched off so that
// the simulator's own ground plane replaces it, with the floor's friction.
DeployPlan PlanDeployment(const DeployConfig& config, RobotModel* model, bool have_reference = false);

}  // namespace rfb::sim
