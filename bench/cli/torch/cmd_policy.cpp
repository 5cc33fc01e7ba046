// rfb policy run DEPLOY.toml --out DIR [--engine bullet|mujoco] [--policy FILE] [--seconds S]
//                [--command VX,VY,YAW_RATE] [--threads N]
//     runs a TorchScript policy as the deploy file says (sim/env/deploy_config.h); writes
//     DIR/rollout.npz and DIR/summary.json; exit 1 when the episode does not complete (a fall,
//     a non-finite or diverging state, a non-finite action).
// rfb policy run TRACKER_DEPLOY.toml --out DIR [--reference CLIP.npz] [--engine E] [--sim-dt DT] [--policy FILE]
//     a tracker's deploy file (sim/env/tracking_config.h; `rfb track train` writes it): the
//     policy follows the reference clip once from its first frame in the tracking environment it
//     trained in (the code path of training and `rfb track eval`); writes DIR/executed.npz (the
//     executed motion as an mjlab motion file, replayable as a reference), DIR/summary.json
//     (the tracking metrics) and DIR/preview.svg (reference and executed motion side by side:
//     tracker::TrackingPreviewSvg); exit 1 when the clip is not tracked to its end
//     (PHC rule).
// rfb policy make-example --kind mlp|gru|lstm|gru-explicit --out FILE.pt
//                         (--deploy DEPLOY.toml | --obs N --act M) [--hidden H] [--seed S] [--output-gain G]
//     a TorchScript policy built in C++ with no outside weights (methods/tracker/torchscript_policy.h).
// rfb policy terms
//     the observation terms a deploy file can name.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include "bench/cli/commands.h"
#include "methods/ppopt/plausibility_rewards.h"
#include "methods/retarget/reference_library.h"
#include "methods/tracker/policy_rollout_io.h"
#include "methods/tracker/torchscript_policy.h"
#include "methods/tracker/tracking_evaluation.h"
#include "sim/env/deploy_config.h"
#include "sim/env/observation_terms.h"
#include "sim/env/policy_episode.h"
#include "sim/env/tracking_config.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/atomic_file.h"
#include "sim/model/load_model.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {

namespace fs = std::filesystem;

sim::RobotModel LoadDeployModel(const sim::DeployConfig& config) {
  if (!fs::exists(config.model_file))
    throw InputError(config.Where("model") + ": no such model file '" + config.model_file + "' (paths are relative to the deploy file)");
  return sim::LoadRobotModel(config.model_file);
}

struct RunArgs {
  std::string deploy, out, engine = "bullet", policy, command, reference;
  double seconds = 0.0, sim_dt = 0.0;
  int threads = 1;
};

Eigen::Vector3d ParseCommand(const std::string& text) {
  std::stringstream in(text);
  std::string item;
  std::vector<double> v;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError("--command: expected three numbers VX,VY,YAW_RATE, found '" + text + "'");
    }
  }
  if (v.size() != 3) throw InputError("--command: expected three numbers VX,VY,YAW_RATE, found '" + text + "'");
  return {v[0], v[1], v[2]};
}

void RunTrackingPolicy(const RunArgs& args) {
  if (!args.command.empty()) throw InputError("--command: a tracker follows its reference clip; it takes no velocity command");
  if (args.seconds != 0.0) throw InputError("--seconds: a tracker plays its reference clip to the end; it takes no episode length");
  ppopt::RegisterPlausibilityRewardTerms();  // the environment may name PP-Opt's reward terms
  const sim::TrackingDeployFile deploy = sim::LoadTrackingDeployFile(args.deploy);
  const std::string policy_file = args.policy.empty() ? deploy.policy_file : args.policy;
  const std::string reference_file = args.reference.empty() ? deploy.reference_file : args.reference;
  if (reference_file.empty()) throw InputError(args.deploy + ": key 'reference': expected the clip to follow (or pass --reference CLIP.npz)");
  const sim::RobotModel model = sim::LoadMjcf(deploy.environment.model_file);
  const sim::ReferenceClip reference_clip = retarget::LoadReferenceNpz(reference_file, model);
  const std::string clip_name = reference_clip.name;
  tracker::TrackingEvalOptions options;
  options.engine = sim::ParseEngine(args.engine);
  options.sim_dt = args.sim_dt;
  options.num_envs = 1;
  options.threads = 1;
  options.record_qpos = true;
  tracker::TorchPolicyOptions policy_options;
  policy_options.threads = args.threads;
  const tracker::TrackingEvalResult result = tracker::EvaluateTracker(
      deploy.environment, model, {reference_clip}, [&] { return std::make_unique<tracker::TorchScriptPolicy>(policy_file, policy_options); },
      options);
  const sim::ReferenceClip executed = tracker::ExecutedClip(result, 0, model);
  fs::create_directories(args.out);
  const std::string executed_path = (fs::path(args.out) / "executed.npz").string();
  const std::string summary_path = (fs::path(args.out) / "summary.json").string();
  const std::string preview_path = (fs::path(args.out) / "preview.svg").string();
  retarget::WriteReferenceClipNpz(executed_path, executed);
  WriteFileAtomically(summary_path, tracker::TrackingEvalJson(result, policy_file));
  WriteFileAtomically(preview_path, tracker::TrackingPreviewSvg(result, 0, reference_clip, deploy.environment, model, policy_file));
  const metrics::TrackingMetrics& m = result.metrics[0];
  std::printf("policy run: %s at dt %g s x %d: clip %s, %d of %d frames, %s (%s); E_mpjpe %.4f rad, E_mpkpe %.4f m; "
              "feet Penetrate %.2f / Float %.2f / Skate %.2f mm\n",
              sim::ToString(result.engine), result.sim_dt, result.decimation, clip_name.c_str(),
              static_cast<int>(result.episodes[0].sim_joints.rows()), result.episodes[0].reference_frames,
              m.success ? "tracked" : "failed", result.end_reasons[0].c_str(), m.e_mpjpe_rad, m.e_mpkpe_m,
              result.artifacts[0].penetrate_mm, result.artifacts[0].float_mm, result.artifacts[0].skate_mm);
  std::printf("policy run: wrote %s, %s and %s\n", executed_path.c_str(), summary_path.c_str(), preview_path.c_str());
  if (!m.success) SetExitCode(1);
}

