// The tracking environment's TOML config: which terms make the observations, rewards,
// terminations and events, with their weights and parameters (sim/env/tracking_terms.h), and
// the control settings. A training config (`rfb track train`) is this file plus the tables its
// trainer owns ([ppo], [references]), which the parser is told to leave alone. Paths are
// relative to the file.
//
//   model = "../robots/g1/g1_29dof.xml"
//   [env]      sim_dt 0.005, decimation 4, episode_seconds 10, anchor_body "torso_link",
//              soft_limit_factor 0.9 (soft limits: the middle 90% of each joint's range)
//   [bodies]   tracked = [14 body names], end_effectors = [...], allowed_contacts = [...],
//              sole_sites = [...] (the feet for the plausibility terms: sites grouped by body)
//   [action]   offset = "reference" (target = reference + scale a) | "default" (default pose +
//              scale a); scale_factor 0.25 (scale = factor * effort limit / kp); clip (none)
//   [pd]       natural_frequency_hz 10, damping_ratio 2 (the armature recipe, REFERENCES.md §4)
//   [sampling] bin_seconds 1, alpha 0.001, uniform_ratio 0.1 (adaptive start sampling),
//              category_share = { walk = 0.2, ... } (optional: that share of the starts is drawn
//              from the category's own clips, failure-weighted among them; shares sum to <= 1),
//              clip_start_share 0 (that share of the starts at the drawn clip's first frame, where
//              evaluation and deployment start, instead of a time inside the drawn bin),
//              failure_weight "count" (a bin's failures, BeyondMimic's rule) | "rate" (its
//              failures per step spent in it: sim/env/start_sampler.h)
//   [[observation.policy]] / [[observation.critic]]  term, scale, noise (uniform +-, policy
//              only), and the term's parameters
//   [observation_options] clip
//   [[reward]]       term, weight, parameters
//   [[termination]]  term, parameters
//   [[event]]        term, mode ("startup" | "reset" | "interval"), interval_s = [min, max]
//                    (interval events), parameters
// A training config may instead name the environment file: environment = "g1_tracking.toml"
// (relative to it), beside its own tables, and add [[reward]] and [[termination]] terms to the
// environment's (e.g. PP-Opt's plausibility terms, PHC's body_position_error; a term the
// environment already has is an error); the keys of its [sampling] replace the environment's.
// Every error is an InputError "file:LINE: key '...': expected ...".
#pragma once

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "sim/env/observation_terms.h"
#include "sim/env/tracking_terms.h"

namespace rfb::sim {

struct RewardTermConfig {
  std::string term;
  double weight = 1.0;
  TermParameters parameters;
  std::string where;
};

struct TerminationTermConfig {
  std::string term;
  TermParameters parameters;
  std::string where;
};

struct EventTermConfig {
  std::string term;
  EventMode mode = EventMode::kReset;
  double interval_min_s = 1.0, interval_max_s = 3.0;  // interval events
  TermParameters parameters;
  std::string where;
};

struct ObservationGroupConfig {
  std::vector<ObservationTermConfig> terms;
  std::vector<double> noise;           // per term: uniform noise +-noise after scaling (0: none)
};

struct TrackingEnvConfig {
  std::string file;
  std::string model_file;              // resolved against the file's folder
  double sim_dt = 0.005;
  int decimation = 4;
  double episode_seconds = 10.0;
  std::string anchor_body = "torso_link";
  double soft_limit_factor = 0.9;
  std::vector<std::string> tracked_bodies, end_effectors, allowed_contacts;
  std::vector<std::string> sole_sites;  // model sites on the soles; grouped by body into feet
  std::string action_offset = "reference";  // "reference" | "default"
  double action_scale_factor = 0.25;
  double action_clip = std::numeric_limits<double>::infinity();
  double natural_frequency_hz = 10.0, damping_ratio = 2.0;
  double bin_seconds = 1.0, sampling_alpha = 0.001, sampling_uniform_ratio = 0.1;
  std::map<std::string, double> sampling_category_share;  // category -> share of the starts
  double sampling_clip_start_share = 0.0;                 // share of the starts at time 0 of their clip
  std::string sampling_failure_weight = "count";          // "count" | "rate"
  ObservationGroupConfig policy_observation, critic_observation;
  double observation_clip = std::numeric_limits<double>::infinity();
  std::vector<RewardTermConfig> rewards;
  std::vector<TerminationTermConfig> terminations;
  std::vector<EventTermConfig> events;
  std::map<std::string, std::string> where;  // "file:line" of each key read
};

// `other_tables`: top-level keys that belong to the caller (not read, not rejected).
TrackingEnvConfig ParseTrackingEnvConfig(const std::string& text, const std::string& path,
                                         const std::vector<std::string>& other_tables = {});
// `environment_file`, when given, replaces the environment the file names (or is, for a file
// holding the environment's tables); a training config's added [[reward]] and [[termination]]
// terms still apply.
TrackingEnvConfig LoadTrackingEnvConfig(const std::string& path, const std::vector<std::string>& other_tables = {},
                                        const std::string& environment_file = "");

// A tracker's deploy file, read by `rfb policy run` (`rfb track train` writes one as deploy.toml
// in its run folder): the environment the policy trained in, the exported policy and, optionally,
// the reference clip it follows. The environment may be a training config (its [ppo] and
// [references] are ignored). Paths are relative to the file:
//   environment = "../../data/tracker/g1_tracking.toml"
//   policy = "policy.pt"
//   reference = "walk.npz"          # optional (`rfb policy run --reference` gives or overrides it)
struct TrackingDeployFile {
  std::string file, environment_file, policy_file, reference_file;  // resolved; reference may be empty
  TrackingEnvConfig environment;
};
// True for a file with top-level `environment` and `policy` keys (not a velocity-policy deploy file).
bool IsTrackingDeployFile(const std::string& path);
// Throws InputError "file:line: key '...': ..." for a missing or bad key, a missing file.
TrackingDeployFile LoadTrackingDeployFile(const std::string& path);
// The text of a deploy file naming these files (written relative to `deploy_path`'s folder).
std::string TrackingDeployText(const std::string& deploy_path, const std::string& environment_file, const std::string& policy_file,
                               const std::string& reference_file = "");

}  // namespace rfb::sim
