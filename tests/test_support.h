// Helpers shared by the test binaries.
#pragma once

#include <gtest/gtest.h>

#include <optional>
#include <string>

namespace rfb::test {

// Root of the project's source tree (for data/ and tests/data/ files).
std::string SourcePath(const std::string& relative);

// A file under $RFB_EXTERNAL_DATA (e.g. ../shared); std::nullopt when the variable is unset
// or the file is missing. Tests use RFB_REQUIRE_EXTERNAL to skip cleanly in that case.
std::optional<std::string> ExternalPath(const std::string& relative);

// A fresh empty directory under the build tree, unique per test.
std::string TempDir();

// How many times `what` occurs in `text` (overlapping occurrences counted).
int CountOccurrences(const std::string& text, const std::string& what);

// Result of running the rfb CLI.
struct CliResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// The rfb binary built beside the tests ($RFB_CLI, set by ctest, else <build>/bin/rfb).
std::string CliPath();
// Runs `rfb <args>` (CliPath()) through the shell.
CliResult RunCli(const std::string& args);
// Starts `rfb <args>` (output to `log`), waits until `file` exists, then kills it with SIGKILL
// (no handler runs: what is on disk is what its last save left). Returns "killed", or what
// happened instead ("exited N" when it ended first, "timed out" after `timeout_s` without `file`).
std::string RunCliAndKillWhenFileAppears(const std::string& args, const std::string& log, const std::string& file,
                                         double timeout_s = 300.0);

}  // namespace rfb::test

#define RFB_REQUIRE_EXTERNAL(var, relative)                                           \
  auto var##_opt = ::rfb::test::ExternalPath(relative);                               \
  if (!var##_opt) GTEST_SKIP() << "RFB_EXTERNAL_DATA not set or lacks " << relative; \
  const std::string var = *var##_opt
