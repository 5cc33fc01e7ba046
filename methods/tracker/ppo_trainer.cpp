#include "methods/tracker/ppo_trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <exception>
#include <sstream>
#include <thread>

#include "methods/tracker/torchscript_policy.h"
#include "methods/training/resumable_training.h"
#include "methods/training/torch/torch_state.h"
#include "methods/training/torch/torch_threads.h"
#include "methods/training/training_curves.h"
#include "sim/env/toml_reader.h"
#include "sim/env/tracking_env.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/random.h"

namespace rfb::tracker {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using sim::RowMatrix;
using sim::VecX;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// rsl_rl's empirical normalisation: running mean and variance over every observation seen in
// rollouts; normalised = (x - mean) / (std + 0.01).
struct Normalizer {
  VecX mean, var;
  double count = 0.0;
  explicit Normalizer(int n = 0) : mean(VecX::Zero(n)), var(VecX::Ones(n)) {}

  void Update(const RowMatrix& x) {
    const double n = static_cast<double>(x.rows());
    if (n == 0) return;
    const VecX batch_mean = x.colwise().mean().transpose();
    const VecX batch_var = (x.rowwise() - batch_mean.transpose()).array().square().colwise().mean().transpose();
    if (count == 0.0) {
      mean = batch_mean;
      var = batch_var;
      count = n;
      return;
    }
    const double total = count + n;
    const VecX delta = batch_mean - mean;
    mean += delta * (n / total);
    var = (var * count + batch_var * n + delta.cwiseProduct(delta) * (count * n / total)) / total;  // Chan et al.
    count = total;
  }
  VecX Scale() const { return var.cwiseSqrt().array() + 0.01; }
  torch::Tensor Apply(const RowMatrix& x) const {
    const RowMatrix normalised = (x.rowwise() - mean.transpose()).array().rowwise() / Scale().transpose().array();
    return torch::from_blob(const_cast<double*>(normalised.data()), {normalised.rows(), normalised.cols()}, torch::kFloat64)
        .to(torch::kFloat32);
  }
};

torch::nn::Sequential Mlp(int in, const std::vector<int>& hidden, int out) {
  torch::nn::Sequential net;
  int width = in;
  for (int h : hidden) {
    net->push_back(torch::nn::Linear(width, h));
    net->push_back(torch::nn::ELU());
    width = h;
  }
  net->push_back(torch::nn::Linear(width, out));
  return net;
}

RowMatrix ToMatrix(const torch::Tensor& t) {
  const torch::Tensor d = t.to(torch::kFloat64).contiguous();
  return Eigen::Map<const RowMatrix>(d.data_ptr<double>(), d.size(0), d.size(1));
}

torch::Tensor ToTensor(const VecX& v) { return torch::from_blob(const_cast<double*>(v.data()), {v.size()}, torch::kFloat64).clone(); }
VecX ToVec(const torch::Tensor& t) {
  const torch::Tensor d = t.to(torch::kFloat64).contiguous();
  return Eigen::Map<const VecX>(d.data_ptr<double>(), d.numel());
}
torch::Tensor Bytes(const std::string& s) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(s.size())}, torch::kUInt8);
  std::memcpy(t.data_ptr<std::uint8_t>(), s.data(), s.size());
  return t;
}
std::string FromBytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<std::uint8_t>()), static_cast<size_t>(c.numel()));
}

nlohmann::json IterationJson(const PpoIteration& it) {
  return {{"iteration", it.iteration}, {"env_steps", it.env_steps}, {"mean_step_reward", it.mean_step_reward},
          {"episodes", it.episodes}, {"episode_return", it.episode_return}, {"episode_seconds", it.episode_seconds},
          {"success", it.success}, {"end_reasons", it.end_reasons}, {"reward_terms", it.reward_terms}, {"policy_loss", it.policy_loss},
          {"value_loss", it.value_loss}, {"entropy", it.entropy}, {"kl", it.kl}, {"learning_rate", it.learning_rate},
          {"action_std", it.action_std}, {"collect_seconds", it.collect_seconds}, {"learn_seconds", it.learn_seconds},
          {"steps_per_second", it.steps_per_second}};
}

double NumberOr(const nlohmann::json& j, double fallback = NAN) { return j.is_number() ? j.get<double>() : fallback; }

