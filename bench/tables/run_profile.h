// Runs a profile (data/profiles/*.toml): a list of stages, each one `rfb` command line, in a run
// directory, with a manifest per stage so that a stage whose inputs have not changed is reused
// rather than recomputed (DESIGN.md: "every arrow is a file on disk").
//
// Profile file:
//   name = "quick"                        # the default run directory is runs/<name>
//   [[stage]]
//   name = "corpus"                       # letters, digits, '-' and '_'; unique
//   command = ["corpus", "make", "--clips", "400", "--out", "{out}"]
//   report = ["stdout.txt"]               # optional: files of the stage put into run.md
//   metrics = { top3 = "out/ground_truth.json#/rows/0/r_precision/top3/mean" }
//                                         # optional: numbers (JSON pointer into a JSON file of the
//                                         # stage; bools count 0/1) collected as "<stage>.<name>"
// Tokens in `command`:
//   {out}            the stage's output, <run>/<stage>/out: a directory or a file, as the command
//                    makes it (not created beforehand)
//   {stage:NAME}     the output of the earlier stage NAME (NAME is then a dependency)
//   {project:PATH}   a project file (rfb::FindProjectFile), hashed as an input of the stage
// `report` paths are relative to the stage directory (e.g. "out/report.md", "stdout.txt").
//
// A stage's key hashes its command as written, the contents of the rfb executables (rfb and
// rfb-learn), its project inputs and the keys of the stages it uses. It is reused when
// <run>/<stage>/manifest.json has the same key and every output file it lists still has its
// hash; otherwise it runs again from scratch in <run>/<stage>.partial, renamed into place when
// the command succeeds (its stdout/stderr are kept as stdout.txt/stderr.txt). A failed stage
// leaves only <run>/<stage>.failed.log and stops the run with the command's exit code.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace rfb::tables {

struct ProfileStage {
  std::string name;
  std::vector<std::string> command;  // arguments after the executable, tokens unexpanded
  std::vector<std::string> report;
  std::vector<std::pair<std::string, std::string>> metrics;  // name -> "FILE#/json/pointer"
  std::vector<std::string> needs;    // stages named by {stage:NAME}, in order of appearance
  std::vector<std::string> project_files;  // PATHs of {project:PATH}, as written
  int line = 0;                      // of the [[stage]] table in the profile
};

struct Profile {
  std::string path;
  std::string name;
  std::vector<ProfileStage> stages;
};

// Parses and checks a profile; InputError naming file:line and what was expected.
Profile LoadProfile(const std::string& path);
// The same from text already read; `path` names it in errors.
Profile ParseProfile(const std::string& text, const std::string& path);

struct RunOptions {
  std::string run_dir;                // e.g. runs/quick
  std::string executable;             // the rfb to run the stages with
  std::vector<std::string> tool_files;  // files whose contents are part of every key (rfb, rfb-learn)
  std::vector<std::string> only;      // run only these stages (and reuse or run what they need); empty = all
  bool force = false;                 // run every selected stage even when its manifest matches
  std::function<void(const std::string& line)> progress;  // one line per stage event
};

struct StageOutcome {
  std::string name;
  bool reused = false;
  double seconds = 0.0;  // of the command (when reused: as recorded in the manifest)
  std::string key;
};

struct RunResult {
  std::vector<StageOutcome> stages;
  std::map<std::string, double> metrics;  // "<stage>.<name>" -> value, of the stages that ran or were reused
  int exit_code = 0;       // 0, or the failed stage's exit code (130 when interrupted)
  std::string failed_stage;
  std::string failure;     // the end of the failed command's stderr
};

// Runs (or reuses) the stages in order and writes <run>/run.json and <run>/run.md (the stage
// table, the metrics and each stage's report files) when all succeed. A metric whose file or
// number is missing is an InputError naming the profile line.
RunResult RunProfile(const Profile& profile, const RunOptions& options);

}  // namespace rfb::tables
