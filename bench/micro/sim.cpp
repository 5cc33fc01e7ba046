// Independent simulation worlds on 1 vs 2 threads (scaling), per engine and G1 model, and the
// Bullet/MuJoCo step-rate ratio of one world measured in the same run.
// (Single-world steps/s per engine: bench_sim_bullet, BM_BulletStep / BM_MujocoStep / BM_Ratio.)
//
// Every world is the G1 standing on flat ground in its standing pose, held by the stiff PD of the
// parity scenarios (bench/parity, sim/env/standing_pose.h StandingPdGains: armature recipe at 25 Hz,
// zeta 1), torques recomputed each 5 ms step, as a training environment steps.
//
// Models: "project" = data/robots/g1/g1_29dof.xml, "capsules" =
// $RFB_EXTERNAL_DATA/models/unitree_g1/g1_mjlab_capsules.xml (skipped when unset).
// Counters: steps_per_s_1thread and steps_per_s_2threads are total world-steps per second with
// the same N worlds split over 1 and 2 threads, measured back to back in each iteration so both
// see the same machine load; speedup_2_over_1 is their ratio (2.0 = perfect scaling). The
// *_cpu_s counters divide by the thread's CPU time instead of the wall clock (for shared machines).
#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sim/control/pd_control.h"
#include "sim/env/standing_pose.h"
#include "sim/env/simulator.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/project_file.h"

namespace {

using namespace rfb::sim;
using Clock = std::chrono::steady_clock;

// CPU time of the calling thread, s: on a machine shared with other work the wall clock measures
// the load as much as the engine; this does not (cache sharing aside).
double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

constexpr double kTimestep = 0.005;  // s, the training setting (REFERENCES.md §4)
const char* const kModelNames[] = {"project", "capsules"};

std::string ModelPath(const std::string& name) {
  namespace fs = std::filesystem;
  if (name == "project") {  // in the source tree the binary was built in
    const std::string p = rfb::FindProjectFile("data/robots/g1/g1_29dof.xml");
    return fs::exists(p) ? p : "";
  }
  const char* root = std::getenv("RFB_EXTERNAL_DATA");
  if (root == nullptr) return "";
  const fs::path p = fs::path(root) / "models/unitree_g1/g1_mjlab_capsules.xml";
  return fs::exists(p) ? p.string() : "";
}

struct LoadedModel {
  RobotModel model;
  std::map<std::string, double> pose_fallback;  // the project G1's standing angles
};

const LoadedModel* Model(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<LoadedModel>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(name);
  if (it != cache.end()) return it->second.get();
  std::unique_ptr<LoadedModel> loaded;
  const std::string path = ModelPath(name);
  if (!path.empty()) {
    loaded = std::make_unique<LoadedModel>();
    loaded->model = LoadMjcf(path);
    const std::string project = ModelPath("project");
    if (loaded->model.keyframes.empty() && !project.empty()) loaded->pose_fallback = StandingJointAngles(LoadMjcf(project));
  }
  return (cache[name] = std::move(loaded)).get();
}

// One standing G1 under PD.
class World {
 public:
  World(Engine engine, const LoadedModel& loaded) : model_(loaded.model) {
    SimulatorOptions options;
    options.timestep = kTimestep;
    sim_ = MakeSimulator(engine, model_, options);
    pd_ = std::make_unique<PdController>(model_, StandingPdGains(model_));
    start_ = StandingQpos(model_, loaded.pose_fallback);
    target_ = pd_->TargetFromQpos(start_);
    sim_->Reset(start_, VecX());
  }
  // Steps n times; a world whose robot failed starts again (counted).
  void Step(int n) {
    for (int i = 0; i < n; ++i) {
      sim_->SetJointTorques(pd_->ComputeTorques(sim_->qpos(), sim_->qvel(), target_));
      if (sim_->Step(1) != StepStatus::kOk) {
        sim_->Reset(start_, VecX());
        ++resets_;
      }
    }
  }
  long resets() const { return resets_; }

 private:
  const RobotModel& model_;
  std::unique_ptr<Simulator> sim_;
  std::unique_ptr<PdController> pd_;
  VecX start_, target_;
  long resets_ = 0;
};

// Steps every world `steps` times, the worlds split into `threads` contiguous groups.
double TimedBlock(std::vector<std::unique_ptr<World>>& worlds, int threads, int steps) {
  const auto begin = Clock::now();
  if (threads == 1) {
    for (auto& w : worlds) w->Step(steps);
  } else {
    std::vector<std::thread> pool;
    const size_t per = (worlds.size() + threads - 1) / threads;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (size_t i = t * per; i < std::min(worlds.size(), (t + 1) * per); ++i) worlds[i]->Step(steps);
      });
    for (std::thread& th : pool) th.join();
  }
  return std::chrono::duration<double>(Clock::now() - begin).count();
}