PpoIteration IterationFromJson(const nlohmann::json& j) {
  PpoIteration it;
  it.iteration = j.at("iteration").get<int>();
  it.env_steps = j.at("env_steps").get<long long>();
  it.mean_step_reward = NumberOr(j.at("mean_step_reward"));
  it.episodes = j.at("episodes").get<int>();
  it.episode_return = NumberOr(j.at("episode_return"));
  it.episode_seconds = NumberOr(j.at("episode_seconds"));
  it.success = NumberOr(j.at("success"));
  it.end_reasons = j.at("end_reasons").get<std::map<std::string, int>>();
  for (const auto& v : j.at("reward_terms")) it.reward_terms.push_back(NumberOr(v));
  it.policy_loss = NumberOr(j.at("policy_loss"));
  it.value_loss = NumberOr(j.at("value_loss"));
  it.entropy = NumberOr(j.at("entropy"));
  it.kl = NumberOr(j.at("kl"));
  it.learning_rate = NumberOr(j.at("learning_rate"));
  it.action_std = NumberOr(j.at("action_std"));
  it.collect_seconds = NumberOr(j.at("collect_seconds"));
  it.learn_seconds = NumberOr(j.at("learn_seconds"));
  it.steps_per_second = NumberOr(j.at("steps_per_second"));
  return it;
}

// Where the start sampler sends the starts and where its failure levels sit, summed per clip
// category (clips without one count as "(none)"): what the summary shows of a many-clip run.
nlohmann::json SamplingByCategory(const sim::TrackingEnv& env) {
  const std::vector<double> starts = env.sampler().ClipProbabilities();
  const std::vector<double> failures = env.sampler().ClipFailureLevels();
  double failure_total = 0.0;
  for (double f : failures) failure_total += f;
  std::map<std::string, double> start_share, failure_share;
  for (size_t c = 0; c < env.clips().size(); ++c) {
    const std::string& category = env.clips()[c].category.empty() ? "(none)" : env.clips()[c].category;
    start_share[category] += starts[c];
    failure_share[category] += failure_total > 0.0 ? failures[c] / failure_total : 0.0;
  }
  return {{"start_share_by_category", start_share}, {"failure_share_by_category", failure_share}};
}

void WriteLog(const std::string& dir, const std::vector<PpoIteration>& log, const std::vector<std::string>& reward_names,
              const nlohmann::json& sampling) {
  std::ostringstream csv;
  csv << "iteration,env_steps,mean_step_reward,episodes,episode_return,episode_seconds,success";
  for (const std::string& r : reward_names) csv << ",reward_" << r;
  csv << ",policy_loss,value_loss,entropy,kl,learning_rate,action_std,collect_seconds,learn_seconds,steps_per_second\n";
  char buffer[64];
  auto put = [&](double v) {
    std::snprintf(buffer, sizeof(buffer), ",%.6g", v);
    csv << buffer;
  };
  for (const PpoIteration& it : log) {
    csv << it.iteration << "," << it.env_steps;
    put(it.mean_step_reward);
    csv << "," << it.episodes;
    put(it.episode_return);
    put(it.episode_seconds);
    put(it.success);
    for (double r : it.reward_terms) put(r);
    for (double v : {it.policy_loss, it.value_loss, it.entropy, it.kl, it.learning_rate, it.action_std, it.collect_seconds,
                     it.learn_seconds, it.steps_per_second})
      put(v);
    csv << "\n";
  }
  WriteFileAtomically((fs::path(dir) / "training_log.csv").string(), csv.str());
  if (!log.empty()) {  // the last iteration as JSON, for profiles' metrics
    nlohmann::json summary = IterationJson(log.back());
    summary["reward_names"] = reward_names;
    summary["sampling"] = sampling;
    WriteFileAtomically((fs::path(dir) / "training_summary.json").string(), summary.dump(2) + "\n");
  }

  std::vector<double> x;
  std::vector<training::CurveSeries> series = {{"episode return", {}}, {"episode length (s)", {}}, {"success (no failure)", {}},
                                               {"mean step reward", {}}, {"action std", {}}, {"policy steps / s", {}}};
  for (const std::string& r : reward_names) series.push_back({"reward: " + r + " (per step)", {}});
  for (const PpoIteration& it : log) {
    x.push_back(it.iteration);
    const double row[] = {it.episode_return, it.episode_seconds, it.success, it.mean_step_reward, it.action_std, it.steps_per_second};
    for (int k = 0; k < 6; ++k) series[k].values.push_back(row[k]);
    for (size_t r = 0; r < reward_names.size(); ++r) series[6 + r].values.push_back(it.reward_terms[r]);
  }
  training::WriteTrainingCurvesSvg((fs::path(dir) / "training_curves.svg").string(), "PPO tracker training", "iteration", x, series);
}

}  // namespace

