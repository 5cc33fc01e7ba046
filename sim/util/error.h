// Error types shared by every part of RoboForge Bench.
//
// InputError: the user's input is wrong (a file, a field, a value). Its message names the
// place ("file.xml:12: ..."), and the CLI maps it to exit code 2. Anything else that is thrown
// is an internal failure (exit code 1).
#pragma once

#include <stdexcept>
#include <string>

namespace rfb {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// "file:line: message" (line omitted when <= 0).
std::string FormatLocation(const std::string& file, int line, const std::string& message);

// Throws InputError(FormatLocation(file, line, message)).
[[noreturn]] void ThrowInputError(const std::string& file, int line, const std::string& message);

}  // namespace rfb