// Args: engine (0 Bullet, 1 MuJoCo), model index, number of worlds.
void BM_WorldsScaling(benchmark::State& state) {
  const Engine engine = state.range(0) == 0 ? Engine::kBullet : Engine::kMuJoCo;
  const std::string name = kModelNames[state.range(1)];
  const int n_worlds = static_cast<int>(state.range(2));
  if (!EngineAvailable(engine)) return state.SkipWithError("engine not in this build");
  const LoadedModel* loaded = Model(name);
  if (loaded == nullptr) return state.SkipWithError(("model '" + name + "' not found (set RFB_EXTERNAL_DATA)").c_str());
  std::vector<std::unique_ptr<World>> worlds;
  for (int i = 0; i < n_worlds; ++i) worlds.push_back(std::make_unique<World>(engine, *loaded));
  constexpr int kSteps = 25;  // per world per block
  double one = 0.0, two = 0.0, one_cpu = 0.0;
  for (auto _ : state) {
    const double c0 = ThreadCpuSeconds();
    one += TimedBlock(worlds, 1, kSteps);
    one_cpu += ThreadCpuSeconds() - c0;
    two += TimedBlock(worlds, 2, kSteps);
  }
  const double world_steps = static_cast<double>(state.iterations()) * kSteps * n_worlds;
  long resets = 0;
  for (auto& w : worlds) resets += w->resets();
  state.SetLabel(std::string(ToString(engine)) + "/" + name + "/" + std::to_string(n_worlds) + " worlds");
  state.counters["steps_per_s_1thread"] = world_steps / one;
  state.counters["steps_per_s_2threads"] = world_steps / two;
  state.counters["speedup_2_over_1"] = one / two;
  state.counters["steps_per_cpu_s_1thread"] = world_steps / one_cpu;
  state.counters["resets"] = static_cast<double>(resets);
}
BENCHMARK(BM_WorldsScaling)
    ->ArgsProduct({{0, 1}, {0, 1}, {8}})
    ->ArgNames({"engine", "model", "worlds"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

// One world per engine, stepped in alternating blocks: the Bullet/MuJoCo step-rate ratio from
// the same run (both engines see the same machine load).
void BM_BulletOverMujoco(benchmark::State& state) {
  const std::string name = kModelNames[state.range(0)];
  if (!EngineAvailable(Engine::kBullet) || !EngineAvailable(Engine::kMuJoCo)) return state.SkipWithError("needs both engines");
  const LoadedModel* loaded = Model(name);
  if (loaded == nullptr) return state.SkipWithError(("model '" + name + "' not found (set RFB_EXTERNAL_DATA)").c_str());
  World bullet(Engine::kBullet, *loaded), mujoco(Engine::kMuJoCo, *loaded);
  double bullet_s = 0.0, mujoco_s = 0.0, bullet_cpu = 0.0, mujoco_cpu = 0.0;
  constexpr int kSteps = 100;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuSeconds();
    bullet.Step(kSteps);
    const auto t1 = Clock::now();
    const double c1 = ThreadCpuSeconds();
    mujoco.Step(kSteps);
    const auto t2 = Clock::now();
    const double c2 = ThreadCpuSeconds();
    bullet_s += std::chrono::duration<double>(t1 - t0).count();
    mujoco_s += std::chrono::duration<double>(t2 - t1).count();
    bullet_cpu += c1 - c0;
    mujoco_cpu += c2 - c1;
  }
  const double steps = static_cast<double>(state.iterations()) * kSteps;
  state.SetLabel(name);
  state.counters["bullet_steps_per_s"] = steps / bullet_s;
  state.counters["mujoco_steps_per_s"] = steps / mujoco_s;
  state.counters["bullet_over_mujoco"] = mujoco_s / bullet_s;  // rate ratio
  state.counters["bullet_steps_per_cpu_s"] = steps / bullet_cpu;
  state.counters["mujoco_steps_per_cpu_s"] = steps / mujoco_cpu;
  state.counters["bullet_over_mujoco_cpu"] = mujoco_cpu / bullet_cpu;
  state.counters["resets"] = static_cast<double>(bullet.resets() + mujoco.resets());
}
BENCHMARK(BM_BulletOverMujoco)->DenseRange(0, 1)->ArgName("model")->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
