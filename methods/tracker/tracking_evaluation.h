// Evaluation of a tracking policy on reference clips (Table 2's rows, sim-to-sim): every clip is
// played once from its first frame, without start noise, pushes or randomisation, in Bullet or
// MuJoCo, at the training control rate or another simulation step (e.g. MuJoCo at 2 ms x 10, the
// usual deploy setting, with the same 20 ms control step); the executed key bodies and joints are
// scored with bench/metrics' tracking metrics (PHC success, E_mpjpe, E_mpkpe, ...). The episode
// ends at the clip's end, at a termination term of the config, or when the PHC rule fails it.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bench/metrics/physics_artifacts.h"
#include "bench/metrics/tracking_metrics.h"
#include "sim/env/policy_episode.h"
#include "sim/env/reference_clip.h"
#include "sim/env/tracking_config.h"

namespace rfb::tracker {

struct TrackingEvalOptions {
  sim::Engine engine = sim::Engine::kBullet;
  double sim_dt = 0.0;                 // > 0 overrides the config's (control dt is kept: decimation adapts)
  int num_envs = 16;                   // clips played at once
  int threads = 2;
  bool record_qpos = false;            // keep each clip's executed states (TrackingEvalResult::qpos)
  std::function<void(int done, int total)> progress;  // clips finished
};

struct TrackingEvalResult {
  std::vector<std::string> clip_names;
  std::vector<metrics::TrackedEpisode> episodes;
  std::vector<metrics::TrackingMetrics> metrics;
  std::vector<std::string> end_reasons;  // per clip: "clip_end", a termination term, "phc_error"
  std::vector<sim::RowMatrix> qpos;      // per clip with record_qpos: the executed states (frames x nq, control rate)
  // The executed feet (a point per foot: its sole sites' centre at the lowest site's height, frames x 3 feet) and their Penetrate /
  // Float / Skate (bench/metrics, mm; Skate per 20 ms control step), per clip and pooled.
  std::vector<metrics::PointTrajectories> feet;
  std::vector<metrics::PhysicsArtifacts> artifacts;
  metrics::PhysicsArtifacts pooled_artifacts;
  metrics::TrackingSummary summary;
  std::map<std::string, metrics::TrackingSummary> by_category;
  sim::Engine engine = sim::Engine::kBullet;
  double sim_dt = 0.0;
  int decimation = 0;
  double wall_seconds = 0.0;
};

// `make_policy` gives one policy per world (each keeps its own state); they are called on the
// calling thread, the worlds are stepped on `threads`.
TrackingEvalResult EvaluateTracker(const sim::TrackingEnvConfig& env_config, const sim::RobotModel& model,
                                   std::vector<sim::ReferenceClip> clips, const std::function<std::unique_ptr<sim::Policy>()>& make_policy,
                                   const TrackingEvalOptions& options);

// Clip `index`'s executed motion (recorded with record_qpos) as a reference clip at the control
// rate, named as the clip.
sim::ReferenceClip ExecutedClip(const TrackingEvalResult& result, int index, const sim::RobotModel& model);

// The picture of clip `index` (methods/retarget/reference_preview_svg.h): `reference` (the clip
// as evaluated) beside its executed motion, titled with the clip, its category, the policy file,
// the engine and whether it was tracked; the error curve over the environment's tracked bodies;
// the end reason. Needs record_qpos.
std::string TrackingPreviewSvg(const TrackingEvalResult& result, int index, const sim::ReferenceClip& reference,
                               const sim::TrackingEnvConfig& env_config, const sim::RobotModel& model, const std::string& policy);

// JSON (summary, per category, per clip) and Markdown (the summary and per-category table).
std::string TrackingEvalJson(const TrackingEvalResult& result, const std::string& policy);
std::string TrackingEvalMarkdown(const TrackingEvalResult& result, const std::string& policy);

}  // namespace rfb::tracker