PpoConfig LoadPpoConfig(const std::string& path) {
  const toml::table root = sim::ParseTomlFile(path);
  PpoConfig c;
  sim::TomlTableReader top(root, path, "");
  const toml::table* ppo = top.Table("ppo");
  if (!ppo) return c;
  sim::TomlTableReader r(*ppo, path, "ppo");
  c.where = r.WhereOf(*ppo, "");
  auto integer = [&](const char* key, int* out, int minimum) {
    long long v = *out;
    if (r.Integer(key, &v) && v < minimum) r.Fail(*ppo->get(key), key, "expected an integer >= " + std::to_string(minimum));
    *out = static_cast<int>(v);
  };
  auto sizes = [&](const char* key, std::vector<int>* out) {
    std::vector<double> v;
    if (!r.Numbers(key, &v, false)) return;
    out->clear();
    for (double x : v) {
      if (x < 1 || x != std::floor(x)) r.Fail(*ppo->get(key), key, "expected layer widths, positive integers");
      out->push_back(static_cast<int>(x));
    }
  };
  integer("num_envs", &c.num_envs, 1);
  integer("threads", &c.threads, 1);
  integer("steps_per_env", &c.steps_per_env, 1);
  integer("iterations", &c.iterations, 1);
  integer("save_every", &c.save_every, 1);
  integer("epochs", &c.epochs, 1);
  integer("minibatches", &c.minibatches, 1);
  r.Positive("learning_rate", &c.learning_rate);
  r.Bool("adaptive_learning_rate", &c.adaptive_learning_rate);
  r.Positive("desired_kl", &c.desired_kl);
  r.Positive("gamma", &c.gamma);
  r.Positive("lambda", &c.lambda, true);
  r.Positive("clip", &c.clip);
  r.Positive("entropy_coef", &c.entropy_coef, true);
  r.Positive("value_coef", &c.value_coef);
  r.Bool("clip_value_loss", &c.clip_value_loss);
  r.Positive("max_grad_norm", &c.max_grad_norm);
  sizes("actor_hidden", &c.actor_hidden);
  sizes("critic_hidden", &c.critic_hidden);
  r.Positive("init_std", &c.init_std);
  if (r.Positive("curriculum_start", &c.curriculum_start) && c.curriculum_start < 1.0)
    r.Fail(*ppo->get("curriculum_start"), "curriculum_start", "expected a scale >= 1 (1 = no curriculum)");
  integer("curriculum_iterations", &c.curriculum_iterations, 0);
  if (c.gamma > 1.0) r.Fail(*ppo->get("gamma"), "gamma", "expected a discount in (0, 1]");
  if (c.lambda > 1.0) r.Fail(*ppo->get("lambda"), "lambda", "expected a value in [0, 1]");
  r.RejectUnknown({"num_envs", "threads", "steps_per_env", "iterations", "save_every", "epochs", "minibatches", "learning_rate",
                   "adaptive_learning_rate", "desired_kl", "gamma", "lambda", "clip", "entropy_coef", "value_coef",
                   "clip_value_loss", "max_grad_norm", "actor_hidden", "critic_hidden", "init_std", "curriculum_start",
                   "curriculum_iterations"});
  return c;
}

