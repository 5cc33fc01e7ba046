// The `rfb` CLI: each area adds its subcommands to the app in its own cmd_*.cpp file.
//
// Exit codes: 0 ok; 1 a check failed or an internal error; 2 bad input (rfb::InputError or a
// command-line error). A handler reports a failed check by calling SetExitCode(1).
#pragma once

#include <CLI/CLI.hpp>

namespace rfb::cli {

void SetExitCode(int code);
int ExitCode();

void AddModelCommands(CLI::App& app);  // rfb model info|check
void AddSimCommands(CLI::App& app);    // rfb sim parity|mjcf
void AddMotionCommands(CLI::App& app); // rfb motion import-bvh, rfb corpus make

}  // namespace rfb::cli
