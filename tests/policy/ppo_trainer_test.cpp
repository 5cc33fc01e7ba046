// PPO on the tracking environment (methods/tracker/ppo_trainer.h), tiny: two FK-made reference
// clips of the project G1 written as motion .npz files, 8 worlds, small nets. What it pins: the
// run folder's files, a stopped run and a resumed one give the very weights of one straight run,
// the [ppo] table's errors, and the exported TorchScript actor runs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>

#include "methods/ppopt/plausibility_rewards.h"
#include "methods/retarget/reference_library.h"
#include "methods/tracker/ppo_trainer.h"
#include "methods/tracker/torchscript_policy.h"
#include "methods/training/torch/torch_threads.h"
#include "sim/env/tracking_config.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::tracker {
namespace {

namespace fs = std::filesystem;

const sim::RobotModel& G1() {
  static const sim::RobotModel model = sim::LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  return model;
}

// 3 s of the standing pose with one arm joint swinging.
sim::ReferenceClip Clip(const std::string& name, const std::string& joint, double amplitude) {
  sim::VecX q = G1().ReferenceQpos();
  for (const sim::Keyframe& k : G1().keyframes)
    if (k.name == "stand") q = k.qpos;
  const int a = G1().joints[G1().FindJoint(joint)].qpos_address;
  sim::RowMatrix qpos(151, q.size());
  for (int t = 0; t < qpos.rows(); ++t) {
    qpos.row(t) = q.transpose();
    qpos(t, a) += amplitude * std::sin(2.0 * std::numbers::pi * 0.5 * t / 50.0);
  }
  return sim::ReferenceClipFromQpos(G1(), qpos, 50.0, name);
}

// A training config in `dir` (the committed environment + a tiny [ppo] and [references]).
std::string WriteConfig(const std::string& dir, int iterations) {
  fs::create_directories(dir + "/refs");
  retarget::WriteReferenceClipNpz(dir + "/refs/wave_left.npz", Clip("wave_left", "left_shoulder_pitch_joint", 0.4));
  retarget::WriteReferenceClipNpz(dir + "/refs/wave_right.npz", Clip("wave_right", "right_shoulder_pitch_joint", 0.4));
  std::ofstream(dir + "/categories.txt") << "wave_left left_arm\nwave_right right_arm\n";
  std::ifstream in(test::SourcePath("data/tracker/g1_tracking.toml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string relative = "model = \"../robots/g1/g1_29dof.xml\"";
  text.replace(text.find(relative), relative.size(), "model = \"" + test::SourcePath("data/robots/g1/g1_29dof.xml") + "\"");
  text += "\n[ppo]\nnum_envs = 8\nthreads = 2\nsteps_per_env = 16\niterations = " + std::to_string(iterations) +
          "\nsave_every = 2\nactor_hidden = [32, 32]\ncritic_hidden = [32, 32]\n[references]\nmotions = \"refs\"\n" +
          "categories = \"categories.txt\"\n";
  const std::string path = dir + "/train.toml";
  std::ofstream(path) << text;
  return path;
}

PpoSummary Train(const std::string& config, const std::string& run, int iterations, std::atomic<bool>* stop = nullptr,
                 std::function<void(const PpoIteration&, int, double)> progress = nullptr, const std::string& init_from = "",
                 bool init_appended_observations = false) {
  const sim::TrackingEnvConfig env = sim::LoadTrackingEnvConfig(config, {"ppo", "references"});
  PpoConfig ppo = LoadPpoConfig(config);
  ppo.iterations = iterations;
  PpoRunOptions options;
  options.run_dir = run;
  options.seed = 5;
  options.stop = stop;
  options.progress = std::move(progress);
  options.init_from = init_from;
  options.init_appended_observations = init_appended_observations;
  return TrainTracker(env, G1(), retarget::LoadReferencesFromConfig(config, G1()), ppo, options);
}

sim::VecX Act(const std::string& policy_file, int observation_size) {
  TorchScriptPolicy policy(policy_file);
  sim::VecX obs(observation_size), action;
  for (int i = 0; i < observation_size; ++i) obs[i] = 0.1 * std::sin(0.3 * i);
  policy.Act(obs, &action);
  return action;
}

TEST(PpoTrainer, AStoppedAndResumedRunEndsWithTheWeightsOfOneStraightRun) {
  const std::string dir = test::TempDir();
  const std::string config = WriteConfig(dir, 4);
  const PpoSummary straight = Train(config, dir + "/straight", 4);
  ASSERT_EQ(straight.iterations_done, 4);
  for (const char* f : {"state.bin", "policy.pt", "training_log.csv", "training_curves.svg"})
    EXPECT_TRUE(fs::exists(dir + "/straight/" + f)) << f;
  EXPECT_GT(straight.log.back().env_steps, 0);
  EXPECT_TRUE(std::isfinite(straight.log.back().value_loss));
  // The summary says where the start sampler sends the starts, per clip category.
  std::ifstream summary_file(dir + "/straight/training_summary.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary.at("iteration").get<int>(), 4);
  const nlohmann::json& starts = summary.at("sampling").at("start_share_by_category");
  ASSERT_EQ(starts.size(), 2u) << starts.dump();
  const double left = starts.at("left_arm").get<double>(), right = starts.at("right_arm").get<double>();
  EXPECT_GT(left, 0.0);
  EXPECT_GT(right, 0.0);
  EXPECT_NEAR(left + right, 1.0, 1e-9);
  EXPECT_EQ(summary.at("sampling").at("failure_share_by_category").size(), 2u);

  // Stop after iteration 1 (the flag is checked before every iteration), then resume to 4.
  std::atomic<bool> stop{false};
  const PpoSummary first = Train(config, dir + "/resumed", 4, &stop, [&](const PpoIteration& it, int, double) {
    if (it.iteration == 1) stop = true;
  });
  EXPECT_TRUE(first.stopped);
  EXPECT_EQ(first.iterations_done, 1);
  const PpoSummary second = Train(config, dir + "/resumed", 4);
  EXPECT_EQ(second.resumed_from, 1);
  EXPECT_EQ(second.iterations_done, 4);
  // The exported actors (normaliser + MLP) agree; 160 = the committed config's policy observation.
  const sim::VecX a = Act(dir + "/straight/policy.pt", 160), b = Act(dir + "/resumed/policy.pt", 160);
  ASSERT_EQ(a.size(), 29);
  EXPECT_EQ(a, b);
  EXPECT_EQ(straight.log.back().mean_step_reward, second.log.back().mean_step_reward);
  EXPECT_EQ(straight.log.back().value_loss, second.log.back().value_loss);
}

TEST(PpoTrainer, TwoUpdateWorkersTakeTheStepOfOneToRounding) {
  // threads = 2 splits every minibatch between two copies of the networks and sums their
  // gradients; the worlds step the same on 1 or 2 threads, so the one-iteration runs differ by
  // the order of float sums only. A missing or double-counted share would not stay this close.
  ASSERT_TRUE(training::BlasAllowsConcurrentCalls()) << "OpenBLAS's serial build is loaded (one update worker): .ci/install-deps.sh installs libopenblas0-pthread";
  const std::string dir = test::TempDir();
  const std::string two = WriteConfig(dir, 1);
  std::ifstream in(two);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("threads = 2"), 11, "threads = 1");
  const std::string one = dir + "/train_one.toml";
  std::ofstream(one) << text;
  const PpoSummary a = Train(one, dir + "/one", 1), b = Train(two, dir + "/two", 1);
  EXPECT_EQ(a.log.back().mean_step_reward, b.log.back().mean_step_reward) << "the collection differs: not the update's doing";
  EXPECT_NEAR(a.log.back().policy_loss, b.log.back().policy_loss, 1e-5 * std::abs(a.log.back().policy_loss) + 1e-8);
  EXPECT_NEAR(a.log.back().value_loss, b.log.back().value_loss, 1e-5 * a.log.back().value_loss);
  const sim::VecX act_one = Act(dir + "/one/policy.pt", 160), act_two = Act(dir + "/two/policy.pt", 160);
  EXPECT_LT((act_one - act_two).norm(), 1e-4 * act_one.norm());
  EXPECT_NE(act_one, act_two) << "the update ran on one worker";
}

TEST(PpoTrainer, AWarmStartBeginsFromTheOtherRunsNetworks) {
  const std::string dir = test::TempDir();
  const std::string config = WriteConfig(dir, 6);
  Train(config, dir + "/source", 6);
  // Another run (other references: another key) for one iteration, fresh and warm-started.
  fs::remove(dir + "/refs/wave_right.npz");
  const PpoSummary fresh_run = Train(config, dir + "/fresh", 1);
  const PpoSummary warm = Train(config, dir + "/warm", 1, nullptr, nullptr, dir + "/source/state.bin");
  EXPECT_EQ(warm.warm_started_from, dir + "/source/state.bin");
  EXPECT_EQ(warm.resumed_from, -1);
  ASSERT_EQ(warm.log.size(), 1u);  // a fresh log: the source's iterations are not this run's
  const sim::VecX source = Act(dir + "/source/policy.pt", 160);
  EXPECT_LT((Act(dir + "/warm/policy.pt", 160) - source).norm(), 0.5 * (Act(dir + "/fresh/policy.pt", 160) - source).norm());
  // The small warm-start file holds all a warm start reads: the same first iteration.
  ASSERT_TRUE(fs::exists(dir + "/source/networks.bin"));
  EXPECT_LT(fs::file_size(dir + "/source/networks.bin"), fs::file_size(dir + "/source/state.bin"));
  const PpoSummary warm_small = Train(config, dir + "/warm_small", 1, nullptr, nullptr, dir + "/source/networks.bin");
  EXPECT_EQ(Act(dir + "/warm_small/policy.pt", 160), Act(dir + "/warm/policy.pt", 160));
  EXPECT_EQ(warm_small.log.back().value_loss, warm.log.back().value_loss);
  // It also starts at the source's adapted learning rate, not the config's: its first updates
  // move the policy about as little as the source's last ones did (KL 0.013 for both when this
  // was written), not with a fresh run's full-rate jolt (0.061; 0.055 for the warm start before
  // it read the rate).
  EXPECT_LT(warm.log.front().kl, 0.5 * fresh_run.log.front().kl);
  EXPECT_NE(warm.log.front().learning_rate, 1e-3);
  std::string text;
  {
    std::ifstream in(config);
    text.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  // A run of a fixed rate keeps its own rate.
  std::string fixed = text;
  fixed.replace(fixed.find("[ppo]\n"), 6, "[ppo]\nadaptive_learning_rate = false\nlearning_rate = 0.0003\n");
  std::ofstream(dir + "/fixed.toml") << fixed;
  EXPECT_EQ(Train(dir + "/fixed.toml", dir + "/fixed", 1, nullptr, nullptr, dir + "/source/state.bin").log.front().learning_rate, 3e-4);

  // Networks of other sizes are refused, naming the state.
  text.replace(text.find("actor_hidden = [32, 32]"), 23, "actor_hidden = [16, 16]");
  std::ofstream(dir + "/small.toml") << text;
  try {
    Train(dir + "/small.toml", dir + "/small", 1, nullptr, nullptr, dir + "/source/state.bin");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("other sizes"), std::string::npos) << e.what();
  }
}

TEST(PpoTrainer, AWarmStartWithAppendedObservationsFirstActsAsItsSource) {
  const std::string dir = test::TempDir();
  const std::string config = WriteConfig(dir, 2);
  Train(config, dir + "/source", 2);
  // The same run with terms appended to both observation groups (ones that are not zero on
  // these standing clips, whose reference anchor hardly moves, so that weights on them would act).
  std::ifstream in(config);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text += "\n[[observation.policy]]\nterm = \"projected_gravity\"\n"
          "[[observation.critic]]\nterm = \"projected_gravity\"\n[[observation.critic]]\nterm = \"reference_anchor_lin_vel_b\"\n";
  const std::string appended = dir + "/appended.toml";
  std::ofstream(appended) << text;
  const std::string source = dir + "/source/state.bin";
  // The new inputs start at zero weight: the first iteration's rollout is the plain warm start's.
  const PpoSummary plain = Train(config, dir + "/plain", 1, nullptr, nullptr, source);
  const PpoSummary widened = Train(appended, dir + "/widened", 1, nullptr, nullptr, source, true);
  const PpoSummary fresh = Train(appended, dir + "/fresh", 1);
  const double r = plain.log.front().mean_step_reward;
  EXPECT_NEAR(widened.log.front().mean_step_reward, r, 1e-6 * std::abs(r));
  EXPECT_GT(std::abs(fresh.log.front().mean_step_reward - r), 1e-4 * std::abs(r)) << "a fresh run collects the same: the check is blind";
  EXPECT_EQ(Act(dir + "/widened/policy.pt", 163).size(), 29);  // 160 + 3 policy inputs
  // Without the flag the sizes are refused; a source with more inputs than the run is refused.
  for (const auto& [run_config, from] : {std::pair{appended, source}, std::pair{config, dir + "/widened/state.bin"}})
    try {
      Train(run_config, dir + "/refused", 1, nullptr, nullptr, from, from != source);
      ADD_FAILURE() << "accepted " << from << " for " << run_config;
    } catch (const InputError& e) {
      EXPECT_TRUE(std::string(e.what()).find("other sizes") != std::string::npos || std::string(e.what()).find("larger") != std::string::npos)
          << e.what();
    }
}

TEST(PpoTrainer, ATrainingKilledWithSigkillResumesFromItsLastSave) {
  // `rfb track train` killed with SIGKILL just after its first save (iteration 2 of 12), then the
  // same command: it resumes from that save and ends with the weights of a run never stopped.
  const std::string dir = test::TempDir();
  const std::string config = WriteConfig(dir, 12);
  const std::string train = "track train " + config + " --seed 3 --out ";
  ASSERT_EQ(test::RunCliAndKillWhenFileAppears(train + dir + "/killed", dir + "/killed.log", dir + "/killed/state.bin"), "killed");
  const test::CliResult resumed = test::RunCli(train + dir + "/killed");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed after iteration "), std::string::npos) << resumed.output;
  const test::CliResult straight = test::RunCli(train + dir + "/straight");
  ASSERT_EQ(straight.exit_code, 0) << straight.output;
  EXPECT_EQ(Act(dir + "/killed/policy.pt", 160), Act(dir + "/straight/policy.pt", 160));
}

TEST(PpoTrainer, BadPpoEntriesNameTheLine) {
  const std::string dir = test::TempDir();
  const std::string path = dir + "/bad.toml";
  std::ofstream(path) << "[ppo]\nnum_envs = 0\n";
  try {
    LoadPpoConfig(path);
    ADD_FAILURE() << "accepted num_envs = 0";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:2: key 'ppo.num_envs': expected an integer >= 1"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "[ppo]\nlearning_rat = 1e-3\n";
  EXPECT_THROW(LoadPpoConfig(path), InputError);
}

// Every committed training config reads: its environment (with the terms it adds) and [ppo].
TEST(PpoTrainer, EveryCommittedTrainingConfigLoads) {
  ppopt::RegisterPlausibilityRewardTerms();  // the PP-Opt configs add its reward terms
  int configs = 0;
  for (const auto& entry : fs::directory_iterator(test::SourcePath("data/tracker"))) {
    if (entry.path().extension() != ".toml" || entry.path().filename() == "g1_tracking.toml") continue;
    SCOPED_TRACE(entry.path().string());
    const sim::TrackingEnvConfig env = sim::LoadTrackingEnvConfig(entry.path().string(), {"ppo", "references"});
    EXPECT_FALSE(env.rewards.empty());
    EXPECT_GE(LoadPpoConfig(entry.path().string()).iterations, 1);
    ++configs;
  }
  EXPECT_GE(configs, 9);
}

}  // namespace
}  // namespace rfb::tracker
