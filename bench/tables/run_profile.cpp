#include "bench/tables/run_profile.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/project_file.h"

extern char** environ;

namespace rfb::tables {
namespace fs = std::filesystem;
namespace {

bool ValidName(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  }
  return true;
}

// Calls on_token(token text without braces) for every {...} in `arg` and on_text for the rest.
// Returns false for an unclosed brace.
template <typename OnText, typename OnToken>
bool ScanTokens(const std::string& arg, OnText on_text, OnToken on_token) {
  size_t at = 0;
  while (at < arg.size()) {
    const size_t open = arg.find('{', at);
    if (open == std::string::npos) {
      on_text(arg.substr(at));
      return true;
    }
    const size_t close = arg.find('}', open);
    if (close == std::string::npos) return false;
    on_text(arg.substr(at, open - at));
    on_token(arg.substr(open + 1, close - open - 1));
    at = close + 1;
  }
  return true;
}

std::vector<std::string> StringArray(const toml::node* node, const std::string& file, int line, const std::string& key) {
  std::vector<std::string> values;
  if (!node) return values;
  const toml::array* array = node->as_array();
  if (!array) ThrowInputError(file, line, "`" + key + "`: expected an array of strings");
  for (const toml::node& item : *array) {
    const auto text = item.value<std::string>();
    if (!text) ThrowInputError(file, static_cast<int>(item.source().begin.line), "`" + key + "`: expected strings only");
    values.push_back(*text);
  }
  return values;
}

struct Stage {
  std::string dir;  // <run>/<name>
  std::string key;
};

std::string Expand(const std::string& arg, const Stage& stage, const std::map<std::string, std::string>& stage_dirs) {
  std::string out;
  ScanTokens(
      arg, [&](const std::string& text) { out += text; },
      [&](const std::string& token) {
        if (token == "out") out += stage.dir + "/out";
        else if (token.rfind("stage:", 0) == 0) out += stage_dirs.at(token.substr(6)) + "/out";
        else out += FindProjectFile(token.substr(8));
      });
  return out;
}

// Files of a finished stage directory (relative path -> hash), without the run's own bookkeeping.
std::map<std::string, std::string> HashOutputs(const std::string& dir) {
  std::map<std::string, std::string> hashes;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string relative = fs::relative(entry.path(), dir).generic_string();
    if (relative == "manifest.json" || relative == "stderr.txt" || relative == "key.txt") continue;
    hashes[relative] = HashText(HashFile(entry.path().string()));
  }
  return hashes;
}

bool ManifestMatches(const std::string& dir, const std::string& key, double* seconds) {
  const std::string path = dir + "/manifest.json";
  if (!fs::exists(path)) return false;
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(ReadFileToString(path));
  } catch (const std::exception&) {
    return false;  // unreadable: recompute
  }
  if (manifest.value("key", "") != key || !manifest.contains("outputs")) return false;
  for (const auto& [relative, hash] : manifest["outputs"].items()) {
    const std::string file = dir + "/" + relative;
    if (!fs::is_regular_file(file) || HashText(HashFile(file)) != hash.get<std::string>()) return false;
  }
  *seconds = manifest.value("seconds", 0.0);
  return true;
}

// The stage's metrics: each a number (or bool) at a JSON pointer in one of its files.
void CollectMetrics(const Profile& profile, const ProfileStage& spec, const std::string& dir, std::map<std::string, double>& metrics) {
  for (const auto& metric : spec.metrics) {
    const std::string& name = metric.first;
    const std::string& where = metric.second;
    const size_t hash = where.find('#');
    const std::string file = dir + "/" + where.substr(0, hash);
    auto fail = [&](const std::string& what) {
      ThrowInputError(profile.path, spec.line, "stage `" + spec.name + "` metric `" + name + "`: " + what);
    };
    if (!fs::is_regular_file(file)) fail(file + " does not exist");
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(ReadFileToString(file));
    } catch (const nlohmann::json::exception& e) {
      fail(file + " is not JSON (" + e.what() + ")");
    }
    nlohmann::json value;
    try {
      value = json.at(nlohmann::json::json_pointer(where.substr(hash + 1)));
    } catch (const nlohmann::json::exception&) {
      fail(file + " has nothing at " + where.substr(hash + 1));
    }
    if (value.is_boolean()) metrics[spec.name + "." + name] = value.get<bool>() ? 1.0 : 0.0;
    else if (value.is_number()) metrics[spec.name + "." + name] = value.get<double>();
    else fail(file + ": expected a number at " + where.substr(hash + 1) + ", found " + value.dump());
  }
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

struct Spawned {
  int exit_code = 0;
  std::string stderr_text;
};

