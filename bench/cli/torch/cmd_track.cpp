// rfb track train CONFIG [--out DIR] [--seed S] [--iterations N] [--refs DIR [--categories F]]
//     [--environment FILE] [--no-resume]
//   trains the reference tracker with PPO (methods/tracker/ppo_trainer.h) in the tracking
//   environment the config describes (sim/env/tracking_config.h), on the clips of its
//   [references] table, with its [ppo] settings; DIR defaults to runs/track/<config name>.
//   Progress on stderr; Ctrl-C (SIGINT/SIGTERM) saves the state, exit 130, and the same command
//   resumes exactly. --iterations overrides ppo.iterations (a larger number trains on); --refs
//   replaces the config's [references] (every clip of DIR); --environment the environment file.
// rfb track eval --policy P --config C [--refs DIR] [--ids a,b] [--categories F] [--engine bullet|mujoco]
//     [--sim-dt S] [--out DIR [--previews K]] [--threads T]
//   plays every reference clip once from its first frame with the TorchScript policy P in the
//   environment of C (no noise, pushes or randomisation) and prints success, E_mpjpe, E_mpkpe and
//   the other tracking metrics, over all clips, the successful ones and per category; --out
//   writes eval.json and eval.md, and with --previews K a picture of each of the first K clips
//   of every category (DIR/previews/<clip>.svg: tracker::TrackingPreviewSvg). The
//   clips: --refs, else the config's [references] table.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "bench/cli/commands.h"
#include "bench/cli/torch/training_cli.h"
#include "methods/ppopt/plausibility_rewards.h"
#include "methods/retarget/reference_library.h"
#include "methods/tracker/ppo_trainer.h"
#include "methods/tracker/torchscript_policy.h"
#include "methods/tracker/tracking_evaluation.h"
#include "sim/util/atomic_file.h"
#include "sim/env/tracking_config.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {

namespace fs = std::filesystem;

struct TrainArgs {
  std::string config, out, refs, categories, environment, init_from;
  std::uint64_t seed = 0;
  int iterations = 0;
  bool no_resume = false;
  bool init_appended_observations = false;
};

void RunTrain(const TrainArgs& args) {
  ppopt::RegisterPlausibilityRewardTerms();  // configs may name PP-Opt's foot_* terms
  const sim::TrackingEnvConfig env = sim::LoadTrackingEnvConfig(args.config, {"ppo", "references"}, args.environment);
  tracker::PpoConfig ppo = tracker::LoadPpoConfig(args.config);
  if (args.iterations > 0) ppo.iterations = args.iterations;
  const sim::RobotModel model = sim::LoadMjcf(env.model_file);
  std::vector<sim::ReferenceClip> clips = args.refs.empty() ? retarget::LoadReferencesFromConfig(args.config, model)
                                                            : retarget::LoadReferenceLibrary(args.refs, model, {}, args.categories);
  const std::string out = args.out.empty() ? (fs::path("runs/track") / fs::path(args.config).stem()).string() : args.out;
  std::fprintf(stderr, "track train: %zu reference clips, %d worlds on %d threads, %d x %d steps per iteration, %d iterations -> %s\n",
               clips.size(), ppo.num_envs, ppo.threads, ppo.num_envs, ppo.steps_per_env, ppo.iterations, out.c_str());
  // The deploy file of the exported policy, for `rfb policy run` (policy.pt appears at the first save).
  fs::create_directories(out);
  const std::string deploy = (fs::path(out) / "deploy.toml").string();
  WriteFileAtomically(deploy, sim::TrackingDeployText(deploy, args.environment.empty() ? args.config : args.environment,
                                                      (fs::path(out) / "policy.pt").string()));
  StopOnSignal signals;
  tracker::PpoRunOptions options;
  options.run_dir = out;
  options.seed = args.seed;
  options.resume = !args.no_resume;
  if (!args.init_from.empty()) {
    options.init_from = args.init_from;
    if (fs::is_directory(args.init_from)) {  // a run folder: its full state, or its warm-start file
      const fs::path state = fs::path(args.init_from) / "state.bin";
      options.init_from = (fs::exists(state) ? state : fs::path(args.init_from) / "networks.bin").string();
    }
    if (!fs::is_regular_file(options.init_from)) throw InputError("--init-from: no training state '" + options.init_from + "'");
    options.init_appended_observations = args.init_appended_observations;
  } else if (args.init_appended_observations) {
    throw InputError("--init-appended-observations: needs --init-from");
  }
  options.stop = signals.stop();
  options.progress = [](const tracker::PpoIteration& it, int iterations, double eta) {
    std::fprintf(stderr,
                 "track train: iteration %d/%d  steps %lld  return %.3f  episode %.2f s  success %.2f  std %.3f  lr %.2g  "
                 "%.0f steps/s (collect %.2f s, learn %.2f s)  ETA %.0f s\n",
                 it.iteration, iterations, it.env_steps, it.episode_return, it.episode_seconds, it.success, it.action_std,
                 it.learning_rate, it.steps_per_second, it.collect_seconds, it.learn_seconds, eta);
    std::string ends;
    for (const auto& [reason, count] : it.end_reasons) ends += " " + reason + " " + std::to_string(count);
    if (!ends.empty()) std::fprintf(stderr, "track train:   episodes ended by%s\n", ends.c_str());
  };
  const tracker::PpoSummary summary = tracker::TrainTracker(env, model, std::move(clips), ppo, options);
  if (summary.resumed_from >= 0) std::printf("resumed after iteration %d\n", summary.resumed_from);
  if (!summary.warm_started_from.empty()) std::printf("warm start: the networks of %s\n", summary.warm_started_from.c_str());
  if (summary.stopped) {
    std::printf("interrupted after %d iterations: state saved to %s/state.bin; run the same command to resume\n", summary.iterations_done,
                out.c_str());
    SetExitCode(130);
    return;
  }
  const tracker::PpoIteration* last = summary.log.empty() ? nullptr : &summary.log.back();
  std::printf("tracker trained: %d iterations, %lld policy steps, %.1f s this run; last: return %.3f, success %.2f -> %s/policy.pt\n",
              summary.iterations_done, last ? last->env_steps : 0LL, summary.seconds, last ? last->episode_return : 0.0,
              last ? last->success : 0.0, out.c_str());
}