PpoSummary TrainTracker(const sim::TrackingEnvConfig& env_config, const sim::RobotModel& model, std::vector<sim::ReferenceClip> clips,
                        const PpoConfig& c, const PpoRunOptions& options) {
  const auto start = Clock::now();
  // The update runs as `update_workers` side by side, each with whole networks of its own and a
  // share of every minibatch (one intra-op thread each: torch splitting products across threads
  // is far slower on these small matrices). OpenBLAS's serial build must not be called from two
  // threads at once: there the update stays on one thread.
  const int update_workers = training::BlasAllowsConcurrentCalls() ? std::max(1, c.threads) : 1;
  training::SetTorchThreads(update_workers > 1 ? 1 : c.threads);
  torch::manual_seed(options.seed);
  fs::create_directories(options.run_dir);
  const std::string state_path = (fs::path(options.run_dir) / "state.bin").string();

  sim::TrackingEnvOptions env_options;
  env_options.num_envs = c.num_envs;
  env_options.threads = c.threads;
  env_options.seed = options.seed;
  sim::TrackingEnv env(env_config, model, std::move(clips), env_options);
  const int N = env.num_envs(), A = env.action_size(), P = env.policy_observation_size(), C = env.critic_observation_size();
  const int T = c.steps_per_env;
  const int R = static_cast<int>(env.reward_names().size());

  torch::nn::Sequential actor = Mlp(P, c.actor_hidden, A), critic = Mlp(C, c.critic_hidden, 1);
  torch::Tensor log_std = torch::full({A}, std::log(c.init_std), torch::kFloat32).set_requires_grad(true);
  // What the optimizer steps, in one order: the actor's, the critic's, the log-std.
  auto all_parameters = [](const torch::nn::Sequential& a, const torch::nn::Sequential& v, const torch::Tensor& s) {
    std::vector<torch::Tensor> list = a->parameters();
    for (const torch::Tensor& p : v->parameters()) list.push_back(p);
    list.push_back(s);
    return list;
  };
  std::vector<torch::Tensor> parameters = all_parameters(actor, critic, log_std);
  torch::optim::Adam optimizer(parameters, torch::optim::AdamOptions(c.learning_rate));
  // The update's copies of the networks: worker 0 trains the networks themselves, worker k > 0
  // its copy, whose weights are set to the networks' at the start of every minibatch.
  struct Replica {
    torch::nn::Sequential actor, critic;
    torch::Tensor log_std;
    std::vector<torch::Tensor> parameters;  // in the order of `parameters`
  };
  std::vector<Replica> replicas{{actor, critic, log_std, parameters}};
  for (int k = 1; k < update_workers; ++k) {
    Replica r{torch::nn::Sequential(std::dynamic_pointer_cast<torch::nn::SequentialImpl>(actor->clone())),
              torch::nn::Sequential(std::dynamic_pointer_cast<torch::nn::SequentialImpl>(critic->clone())),
              log_std.detach().clone().set_requires_grad(true), {}};
    r.parameters = all_parameters(r.actor, r.critic, r.log_std);
    replicas.push_back(std::move(r));
  }
  Normalizer policy_norm(P), critic_norm(C);
  double learning_rate = c.learning_rate;
  sim::TrackingStep step;
  std::vector<PpoIteration> log;

  // The run key: whatever decides the numbers of every iteration.
  training::RunKey key;
  key.numbers = {static_cast<double>(options.seed), double(N), double(T), double(c.epochs), double(c.minibatches), c.learning_rate,
                 c.desired_kl, c.gamma, c.lambda, c.clip, c.entropy_coef, c.value_coef, c.max_grad_norm, c.init_std,
                 double(c.adaptive_learning_rate), double(c.clip_value_loss), double(P), double(C), double(A),
                 double(env.clips().size()), c.curriculum_start, double(c.curriculum_iterations)};
  for (int h : c.actor_hidden) key.text += std::to_string(h) + ",";
  key.text += "|";
  for (int h : c.critic_hidden) key.text += std::to_string(h) + ",";
  for (const sim::ReferenceClip& clip : env.clips()) key.text += "|" + clip.name;

  PpoSummary summary;
  training::Position position;
  auto read = [](torch::serialize::InputArchive& archive, const char* name) {
    torch::Tensor v;
    archive.read(name, v);
    return v;
  };
  // The networks (into these, of the state's sizes) and observation statistics of a state (this
  // run's, or another's for a warm start); returns its learning rate.
  auto load_networks_into = [&](torch::serialize::InputArchive& archive, torch::nn::Sequential into_actor,
                                torch::nn::Sequential into_critic) {
    torch::serialize::InputArchive actor_archive, critic_archive;
    archive.read("actor", actor_archive);
    archive.read("critic", critic_archive);
    into_actor->load(actor_archive);
    into_critic->load(critic_archive);
    log_std.data().copy_(read(archive, "log_std"));
    policy_norm.mean = ToVec(read(archive, "policy_mean"));
    policy_norm.var = ToVec(read(archive, "policy_var"));
    critic_norm.mean = ToVec(read(archive, "critic_mean"));
    critic_norm.var = ToVec(read(archive, "critic_var"));
    const VecX scalars = ToVec(read(archive, "scalars"));
    policy_norm.count = scalars[0];
    critic_norm.count = scalars[1];
    return scalars[2];
  };
  auto load_networks = [&](torch::serialize::InputArchive& archive) { return load_networks_into(archive, actor, critic); };
  // load_networks for a source whose observation groups lack terms this run appended at their
  // ends: the first layers' weights of the new inputs start at zero, so the policy first acts
  // as the source's did; their normaliser entries start at mean 0, variance 1 (the source's
  // sample count, kept for the old entries, makes them adapt slowly).
  auto load_widened = [&](torch::serialize::InputArchive& archive, const std::string& source) {
    const int P0 = static_cast<int>(read(archive, "policy_mean").size(0)), C0 = static_cast<int>(read(archive, "critic_mean").size(0));
    if (P0 > P || C0 > C)
      throw InputError(source + ": its observations (policy " + std::to_string(P0) + ", critic " + std::to_string(C0) +
                       ") are larger than this run's (" + std::to_string(P) + ", " + std::to_string(C) +
                       "); appended observations only add inputs");
    torch::nn::Sequential source_actor = Mlp(P0, c.actor_hidden, A), source_critic = Mlp(C0, c.critic_hidden, 1);
    const double rate = load_networks_into(archive, source_actor, source_critic);
    torch::NoGradGuard no_grad;
    auto widen = [&](const torch::nn::Sequential& from, const torch::nn::Sequential& to) {
      const std::vector<torch::Tensor> a = from->parameters(), b = to->parameters();
      bool same_layers = a.size() == b.size();
      for (size_t i = 0; same_layers && i < a.size(); ++i) same_layers = i == 0 ? a[0].size(0) == b[0].size(0) : a[i].sizes() == b[i].sizes();
      if (!same_layers) throw InputError(source + ": its networks have other sizes than this run's (config and environment)");
      for (size_t i = 1; i < a.size(); ++i) b[i].copy_(a[i]);
      b[0].zero_();  // the first layer's weight, [hidden, inputs]: the new inputs' columns stay zero
      b[0].narrow(1, 0, a[0].size(1)).copy_(a[0]);
    };
    widen(source_actor, actor);
    widen(source_critic, critic);
    auto pad_statistics = [](Normalizer* n, int size) {
      VecX mean = VecX::Zero(size), var = VecX::Ones(size);
      mean.head(n->mean.size()) = n->mean;
      var.head(n->var.size()) = n->var;
      n->mean = mean;
      n->var = var;
    };
    pad_statistics(&policy_norm, P);
    pad_statistics(&critic_norm, C);
    return rate;
  };
  if (options.resume)
    if (std::optional<training::SavedState> saved = training::LoadState(state_path, key)) {
      std::istringstream in(saved->payload);
      torch::serialize::InputArchive archive;
      archive.load_from(in);
      learning_rate = load_networks(archive);
      torch::serialize::InputArchive optimizer_archive;
      archive.read("optimizer", optimizer_archive);
      optimizer.load(optimizer_archive);
      env.RestoreState(FromBytes(read(archive, "env")));
      step.policy_observation = ToMatrix(read(archive, "policy_obs"));
      step.critic_observation = ToMatrix(read(archive, "critic_obs"));
      for (const auto& j : nlohmann::json::parse(FromBytes(read(archive, "log")))) log.push_back(IterationFromJson(j));
      position = saved->position;
      summary.resumed_from = position.epoch;
    }
  if (summary.resumed_from < 0 && !options.init_from.empty()) {
    // A warm start: another run's actor, critic, observation statistics and, when this run
    // adapts its rate, the other's adapted learning rate (a fixed rate stays the config's); a
    // fresh optimizer, log and environment. The networks must have this run's sizes.
    // (Starting an adaptive run at the config's rate jolts the policy: a fresh Adam's first steps
    // are full-size in every weight, and the warm-started full runs began with KL 4 to 5.)
    const training::SavedState other = training::LoadStateOfAnyRun(options.init_from);
    std::istringstream in(other.payload);
    torch::serialize::InputArchive archive;
    auto shapes = [&] {
      std::vector<std::vector<std::int64_t>> s;
      for (const torch::Tensor& t : parameters) s.emplace_back(t.sizes().begin(), t.sizes().end());
      return s;
    };
    const auto expected = shapes();
    try {
      archive.load_from(in);
      const double adapted_rate = options.init_appended_observations ? load_widened(archive, options.init_from) : load_networks(archive);
      if (c.adaptive_learning_rate) learning_rate = adapted_rate;
    } catch (const c10::Error& e) {
      throw InputError(options.init_from + ": not a tracker state (" + std::string(e.what_without_backtrace()).substr(0, 200) + ")");
    }
    if (shapes() != expected || policy_norm.mean.size() != P || critic_norm.mean.size() != C)
      throw InputError(options.init_from + ": its networks or observations have other sizes than this run's (config and environment)");
    summary.warm_started_from = options.init_from;
  }
  if (summary.resumed_from < 0) env.Reset(&step);

  training::SetLearningRate(optimizer, learning_rate);

  // What load_networks reads: the networks and the observation statistics.
  auto write_networks = [&](torch::serialize::OutputArchive& archive) {
    torch::serialize::OutputArchive actor_archive, critic_archive;
    actor->save(actor_archive);
    critic->save(critic_archive);
    archive.write("actor", actor_archive);
    archive.write("critic", critic_archive);
    archive.write("log_std", log_std.detach());
    archive.write("policy_mean", ToTensor(policy_norm.mean));
    archive.write("policy_var", ToTensor(policy_norm.var));
    archive.write("critic_mean", ToTensor(critic_norm.mean));
    archive.write("critic_var", ToTensor(critic_norm.var));
    archive.write("scalars", ToTensor((VecX(3) << policy_norm.count, critic_norm.count, learning_rate).finished()));
  };
  auto save = [&](const training::Position& at) {
    torch::serialize::OutputArchive archive, optimizer_archive;
    write_networks(archive);
    optimizer.save(optimizer_archive);
    archive.write("optimizer", optimizer_archive);
    archive.write("env", Bytes(env.SaveState()));
    archive.write("policy_obs", torch::from_blob(step.policy_observation.data(), {N, P}, torch::kFloat64).clone());
    archive.write("critic_obs", torch::from_blob(step.critic_observation.data(), {N, C}, torch::kFloat64).clone());
    nlohmann::json entries = nlohmann::json::array();
    for (const PpoIteration& it : log) entries.push_back(IterationJson(it));
    archive.write("log", Bytes(entries.dump()));
    std::ostringstream bytes;
    archive.save_to(bytes);
    training::SaveState(state_path, key, at, bytes.str());
    // The warm-start file: far smaller than the state (no optimizer moments, environment or
    // log), small enough to commit with a snapshot; --init-from reads it like a state.
    torch::serialize::OutputArchive networks;
    write_networks(networks);
    std::ostringstream network_bytes;
    networks.save_to(network_bytes);
    training::SaveState((fs::path(options.run_dir) / "networks.bin").string(), key, at, network_bytes.str());

    // The deployable actor: normaliser + MLP as one TorchScript module.
    TorchScriptModuleSpec spec;
    spec.class_name = "TrackerPolicy";
    auto tensor_data = [](const std::string& name, const torch::Tensor& t) {
      const torch::Tensor f = t.detach().to(torch::kFloat32).contiguous();
      TensorData d{name, std::vector<std::int64_t>(f.sizes().begin(), f.sizes().end()), {}};
      d.values.assign(f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
      return d;
    };
    spec.buffers.push_back(tensor_data("obs_mean", ToTensor(policy_norm.mean)));
    spec.buffers.push_back(tensor_data("obs_scale", ToTensor(policy_norm.Scale())));
    std::string source = "\ndef forward(self, obs):\n    x = (obs - self.obs_mean) / self.obs_scale\n";
    int layer = 0;
    const std::vector<torch::Tensor> actor_parameters = actor->parameters();
    for (size_t k = 0; k + 1 < actor_parameters.size(); k += 2, ++layer) {
      const std::string w = "w" + std::to_string(layer), b = "b" + std::to_string(layer);
      spec.parameters.push_back(tensor_data(w, actor_parameters[k]));
      spec.parameters.push_back(tensor_data(b, actor_parameters[k + 1]));
      const bool last = k + 2 >= actor_parameters.size();
      source += last ? "    return torch.matmul(x, self." + w + ".t()) + self." + b + "\n"
                     : "    x = torch.elu(torch.matmul(x, self." + w + ".t()) + self." + b + ")\n";
    }
    spec.source = source;
    SaveTorchScriptModule(spec, (fs::path(options.run_dir) / "policy.pt").string());
    WriteLog(options.run_dir, log, env.reward_names(), SamplingByCategory(env));
  };

  training::LoopOptions loop;
  loop.epochs = c.iterations;
  loop.batches = 1;
  loop.stop = options.stop;
  loop.progress_every = 1 << 30;  // the PPO progress callback reports instead

  const double gamma = c.gamma;
  auto iterate = [&](int iteration, int) -> double {
    const auto collect_start = Clock::now();
    if (c.curriculum_iterations > 0) {
      const double progress = std::min(1.0, static_cast<double>(iteration) / c.curriculum_iterations);
      env.SetTerminationScale(c.curriculum_start + (1.0 - c.curriculum_start) * progress);
    }
    auto gen = at::detail::createCPUGenerator(BatchSeed(options.seed, iteration, -1));
    torch::Tensor obs_buf = torch::empty({T, N, P}), critic_buf = torch::empty({T, N, C}), act_buf = torch::empty({T, N, A});
    torch::Tensor logp_buf = torch::empty({T, N}), value_buf = torch::empty({T, N}), reward_buf = torch::empty({T, N}),
                  done_buf = torch::empty({T, N}), mu_buf = torch::empty({T, N, A});
    PpoIteration it;
    it.iteration = iteration + 1;
    it.reward_terms.assign(R, 0.0);
    double episode_return = 0.0, episode_seconds = 0.0, successes = 0.0;
    double reward_sum = 0.0;
    for (int t = 0; t < T; ++t) {
      policy_norm.Update(step.policy_observation);
      critic_norm.Update(step.critic_observation);
      const torch::Tensor obs = policy_norm.Apply(step.policy_observation), crit = critic_norm.Apply(step.critic_observation);
      torch::Tensor mu, action, value;
      {
        torch::NoGradGuard guard;
        mu = actor->forward(obs);
        const torch::Tensor stddev = log_std.exp();
        action = mu + stddev * torch::randn({N, A}, gen);
        logp_buf[t] = (-0.5 * ((action - mu) / stddev).pow(2) - log_std - 0.5 * std::log(2.0 * M_PI)).sum(-1);
        value = critic->forward(crit).squeeze(-1);
      }
      obs_buf[t] = obs;
      critic_buf[t] = crit;
      act_buf[t] = action;
      mu_buf[t] = mu;
      value_buf[t] = value;
      env.Step(ToMatrix(action), &step);
      VecX reward = step.reward;
      bool any_truncated = false;
      for (int i = 0; i < N; ++i) any_truncated = any_truncated || step.truncated[i];
      if (any_truncated) {  // a time-out is not a failure: bootstrap with the value of the state it ended in
        torch::NoGradGuard guard;
        const VecX final_value = ToVec(critic->forward(critic_norm.Apply(step.final_critic_observation)).squeeze(-1));
        for (int i = 0; i < N; ++i)
          if (step.truncated[i]) reward[i] += gamma * final_value[i];
      }
      torch::Tensor done = torch::empty({N});
      for (int i = 0; i < N; ++i) done[i] = (step.terminated[i] || step.truncated[i]) ? 1.0f : 0.0f;
      reward_buf[t] = ToTensor(reward).to(torch::kFloat32);
      done_buf[t] = done;
      reward_sum += step.reward.sum();
      for (int r = 0; r < R; ++r) it.reward_terms[r] += step.reward_terms.col(r).sum();
      for (const sim::EpisodeEnd& e : step.episodes) {
        ++it.episodes;
        episode_return += e.reward;
        episode_seconds += e.steps * env.control_dt();
        successes += e.failed ? 0.0 : 1.0;
        ++it.end_reasons[e.reason];
      }
    }
    torch::Tensor last_value;
    {
      torch::NoGradGuard guard;
      last_value = critic->forward(critic_norm.Apply(step.critic_observation)).squeeze(-1);
    }
    // GAE.
    torch::Tensor advantages = torch::zeros({T, N}), gae = torch::zeros({N});
    for (int t = T - 1; t >= 0; --t) {
      const torch::Tensor next_value = t == T - 1 ? last_value : value_buf[t + 1];
      const torch::Tensor not_done = 1.0 - done_buf[t];
      const torch::Tensor delta = reward_buf[t] + gamma * next_value * not_done - value_buf[t];
      gae = delta + gamma * c.lambda * not_done * gae;
      advantages[t] = gae;
    }
    const torch::Tensor returns = advantages + value_buf;
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8);
    it.collect_seconds = Seconds(collect_start);

    // The update.
    const auto learn_start = Clock::now();
    const int batch = T * N, minibatch = std::max(1, batch / c.minibatches);
    const torch::Tensor obs_flat = obs_buf.reshape({batch, P}), critic_flat = critic_buf.reshape({batch, C}),
                        act_flat = act_buf.reshape({batch, A}), logp_flat = logp_buf.reshape({batch}),
                        value_flat = value_buf.reshape({batch}), return_flat = returns.reshape({batch}),
                        adv_flat = advantages.reshape({batch}), mu_flat = mu_buf.reshape({batch, A});
    const torch::Tensor old_std = log_std.detach().exp();
    double policy_loss_sum = 0.0, value_loss_sum = 0.0, entropy_sum = 0.0, kl_sum = 0.0;
    int updates = 0;
    for (int epoch = 0; epoch < c.epochs; ++epoch) {
      const torch::Tensor order = torch::randperm(batch, gen, torch::kLong);
      for (int m = 0; m + minibatch <= batch; m += minibatch) {
        // Worker k takes samples [m + minibatch k / W, m + minibatch (k + 1) / W) of the minibatch
        // and back-propagates its share of the minibatch's mean losses into its networks.
        struct Share {
          double policy_loss = 0.0, value_loss = 0.0, kl = 0.0;  // each weighted by the share's size
          double entropy = 0.0;                                  // the policy's, the same in every share
        };
        std::vector<Share> shares(replicas.size());
        {
          torch::NoGradGuard guard;  // the copies start from the networks' weights (also after a resume or warm start)
          for (size_t k = 1; k < replicas.size(); ++k)
            for (size_t i = 0; i < parameters.size(); ++i) replicas[k].parameters[i].copy_(parameters[i]);
        }
        auto work = [&](int k) {
          Replica& r = replicas[static_cast<size_t>(k)];
          const int W = static_cast<int>(replicas.size());
          const std::int64_t begin = m + static_cast<std::int64_t>(minibatch) * k / W, end = m + static_cast<std::int64_t>(minibatch) * (k + 1) / W;
          const double weight = static_cast<double>(end - begin) / minibatch;
          const torch::Tensor idx = order.slice(0, begin, end);
          const torch::Tensor mu = r.actor->forward(obs_flat.index({idx}));
          const torch::Tensor stddev = r.log_std.exp();
          const torch::Tensor actions = act_flat.index({idx});
          const torch::Tensor logp = (-0.5 * ((actions - mu) / stddev).pow(2) - r.log_std - 0.5 * std::log(2.0 * M_PI)).sum(-1);
          const torch::Tensor entropy = (0.5 + 0.5 * std::log(2.0 * M_PI) + r.log_std).sum().expand({end - begin});
          const torch::Tensor value = r.critic->forward(critic_flat.index({idx})).squeeze(-1);
          {
            torch::NoGradGuard guard;
            const torch::Tensor old_mu = mu_flat.index({idx});
            const torch::Tensor kl = (torch::log(stddev / old_std) + (old_std.pow(2) + (old_mu - mu).pow(2)) / (2.0 * stddev.pow(2)) - 0.5)
                                         .sum(-1)
                                         .mean();
            shares[static_cast<size_t>(k)].kl = weight * kl.item<double>();
          }
          const torch::Tensor adv = adv_flat.index({idx});
          const torch::Tensor ratio = torch::exp(logp - logp_flat.index({idx}));
          const torch::Tensor surrogate = torch::max(-adv * ratio, -adv * torch::clamp(ratio, 1.0 - c.clip, 1.0 + c.clip)).mean();
          const torch::Tensor target = return_flat.index({idx}), old_value = value_flat.index({idx});
          torch::Tensor value_loss;
          if (c.clip_value_loss) {
            const torch::Tensor clipped = old_value + torch::clamp(value - old_value, -c.clip, c.clip);
            value_loss = torch::max((value - target).pow(2), (clipped - target).pow(2)).mean();
          } else {
            value_loss = (value - target).pow(2).mean();
          }
          const torch::Tensor loss = weight * (surrogate + c.value_coef * value_loss - c.entropy_coef * entropy.mean());
          for (torch::Tensor& p : r.parameters)
            if (p.grad().defined()) p.mutable_grad().detach_().zero_();  // as Optimizer::zero_grad
          loss.backward();
          shares[static_cast<size_t>(k)].policy_loss = weight * surrogate.item<double>();
          shares[static_cast<size_t>(k)].value_loss = weight * value_loss.item<double>();
          shares[static_cast<size_t>(k)].entropy = entropy.mean().item<double>();
        };
        std::vector<std::exception_ptr> failures(replicas.size());
        auto guarded_work = [&](int k) {
          try {
            work(k);
          } catch (...) {
            failures[static_cast<size_t>(k)] = std::current_exception();
          }
        };
        std::vector<std::thread> helpers;
        for (int k = 1; k < static_cast<int>(replicas.size()); ++k) helpers.emplace_back(guarded_work, k);
        guarded_work(0);
        for (std::thread& h : helpers) h.join();
        for (const std::exception_ptr& f : failures)
          if (f) std::rethrow_exception(f);
        Share total;
        for (const Share& sh : shares) {
          total.policy_loss += sh.policy_loss;
          total.value_loss += sh.value_loss;
          total.kl += sh.kl;
        }
        total.entropy = shares[0].entropy;
        // The minibatch's gradient: the workers' summed in worker order (the same threads give the same bits).
        {
          torch::NoGradGuard guard;
          for (size_t k = 1; k < replicas.size(); ++k)
            for (size_t i = 0; i < parameters.size(); ++i) parameters[i].mutable_grad().add_(replicas[k].parameters[i].grad());
        }
        kl_sum += total.kl;
        if (c.adaptive_learning_rate) {
          if (total.kl > 2.0 * c.desired_kl) learning_rate = std::max(1e-5, learning_rate / 1.5);
          else if (total.kl < c.desired_kl / 2.0 && total.kl > 0.0) learning_rate = std::min(1e-2, learning_rate * 1.5);
          training::SetLearningRate(optimizer, learning_rate);
        }
        torch::nn::utils::clip_grad_norm_(parameters, c.max_grad_norm);
        optimizer.step();
        policy_loss_sum += total.policy_loss;
        value_loss_sum += total.value_loss;
        entropy_sum += total.entropy;
        ++updates;
      }
    }
    it.learn_seconds = Seconds(learn_start);
    const double samples = static_cast<double>(batch);
    it.env_steps = (log.empty() ? 0 : log.back().env_steps) + batch;
    it.mean_step_reward = reward_sum / samples;
    for (double& r : it.reward_terms) r /= samples;
    if (it.episodes > 0) {
      it.episode_return = episode_return / it.episodes;
      it.episode_seconds = episode_seconds / it.episodes;
      it.success = successes / it.episodes;
    }
    it.policy_loss = policy_loss_sum / std::max(1, updates);
    it.value_loss = value_loss_sum / std::max(1, updates);
    it.entropy = entropy_sum / std::max(1, updates);
    it.kl = kl_sum / std::max(1, updates);
    it.learning_rate = learning_rate;
    it.action_std = log_std.detach().exp().mean().item<double>();
    it.steps_per_second = samples / std::max(1e-9, it.collect_seconds + it.learn_seconds);
    if (!std::isfinite(it.policy_loss) || !std::isfinite(it.value_loss))
      throw std::runtime_error("PPO: the loss became non-finite at iteration " + std::to_string(it.iteration));
    log.push_back(it);
    if (options.progress) {
      const int left = c.iterations - it.iteration;
      options.progress(it, c.iterations, left * (it.collect_seconds + it.learn_seconds));
    }
    return it.value_loss;
  };

  const training::LoopResult result = training::RunEpochs(
      loop, position, [](int) {}, iterate,
      [&](const training::Position& at, bool epoch_finished) {
        if (!epoch_finished || at.epoch % c.save_every == 0 || at.epoch >= c.iterations) save(at);
      });
  summary.iterations_done = static_cast<int>(log.size());
  summary.stopped = result.stopped;
  summary.seconds = Seconds(start);
  summary.log = log;
  return summary;
}

}  // namespace rfb::tracker
