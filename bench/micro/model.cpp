// bench_model: how long model loading and kinematics take.
//
//   ParseCompile/<file>    LoadRobotModel (parse, defaults, meshes, inertias) of each G1 file
//   MujocoCompile/<file>   libmujoco 2.2.2 compiling the 2.2.2-compatible equivalent, for scale
//   ForwardKinematics/<m>  Kinematics::ComputeForward (all bodies and sites) per call
//   MujocoKinematics/<m>   mj_kinematics on the same model, for scale
//   BodyJacobian/<m>       PointJacobian of the deepest body (a wrist) per call
//   MassMatrix/<m>         ComputeMassMatrix (CRBA, nv x nv) per call
//
// G1 files come from $RFB_EXTERNAL_DATA/models/unitree_g1 (skipped when unset) and the project's
// data/robots/g1/g1_29dof.xml. Configurations cycle through 64 seeded random ones.
// Run: bench_model --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sim/kin/configuration_sampler.h"
#include "sim/kin/kinematics.h"
#include "sim/model/load_model.h"
#include "sim/util/project_file.h"
#ifdef RFB_WITH_MUJOCO
#include "sim/mujoco/mujoco222_compat.h"
#include "sim/mujoco/mujoco_model.h"
#endif

namespace {

namespace fs = std::filesystem;
using rfb::sim::Kinematics;
using rfb::sim::RobotModel;

struct ModelFile {
  std::string label;
  std::string path;
};

std::vector<ModelFile> G1Files() {
  std::vector<ModelFile> files;
  const fs::path project = rfb::FindProjectFile("data/robots/g1/g1_29dof.xml");
  if (fs::exists(project)) files.push_back({"project_g1_29dof.xml", project.string()});
  if (const char* external = std::getenv("RFB_EXTERNAL_DATA")) {
    const fs::path dir = fs::path(external) / "models/unitree_g1";
    for (const char* name : {"g1_mjlab_capsules.xml", "g1_29dof_rev_1_0.xml", "g1_29dof.xml", "g1_23dof.xml",
                             "g1_29dof_rev_1_0.urdf"})
      if (fs::exists(dir / name)) files.push_back({name, (dir / name).string()});
  }
  return files;
}

std::vector<rfb::sim::VecX> Configurations(const RobotModel& model) {
  rfb::sim::ConfigurationSampler sampler(model, 1);
  std::vector<rfb::sim::VecX> configurations;
  for (int i = 0; i < 64; ++i) configurations.push_back(sampler.Sample());
  return configurations;
}

void ParseCompile(benchmark::State& state, const std::string& path) {
  for (auto _ : state) {
    RobotModel model = rfb::sim::LoadRobotModel(path);
    benchmark::DoNotOptimize(model.bodies.data());
  }
}

#ifdef RFB_WITH_MUJOCO
void MujocoCompile(benchmark::State& state, const std::string& path) {
  const rfb::sim::CompatModel compat = rfb::sim::MakeMujoco222Compatible(path);
  for (auto _ : state) {
    rfb::sim::MjModelPtr model = rfb::sim::CompileMujocoText(compat);
    benchmark::DoNotOptimize(model.get());
  }
}
#endif

void ForwardKinematics(benchmark::State& state, std::shared_ptr<const RobotModel> model) {
  Kinematics kin(*model);
  const auto configurations = Configurations(*model);
  size_t i = 0;
  for (auto _ : state) {
    kin.ComputeForward(configurations[i++ & 63]);
    benchmark::DoNotOptimize(kin.body_position(kin.nbody() - 1).data());
  }
  state.counters["bodies"] = kin.nbody();
}

#ifdef RFB_WITH_MUJOCO
void MujocoKinematics(benchmark::State& state, std::shared_ptr<const RobotModel> model) {
  rfb::sim::MjModelPtr mj = rfb::sim::CompileMujocoText(rfb::sim::MakeMujoco222Compatible(model->source_file));
  rfb::sim::MjDataPtr data(mj_makeData(mj.get()));
  const auto configurations = Configurations(*model);
  size_t i = 0;
  for (auto _ : state) {
    const auto& q = configurations[i++ & 63];
    for (int k = 0; k < mj->nq; ++k) data->qpos[k] = q[k];
    mj_kinematics(mj.get(), data.get());
    benchmark::DoNotOptimize(data->xpos);
  }
  state.counters["bodies"] = mj->nbody;
}
#endif

// The body with the most dofs between it and the root.
int DeepestBody(const RobotModel& model) {
  int best = 0, best_depth = -1;
  for (size_t b = 0; b < model.bodies.size(); ++b) {
    int depth = 0;
    for (int p = static_cast<int>(b); p > 0; p = model.bodies[p].parent) depth += static_cast<int>(model.bodies[p].joints.size());
    if (depth > best_depth) {
      best_depth = depth;
      best = static_cast<int>(b);
    }
  }
  return best;
}

void BodyJacobian(benchmark::State& state, std::shared_ptr<const RobotModel> model) {
  Kinematics kin(*model);
  const auto configurations = Configurations(*model);
  kin.ComputeForward(configurations[0]);
  const int body = DeepestBody(*model);
  rfb::sim::Matrix3X jacp(3, kin.nv()), jacr(3, kin.nv());
  for (auto _ : state) {
    kin.PointJacobian(body, kin.body_position(body), &jacp, &jacr);
    benchmark::DoNotOptimize(jacp.data());
    benchmark::DoNotOptimize(jacr.data());
  }
  state.SetLabel(model->bodies[body].name);
  state.counters["nv"] = kin.nv();
}

void MassMatrix(benchmark::State& state, std::shared_ptr<const RobotModel> model) {
  Kinematics kin(*model);
  const auto configurations = Configurations(*model);
  kin.ComputeForward(configurations[0]);
  rfb::sim::MatX mass(kin.nv(), kin.nv());
  for (auto _ : state) {
    kin.ComputeMassMatrix(&mass);
    benchmark::DoNotOptimize(mass.data());
  }
  state.counters["nv"] = kin.nv();
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const std::vector<ModelFile> files = G1Files();
  for (const ModelFile& file : files) {
    benchmark::RegisterBenchmark(("ParseCompile/" + file.label).c_str(), ParseCompile, file.path)->Unit(benchmark::kMillisecond);
#ifdef RFB_WITH_MUJOCO
    benchmark::RegisterBenchmark(("MujocoCompile/" + file.label).c_str(), MujocoCompile, file.path)->Unit(benchmark::kMillisecond);
#endif
  }
  // Kinematics on the floating-base G1s (30 bodies + world).
  for (const ModelFile& file : files) {
    if (file.label != "project_g1_29dof.xml" && file.label != "g1_mjlab_capsules.xml") continue;
    auto model = std::make_shared<const RobotModel>(rfb::sim::LoadRobotModel(file.path));
    benchmark::RegisterBenchmark(("ForwardKinematics/" + file.label).c_str(), ForwardKinematics, model)->Unit(benchmark::kNanosecond);
#ifdef RFB_WITH_MUJOCO
    benchmark::RegisterBenchmark(("MujocoKinematics/" + file.label).c_str(), MujocoKinematics, model)->Unit(benchmark::kNanosecond);
#endif
    benchmark::RegisterBenchmark(("BodyJacobian/" + file.label).c_str(), BodyJacobian, model)->Unit(benchmark::kNanosecond);
    benchmark::RegisterBenchmark(("MassMatrix/" + file.label).c_str(), MassMatrix, model)->Unit(benchmark::kNanosecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