// Zero actions: with the config's `offset = "reference"` the PD controller plays the reference
// open loop, the baseline a trained residual has to beat.
class ZeroPolicy : public sim::Policy {
 public:
  explicit ZeroPolicy(int actions) : actions_(actions) {}
  void Reset() override {}
  void Act(const sim::VecX&, sim::VecX* action) override { *action = sim::VecX::Zero(actions_); }
  std::string Describe() const override { return "zero actions"; }

 private:
  int actions_;
};

struct EvalArgs {
  std::string policy, config, refs, ids, categories, engine = "bullet", out;
  double sim_dt = 0.0;
  int threads = 2;
  int previews = 0;  // preview pictures of the first clips of each category
};

void RunEval(const EvalArgs& args) {
  ppopt::RegisterPlausibilityRewardTerms();
  const sim::TrackingEnvConfig env = sim::LoadTrackingEnvConfig(args.config, {"ppo", "references"});
  const sim::RobotModel model = sim::LoadMjcf(env.model_file);
  std::vector<std::string> ids;
  for (size_t a = 0; a < args.ids.size();) {
    const size_t b = args.ids.find(',', a);
    ids.push_back(args.ids.substr(a, b == std::string::npos ? std::string::npos : b - a));
    a = b == std::string::npos ? args.ids.size() : b + 1;
  }
  std::vector<sim::ReferenceClip> clips = args.refs.empty() ? retarget::LoadReferencesFromConfig(args.config, model)
                                                            : retarget::LoadReferenceLibrary(args.refs, model, ids, args.categories);
  if (args.previews > 0 && args.out.empty()) throw InputError("--previews: the pictures go to --out DIR/previews: give --out");
  // The clips to draw: the first `previews` of each category, kept before the evaluation takes the clips.
  std::vector<std::pair<size_t, sim::ReferenceClip>> previewed;
  std::map<std::string, int> per_category;
  for (size_t c = 0; c < clips.size() && args.previews > 0; ++c)
    if (per_category[clips[c].category]++ < args.previews) previewed.emplace_back(c, clips[c]);
  tracker::TrackingEvalOptions options;
  options.engine = sim::ParseEngine(args.engine);
  options.sim_dt = args.sim_dt;
  options.threads = args.threads;
  options.record_qpos = !previewed.empty();
  options.progress = [](int done, int total) {
    if (done == total || done % std::max(1, total / 10) == 0) std::fprintf(stderr, "track eval: %d/%d clips\n", done, total);
  };
  std::function<std::unique_ptr<sim::Policy>()> make_policy;
  if (args.policy == "zero") {
    const int actions = model.nu();
    make_policy = [actions] { return std::make_unique<ZeroPolicy>(actions); };
  } else {
    if (!fs::is_regular_file(args.policy)) throw InputError("--policy: no such file '" + args.policy + "' (a policy.pt, or zero)");
    make_policy = [&] { return std::make_unique<tracker::TorchScriptPolicy>(args.policy); };
  }
  const tracker::TrackingEvalResult result = tracker::EvaluateTracker(env, model, std::move(clips), make_policy, options);
  const std::string md = tracker::TrackingEvalMarkdown(result, args.policy);
  std::printf("%s", md.c_str());
  if (!args.out.empty()) {
    fs::create_directories(args.out);
    WriteFileAtomically((fs::path(args.out) / "eval.json").string(), tracker::TrackingEvalJson(result, args.policy));
    WriteFileAtomically((fs::path(args.out) / "eval.md").string(), md);
    std::printf("-> %s/eval.json, eval.md\n", args.out.c_str());
  }
  if (!previewed.empty()) {
    const fs::path folder = fs::path(args.out) / "previews";
    fs::create_directories(folder);
    for (const auto& [index, reference] : previewed)
      WriteFileAtomically((folder / (reference.name + ".svg")).string(),
                          tracker::TrackingPreviewSvg(result, static_cast<int>(index), reference, env, model, args.policy));
    std::printf("-> %s (%zu pictures)\n", folder.string().c_str(), previewed.size());
  }
}