// The running stage command: SIGINT/SIGTERM sent to this process are passed on to it (a Ctrl-C
// in a terminal reaches both; the commands stop at their next safe point either way).
volatile std::sig_atomic_t g_child = 0;
extern "C" void ForwardSignal(int signal) {
  if (g_child > 0) kill(static_cast<pid_t>(g_child), signal);
}

// Runs executable+args with stdout to `stdout_path`; its stderr is both kept and echoed to ours.
// SIGINT/SIGTERM are the child's to handle (it saves its state); this process waits for it.
Spawned Spawn(const std::string& executable, const std::vector<std::string>& args, const std::string& stdout_path) {
  int err_pipe[2];
  if (pipe(err_pipe) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, err_pipe[0]);
  posix_spawn_file_actions_addclose(&actions, err_pipe[1]);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF);

  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(executable.c_str()));
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, executable.c_str(), &actions, &attributes, argv.data(), environ);
  g_child = pid;
  auto* previous_int = std::signal(SIGINT, ForwardSignal);
  auto* previous_term = std::signal(SIGTERM, ForwardSignal);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  close(err_pipe[1]);
  Spawned result;
  if (spawned != 0) {
    close(err_pipe[0]);
    std::signal(SIGINT, previous_int);
    std::signal(SIGTERM, previous_term);
    throw std::runtime_error("cannot run " + executable + ": " + std::strerror(spawned));
  }
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(err_pipe[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    result.stderr_text.append(buffer, static_cast<size_t>(n));
    std::fwrite(buffer, 1, static_cast<size_t>(n), stderr);
  }
  close(err_pipe[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  g_child = 0;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string Tail(const std::string& text, int lines) {
  size_t at = text.size();
  if (at > 0 && text[at - 1] == '\n') --at;
  for (int i = 0; i < lines && at != std::string::npos && at > 0; ++i) at = text.rfind('\n', at - 1);
  return at == std::string::npos || at == 0 ? text : text.substr(at + 1);
}

std::string JoinCommand(const std::string& executable, const std::vector<std::string>& args) {
  std::string line = executable;
  for (const std::string& arg : args) line += " " + arg;
  return line;
}

std::string FormatValue(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

void WriteRunReport(const Profile& profile, const RunOptions& options, const RunResult& result) {
  nlohmann::json stages = nlohmann::json::array();
  std::ostringstream md;
  md << "# Run " << profile.name << "\n\nProfile `" << profile.path << "`; every stage's `manifest.json` has its "
     << "command, inputs and output hashes.\n\n| stage | status | seconds | key |\n|---|---|---|---|\n";
  for (const StageOutcome& stage : result.stages) {
    stages.push_back({{"stage", stage.name}, {"reused", stage.reused}, {"seconds", stage.seconds}, {"key", stage.key}});
    md << "| " << stage.name << " | " << (stage.reused ? "reused" : "ran") << " | " << std::fixed;
    md.precision(1);
    md << stage.seconds << " | `" << stage.key << "` |\n";
  }
  if (!result.metrics.empty()) {
    md << "\n| metric | value |\n|---|---:|\n";
    for (const auto& [name, value] : result.metrics) md << "| " << name << " | " << FormatValue(value) << " |\n";
  }
  for (const StageOutcome& outcome : result.stages) {
    for (const ProfileStage& spec : profile.stages) {
      if (spec.name != outcome.name) continue;
      for (const std::string& file : spec.report) {
        const std::string path = options.run_dir + "/" + spec.name + "/" + file;
        md << "\n## " << spec.name << ": " << file << "\n\n";
        if (!fs::is_regular_file(path)) {
          md << "(missing)\n";
          continue;
        }
        const std::string text = ReadFileToString(path);
        const bool markdown = fs::path(file).extension() == ".md";
        md << (markdown ? "" : "```\n") << text << (text.empty() || text.back() == '\n' ? "" : "\n") << (markdown ? "" : "```\n");
      }
    }
  }
  WriteFileAtomically(options.run_dir + "/run.json",
                      nlohmann::json{{"profile", profile.path}, {"name", profile.name}, {"stages", stages}, {"metrics", result.metrics}}
                              .dump(2) +
                          "\n");
  WriteFileAtomically(options.run_dir + "/run.md", md.str());
}

}  // namespace

Profile LoadProfile(const std::string& path) { return ParseProfile(ReadFileToString(path), path); }

Profile ParseProfile(const std::string& text, const std::string& path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    ThrowInputError(path, static_cast<int>(e.source().begin.line), std::string("not valid TOML: ") + std::string(e.description()));
  }
  Profile profile;
  profile.path = path;
  for (const auto& [key, node] : root) {
    if (key != "name" && key != "stage") {
      ThrowInputError(path, static_cast<int>(node.source().begin.line), "unknown key `" + std::string(key.str()) + "` (expected name, stage)");
    }
  }
  const auto name = root["name"].value<std::string>();
  if (!name || !ValidName(*name)) ThrowInputError(path, 1, "`name`: expected a profile name of letters, digits, '-' and '_'");
  profile.name = *name;
  const toml::array* stages = root["stage"].as_array();
  if (!stages || stages->empty()) ThrowInputError(path, 1, "expected at least one [[stage]]");
  std::set<std::string> names;
  for (const toml::node& node : *stages) {
    const int line = static_cast<int>(node.source().begin.line);
    const toml::table* table = node.as_table();
    if (!table) ThrowInputError(path, line, "`stage`: expected [[stage]] tables");
    ProfileStage stage;
    stage.line = line;
    for (const auto& [key, value] : *table) {
      if (key != "name" && key != "command" && key != "report" && key != "metrics") {
        ThrowInputError(path, static_cast<int>(value.source().begin.line),
                        "unknown stage key `" + std::string(key.str()) + "` (expected name, command, report, metrics)");
      }
    }
    const auto stage_name = (*table)["name"].value<std::string>();
    if (!stage_name || !ValidName(*stage_name)) ThrowInputError(path, line, "stage `name`: expected letters, digits, '-' and '_'");
    stage.name = *stage_name;
    if (!names.insert(stage.name).second) ThrowInputError(path, line, "stage `" + stage.name + "` is defined twice");
    stage.command = StringArray(table->get("command"), path, line, "command");
    if (stage.command.empty()) ThrowInputError(path, line, "stage `" + stage.name + "`: expected a non-empty `command` array");
    stage.report = StringArray(table->get("report"), path, line, "report");
    if (const toml::node* metrics = table->get("metrics")) {
      const toml::table* entries = metrics->as_table();
      if (!entries) ThrowInputError(path, static_cast<int>(metrics->source().begin.line), "`metrics`: expected a table of name = \"FILE#/pointer\"");
      for (const auto& [metric, where] : *entries) {
        const int metric_line = static_cast<int>(where.source().begin.line);
        const auto text = where.value<std::string>();
        const size_t hash = text ? text->find('#') : std::string::npos;
        if (!ValidName(std::string(metric.str())) || hash == std::string::npos || hash == 0 || hash + 1 >= text->size() ||
            (*text)[hash + 1] != '/') {
          ThrowInputError(path, metric_line, "metric `" + std::string(metric.str()) + "`: expected \"FILE#/json/pointer\" (e.g. \"out/summary.json#/min_pelvis_height\")");
        }
        stage.metrics.emplace_back(std::string(metric.str()), *text);
      }
    }
    for (const std::string& arg : stage.command) {
      const bool closed = ScanTokens(
          arg, [](const std::string&) {},
          [&](const std::string& token) {
            if (token == "out") return;
            if (token.rfind("stage:", 0) == 0) {
              const std::string needed = token.substr(6);
              if (needed == stage.name || !names.count(needed)) {
                ThrowInputError(path, line, "stage `" + stage.name + "`: {stage:" + needed + "} is not an earlier stage");
              }
              if (std::find(stage.needs.begin(), stage.needs.end(), needed) == stage.needs.end()) stage.needs.push_back(needed);
              return;
            }
            if (token.rfind("project:", 0) == 0 && token.size() > 8) {
              stage.project_files.push_back(token.substr(8));
              return;
            }
            ThrowInputError(path, line, "stage `" + stage.name + "`: unknown token {" + token +
                                            "} (expected {out}, {stage:NAME} or {project:PATH})");
          });
      if (!closed) ThrowInputError(path, line, "stage `" + stage.name + "`: unclosed '{' in `" + arg + "`");
    }
    profile.stages.push_back(std::move(stage));
  }
  return profile;
}

RunResult RunProfile(const Profile& profile, const RunOptions& options) {
  auto progress = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  // Which stages: the requested ones and, transitively, what they use.
  std::set<std::string> selected;
  if (options.only.empty()) {
    for (const ProfileStage& stage : profile.stages) selected.insert(stage.name);
  } else {
    for (const std::string& name : options.only) {
      if (std::none_of(profile.stages.begin(), profile.stages.end(), [&](const ProfileStage& s) { return s.name == name; })) {
        ThrowInputError("--stages", 0, "no stage `" + name + "` in " + profile.path);
      }
      selected.insert(name);
    }
    for (auto stage = profile.stages.rbegin(); stage != profile.stages.rend(); ++stage) {
      if (selected.count(stage->name)) selected.insert(stage->needs.begin(), stage->needs.end());
    }
  }

  std::uint64_t tool_hash = kFnvOffset;
  for (const std::string& file : options.tool_files) tool_hash = Fnv1a(HashText(HashFile(file)), tool_hash);
  fs::create_directories(options.run_dir);
  // The run's report describes this run only: no stale one stays beside a failed run.
  fs::remove(options.run_dir + "/run.json");
  fs::remove(options.run_dir + "/run.md");

  RunResult result;
  std::map<std::string, std::string> keys, stage_dirs;
  const int total = static_cast<int>(selected.size());
  int index = 0;
  for (const ProfileStage& spec : profile.stages) {
    if (!selected.count(spec.name)) continue;
    ++index;
    Stage stage{options.run_dir + "/" + spec.name, ""};
    stage_dirs[spec.name] = stage.dir;

    // The key: command as written, the tools, project inputs' contents, used stages' keys.
    nlohmann::json inputs = nlohmann::json::object(), needs = nlohmann::json::object();
    std::uint64_t key = Fnv1a("rfb-run-1", kFnvOffset);
    key = Fnv1a(HashText(tool_hash), key);
    for (const std::string& arg : spec.command) key = Fnv1a(std::string(1, '\0') + arg, key);
    for (const std::string& file : spec.project_files) {
      const std::string found = FindProjectFile(file);
      if (!fs::is_regular_file(found)) {
        ThrowInputError(profile.path, spec.line, "stage `" + spec.name + "`: project file " + file + " not found");
      }
      inputs[file] = HashText(HashFile(found));
      key = Fnv1a(file + "=" + inputs[file].get<std::string>(), key);
    }
    for (const std::string& needed : spec.needs) {
      needs[needed] = keys.at(needed);
      key = Fnv1a(needed + "=" + keys.at(needed), key);
    }
    stage.key = HashText(key);
    keys[spec.name] = stage.key;
    const std::string prefix = "[" + std::to_string(index) + "/" + std::to_string(total) + "] " + spec.name;

    double seconds = 0.0;
    if (!options.force && ManifestMatches(stage.dir, stage.key, &seconds)) {
      progress(prefix + ": reused (manifest matches)");
      result.stages.push_back({spec.name, true, seconds, stage.key});
      CollectMetrics(profile, spec, stage.dir, result.metrics);
      continue;
    }
    // An interrupted attempt of the same key resumes in place (the commands resume from their own
    // state); anything else starts afresh.
    const std::string key_file = stage.dir + "/key.txt";
    const bool resume = !options.force && fs::exists(key_file) && !fs::exists(stage.dir + "/manifest.json") &&
                        ReadFileToString(key_file) == stage.key + "\n";
    if (!resume) fs::remove_all(stage.dir);
    fs::create_directories(stage.dir);
    WriteFileAtomically(key_file, stage.key + "\n");
    fs::remove(options.run_dir + "/" + spec.name + ".failed.log");

    std::vector<std::string> args;
    for (const std::string& arg : spec.command) args.push_back(Expand(arg, stage, stage_dirs));
    progress(prefix + (resume ? ": resuming: " : ": running: ") + JoinCommand("rfb", args));
    const auto start = std::chrono::steady_clock::now();
    const Spawned run = Spawn(options.executable, args, stage.dir + "/stdout.txt");
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    WriteFileAtomically(stage.dir + "/stderr.txt", run.stderr_text);
    if (run.exit_code != 0) {
      WriteFileAtomically(options.run_dir + "/" + spec.name + ".failed.log",
                          JoinCommand(options.executable, args) + "\nexit code " + std::to_string(run.exit_code) + "\n" + run.stderr_text);
      const bool interrupted = run.exit_code == 130 || run.exit_code == 128 + SIGINT || run.exit_code == 128 + SIGTERM;
      if (!interrupted) fs::remove_all(stage.dir);  // an interrupted one stays to resume
      progress(prefix + (interrupted ? ": interrupted" : ": failed with exit code " + std::to_string(run.exit_code)) +
               " (" + options.run_dir + "/" + spec.name + ".failed.log)");
      result.exit_code = interrupted ? 130 : run.exit_code;
      result.failed_stage = spec.name;
      result.failure = Tail(run.stderr_text, 5);
      return result;
    }
    const nlohmann::json manifest = {{"stage", spec.name},
                                     {"key", stage.key},
                                     {"profile", profile.path},
                                     {"command", args},
                                     {"tools", HashText(tool_hash)},
                                     {"inputs", inputs},
                                     {"needs", needs},
                                     {"outputs", HashOutputs(stage.dir)},
                                     {"seconds", seconds},
                                     {"finished", UtcNow()}};
    WriteFileAtomically(stage.dir + "/manifest.json", manifest.dump(2) + "\n");
    fs::remove(key_file);
    char took[32];
    std::snprintf(took, sizeof took, "%.1f s", seconds);
    progress(prefix + ": done in " + took);
    result.stages.push_back({spec.name, false, seconds, stage.key});
    CollectMetrics(profile, spec, stage.dir, result.metrics);
  }
  WriteRunReport(profile, options, result);
  return result;
}

}  // namespace rfb::tables