void RunPolicy(const RunArgs& args) {
  if (fs::is_regular_file(args.deploy) && sim::IsTrackingDeployFile(args.deploy)) return RunTrackingPolicy(args);
  if (!args.reference.empty()) throw InputError("--reference: only a tracker's deploy file (environment = ..., policy = ...) follows a clip");
  if (args.sim_dt != 0.0) throw InputError("--sim-dt: set control.sim_dt and control.decimation in the deploy file");
  const sim::Engine engine = sim::ParseEngine(args.engine);
  sim::DeployConfig config = sim::LoadDeployConfig(args.deploy);
  if (!args.policy.empty()) config.policy_file = args.policy;
  if (config.policy_file.empty()) throw InputError(args.deploy + ": key 'policy': expected the policy file (or pass --policy FILE)");
  if (!args.command.empty()) config.velocity_command = ParseCommand(args.command);
  if (args.seconds < 0.0) throw InputError("--seconds: expected a positive number");
  sim::RobotModel model = LoadDeployModel(config);
  const sim::DeployPlan plan = sim::PlanDeployment(config, &model);

  tracker::TorchPolicyOptions policy_options;
  policy_options.state_shapes = config.state_shapes;
  policy_options.threads = args.threads;
  tracker::TorchScriptPolicy policy(config.policy_file, policy_options);

  std::fprintf(stderr, "policy run: %s in %s, %d policy joints (+%zu held), obs %d, dt %g s x %d, %s\n", policy.Describe().c_str(),
               sim::ToString(engine), static_cast<int>(plan.policy_joints.size()), plan.held_joints.size(), plan.observation.size(),
               plan.simulator.timestep, plan.decimation, plan.gains.source.c_str());
  const auto start = std::chrono::steady_clock::now();
  int last_tenth = -1;
  sim::PolicyRunOptions run;
  run.seconds = args.seconds;
  run.progress = [&](int done, int total) {
    const int tenth = 10 * done / total;
    if (tenth == last_tenth && done != total) return;
    last_tenth = tenth;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double rate = done / std::max(1e-9, elapsed);
    std::fprintf(stderr, "policy run: step %d/%d (%.0f steps/s, ETA %.1f s)\n", done, total, rate, (total - done) / rate);
  };
  const sim::PolicyRollout rollout = sim::RunPolicyEpisode(plan, model, engine, policy, run);

  fs::create_directories(args.out);
  const std::string rollout_path = (fs::path(args.out) / "rollout.npz").string();
  const std::string summary_path = (fs::path(args.out) / "summary.json").string();
  tracker::WritePolicyRollout(rollout_path, rollout);
  tracker::WritePolicySummary(summary_path, sim::PolicySummaryJson(rollout, plan, model, config, policy.Describe()));

  std::printf("policy run: %s, %s: %d steps (%.2f s simulated in %.2f s wall), distance %.3f m, mean velocity %.3f m/s, "
              "min pelvis height %.3f m, %s\n",
              sim::ToString(engine), sim::ToString(rollout.status), rollout.control_steps(), rollout.simulated_seconds(),
              rollout.wall_seconds, rollout.distance_travelled, rollout.mean_velocity, rollout.min_pelvis_height,
              rollout.fell ? "fell" : "did not fall");
  if (!rollout.status_detail.empty()) std::printf("policy run: %s\n", rollout.status_detail.c_str());
  std::printf("policy run: wrote %s and %s\n", rollout_path.c_str(), summary_path.c_str());
  if (rollout.status != sim::EpisodeStatus::kCompleted) SetExitCode(1);
}

