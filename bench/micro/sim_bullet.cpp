// Simulation steps per second of the Unitree G1, Bullet vs MuJoCo at the same dt, one thread,
// and independent worlds on 1 vs 2 threads.
//
// Scenario (every benchmark): the robot stands on the ground in the "stand" keyframe, held by
// explicit PD (the armature recipe of REFERENCES.md section 4 at 25 Hz, damping ratio 1), torques
// recomputed every step as the training loop does. The step count is per engine step (dt 5 ms).
//
// Models: "project" = data/robots/g1/g1_29dof.xml (primitive collisions); "capsules" and
// "meshes" = $RFB_EXTERNAL_DATA/models/unitree_g1/{g1_mjlab_capsules,g1_29dof}.xml (skipped when
// the variable is unset). Run with --benchmark_counters_tabular=true; the counter steps_per_s
// is the number to read, bullet_over_mujoco (BM_Ratio) the ratio from the same run.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "sim/control/pd_control.h"
#include "sim/env/simulator.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/project_file.h"

namespace {

using namespace rfb::sim;

std::string FindModel(const std::string& name) {
  namespace fs = std::filesystem;
  if (name == "project") {  // in the source tree the binary was built in
    const std::string p = rfb::FindProjectFile("data/robots/g1/g1_29dof.xml");
    return fs::exists(p) ? p : "";
  }
  const char* root = std::getenv("RFB_EXTERNAL_DATA");
  if (!root) return "";
  const fs::path p = fs::path(root) / "models/unitree_g1" / (name == "capsules" ? "g1_mjlab_capsules.xml" : "g1_29dof.xml");
  return fs::exists(p) ? p.string() : "";
}

const RobotModel* Model(const std::string& name) {
  static std::mutex mutex;  // benchmark threads share the cache
  const std::lock_guard<std::mutex> lock(mutex);
  static std::map<std::string, std::unique_ptr<RobotModel>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second.get();
  const std::string path = FindModel(name);
  std::unique_ptr<RobotModel> model;
  if (!path.empty()) model = std::make_unique<RobotModel>(LoadMjcf(path));
  return (cache[name] = std::move(model)).get();
}

// The standing pose: the model's "stand" keyframe, else the project model's (same joint layout).
VecX StandingQpos(const RobotModel& model) {
  for (const Keyframe& k : model.keyframes)
    if (k.name == "stand") return k.qpos;
  if (const RobotModel* project = Model("project"); project && project != &model)
    for (const Keyframe& k : project->keyframes)
      if (k.name == "stand" && k.qpos.size() == model.nq()) return k.qpos;
  return model.ReferenceQpos();
}

// Standing gains: REFERENCES.md section 4's armature recipe at 25 Hz, damping ratio 1
// (kp = a w^2, kd = 2 a w): stiff enough for static balance, stable under explicit PD at 5 ms.
PdGains StandingGains(const RobotModel& model) {
  PdGains gains;
  gains.source = "bench: armature recipe at 25 Hz, damping ratio 1";
  const double w = 2.0 * 3.141592653589793 * 25.0;
  for (int j : ActuatedJoints(model)) {
    PdJointGains g;
    g.joint = j;
    g.kp = model.joints[j].armature * w * w;
    g.kd = 2.0 * model.joints[j].armature * w;
    ModelEffortRange(model, j, &g.effort_min, &g.effort_max);
    gains.joints.push_back(g);
  }
  return gains;
}

// One standing G1 world, stepped with PD.
struct World {
  std::unique_ptr<Simulator> sim;
  std::unique_ptr<PdController> pd;
  VecX target;
  World(Engine engine, const RobotModel& model) {
    SimulatorOptions options;
    options.timestep = 0.005;
    sim = MakeSimulator(engine, model, options);
    pd = std::make_unique<PdController>(model, StandingGains(model));
    const VecX q0 = StandingQpos(model);
    target = pd->TargetFromQpos(q0);
    sim->Reset(q0, VecX());
    for (int i = 0; i < 100; ++i) StepOnce();  // settle on the ground before timing
  }
  StepStatus StepOnce() {
    sim->SetJointTorques(pd->ComputeTorques(sim->qpos(), sim->qvel(), target));
    return sim->Step(1);
  }
};

const char* kModels[] = {"project", "capsules", "meshes"};

void StepBenchmark(benchmark::State& state, Engine engine) {
  const std::string name = kModels[state.range(0)];
  const RobotModel* model = Model(name);
  if (!model) return state.SkipWithError(("model '" + name + "' not found (set RFB_EXTERNAL_DATA)").c_str());
  if (!EngineAvailable(engine)) return state.SkipWithError("engine not in this build");
  World world(engine, *model);
  for (auto _ : state)
    if (world.StepOnce() != StepStatus::kOk) return state.SkipWithError("the standing robot failed");
  state.SetLabel(name);
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["pelvis_z_m"] = world.sim->qpos()[2];
}

void BM_BulletStep(benchmark::State& state) { StepBenchmark(state, Engine::kBullet); }
void BM_MujocoStep(benchmark::State& state) { StepBenchmark(state, Engine::kMuJoCo); }
BENCHMARK(BM_BulletStep)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MujocoStep)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

// Bullet / MuJoCo steps per second measured back to back in one benchmark: alternating blocks
// of 200 steps per engine, so both see the same machine load.
void BM_Ratio(benchmark::State& state) {
  const std::string name = kModels[state.range(0)];
  const RobotModel* model = Model(name);
  if (!model) return state.SkipWithError(("model '" + name + "' not found (set RFB_EXTERNAL_DATA)").c_str());
  if (!EngineAvailable(Engine::kMuJoCo)) return state.SkipWithError("MuJoCo not in this build");
  World bullet(Engine::kBullet, *model), mujoco(Engine::kMuJoCo, *model);
  double bullet_s = 0.0, mujoco_s = 0.0;
  long steps = 0;
  using clock = std::chrono::steady_clock;
  for (auto _ : state) {
    auto t0 = clock::now();
    for (int i = 0; i < 200; ++i) bullet.StepOnce();
    auto t1 = clock::now();
    for (int i = 0; i < 200; ++i) mujoco.StepOnce();
    auto t2 = clock::now();
    bullet_s += std::chrono::duration<double>(t1 - t0).count();
    mujoco_s += std::chrono::duration<double>(t2 - t1).count();
    steps += 200;
  }
  state.SetLabel(name);
  state.counters["bullet_steps_per_s"] = steps / bullet_s;
  state.counters["mujoco_steps_per_s"] = steps / mujoco_s;
  state.counters["bullet_over_mujoco"] = mujoco_s / bullet_s;
}
BENCHMARK(BM_Ratio)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// N independent Bullet worlds, one per thread: per-thread and total steps per second.
void BM_BulletWorldsPerThread(benchmark::State& state) {
  const RobotModel* model = Model("capsules");
  if (!model) model = Model("project");
  if (!model) return state.SkipWithError("no G1 model found");
  World world(Engine::kBullet, *model);  // each thread owns its world
  for (auto _ : state) world.StepOnce();
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps_per_s_per_thread"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kAvgThreads);
}
BENCHMARK(BM_BulletWorldsPerThread)->Threads(1)->Threads(2)->UseRealTime()->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
