// rfb: the RoboForge Bench command line.
#include <cstdio>
#include <exception>
#include <map>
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
}  // namespace rfb::cli

int main(int argc, char** argv) {
  CLI::App app{"rfb: RoboForge Bench, text-guided humanoid whole-body control benchmarks"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "rfb 0.1.0");
  rfb::cli::AddRegisteredCommands(app);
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
