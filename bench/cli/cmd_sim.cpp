// rfb sim parity [--model FILE] [--json] [--scenario ID]... [--dt S] [--decimation N] [--quick]
//                [--pose-from FILE]
//     the cross-engine parity scenarios (bench/parity/engine_parity.h) in Bullet and MuJoCo, with
//     their differences and pass/fail; exit 1 when one fails.
// rfb sim mjcf FILE --out DIR [--fixed-base] [--no-ground] [--no-self-collision]
//     the 2.2.2-compatible MJCF the MuJoCo backend compiles for FILE, for inspection.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/cli/commands.h"
#include "bench/parity/engine_parity.h"
#include "sim/env/standing_pose.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "sim/util/project_file.h"
#ifdef RFB_WITH_MUJOCO
#include "sim/mujoco/mjcf_writer.h"
#endif

namespace rfb::cli {
namespace {

using nlohmann::json;

constexpr const char* kDefaultModel = "data/robots/g1/g1_29dof.xml";

struct ParityArgs {
  std::string model = kDefaultModel;
  std::string pose_from;  // the model whose standing keyframe serves models without one
  bool json = false;
  bool quick = false;
  std::vector<std::string> scenarios;
  double dt = 0.0;
  int decimation = 0;
};

// The default model is the project's G1, found from the working directory or the binary.
sim::RobotModel LoadModel(const std::string& given) {
  const std::string path = given == kDefaultModel ? FindProjectFile(given) : given;
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such model file (pass --model FILE)");
  return sim::LoadMjcf(path);
}

json ReportJson(const parity::EngineParityReport& report, const std::string& pose_source) {
  json j;
  j["model"] = report.model;
  j["standing_pose"] = pose_source;
  const parity::EngineParityOptions& o = report.options;
  json engines = json::array();
  for (sim::Engine e : o.engines) engines.push_back(sim::ToString(e));
  j["options"] = {{"engines", engines},
                  {"dt", o.dt},
                  {"decimation", o.decimation},
                  {"ground_friction", o.ground_friction},
                  {"tracking_seconds", o.tracking_seconds},
                  {"drop_height", o.drop_height},
                  {"drop_seconds", o.drop_seconds},
                  {"stand_seconds", o.stand_seconds},
                  {"spin_seconds", o.spin_seconds},
                  {"spin_dts", o.spin_dts},
                  {"limits_seconds", o.limits_seconds},
                  {"determinism_seconds", o.determinism_seconds},
                  {"standing_frequency_hz", o.standing_frequency_hz},
                  {"standing_damping_ratio", o.standing_damping_ratio},
                  {"momentum_drift_max", o.momentum_drift_max},
                  {"euler_momentum_drift_max", o.euler_momentum_drift_max},
                  {"euler_energy_drift_max", o.euler_energy_drift_max}};
  j["passed"] = report.passed();
  json scenarios = json::array();
  for (const parity::ScenarioResult& s : report.scenarios) {
    json metrics = json::object();
    for (const parity::ParityMetric& m : s.metrics) metrics[m.name] = {{"value", m.value}, {"unit", m.unit}};
    scenarios.push_back({{"id", s.id},
                         {"criterion", s.criterion},
                         {"passed", s.passed},
                         {"cross_engine_evaluated", s.cross_engine_evaluated},
                         {"wall_seconds", s.wall_seconds},
                         {"metrics", metrics},
                         {"notes", s.notes}});
  }
  j["scenarios"] = scenarios;
  return j;
}

void PrintReport(const parity::EngineParityReport& report, const std::string& pose_source) {
  std::printf("parity: %s  (dt %g s, decimation %d)\n", report.model.c_str(), report.options.dt, report.options.decimation);
  std::printf("standing pose: %s\n", pose_source.c_str());
  for (const parity::ScenarioResult& s : report.scenarios) {
    std::printf("\n[%s] %s  (%.1f s)\n  %s\n", s.passed ? "PASS" : "FAIL", s.id.c_str(), s.wall_seconds, s.criterion.c_str());
    size_t width = 0;
    for (const parity::ParityMetric& m : s.metrics) width = std::max(width, m.name.size());
    for (const parity::ParityMetric& m : s.metrics)
      std::printf("  %-*s  %.6g %s\n", static_cast<int>(width), m.name.c_str(), m.value, m.unit.c_str());
    for (const std::string& n : s.notes) std::printf("  - %s\n", n.c_str());
  }
  std::printf("\n%s\n", report.passed() ? "parity: PASS" : "parity: FAIL");
}

void RunParity(const ParityArgs& args) {
  const std::vector<std::string>& known = parity::EngineParityScenarioIds();
  for (const std::string& id : args.scenarios)
    if (std::find(known.begin(), known.end(), id) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError("--scenario: unknown '" + id + "' (known: " + list + ")");
    }
  const sim::RobotModel model = LoadModel(args.model);
  parity::EngineParityOptions options;
  if (args.dt > 0.0) options.dt = args.dt;
  if (args.decimation > 0) options.decimation = args.decimation;
  std::string pose_source = "the model's keyframe";
  if (model.keyframes.empty()) {
    const std::string donor = args.pose_from.empty() ? FindProjectFile(kDefaultModel) : args.pose_from;
    if (std::filesystem::exists(donor)) {
      options.standing_pose_fallback = sim::StandingJointAngles(LoadModel(donor));
      pose_source = "joint angles of the standing keyframe of " + donor + ", root lifted onto the ground";
    } else {
      pose_source = "the reference pose lifted onto the ground (no keyframe; " + donor + " not found)";
    }
  } else if (!args.pose_from.empty()) {
    pose_source += " (--pose-from ignored)";
  }
  if (args.quick) {  // the horizons the tests use
    options.tracking_seconds = 1.0;
    options.drop_seconds = 1.5;
    options.stand_seconds = 2.0;
    options.spin_seconds = 1.0;
    options.limits_seconds = 1.0;
    options.determinism_seconds = 0.5;
  }
  std::vector<std::string> missing;
  options.engines.clear();
  for (sim::Engine e : {sim::Engine::kBullet, sim::Engine::kMuJoCo}) {
    if (sim::EngineAvailable(e)) options.engines.push_back(e);
    else missing.push_back(sim::ToString(e));
  }
  parity::EngineParityReport report;
  report.model = args.model;
  report.options = options;
  const std::vector<std::string>& ids = args.scenarios.empty() ? parity::EngineParityScenarioIds() : args.scenarios;
  for (const std::string& id : ids) {
    if (!args.json) std::fprintf(stderr, "rfb sim parity: %s ...\n", id.c_str());
    report.scenarios.push_back(parity::RunEngineParityScenario(id, model, options));
  }
  for (const std::string& m : missing)
    for (parity::ScenarioResult& s : report.scenarios) {
      s.notes.push_back("engine '" + m + "' is not built: parity cannot pass");
      s.passed = false;
    }
  if (args.json) std::printf("%s\n", ReportJson(report, pose_source).dump(2).c_str());
  else PrintReport(report, pose_source);
  if (!report.passed()) SetExitCode(1);
}

#ifdef RFB_WITH_MUJOCO
struct MjcfArgs {
  std::string model, out;
  bool fixed_base = false, no_ground = false, no_self_collision = false;
};

void RunMjcf(const MjcfArgs& args) {
  const sim::RobotModel model = LoadModel(args.model);
  sim::MjcfWriterOptions options;
  options.fixed_base = args.fixed_base;
  options.ground_plane = !args.no_ground;
  options.self_collision = !args.no_self_collision;
  const sim::MjcfDocument doc = sim::WriteMjcf(model, options);
  sim::WriteMjcfToDirectory(doc, args.out);
  std::printf("wrote %s/model.xml and %zu mesh file(s)\n", args.out.c_str(), doc.assets.size());
}
#endif

void AddSimCommands(CLI::App& app) {
  CLI::App* sim = app.add_subcommand("sim", "Simulation engines: cross-engine parity, MuJoCo model export");
  sim->require_subcommand(1);

  auto parity_args = std::make_shared<ParityArgs>();
  CLI::App* parity = sim->add_subcommand("parity", "Scripted scenarios in Bullet and MuJoCo with their differences (exit 1 on failure)");
  parity->add_option("--model", parity_args->model, "Robot model (MJCF)")->capture_default_str();
  parity->add_flag("--json", parity_args->json, "Print the report as JSON");
  parity->add_option("--pose-from", parity_args->pose_from,
                     "For a model without keyframes: take the standing joint angles from this model's keyframe (default: the project G1)");
  parity->add_flag("--quick", parity_args->quick, "Short horizons (as in the tests)");
  parity->add_option("--scenario", parity_args->scenarios, "Run only these scenarios (tracking, drop, stand, spin, limits, determinism)");
  parity->add_option("--dt", parity_args->dt, "Simulation timestep, s (default 0.005)");
  parity->add_option("--decimation", parity_args->decimation, "Simulation steps per control step (default 4)");
  parity->callback([parity_args] { RunParity(*parity_args); });

#ifdef RFB_WITH_MUJOCO
  auto mjcf_args = std::make_shared<MjcfArgs>();
  CLI::App* mjcf = sim->add_subcommand("mjcf", "Write the MuJoCo 2.2.2 model the MuJoCo backend compiles");
  mjcf->add_option("model", mjcf_args->model, "Robot model (MJCF)")->required();
  mjcf->add_option("--out", mjcf_args->out, "Output directory")->required();
  mjcf->add_flag("--fixed-base", mjcf_args->fixed_base, "Weld the root body to the world");
  mjcf->add_flag("--no-ground", mjcf_args->no_ground, "No ground plane");
  mjcf->add_flag("--no-self-collision", mjcf_args->no_self_collision, "Robot geoms collide with the ground only");
  mjcf->callback([mjcf_args] { RunMjcf(*mjcf_args); });
#endif
}

}  // namespace

const CommandRegistrar kRegisterSim("sim", &AddSimCommands);

}  // namespace rfb::cli
