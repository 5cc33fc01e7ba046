// rfb model info FILE [--json]        what a model file contains, as the project imports it
// rfb model check FILE [--json] [--against REF] [--write-compat OUT]
//     parity with MuJoCo 2.2.2's own compiler (and optionally with a reference model)
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/cli/commands.h"
#include "sim/kin/model_check.h"
#include "sim/model/load_model.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#ifdef RFB_WITH_MUJOCO
#include "sim/mujoco/mujoco222_compat.h"
#include "sim/mujoco/parity.h"
#endif

namespace rfb::cli {

namespace {

using nlohmann::json;
using sim::CheckReport;
using sim::CheckRow;
using sim::RobotModel;

std::string Number(double value, const char* format = "%.6g") {
  if (value != value) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// A text table with left-aligned columns separated by two spaces.
class Table {
 public:
  explicit Table(std::vector<std::string> header) { rows_.push_back(std::move(header)); }
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void Print(FILE* out, const std::string& indent = "") const {
    std::vector<size_t> width;
    for (const auto& row : rows_)
      for (size_t c = 0; c < row.size(); ++c) {
        if (width.size() <= c) width.push_back(0);
        width[c] = std::max(width[c], row[c].size());
      }
    for (const auto& row : rows_) {
      std::string line = indent;
      for (size_t c = 0; c < row.size(); ++c) {
        line += row[c];
        if (c + 1 < row.size()) line += std::string(width[c] - row[c].size() + 2, ' ');
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      std::fprintf(out, "%s\n", line.c_str());
    }
  }

 private:
  std::vector<std::vector<std::string>> rows_;
};

std::string Range(bool limited, const double range[2]) {
  if (!limited) return "-";
  return "[" + Number(range[0], "%.5g") + ", " + Number(range[1], "%.5g") + "]";
}

// ------------------------------------------------------------------------------------ info

json InfoJson(const RobotModel& m) {
  json j;
  j["file"] = m.source_file;
  j["name"] = m.name;
  j["nq"] = m.nq();
  j["nv"] = m.nv();
  j["nu"] = m.nu();
  j["nbody"] = m.bodies.size();
  j["njnt"] = m.joints.size();
  j["ngeom"] = m.geoms.size();
  j["nsite"] = m.sites.size();
  j["nkey"] = m.keyframes.size();
  j["total_mass_kg"] = m.TotalMass();
  j["timestep_s"] = m.options.timestep;
  j["integrator"] = sim::ToString(m.options.integrator);
  json bodies = json::array();
  for (const sim::Body& b : m.bodies)
    bodies.push_back({{"name", b.name},
                      {"parent", b.parent},
                      {"mass_kg", b.inertial.mass},
                      {"pos", {b.pos.x(), b.pos.y(), b.pos.z()}},
                      {"quat", {b.quat.w(), b.quat.x(), b.quat.y(), b.quat.z()}}});
  j["bodies"] = bodies;
  json joints = json::array();
  for (const sim::Joint& jt : m.joints) {
    json e = {{"name", jt.name},
              {"type", sim::ToString(jt.type)},
              {"body", m.bodies[jt.body].name},
              {"qpos_address", jt.qpos_address},
              {"dof_address", jt.dof_address},
              {"limited", jt.limited},
              {"armature", jt.armature},
              {"damping", jt.damping},
              {"frictionloss", jt.frictionloss}};
    if (jt.limited) e["range"] = {jt.range[0], jt.range[1]};
    if (jt.actuator_force_limited) e["actuator_force_range"] = {jt.actuator_force_range[0], jt.actuator_force_range[1]};
    joints.push_back(e);
  }
  j["joints"] = joints;
  json actuators = json::array();
  for (const sim::Actuator& a : m.actuators) {
    json e = {{"name", a.name},
              {"type", sim::ToString(a.type)},
              {"joint", a.joint >= 0 ? m.joints[a.joint].name : ""},
              {"gear", a.gear},
              {"kp", a.kp},
              {"kv", a.kv}};
    if (a.ctrl_limited) e["ctrl_range"] = {a.ctrl_range[0], a.ctrl_range[1]};
    if (a.force_limited) e["force_range"] = {a.force_range[0], a.force_range[1]};
    actuators.push_back(e);
  }
  j["actuators"] = actuators;
  json warnings = json::array();
  for (const sim::ImportWarning& w : m.warnings) warnings.push_back({{"where", w.source.ToString()}, {"message", w.message}});
  j["warnings"] = warnings;
  return j;
}

void PrintInfo(const RobotModel& m) {
  std::printf("file: %s\nmodel: %s\n", m.source_file.c_str(), m.name.c_str());
  std::printf("nq %d  nv %d  nu %d  bodies %zu  joints %zu  geoms %zu  sites %zu  keyframes %zu\n", m.nq(), m.nv(), m.nu(),
              m.bodies.size(), m.joints.size(), m.geoms.size(), m.sites.size(), m.keyframes.size());
  std::printf("total mass %.6g kg  timestep %.6g s  integrator %s\n\n", m.TotalMass(), m.options.timestep,
              sim::ToString(m.options.integrator));
  std::printf("bodies:\n");
  Table bodies({"#", "name", "parent", "mass (kg)", "joints"});
  for (size_t i = 0; i < m.bodies.size(); ++i) {
    const sim::Body& b = m.bodies[i];
    bodies.Add({std::to_string(i), b.name, b.parent >= 0 ? m.bodies[b.parent].name : "-", Number(b.inertial.mass),
                std::to_string(b.joints.size())});
  }
  bodies.Print(stdout, "  ");
  std::printf("\njoints:\n");
  Table joints({"#", "name", "type", "body", "qpos", "dof", "range", "armature", "damping", "actuator force"});
  for (size_t i = 0; i < m.joints.size(); ++i) {
    const sim::Joint& j = m.joints[i];
    joints.Add({std::to_string(i), j.name, sim::ToString(j.type), m.bodies[j.body].name, std::to_string(j.qpos_address),
                std::to_string(j.dof_address), Range(j.limited, j.range), Number(j.armature), Number(j.damping),
                Range(j.actuator_force_limited, j.actuator_force_range)});
  }
  joints.Print(stdout, "  ");
  std::printf("\nactuators:\n");
  if (m.actuators.empty()) std::printf("  (none)\n");
  else {
    Table actuators({"#", "name", "type", "joint", "gear", "kp", "kv", "ctrl range", "force range"});
    for (size_t i = 0; i < m.actuators.size(); ++i) {
      const sim::Actuator& a = m.actuators[i];
      actuators.Add({std::to_string(i), a.name, sim::ToString(a.type), a.joint >= 0 ? m.joints[a.joint].name : "-",
                     Number(a.gear), Number(a.kp), Number(a.kv), Range(a.ctrl_limited, a.ctrl_range),
                     Range(a.force_limited, a.force_range)});
    }
    actuators.Print(stdout, "  ");
  }
  std::printf("\nwarnings:%s\n", m.warnings.empty() ? " none" : "");
  for (const sim::ImportWarning& w : m.warnings) std::printf("  %s: %s\n", w.source.ToString().c_str(), w.message.c_str());
}

// ----------------------------------------------------------------------------------- check

json ReportJson(const CheckReport& report) {
  json rows = json::array();
  for (const CheckRow& row : report.rows) {
    json e = {{"quantity", row.quantity}, {"unit", row.unit}, {"tolerance", row.tolerance}, {"pass", row.pass}, {"worst", row.worst}};
    if (row.max_difference == row.max_difference && std::abs(row.max_difference) != INFINITY)
      e["max_difference"] = row.max_difference;
    else
      e["max_difference"] = nullptr;  // not comparable
    rows.push_back(e);
  }
  return {{"file", report.file},   {"reference", report.reference}, {"passed", report.passed()},
          {"rows", rows},           {"notes", report.notes},         {"details", report.details}};
}

void PrintReport(const std::string& title, const CheckReport& report, bool verbose) {
  std::printf("%s\n  file:      %s\n  reference: %s\n\n", title.c_str(), report.file.c_str(), report.reference.c_str());
  Table table({"quantity", "max difference", "tolerance", "unit", "result", "worst at"});
  int passed = 0;
  for (const CheckRow& row : report.rows) {
    passed += row.pass;
    table.Add({row.quantity, Number(row.max_difference, "%.3g"), Number(row.tolerance, "%.3g"), row.unit,
               row.pass ? "pass" : "FAIL", row.worst});
  }
  table.Print(stdout, "  ");
  std::printf("\n  %s: %d of %zu checks pass\n", report.passed() ? "PASS" : "FAIL", passed, report.rows.size());
  if (!report.notes.empty()) {
    std::printf("  notes:\n");
    for (const std::string& note : report.notes) std::printf("    %s\n", note.c_str());
  }
  if (verbose && !report.details.empty()) {
    std::printf("  details:\n");
    for (const std::string& line : report.details) std::printf("    %s\n", line.c_str());
  }
  std::printf("\n");
}

struct ModelArgs {
  std::string file;
  bool json = false;
  bool floating_base = false;
  bool verbose = false;
  // check only
  std::string against;
  std::string write_compat;
  int configurations = 100;
  uint64_t seed = 1;
};

sim::LoadOptions LoadOptionsFor(const ModelArgs& args) {
  sim::LoadOptions options;
  options.urdf.floating_base = args.floating_base;
  return options;
}

void RunInfo(const ModelArgs& args) {
  const RobotModel model = sim::LoadRobotModel(args.file, LoadOptionsFor(args));
  if (args.json)
    std::printf("%s\n", InfoJson(model).dump(2).c_str());
  else
    PrintInfo(model);
}

void RunCheck(const ModelArgs& args) {
  if (args.configurations < 1) throw InputError("--configurations must be at least 1");
  const RobotModel model = sim::LoadRobotModel(args.file, LoadOptionsFor(args));
  json out = {{"file", args.file}};
  bool passed = true;
#ifdef RFB_WITH_MUJOCO
  if (!args.write_compat.empty()) {
    sim::CompatOptions compat_options;
    compat_options.urdf_floating_base = args.floating_base;
    const sim::CompatModel compat = sim::MakeMujoco222Compatible(args.file, compat_options);
    WriteFileAtomically(args.write_compat, compat.xml);
  }
  sim::ModelParityOptions parity_options;
  parity_options.configurations = args.configurations;
  parity_options.seed = args.seed;
  parity_options.urdf_floating_base = args.floating_base;
  const CheckReport parity = sim::CheckParityWithMujoco(model, args.file, parity_options);
  passed = passed && parity.passed();
  if (args.json)
    out["parity"] = ReportJson(parity);
  else
    PrintReport("Parity with MuJoCo 2.2.2's model compiler", parity, args.verbose);
#else
  if (!args.write_compat.empty()) throw InputError("--write-compat needs a build with MuJoCo (RFB_WITH_MUJOCO)");
  if (args.against.empty()) throw InputError("this build has no MuJoCo (RFB_WITH_MUJOCO=OFF): only --against REF can be checked");
#endif
  if (!args.against.empty()) {
    const RobotModel reference = sim::LoadRobotModel(args.against, LoadOptionsFor(args));
    sim::ReferenceComparisonOptions options;
    options.configurations = args.configurations;
    options.seed = args.seed;
    const CheckReport comparison = sim::CompareWithReference(model, reference, options);
    passed = passed && comparison.passed();
    if (args.json)
      out["against"] = ReportJson(comparison);
    else
      PrintReport("Against the reference model", comparison, args.verbose);
  }
  out["passed"] = passed;
  if (args.json) std::printf("%s\n", out.dump(2).c_str());
  else std::printf("%s\n", passed ? "model check: PASS" : "model check: FAIL");
  if (!passed) SetExitCode(1);
}

void AddModelCommands(CLI::App& app) {
  CLI::App* model = app.add_subcommand("model", "Inspect robot model files and check them against MuJoCo");
  model->require_subcommand(1);
  auto args = std::make_shared<ModelArgs>();

  CLI::App* info = model->add_subcommand("info", "Sizes, bodies, joints, actuators, total mass and warnings of a model");
  info->add_option("FILE", args->file, "MJCF (.xml) or URDF (.urdf) file")->required();
  info->add_flag("--json", args->json, "Print JSON instead of tables");
  info->add_flag("--floating-base", args->floating_base, "URDF: give the root link a free joint (default: fixed base, as MuJoCo)");
  info->callback([args] { RunInfo(*args); });

  CLI::App* check = model->add_subcommand(
      "check", "Parity with MuJoCo 2.2.2's compiler (sizes, mass properties, kinematics at random configurations)");
  check->add_option("FILE", args->file, "MJCF (.xml) or URDF (.urdf) file")->required();
  check->add_flag("--json", args->json, "Print JSON instead of tables");
  check->add_flag("--floating-base", args->floating_base,
                  "URDF (FILE or REF): give the root link a free joint (MuJoCo's reference gets one too)");
  check->add_option("--against", args->against,
                    "Also compare with this reference model: same joint names and order, body positions within 1 mm at "
                    "random configurations, total mass within 0.5%");
  check->add_flag("--verbose", args->verbose, "List every change made for the 2.2.2-compatible equivalent");
  check->add_option("--configurations", args->configurations, "Random configurations to compare (default 100)");
  check->add_option("--seed", args->seed, "Seed of the random configurations (default 1)");
  check->add_option("--write-compat", args->write_compat, "Write the MuJoCo 2.2.2-compatible equivalent of FILE here");
  check->callback([args] { RunCheck(*args); });
}

}  // namespace

const CommandRegistrar kRegisterModel("model", &AddModelCommands);

}  // namespace rfb::cli
