#include "tests/test_support.h"

#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <sys/wait.h>

namespace rfb::test {

std::string SourcePath(const std::string& relative) { return std::string(RFB_SOURCE_DIR) + "/" + relative; }

std::optional<std::string> ExternalPath(const std::string& relative) {
  const char* root = std::getenv("RFB_EXTERNAL_DATA");
  if (root == nullptr || *root == '\0') return std::nullopt;
  std::filesystem::path p = std::filesystem::path(root) / relative;
  if (!std::filesystem::exists(p)) return std::nullopt;
  return std::filesystem::absolute(p).string();
}

int CountOccurrences(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto* suite = ::testing::UnitTest::GetInstance()->current_test_suite();
  // Outside a test (a suite's SetUpTestSuite), the suite's name and the process id: ctest runs
  // the tests of one suite as concurrent processes, each setting the suite up in its own folder.
  std::string name = info    ? std::string(info->test_suite_name()) + "." + info->name()
                     : suite ? std::string(suite->name()) + ".suite." + std::to_string(::getpid())
                             : "misc." + std::to_string(::getpid());
  for (char& c : name)
    if (c == '/') c = '_';
  std::filesystem::path dir = std::filesystem::path(RFB_BINARY_DIR) / "test_tmp" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::string CliPath() {
  const char* cli = std::getenv("RFB_CLI");
  return cli ? cli : std::string(RFB_BINARY_DIR) + "/bin/rfb";
}

CliResult RunCli(const std::string& args) {
  std::string command = CliPath() + " " + args + " 2>&1";
  CliResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string RunCliAndKillWhenFileAppears(const std::string& args, const std::string& log, const std::string& file,
                                         double timeout_s) {
  const std::string command = "exec " + CliPath() + " " + args + " > " + log + " 2>&1";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  if (pid < 0) return "fork failed";
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  while (true) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return "exited " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    if (std::filesystem::exists(file)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL ? "killed" : "exited before the kill";
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return "timed out";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace rfb::test
