// Policy steps per second of the tracking environment (sim/env/tracking_env.h) on the project G1
// with the committed config (data/tracker/g1_tracking.toml: dt 5 ms x 4, 14 tracked bodies, all
// terms and events), everything but the policy included: PD at every simulation step, tracking
// frame, rewards, terminations, observations, resets. The policy is replaced by fixed small
// actions, so the robot falls and resets now and then, as early in training.
// Counters: policy_steps_per_s (world control steps per wall second, all worlds together) and
// sim_steps_per_s (x decimation). Args: worlds, threads.
// The simulation's own share: bench_sim_bullet's BM_BulletStep (raw steps per second).
// Measured (2-core VM shared with other jobs, load ~6; medians of 5 repetitions, CPU time of the
// stepping thread): 16 worlds on 1 thread ~5.4k policy steps/s (~22k simulation steps/s; 3.1k
// before the Bullet backend's tree-sparse inertia, Newton-Euler forces and per-link contact
// responses). perf: ~95% of the step is StepWithPd (simulation and PD), ~5% the environment's
// own terms (frame, rewards, observations, resets).
#include <benchmark/benchmark.h>

#include <cmath>

#include "sim/env/reference_clip.h"
#include "sim/env/tracking_env.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/project_file.h"

namespace {

using namespace rfb::sim;

const RobotModel& Model() {
  static const RobotModel model = LoadMjcf(rfb::FindProjectFile("data/robots/g1/g1_29dof.xml"));
  return model;
}

ReferenceClip StandingClip() {
  VecX q = Model().ReferenceQpos();
  for (const Keyframe& k : Model().keyframes)
    if (k.name == "stand") q = k.qpos;
  RowMatrix qpos(251, q.size());
  for (int t = 0; t < qpos.rows(); ++t) qpos.row(t) = q.transpose();
  return ReferenceClipFromQpos(Model(), qpos, 50.0, "stand");
}

void BM_TrackingEnvStep(benchmark::State& state) {
  TrackingEnvOptions options;
  options.num_envs = static_cast<int>(state.range(0));
  options.threads = static_cast<int>(state.range(1));
  const TrackingEnvConfig config = LoadTrackingEnvConfig(rfb::FindProjectFile("data/tracker/g1_tracking.toml"));
  TrackingEnv env(config, Model(), {StandingClip()}, options);
  TrackingStep step;
  env.Reset(&step);
  RowMatrix actions(options.num_envs, env.action_size());
  long long k = 0;
  for (auto _ : state) {
    for (int i = 0; i < actions.rows(); ++i)
      for (int j = 0; j < actions.cols(); ++j) actions(i, j) = 0.1 * std::sin(0.05 * static_cast<double>(k) + j + i);
    env.Step(actions, &step);
    ++k;
  }
  const double steps = static_cast<double>(state.iterations()) * options.num_envs;
  state.counters["policy_steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["sim_steps_per_s"] = benchmark::Counter(steps * config.decimation, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TrackingEnvStep)->Args({16, 1})->Args({16, 2})->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
