// The `rfb` CLI: each area adds its subcommands to the app in its own cmd_*.cpp file, which
// registers itself at start-up with a CommandRegistrar (the cmd_*.cpp files are compiled into the
// executable itself, so these static objects are always linked).
//
// Commands that need libtorch (bench/cli/torch/, built only when RFB_WITH_TORCH is on) go into a
// second executable, rfb-learn, beside rfb: `rfb` runs it (exec) for the commands listed in
// kLearnedCommands, so that every other command starts without loading libtorch and its ~300
// shared libraries (about 0.8 s a start).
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

struct LearnedCommand {
  const char* name;
  const char* description;  // the top-level subcommand's help line, in rfb and rfb-learn alike
};
inline constexpr LearnedCommand kLearnedCommands[] = {
    {"eval", "evaluation tables"},
    {"evaluator", "the text-motion evaluator: train, score, check"},
    {"policy", "Run externally trained TorchScript policies in Bullet or MuJoCo"},
    {"generator", "the motion generator: train the motion VAE and the latent diffusion, reconstruct, fine-tune"},
    {"generate", "text to motion with the motion generator: features, joints, latents, SVG filmstrips"},
    {"track", "the reference tracker: train with PPO, evaluate"},
};
// The description of the learned command `name`; throws std::logic_error for a name not listed.
const char* LearnedCommandDescription(const char* name);

}  // namespace rfb::cli
