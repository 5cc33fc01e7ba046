// PPO for the tracking environment (sim/env/tracking_env.h), in libtorch (only the .cpp includes
// it): rsl_rl's algorithm as the tracking recipe uses it (REFERENCES.md §4a) — GAE, the clipped
// surrogate, a clipped value loss, an entropy bonus, the adaptive-KL learning rate, gradient-norm
// clipping, empirical observation normalisation, an MLP actor with a state-independent Gaussian
// head and an MLP critic on the privileged (critic) observations. Time-outs bootstrap with the
// critic's value of the state that ended the episode.
//
// A run lives in one folder:
//   state.bin           the training state (methods/training/resumable_training.h): weights,
//                       Adam moments, normalisers, learning rate, the environment's state and
//                       its last observations; written every `save_every` iterations and on stop,
//                       so the same command resumes bit-identically (1 torch thread)
//   networks.bin        the warm-start file written with every state: the actor, critic and
//                       normalisers only (what --init-from needs; small enough to commit)
//   policy.pt           the actor with its observation normaliser as one TorchScript module
//                       (observation -> action), written with every state
//   deploy.toml         how to run it (rfb track train writes it): the environment, the policy
//   training_log.csv    one row per iteration (see PpoIteration); training_summary.json the last
//                       one, plus the start sampler's start and failure shares per clip category
//   training_curves.svg return, episode length, success, each reward term, std, rates
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sim/env/reference_clip.h"
#include "sim/env/tracking_config.h"

namespace rfb::tracker {

struct PpoConfig {
  int num_envs = 64;                   // worlds stepped together
  int threads = 2;                     // threads stepping the worlds, and the PPO update's workers (each with a copy of the networks and a share of every minibatch)
  int steps_per_env = 24;              // rollout length per iteration
  int iterations = 1000;
  int save_every = 10;                 // iterations between states
  int epochs = 5;                      // passes over each rollout
  int minibatches = 4;
  double learning_rate = 1e-3;
  bool adaptive_learning_rate = true;  // rsl_rl's KL rule: lr / 1.5 above 2 KL*, x 1.5 below KL* / 2
  double desired_kl = 0.01;
  double gamma = 0.99, lambda = 0.95;
  double clip = 0.2;
  double entropy_coef = 0.005;
  double value_coef = 1.0;
  bool clip_value_loss = true;
  double max_grad_norm = 1.0;
  std::vector<int> actor_hidden = {256, 256, 128};
  std::vector<int> critic_hidden = {256, 256, 128};
  double init_std = 0.3;               // residual actions around the reference need little noise
  // Termination curriculum (ASAP): termination thresholds start at `curriculum_start` times the
  // config's and shrink linearly to 1x over `curriculum_iterations` (1 / 0: none).
  double curriculum_start = 1.0;
  int curriculum_iterations = 0;
  std::string where;                   // the [ppo] table, for errors
};

// Reads the [ppo] table of a training config (any key missing keeps its default). Throws
// InputError "file:line: key 'ppo.x': expected ...".
PpoConfig LoadPpoConfig(const std::string& path);

// One iteration's figures (a row of training_log.csv).
struct PpoIteration {
  int iteration = 0;                   // 1-based
  long long env_steps = 0;             // total policy steps so far
  double mean_step_reward = 0.0;       // per world step
  int episodes = 0;                    // episodes that ended in this iteration
  double episode_return = NAN, episode_seconds = NAN;  // means over those episodes
  double success = NAN;                // share of them that ended without a failure
  std::map<std::string, int> end_reasons;  // how they ended: termination term, "time_out", "clip_end"
  std::vector<double> reward_terms;    // per world step, in the config's reward order
  double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, kl = 0.0;
  double learning_rate = 0.0, action_std = 0.0;
  double collect_seconds = 0.0, learn_seconds = 0.0;  // this iteration
  double steps_per_second = 0.0;       // policy steps / (collect + learn)
};

struct PpoRunOptions {
  std::string run_dir;
  std::uint64_t seed = 0;
  bool resume = true;                  // continue from run_dir/state.bin when present
  std::string init_from;               // a fresh run starts from this other run's state.bin or networks.bin (weights, observation statistics)
  bool init_appended_observations = false;  // init_from's observation groups are this run's less terms appended at their ends
  std::atomic<bool>* stop = nullptr;   // checked before every iteration
  std::function<void(const PpoIteration&, int iterations, double eta_seconds)> progress;
};

struct PpoSummary {
  int iterations_done = 0;
  int resumed_from = -1;               // iterations already done when resumed; -1 fresh
  std::string warm_started_from;       // init_from, when a fresh run used it
  bool stopped = false;
  double seconds = 0.0;
  std::vector<PpoIteration> log;       // every iteration of the run, resumed ones included
};

// Trains and writes the run folder. Throws InputError for a config the environment rejects or a
// state of another run in run_dir.
PpoSummary TrainTracker(const sim::TrackingEnvConfig& env_config, const sim::RobotModel& model, std::vector<sim::ReferenceClip> clips,
                        const PpoConfig& config, const PpoRunOptions& options);

}  // namespace rfb::tracker
