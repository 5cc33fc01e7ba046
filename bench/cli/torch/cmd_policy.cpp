// rfb policy run DEPLOY.toml --out DIR [--engine bullet|mujoco] [--policy FILE] [--seconds S]
//                [--command VX,VY,YAW_RATE] [--threads N]
//     runs a TorchScript policy as the deploy file says (sim/env/deploy_config.h); writes
//     DIR/rollout.npz and DIR/summary.json; exit 1 when the episode does not complete (a fall,
//     a non-finite or diverging state, a non-finite action).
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
#include "methods/tracker/policy_rollout_io.h"
#include "methods/tracker/torchscript_policy.h"
#include "sim/env/deploy_config.h"
#include "sim/env/observation_terms.h"
#include "sim/env/policy_episode.h"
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
  std::string deploy, out, engine = "bullet", policy, command;
  double seconds = 0.0;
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

void RunPolicy(const RunArgs& args) {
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
