// rfb run [PROFILE] [--out DIR] [--stages a,b] [--force] [--baseline FILE]
//     [--write-baseline FILE [--tolerance REL]]
//   runs a profile's stages (bench/tables/run_profile.h) in a run directory (default
//   runs/<profile name>), reusing every stage whose manifest still matches; writes run.json and
//   run.md there. --baseline compares the run's metrics with a committed baseline
//   (bench/tables/regression_check.h; regression.md in the run directory). Exit code: 0; 1 a
//   metric off its baseline; else the failed stage's (2 bad input, 1 failure, 130 interrupted).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench/cli/commands.h"
#include "bench/tables/regression_check.h"
#include "bench/tables/run_profile.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/project_file.h"

namespace rfb::cli {
namespace {

namespace fs = std::filesystem;

struct RunArgs {
  std::string profile = "data/profiles/quick.toml";
  std::string out;
  std::vector<std::string> stages;
  bool force = false;
  std::string baseline, write_baseline;
  double tolerance = 0.05;
};

void RunRun(const RunArgs& args) {
  if (!(args.tolerance >= 0.0)) ThrowInputError("--tolerance", 0, "expected a relative tolerance >= 0");
  // Read the baseline before the work, so that a bad file costs nothing.
  if (!args.baseline.empty()) tables::CheckAgainstBaseline({}, args.baseline);
  const tables::Profile profile = tables::LoadProfile(FindProjectFile(args.profile));
  tables::RunOptions options;
  options.run_dir = args.out.empty() ? "runs/" + profile.name : args.out;
  options.executable = fs::read_symlink("/proc/self/exe").string();
  options.tool_files.push_back(options.executable);
  const fs::path learn = fs::path(options.executable).parent_path() / "rfb-learn";
  if (fs::exists(learn)) options.tool_files.push_back(learn.string());
  options.only = args.stages;
  options.force = args.force;
  options.progress = [](const std::string& line) { std::fprintf(stderr, "run: %s\n", line.c_str()); };
  std::fprintf(stderr, "run: profile %s (%zu stages) -> %s\n", profile.path.c_str(), profile.stages.size(), options.run_dir.c_str());
  fs::remove(options.run_dir + "/regression.md");  // describes this run only
  const tables::RunResult result = tables::RunProfile(profile, options);
  if (result.exit_code != 0) {
    std::fprintf(stderr, "rfb: stage `%s` %s; its command said:\n%s\n", result.failed_stage.c_str(),
                 result.exit_code == 130 ? "was interrupted (run again to resume)" : "failed", result.failure.c_str());
    SetExitCode(result.exit_code);
    return;
  }
  int reused = 0;
  for (const tables::StageOutcome& stage : result.stages) reused += stage.reused;
  std::printf("run %s: %zu stages (%d ran, %d reused), %zu metrics -> %s/run.md\n", profile.name.c_str(), result.stages.size(),
              static_cast<int>(result.stages.size()) - reused, reused, result.metrics.size(), options.run_dir.c_str());
  if (!args.write_baseline.empty()) {
    char made_with[512];
    std::snprintf(made_with, sizeof made_with, "rfb run %s --write-baseline FILE --tolerance %g (then tolerances set by hand where noted)",
                  args.profile.c_str(), args.tolerance);
    tables::WriteBaseline(args.write_baseline, profile.name, made_with, result.metrics, args.tolerance, 1e-9);
    std::printf("baseline of %zu metrics (tolerance %g relative) -> %s\n", result.metrics.size(), args.tolerance, args.write_baseline.c_str());
  }
  if (!args.baseline.empty()) {
    const std::vector<tables::MetricCheck> checks = tables::CheckAgainstBaseline(result.metrics, args.baseline);
    const std::string table = tables::MetricChecksMarkdown(checks);
    WriteFileAtomically(options.run_dir + "/regression.md", "# Regression check against " + args.baseline + "\n\n" + table);
    std::printf("%s", table.c_str());
    const int failed = tables::CountFailed(checks);
    std::printf("regression: %zu metrics, %d off their baseline -> %s\n", checks.size(), failed, failed ? "FAIL" : "PASS");
    if (failed) SetExitCode(1);
  }
}

void AddRunCommands(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "run a profile's stages in a run directory, reusing what has not changed");
  run->add_option("profile", args->profile, "profile file (TOML; data/profiles/)")->capture_default_str();
  run->add_option("--out", args->out, "run directory (default runs/<profile name>)");
  run->add_option("--stages", args->stages, "only these stages (and what they use)")->delimiter(',');
  run->add_flag("--force", args->force, "run the selected stages even when their manifests match");
  run->add_option("--baseline", args->baseline, "compare the run's metrics with this baseline (exit 1 when one is off)");
  run->add_option("--write-baseline", args->write_baseline, "write the run's metrics as a baseline to this file");
  run->add_option("--tolerance", args->tolerance, "relative tolerance of --write-baseline")->capture_default_str();
  run->callback([args] { RunRun(*args); });
}

}  // namespace

const CommandRegistrar kRegisterRun("run", &AddRunCommands);

}  // namespace rfb::cli
