// rfb: the RoboForge Bench command line. Compiled twice: as `rfb` (every command without
// libtorch; it runs rfb-learn for the learned ones) and, with RFB_LEARN, as `rfb-learn` (the
// commands of bench/cli/torch/). See commands.h.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

#include "bench/cli/commands.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {
int g_exit_code = 0;
}
void SetExitCode(int code) {
  if (code > g_exit_code) g_exit_code = code;
}
int ExitCode() { return g_exit_code; }

namespace {
// Function-local so that registrars in other translation units find it constructed.
std::multimap<std::string, AddCommandsFunction>& Registry() {
  static std::multimap<std::string, AddCommandsFunction> registry;
  return registry;
}
}  // namespace

CommandRegistrar::CommandRegistrar(const char* name, AddCommandsFunction add) { Registry().emplace(name, add); }

void AddRegisteredCommands(CLI::App& app) {
  for (const auto& [name, add] : Registry()) add(app);
}

namespace {
const LearnedCommand* FindLearnedCommand(const char* name) {
  for (const LearnedCommand& command : kLearnedCommands) {
    if (std::strcmp(command.name, name) == 0) return &command;
  }
  return nullptr;
}
}  // namespace

const char* LearnedCommandDescription(const char* name) {
  if (const LearnedCommand* command = FindLearnedCommand(name)) return command->description;
  throw std::logic_error(std::string("not a learned command: ") + name);
}

#ifndef RFB_LEARN
namespace {

// Runs rfb-learn from this executable's directory with the same arguments; returns only on failure.
[[noreturn]] void RunLearnedCommand(char** argv) {
#ifdef RFB_WITH_TORCH
  const std::filesystem::path learn = std::filesystem::read_symlink("/proc/self/exe").parent_path() / "rfb-learn";
  const std::string path = learn.string();
  argv[0] = const_cast<char*>(path.c_str());
  execv(path.c_str(), argv);
  std::fprintf(stderr, "rfb: internal error: `%s` is run by %s: %s (build the rfb-learn target)\n", argv[1], path.c_str(),
               std::strerror(errno));
  std::exit(1);
#else
  std::fprintf(stderr, "rfb: error: `%s` needs a build with libtorch (cmake -DRFB_WITH_TORCH=ON)\n", argv[1]);
  std::exit(2);
#endif
}
}  // namespace
#endif
}  // namespace rfb::cli

int main(int argc, char** argv) {
#ifndef RFB_LEARN
  if (argc > 1 && rfb::cli::FindLearnedCommand(argv[1])) rfb::cli::RunLearnedCommand(argv);
#endif
  CLI::App app{"rfb: RoboForge Bench, text-guided humanoid whole-body control benchmarks", "rfb"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "rfb 0.1.0");
  rfb::cli::AddRegisteredCommands(app);
#ifndef RFB_LEARN
  // Listed in the help; running one goes to rfb-learn above.
  for (const rfb::cli::LearnedCommand& command : rfb::cli::kLearnedCommands) app.add_subcommand(command.name, command.description);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Help and version are "errors" with exit code 0 in CLI11; usage errors become 2.
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const rfb::InputError& e) {
    std::fprintf(stderr, "rfb: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfb: internal error: %s\n", e.what());
    return 1;
  }
  return rfb::cli::ExitCode();
}
