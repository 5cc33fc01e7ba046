// Policy steps per second of tracker training (methods/tracker/ppo_trainer.h), everything
// included: the rollout (simulation at dt 5 ms x 4 with PD at every step, the tracking frame,
// rewards, terminations, observations, resets, the actor's and critic's inference, GAE) and the
// PPO update (5 epochs x 4 minibatches). The settings are the full profile's
// (data/tracker/full_phc.toml's [ppo]: 64 worlds x 24 steps a rollout, 256-256-128 actor and
// critic) on the committed environment (data/tracker/g1_tracking.toml) and the project G1; the
// references are two synthetic 5 s clips (standing, an arm wave), so a fresh policy falls and
// resets now and then, as early in training. Arg: threads (PpoConfig::threads: the worlds' and
// the update's workers).
// Each benchmark iteration trains a fresh run of kIterations PPO iterations; the time counted is
// the training log's collect + learn time of every iteration but the first (warm-up), so run
// setup and the final save are left out. Counters: policy_steps_per_s and the split of that time,
// collect_share (rollout) and learn_share (update); collect_steps_per_s and learn_steps_per_s
// are the rates each half alone would allow.
// Measured (2-core AMD EPYC VM, the two trainings of the day paused, medians of 3 repetitions,
// 2026-12-25): 2 threads 6.33k policy steps/s, of which the rollout takes 58% (10.8k/s alone) and
// the update 42% (15.2k/s alone); 1 thread 3.72k/s (6.0k / 9.7k). perf on a live training: ~35% of
// the time in sgemm (the update's forward and backward passes), ~50% in the Bullet step
// (JointSpaceInertia, contacts, the row solver). The 10k/s aim needs both halves about halved.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "methods/tracker/ppo_trainer.h"
#include "sim/env/reference_clip.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/project_file.h"

namespace {

namespace fs = std::filesystem;
using namespace rfb;

constexpr int kIterations = 6;

const sim::RobotModel& Model() {
  static const sim::RobotModel model = sim::LoadMjcf(FindProjectFile("data/robots/g1/g1_29dof.xml"));
  return model;
}

// 5 s at 50 fps on the model's standing keyframe; `wave` swings the left shoulder 0.5 rad at 0.5 Hz.
sim::ReferenceClip Clip(bool wave) {
  sim::VecX q = Model().ReferenceQpos();
  for (const sim::Keyframe& k : Model().keyframes)
    if (k.name == "stand") q = k.qpos;
  const int shoulder = Model().joints[Model().FindJoint("left_shoulder_pitch_joint")].qpos_address;
  sim::RowMatrix qpos(251, q.size());
  for (int t = 0; t < qpos.rows(); ++t) {
    qpos.row(t) = q.transpose();
    if (wave) qpos(t, shoulder) += 0.5 * std::sin(M_PI * t / 50.0);
  }
  return sim::ReferenceClipFromQpos(Model(), qpos, 50.0, wave ? "wave" : "stand");
}

void BM_TrackerTrainingIteration(benchmark::State& state) {
  const std::string config_file = FindProjectFile("data/tracker/full_phc.toml");
  const sim::TrackingEnvConfig env = sim::LoadTrackingEnvConfig(config_file, {"ppo", "references"});
  tracker::PpoConfig ppo = tracker::LoadPpoConfig(config_file);
  ppo.threads = static_cast<int>(state.range(0));
  ppo.iterations = kIterations;
  ppo.save_every = 1 << 20;  // only the final save
  const fs::path run = fs::temp_directory_path() / ("rfb_bench_tracker_" + std::to_string(::getpid()));
  double collect = 0.0, learn = 0.0, steps = 0.0;
  for (auto _ : state) {
    fs::remove_all(run);
    tracker::PpoRunOptions options;
    options.run_dir = run.string();
    options.seed = 0;
    options.resume = false;
    const tracker::PpoSummary summary = tracker::TrainTracker(env, Model(), {Clip(false), Clip(true)}, ppo, options);
    double seconds = 0.0;
    for (size_t i = 1; i < summary.log.size(); ++i) {
      collect += summary.log[i].collect_seconds;
      learn += summary.log[i].learn_seconds;
      seconds += summary.log[i].collect_seconds + summary.log[i].learn_seconds;
      steps += static_cast<double>(ppo.num_envs) * ppo.steps_per_env;
    }
    state.SetIterationTime(seconds);
  }
  fs::remove_all(run);
  state.counters["policy_steps_per_s"] = steps / (collect + learn);
  state.counters["collect_share"] = collect / (collect + learn);
  state.counters["learn_share"] = learn / (collect + learn);
  state.counters["collect_steps_per_s"] = steps / collect;
  state.counters["learn_steps_per_s"] = steps / learn;
}
BENCHMARK(BM_TrackerTrainingIteration)->Arg(1)->Arg(2)->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