void AddTrackCommands(CLI::App& app) {
  CLI::App* track = app.add_subcommand("track", LearnedCommandDescription("track"));
  track->require_subcommand(1);
  static TrainArgs train;
  CLI::App* t = track->add_subcommand("train", "train the reference tracker with PPO (Ctrl-C saves; the same command resumes)");
  t->add_option("config", train.config, "training config: the tracking environment plus [ppo] and [references]")->required()->check(CLI::ExistingFile);
  t->add_option("--out", train.out, "run folder (default runs/track/<config name>)");
  t->add_option("--seed", train.seed, "seed (same seed -> same run)")->capture_default_str();
  t->add_option("--iterations", train.iterations, "override ppo.iterations");
  t->add_option("--refs", train.refs, "folder of reference .npz clips, instead of the config's [references]");
  t->add_option("--categories", train.categories, "\"<id> <category>\" lines for --refs");
  t->add_option("--environment", train.environment, "the environment file, instead of the config's (its added [[reward]] terms still apply)");
  t->add_flag("--no-resume", train.no_resume, "ignore an existing state in the run folder");
  t->add_option("--init-from", train.init_from,
                "a fresh run starts from another run's networks and observation statistics (its folder, state.bin or networks.bin)");
  t->add_flag("--init-appended-observations", train.init_appended_observations,
              "with --init-from: this run's observation groups are the source's with terms appended at their ends; "
              "the new inputs start at zero weight");
  t->callback([] { RunTrain(train); });

  static EvalArgs eval;
  CLI::App* e = track->add_subcommand("eval", "play every reference clip once with a policy and score the tracking");
  e->add_option("--policy", eval.policy, "TorchScript policy (a run folder's policy.pt), or zero (the reference played open loop by the PD)")
      ->required();
  e->add_option("--config", eval.config, "the tracking environment (the training config)")->required()->check(CLI::ExistingFile);
  e->add_option("--refs", eval.refs, "folder of reference .npz clips (default: the config's [references])");
  e->add_option("--ids", eval.ids, "comma-separated clip ids of --refs");
  e->add_option("--categories", eval.categories, "\"<id> <category>\" lines for --refs");
  e->add_option("--engine", eval.engine, "bullet | mujoco")->capture_default_str();
  e->add_option("--sim-dt", eval.sim_dt, "simulation step (s); the control step stays the config's (e.g. 0.002 -> decimation 10)");
  e->add_option("--threads", eval.threads, "threads stepping the worlds")->capture_default_str();
  e->add_option("--out", eval.out, "folder for eval.json and eval.md");
  e->add_option("--previews", eval.previews, "also draw the first K clips of each category: --out/previews/<clip>.svg (reference vs executed)")
      ->capture_default_str();
  e->callback([] { RunEval(eval); });
}

const CommandRegistrar kRegisterTrack("track", &AddTrackCommands);

}  // namespace
}  // namespace rfb::cli
