// The episode loop of `rfb policy run`: a policy drives a robot in either engine through
// sim/control's explicit PD, as a deploy file (sim/env/deploy_config.h) sets it up.
//
// Each control step k (time t_k = k * decimation * dt):
//   1. obs_k = the configured observation terms of the current state (last_action = a_{k-1}, 0 at k = 0);
//   2. a_k = policy(obs_k) (clipped to +-action_clip when configured);
//   3. target = default_joint_pos + action_scale * a_k for the policy joints, the start pose for
//      the other actuated joints; held for `decimation` simulation steps, the PD torques
//      recomputed and clamped to the effort limits at every one of them;
//   4. the state after those steps is recorded, with the ground contact forces per body.
// The episode ends after `seconds`, on a fall (the root body below fall_height, when
// stop_on_fall), on a non-finite or diverging state (the engine's StepStatus), or when the policy
// outputs a non-finite action. Nothing here knows about torch: the policy is an interface.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sim/control/pd_control.h"
#include "sim/env/deploy_config.h"
#include "sim/env/simulator.h"

namespace rfb::sim {

class Policy {
 public:
  virtual ~Policy() = default;
  // Clears any recurrent state; called at the start of every episode.
  virtual void Reset() = 0;
  // One action for one observation. The action's size is checked by the caller.
  virtual void Act(const VecX& observation, VecX* action) = 0;
  virtual std::string Describe() const { return "policy"; }
};

enum class EpisodeStatus { kCompleted, kFell, kNonFinite, kDiverged, kPolicyNonFinite };
const char* ToString(EpisodeStatus status);  // "completed", "fell", "non_finite", "diverged", "policy_non_finite"

struct PolicyRollout {
  Engine engine = Engine::kBullet;
  double dt = 0.0;
  int decimation = 1;
  VecX qpos0, qvel0;                   // the start state
  // One entry per control step (after the step; observation and action are its inputs).
  std::vector<double> time;
  std::vector<VecX> qpos, qvel, observation, action, target;
  std::vector<VecX> contact_force;     // per RobotModel body: summed ground normal force, N
  std::vector<VecX> torque;            // applied joint torques (policy joints, then held) at the last sim step
  EpisodeStatus status = EpisodeStatus::kCompleted;
  std::string status_detail;
  int sim_steps = 0;
  PdStatistics pd;                     // the PD clamp's view: what was commanded
  AppliedEffortStatistics applied;     // what the engine applied (read back), every simulation step
  double wall_seconds = 0.0;

  // Summary figures (root body = pelvis on the G1).
  double distance_travelled = 0.0;     // m, horizontal, start to end
  double path_length = 0.0;            // m, horizontal, summed over control steps
  double mean_velocity = 0.0;          // m/s, distance_travelled / simulated time
  Vec3 mean_velocity_xy_yaw = Vec3::Zero();  // m/s, m/s, rad/s: the mean of (vx, vy) in the start heading frame and of yaw rate
  double min_pelvis_height = 0.0;      // m, over the start and every control step
  bool fell = false;
  double simulated_seconds() const { return time.empty() ? 0.0 : time.back(); }
  int control_steps() const { return static_cast<int>(time.size()); }
};

struct PolicyRunOptions {
  double seconds = 0.0;                // > 0 overrides the deploy file's episode length
  // Called after each control step with (done, total); e.g. progress on stderr.
  std::function<void(int done, int total)> progress;
  // Reference frames for tracker terms (policy joint order); null when the run has none.
  std::function<void(double time, ReferenceFrame* frame)> reference;
};

// Runs one episode from plan.initial_qpos at rest. Throws InputError when the policy's action
// does not have one value per policy joint.
PolicyRollout RunPolicyEpisode(const DeployPlan& plan, const RobotModel& model, Engine engine, Policy& policy,
                               const PolicyRunOptions& options = {});

// The JSON summary (one object; see README.md "Running a policy").
std::string PolicySummaryJson(const PolicyRollout& rollout, const DeployPlan& plan, const RobotModel& model,
                              const DeployConfig& config, const std::string& policy_description);

}  // namespace rfb::sim
