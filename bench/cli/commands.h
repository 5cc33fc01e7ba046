// The `rfb` CLI: each area adds its subcommands to the app in its own cmd_*.cpp file, which
// registers itself at start-up with a CommandRegistrar (bench/cli/*.cpp are compiled into the rfb
// executable itself, so these static objects are always linked). Commands that need libtorch live
// in bench/cli/torch/, compiled only when RFB_WITH_TORCH is on.
//
// Exit codes: 0 ok; 1 a check failed or an internal error; 2 bad input (rfb::InputError or a
// command-line error). A handler reports a failed check by calling SetExitCode(1).
#pragma once

#include <CLI/CLI.hpp>

namespace rfb::cli {

void SetExitCode(int code);
int ExitCode();

using AddCommandsFunction = void (*)(CLI::App& app);

// Registers `add` to be called on the app before parsing. Subcommands appear in the help in
// registration order, so `name` (the top-level subcommand) is used to sort them.
struct CommandRegistrar {
  CommandRegistrar(const char* name, AddCommandsFunction add);
};

void AddRegisteredCommands(CLI::App& app);

}  // namespace rfb::cli
