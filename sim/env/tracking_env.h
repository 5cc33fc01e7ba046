// The tracking environment: N independent worlds, each a robot that follows reference clips
// with its own actuators through sim/control's explicit PD, composed from named terms by a
// TrackingEnvConfig (sim/env/tracking_config.h, tracking_terms.h). Training, evaluation and
// deployment step this one class.
//
// One control step of world i (control dt = decimation * sim_dt), from the policy's action a:
//   1. the action used is a delayed by the world's action_delay steps (0 unless randomised);
//      target = offset + scale * a + joint_offset, with offset = the reference's joint angles at
//      the END of this step ("reference", residual actions) or the default pose ("default");
//      scale = scale_factor * effort limit / kp per joint; held for `decimation` simulation
//      steps with the torques recomputed and clamped to the effort limits at every one;
//   2. interval events that fall due (pushes) change the state;
//   3. the tracking frame is built (robot bodies from the engine, the reference at the new
//      clip time, re-anchored), rewards are summed as sum_k weight_k * term_k * control_dt,
//      termination terms are checked; a non-finite or diverging state terminates too;
//   4. time-outs (episode_seconds reached, or the clip's end) truncate: not failures, so the
//      trainer bootstraps them; their final critic observation is kept;
//   5. with auto_reset, every world that finished starts again: a (clip, time) from the
//      adaptive start sampler (failures recorded in the bin where they happened), the reference
//      state there as the start state (reference-state initialisation), then the reset events
//      (start-state noise), joints clipped to the soft limits.
// Steps 1-4 and the resets run on a thread pool, one world per task; start draws and sampler
// updates run on the calling thread in world order. Each world has its own random stream (seed,
// world index), so results do not depend on the thread count.
//
// Nothing is assistive: the robot is moved only by its PD torques, gravity and contacts; start
// states and pushes set the state between episodes or as disturbances, never during tracking.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/env/reference_clip.h"
#include "sim/env/simulator.h"
#include "sim/env/start_sampler.h"
#include "sim/env/tracking_config.h"

namespace rfb::sim {

struct TrackingEnvOptions {
  int num_envs = 1;
  int threads = 1;                     // worker threads including the caller
  std::uint64_t seed = 0;
  Engine engine = Engine::kBullet;
  bool auto_reset = true;              // false: a finished world waits for StartEpisode
  bool randomize = true;               // false: no startup/interval events, no observation noise
  // false: starts uniform over clip time ([sampling] category_share and clip_start_share unused)
  bool adaptive_sampling = true;
};

// A finished episode.
struct EpisodeEnd {
  int env = 0, clip = 0;
  double start_time = 0.0, end_time = 0.0;  // s into the clip
  int steps = 0;                       // control steps
  bool failed = false;                 // a termination term (or a non-finite state) ended it
  std::string reason;                  // the term that ended it, "time_out" or "clip_end"
  double reward = 0.0;                 // summed
  std::vector<double> reward_terms;    // summed per reward term (weighted, dt-scaled)
};

struct TrackingStep {
  RowMatrix policy_observation;        // N x P, after any reset
  RowMatrix critic_observation;        // N x C, after any reset
  VecX reward;                         // N
  std::vector<char> terminated, truncated;  // N
  RowMatrix final_critic_observation;  // N x C: the state that ended an episode (rows of truncated worlds)
  RowMatrix reward_terms;              // N x R, this step's weighted, dt-scaled terms
  std::vector<EpisodeEnd> episodes;    // the episodes that ended in this step, in world order
};

class TrackingEnv {
 public:
  // Throws InputError for config entries the model or the clips cannot serve (unknown bodies or
  // joints, a clip without the root or a tracked body, terms the observation registry rejects).
  TrackingEnv(const TrackingEnvConfig& config, const RobotModel& model, std::vector<ReferenceClip> clips,
              const TrackingEnvOptions& options);
  ~TrackingEnv();
  TrackingEnv(const TrackingEnv&) = delete;
  TrackingEnv& operator=(const TrackingEnv&) = delete;

  int num_envs() const;
  int action_size() const;             // policy joints (the model's actuated joints, actuator order)
  int policy_observation_size() const;
  int critic_observation_size() const;
  double control_dt() const;
  const std::vector<std::string>& reward_names() const;
  const std::vector<std::string>& joint_names() const;   // policy joint order
  const std::vector<ObservationSlice>& policy_layout() const;
  const std::vector<ObservationSlice>& critic_layout() const;
  const std::vector<ReferenceClip>& clips() const;
  const StartSampler& sampler() const;
  VecX action_scale() const;           // per policy joint

  // Starts an episode in every world (drawn starts) and returns the first observations.
  void Reset(TrackingStep* out);
  // One control step of every active world; actions N x action_size().
  void Step(const RowMatrix& actions, TrackingStep* out);
  // Starts world `env` on `clip` at `time` (s), with or without the reset events (evaluation:
  // time 0, no noise); its observation rows in `out` are refreshed.
  void StartEpisode(int env, int clip, double time, bool reset_events, TrackingStep* out);
  bool active(int env) const;          // false once finished without auto_reset

  // Multiplies the `threshold` of every termination term by `scale` (>= 1 loosens them): the
  // trainer's termination curriculum (ASAP: start loose, tighten toward the config's values).
  void SetTerminationScale(double scale);

  // Everything that changes while stepping (each world's engine state, episode clock, random
  // stream, delayed actions; the start sampler), as bytes: a trainer saves it with its own state
  // so that a resumed run continues bit-identically. RestoreState needs an environment built
  // with the same config, model, clips and options; it throws InputError otherwise. The
  // observations are not part of it (the caller keeps the last TrackingStep).
  std::string SaveState() const;
  void RestoreState(const std::string& bytes);

  // The world's tracking frame after its last step or start (robot and reference bodies).
  const TrackingFrame& frame(int env) const;

  // The world's current state (RobotModel layout) and reference clip time.
  const Simulator& simulator(int env) const;
  double clip_time(int env) const;
  int clip(int env) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rfb::sim
