#include "methods/tracker/tracking_evaluation.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <nlohmann/json.hpp>

#include "methods/retarget/reference_preview_svg.h"
#include "sim/env/tracking_env.h"
#include "sim/env/tracking_terms.h"
#include "sim/util/error.h"

namespace rfb::tracker {
namespace {

// Appends one frame of the world's tracking frame to the episode and its feet.
void Record(const sim::TrackingFrame& f, metrics::TrackedEpisode* e, metrics::PointTrajectories* feet) {
  const Eigen::Index row = feet->rows(), nf = static_cast<Eigen::Index>(f.foot_pos.size());
  feet->conservativeResize(row + 1, 3 * nf);
  for (Eigen::Index k = 0; k < nf; ++k) feet->row(row).segment<3>(3 * k) = f.foot_pos[k].transpose();
  const Eigen::Index k = e->sim_joints.rows();
  const Eigen::Index J = f.joint_pos.size(), B = static_cast<Eigen::Index>(f.robot_pos.size());
  e->sim_joints.conservativeResize(k + 1, J);
  e->ref_joints.conservativeResize(k + 1, J);
  e->sim_bodies.conservativeResize(k + 1, 3 * B);
  e->ref_bodies.conservativeResize(k + 1, 3 * B);
  e->sim_anchor.conservativeResize(k + 1, 3);
  e->ref_anchor.conservativeResize(k + 1, 3);
  e->sim_anchor_yaw.conservativeResize(k + 1);
  e->ref_anchor_yaw.conservativeResize(k + 1);
  e->sim_joints.row(k) = f.joint_pos.transpose();
  e->ref_joints.row(k) = f.ref_joint_pos.transpose();
  for (Eigen::Index b = 0; b < B; ++b) {
    e->sim_bodies.row(k).segment<3>(3 * b) = f.robot_pos[b].transpose();
    e->ref_bodies.row(k).segment<3>(3 * b) = f.ref_pos[b].transpose();
  }
  e->sim_anchor.row(k) = f.robot_pos[f.anchor].transpose();
  e->ref_anchor.row(k) = f.ref_pos[f.anchor].transpose();
  e->sim_anchor_yaw[k] = sim::Yaw(f.robot_quat[f.anchor]);
  e->ref_anchor_yaw[k] = sim::Yaw(f.ref_quat[f.anchor]);
}

void AppendRow(const sim::VecX& row, sim::RowMatrix* m) {
  m->conservativeResize(m->rows() + 1, row.size());
  m->row(m->rows() - 1) = row.transpose();
}

nlohmann::json MetricsJson(const metrics::TrackingMetrics& m) {
  return {{"e_mpjpe_rad", m.e_mpjpe_rad}, {"e_mpkpe_m", m.e_mpkpe_m}, {"mpjpe_g_mm", m.mpjpe_g_mm}, {"mpjpe_l_mm", m.mpjpe_l_mm},
          {"vel_error_mm_per_frame", m.vel_error_mm_per_frame}, {"accel_error_mm_per_frame2", m.accel_error_mm_per_frame2}};
}

nlohmann::json SummaryJson(const metrics::TrackingSummary& s) {
  nlohmann::json j = {{"episodes", s.episodes}, {"successes", s.successes}, {"success_rate", s.success_rate}, {"all", MetricsJson(s.all)}};
  j["successful"] = s.successful ? MetricsJson(*s.successful) : nlohmann::json(nullptr);
  return j;
}

}  // namespace

TrackingEvalResult EvaluateTracker(const sim::TrackingEnvConfig& env_config, const sim::RobotModel& model,
                                   std::vector<sim::ReferenceClip> clips, const std::function<std::unique_ptr<sim::Policy>()>& make_policy,
                                   const TrackingEvalOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  sim::TrackingEnvConfig config = env_config;
  if (options.sim_dt > 0.0) {
    const double control_dt = config.sim_dt * config.decimation;
    const double steps = control_dt / options.sim_dt;
    if (std::abs(steps - std::round(steps)) > 1e-6)
      throw InputError("--sim-dt: the control step " + std::to_string(control_dt) + " s is not a whole number of " +
                       std::to_string(options.sim_dt) + " s steps");
    config.sim_dt = options.sim_dt;
    config.decimation = static_cast<int>(std::lround(steps));
  }
  config.episode_seconds = 1e9;  // a clip plays to its end
  const int total = static_cast<int>(clips.size());
  sim::TrackingEnvOptions env_options;
  env_options.num_envs = std::max(1, std::min(options.num_envs, total));
  env_options.threads = options.threads;
  env_options.engine = options.engine;
  env_options.auto_reset = false;
  env_options.randomize = false;
  env_options.adaptive_sampling = false;
  TrackingEvalResult result;
  result.engine = options.engine;
  result.sim_dt = config.sim_dt;
  result.decimation = config.decimation;
  std::vector<std::string> categories;
  for (const sim::ReferenceClip& c : clips) {
    result.clip_names.push_back(c.name);
    categories.push_back(c.category);
  }
  sim::TrackingEnv env(config, model, std::move(clips), env_options);
  const int N = env.num_envs();
  // PHC's failure rule is the environment's body_position_error term at 0.5 m.
  const sim::TerminationTermDefinition* phc_rule = sim::FindTerminationTerm("body_position_error");
  const sim::TermParameters phc_threshold = {{"threshold", metrics::kPhcFailureDistanceM}};
  std::vector<std::unique_ptr<sim::Policy>> policies;
  for (int i = 0; i < N; ++i) policies.push_back(make_policy());
  result.episodes.resize(total);
  result.end_reasons.resize(total);
  result.feet.resize(total);
  if (options.record_qpos) result.qpos.resize(total);
  std::vector<int> clip_of(N, -1);
  int next = 0, done = 0;
  sim::TrackingStep step;
  auto start_clip = [&](int world) {
    if (next >= total) {
      clip_of[world] = -1;
      return;
    }
    clip_of[world] = next;
    env.StartEpisode(world, next, 0.0, false, &step);
    policies[world]->Reset();
    metrics::TrackedEpisode& e = result.episodes[next];
    e.reference_frames = static_cast<int>(std::floor(env.clips()[next].duration() / env.control_dt() + 1e-9)) + 1;
    e.category = categories[next];
    Record(env.frame(world), &e, &result.feet[next]);
    if (options.record_qpos) AppendRow(env.simulator(world).qpos(), &result.qpos[next]);
    ++next;
  };
  for (int i = 0; i < N; ++i) start_clip(i);
  sim::RowMatrix actions = sim::RowMatrix::Zero(N, env.action_size());
  sim::VecX obs, action;
  while (done < total) {
    for (int i = 0; i < N; ++i) {
      if (clip_of[i] < 0) continue;
      obs = step.policy_observation.row(i).transpose();
      policies[i]->Act(obs, &action);
      if (action.size() != env.action_size())
        throw InputError(policies[i]->Describe() + ": outputs " + std::to_string(action.size()) + " actions; the environment has " +
                         std::to_string(env.action_size()) + " joints");
      actions.row(i) = action.transpose();
    }
    env.Step(actions, &step);
    for (int i = 0; i < N; ++i) {
      const int c = clip_of[i];
      if (c < 0) continue;
      metrics::TrackedEpisode& e = result.episodes[c];
      const bool finished = !env.active(i);
      std::string reason;
      if (finished) {
        for (const sim::EpisodeEnd& end : step.episodes)
          if (end.env == i) reason = end.reason, e.terminated = end.failed;
      }
      if (reason != "non_finite" && reason != "diverged") {
        Record(env.frame(i), &e, &result.feet[c]);
        if (options.record_qpos) AppendRow(env.simulator(i).qpos(), &result.qpos[c]);
      }
      const bool phc_failed = e.sim_joints.rows() > metrics::kPhcGraceFrames && phc_rule->compute(env.frame(i), phc_threshold);
      if (finished || phc_failed) {
        result.end_reasons[c] = finished ? reason : "phc_error";
        ++done;
        if (options.progress) options.progress(done, total);
        start_clip(i);  // a world the env still holds active is simply restarted on the next clip
      }
    }
  }
  for (const metrics::TrackedEpisode& e : result.episodes) result.metrics.push_back(metrics::ComputeTrackingMetrics(e));
  result.summary = metrics::SummariseTracking(result.metrics);
  std::vector<metrics::ClipArtifacts> pooled;
  for (const metrics::PointTrajectories& feet : result.feet) {
    std::vector<int> points;
    for (int k = 0; k < feet.cols() / 3; ++k) points.push_back(k);
    metrics::PhysicsArtifactOptions artifact_options;
    artifact_options.feet = metrics::SolePointsZUp(points);
    const metrics::PhysicsArtifacts a = points.empty() ? metrics::PhysicsArtifacts() : metrics::ComputePhysicsArtifacts(feet, artifact_options);
    result.artifacts.push_back(a);
    pooled.push_back({a, static_cast<int>(feet.rows())});
  }
  result.pooled_artifacts = metrics::PoolArtifacts(pooled);
  result.by_category = metrics::SummariseTrackingByCategory(result.episodes, result.metrics);
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

sim::ReferenceClip ExecutedClip(const TrackingEvalResult& result, int index, const sim::RobotModel& model) {
  if (index < 0 || static_cast<size_t>(index) >= result.qpos.size())
    throw std::invalid_argument("ExecutedClip: no recorded states for clip " + std::to_string(index) + " (record_qpos)");
  return sim::ReferenceClipFromQpos(model, result.qpos[index], 1.0 / (result.sim_dt * result.decimation), result.clip_names[index]);
}

std::string TrackingPreviewSvg(const TrackingEvalResult& result, int index, const sim::ReferenceClip& reference,
                               const sim::TrackingEnvConfig& env_config, const sim::RobotModel& model, const std::string& policy) {
  retarget::ReferencePreviewOptions options;
  options.title = reference.name + (reference.category.empty() ? "" : " (" + reference.category + ")") + ": " +
                  std::filesystem::path(policy).filename().string() + " in " + sim::ToString(result.engine) +
                  (result.metrics[index].success ? ", tracked" : ", failed");
  options.error_bodies = env_config.tracked_bodies;
  options.end_label = result.end_reasons[index];
  return retarget::ReferencePreviewSvg(model, reference, ExecutedClip(result, index, model), options);
}

std::string TrackingEvalJson(const TrackingEvalResult& r, const std::string& policy) {
  nlohmann::json j;
  j["policy"] = policy;
  j["engine"] = sim::ToString(r.engine);
  j["sim_dt"] = r.sim_dt;
  j["decimation"] = r.decimation;
  j["summary"] = SummaryJson(r.summary);
  j["feet"] = {{"penetrate_mm", r.pooled_artifacts.penetrate_mm}, {"float_mm", r.pooled_artifacts.float_mm},
               {"skate_mm_per_step", r.pooled_artifacts.skate_mm}};
  nlohmann::json cats = nlohmann::json::object();
  for (const auto& [category, s] : r.by_category) cats[category.empty() ? "(none)" : category] = SummaryJson(s);
  j["by_category"] = cats;
  nlohmann::json clips = nlohmann::json::array();
  for (size_t i = 0; i < r.clip_names.size(); ++i) {
    nlohmann::json c = MetricsJson(r.metrics[i]);
    c["clip"] = r.clip_names[i];
    c["category"] = r.episodes[i].category;
    c["success"] = r.metrics[i].success;
    c["frames"] = r.episodes[i].sim_joints.rows();
    c["reference_frames"] = r.episodes[i].reference_frames;
    c["end"] = r.end_reasons[i];
    c["feet"] = {{"penetrate_mm", r.artifacts[i].penetrate_mm}, {"float_mm", r.artifacts[i].float_mm},
                 {"skate_mm_per_step", r.artifacts[i].skate_mm}};
    clips.push_back(c);
  }
  j["clips"] = clips;
  j["wall_seconds"] = r.wall_seconds;
  return j.dump(2) + "\n";
}

std::string TrackingEvalMarkdown(const TrackingEvalResult& r, const std::string& policy) {
  std::string md = "# Tracking evaluation\n\n";
  char line[512];
  std::snprintf(line, sizeof(line), "Policy `%s`, %s at dt %.4g s x %d; every clip once from its first frame, no noise.\n\n",
                policy.c_str(), sim::ToString(r.engine), r.sim_dt, r.decimation);
  md += line;
  md += "E_mpjpe: per-joint mean angle error (rad). E_mpkpe: 14 key bodies, reference re-anchored (m). "
        "Success: PHC rule (mean body error > 0.5 m or a termination fails a clip).\n\n";
  md += "| category | clips | Succ | E_mpjpe (rad) | E_mpkpe (m) | mpjpe_g (mm) | mpjpe_l (mm) |\n|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, const metrics::TrackingSummary& s) {
    std::snprintf(line, sizeof(line), "| %s | %d | %.3f | %.4f | %.4f | %.1f | %.1f |\n", name.c_str(), s.episodes, s.success_rate,
                  s.all.e_mpjpe_rad, s.all.e_mpkpe_m, s.all.mpjpe_g_mm, s.all.mpjpe_l_mm);
    md += line;
  };
  row("**all**", r.summary);
  for (const auto& [category, s] : r.by_category) row(category.empty() ? "(none)" : category, s);
  std::snprintf(line, sizeof(line),
                "\nExecuted feet (a point per foot: its sole sites' centre at the lowest site's height; every frame of every clip pooled): Penetrate %.2f mm, Float %.2f mm, "
                "Skate %.2f mm per 20 ms step. Penetrate of a resting sole is the contact solver's slack.\n",
                r.pooled_artifacts.penetrate_mm, r.pooled_artifacts.float_mm, r.pooled_artifacts.skate_mm);
  md += line;
  std::map<std::string, int> ends;
  for (const std::string& reason : r.end_reasons) ++ends[reason];
  double followed = 0.0;
  for (const metrics::TrackedEpisode& e : r.episodes)
    followed += static_cast<double>(e.sim_joints.rows()) / std::max(1, e.reference_frames);
  std::snprintf(line, sizeof(line), "\nA clip's frames played before its episode ended: %.1f%% on average.\n",
                100.0 * followed / std::max<size_t>(1, r.episodes.size()));
  md += line;
  md += "Episodes ended by:";
  for (const auto& [reason, count] : ends) md += " " + reason + " " + std::to_string(count) + ",";
  md.back() = '.';
  md += "\n";
  if (r.summary.successful) {
    std::snprintf(line, sizeof(line), "\nOver the %d successful clips: E_mpjpe %.4f rad, E_mpkpe %.4f m.\n", r.summary.successes,
                  r.summary.successful->e_mpjpe_rad, r.summary.successful->e_mpkpe_m);
    md += line;
  }
  return md;
}

}  // namespace rfb::tracker