struct ExampleArgs {
  std::string kind = "mlp", out, deploy;
  int obs = 0, act = 0, hidden = 64;
  std::uint64_t seed = 0;
  double output_gain = 0.0;
};

void RunMakeExample(const ExampleArgs& args) {
  tracker::ExamplePolicyOptions o;
  o.kind = tracker::ParseExamplePolicyKind(args.kind);
  o.observation_size = args.obs;
  o.action_size = args.act;
  o.hidden = args.hidden;
  o.seed = args.seed;
  o.output_gain = args.output_gain;
  if (!args.deploy.empty()) {  // the sizes the deploy file's observation and joints give
    const sim::DeployConfig config = sim::LoadDeployConfig(args.deploy);
    sim::RobotModel model = LoadDeployModel(config);
    const sim::DeployPlan plan = sim::PlanDeployment(config, &model);
    o.observation_size = plan.observation.size();
    o.action_size = static_cast<int>(plan.policy_joints.size());
  }
  if (o.observation_size < 1 || o.action_size < 1) throw InputError("make-example: give --deploy FILE, or --obs N and --act M (>= 1)");
  tracker::SaveTorchScriptModule(tracker::ExamplePolicySpec(o), args.out);
  std::printf("policy make-example: %s policy, obs %d -> %d actions, hidden %d, seed %llu, output gain %g -> %s\n",
              tracker::ToString(o.kind), o.observation_size, o.action_size, o.hidden, static_cast<unsigned long long>(o.seed),
              o.output_gain, args.out.c_str());
}

void PrintTerms() {
  for (const std::string& name : sim::ObservationTermNames()) {
    const sim::ObservationTermDefinition* d = sim::FindObservationTerm(name);
    std::string params;
    for (const auto& [k, v] : d->parameters) {
      char value[32];
      std::snprintf(value, sizeof(value), "%g", v);
      params += (params.empty() ? "" : ", ") + k + " = " + value;
    }
    std::printf("%-20s %s%s%s\n", name.c_str(), d->description.c_str(), params.empty() ? "" : "; parameters: ", params.c_str());
  }
}

void AddPolicyCommands(CLI::App& app) {
  CLI::App* policy = app.add_subcommand("policy", LearnedCommandDescription("policy"));
  policy->require_subcommand(1);

  auto run_args = std::make_shared<RunArgs>();
  CLI::App* run = policy->add_subcommand("run", "Run a policy as a deploy file (TOML) says; write rollout.npz and summary.json");
  run->add_option("deploy", run_args->deploy, "Deploy file (TOML)")->required();
  run->add_option("--out", run_args->out, "Output directory")->required();
  run->add_option("--engine", run_args->engine, "bullet or mujoco")->capture_default_str();
  run->add_option("--policy", run_args->policy, "TorchScript policy (overrides the deploy file's)");
  run->add_option("--seconds", run_args->seconds, "Episode length (overrides episode.seconds)");
  run->add_option("--command", run_args->command, "Velocity command VX,VY,YAW_RATE (overrides command.velocity)");
  run->add_option("--threads", run_args->threads, "Torch intra-op threads")->capture_default_str();
  run->add_option("--reference", run_args->reference, "a tracker's deploy file: the reference clip (.npz) to follow");
  run->add_option("--sim-dt", run_args->sim_dt,
                  "a tracker's deploy file: the simulation step (s); the control step stays the environment's (0.002 -> x 10)");
  run->callback([run_args] { RunPolicy(*run_args); });

  auto example_args = std::make_shared<ExampleArgs>();
  CLI::App* example = policy->add_subcommand("make-example", "Write a TorchScript example policy built in C++ (no outside weights)");
  example->add_option("--kind", example_args->kind, "mlp, gru, lstm (state in buffers, reset_memory) or gru-explicit (forward(obs, state))")
      ->capture_default_str();
  example->add_option("--out", example_args->out, "Output file (.pt)")->required();
  example->add_option("--deploy", example_args->deploy, "Take the observation and action sizes from this deploy file");
  example->add_option("--obs", example_args->obs, "Observation size");
  example->add_option("--act", example_args->act, "Action size");
  example->add_option("--hidden", example_args->hidden, "Hidden width")->capture_default_str();
  example->add_option("--seed", example_args->seed, "Seed of the weights")->capture_default_str();
  example->add_option("--output-gain", example_args->output_gain,
                      "Scale of the output layer's weights; 0 = always zero actions (holds the default pose)")
      ->capture_default_str();
  example->callback([example_args] { RunMakeExample(*example_args); });

  CLI::App* terms = policy->add_subcommand("terms", "List the observation terms a deploy file can use");
  terms->callback([] { PrintTerms(); });
}

}  // namespace

const CommandRegistrar kRegisterPolicy("policy", &AddPolicyCommands);

}  // namespace rfb::cli
