// rfb run's stage runner (bench/tables/run_profile.h) with the real rfb: stages run once and are
// then reused; a changed input or a touched output reruns exactly the stages it affects; a
// failing stage leaves nothing half-made; bad profiles name file:line.
#include "bench/tables/run_profile.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::tables {
namespace {

namespace fs = std::filesystem;

std::string WriteProfile(const std::string& dir, const std::string& text) {
  const std::string path = dir + "/profile.toml";
  WriteFileAtomically(path, text);
  return path;
}

// The error message of LoadProfile on `text`, or "" when it loads.
std::string ProfileError(const std::string& text) {
  try {
    LoadProfile(WriteProfile(test::TempDir(), text));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

RunOptions Options(const std::string& run_dir) {
  RunOptions options;
  options.run_dir = run_dir;
  options.executable = test::CliPath();
  options.tool_files = {options.executable};
  return options;
}

std::vector<bool> Reused(const RunResult& result) {
  std::vector<bool> reused;
  for (const StageOutcome& stage : result.stages) reused.push_back(stage.reused);
  return reused;
}

TEST(RunProfile, RunsOnceThenReusesAndRerunsWhatAChangeAffects) {
  const std::string dir = test::TempDir();
  const std::string model = dir + "/g1.xml";
  fs::copy_file(test::SourcePath("data/robots/g1/g1_29dof.xml"), model);
  const Profile profile = LoadProfile(WriteProfile(dir, R"(name = "tiny"
[[stage]]
name = "corpus"
command = ["corpus", "make", "--clips", "12", "--seed", "3", "--out", "{out}"]
[stage.metrics]
clips = "out/corpus.json#/clips"
[[stage]]
name = "check"
command = ["motion", "check", "{stage:corpus}"]
report = ["stdout.txt"]
[[stage]]
name = "model"
command = ["model", "info", "{project:)" + model + R"(}"]
)"));
  ASSERT_EQ(profile.stages.size(), 3u);
  EXPECT_EQ(profile.stages[1].needs, std::vector<std::string>{"corpus"});
  const std::string run = dir + "/run";

  const RunResult first = RunProfile(profile, Options(run));
  ASSERT_EQ(first.exit_code, 0) << first.failure;
  EXPECT_EQ(Reused(first), (std::vector<bool>{false, false, false}));
  EXPECT_TRUE(fs::exists(run + "/corpus/out/new_joint_vecs"));
  EXPECT_TRUE(fs::exists(run + "/run.md"));
  EXPECT_NE(ReadFileToString(run + "/run.md").find("check: 0 errors"), std::string::npos);
  const nlohmann::json manifest = nlohmann::json::parse(ReadFileToString(run + "/check/manifest.json"));
  EXPECT_EQ(manifest["needs"]["corpus"], first.stages[0].key);
  EXPECT_TRUE(manifest["outputs"].contains("stdout.txt"));

  EXPECT_EQ(first.metrics.at("corpus.clips"), 12.0);
  const RunResult again = RunProfile(profile, Options(run));
  EXPECT_EQ(Reused(again), (std::vector<bool>{true, true, true}));
  EXPECT_EQ(again.metrics, first.metrics);  // read back from the reused outputs

  // A touched output of the corpus reruns it; the check's key depends on the corpus key only,
  // which is the same, so the check is reused.
  { std::ofstream(run + "/corpus/out/texts/000000.txt", std::ios::app) << "tampered\n"; }
  EXPECT_EQ(Reused(RunProfile(profile, Options(run))), (std::vector<bool>{false, true, true}));

  // A changed project input reruns the stage that names it.
  { std::ofstream(model, std::ios::app) << "<!-- edited -->\n"; }
  EXPECT_EQ(Reused(RunProfile(profile, Options(run))), (std::vector<bool>{true, true, false}));

  // --stages: only what is asked and what it uses; --force reruns them.
  RunOptions only = Options(run);
  only.only = {"check"};
  only.force = true;
  const RunResult forced = RunProfile(profile, only);
  ASSERT_EQ(forced.stages.size(), 2u);
  EXPECT_EQ(Reused(forced), (std::vector<bool>{false, false}));
}

TEST(RunProfile, FailedStageStopsTheRunAndLeavesOnlyItsLog) {
  const std::string dir = test::TempDir();
  const Profile profile = LoadProfile(WriteProfile(dir, R"(name = "fails"
[[stage]]
name = "corpus"
command = ["corpus", "make", "--clips", "12", "--out", "{out}"]
[[stage]]
name = "bad"
command = ["motion", "check", ")" + dir + R"(/no-such-dataset"]
[[stage]]
name = "never"
command = ["motion", "check", "{stage:corpus}"]
)"));
  const std::string run = dir + "/run";
  const RunResult result = RunProfile(profile, Options(run));
  EXPECT_EQ(result.exit_code, 2);  // motion check's exit code for bad input
  EXPECT_EQ(result.failed_stage, "bad");
  EXPECT_NE(result.failure.find("no-such-dataset"), std::string::npos) << result.failure;
  EXPECT_TRUE(fs::exists(run + "/corpus/manifest.json"));
  EXPECT_FALSE(fs::exists(run + "/bad"));
  EXPECT_TRUE(fs::exists(run + "/bad.failed.log"));
  EXPECT_FALSE(fs::exists(run + "/never"));
  EXPECT_FALSE(fs::exists(run + "/run.md"));
}

TEST(RunProfile, BadProfilesNameTheLineAndWhatWasExpected) {
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"model\"]\nreprot = [\"x\"]\n").find(":5: unknown stage key `reprot`"),
            std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"m\", \"{stage:b}\"]\n[[stage]]\nname = \"b\"\ncommand = [\"m\"]\n")
                .find(":2: stage `a`: {stage:b} is not an earlier stage"),
            std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"{outt}\"]\n").find("unknown token {outt}"), std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"{out\"]\n").find("unclosed '{'"), std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"m\"]\n[[stage]]\nname = \"a\"\ncommand = [\"m\"]\n").find(":5: stage `a` is defined twice"),
            std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = []\n").find("non-empty `command`"), std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [1]\n").find(":4: `command`: expected strings only"), std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n").find("expected at least one [[stage]]"), std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"m\"]\n[stage.metrics]\ntop3 = \"out.json\"\n")
                .find(":6: metric `top3`: expected \"FILE#/json/pointer\""),
            std::string::npos);
  EXPECT_NE(ProfileError("name = \"x\"\n[[stage]\n").find(":2: not valid TOML"), std::string::npos);
  EXPECT_EQ(ProfileError("name = \"x\"\n[[stage]]\nname = \"a\"\ncommand = [\"m\", \"--out\", \"{out}\"]\n"), "");
}

TEST(RunProfile, TheCommittedProfilesLoadAndTheCliRefusesABadOne) {
  const Profile quick = LoadProfile(test::SourcePath("data/profiles/quick.toml"));
  EXPECT_EQ(quick.name, "quick");
  EXPECT_GE(quick.stages.size(), 5u);
  // Every committed profile parses and names only project files that exist (the full profiles
  // are not run by ctest).
  int profiles = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourcePath("data/profiles"))) {
    if (entry.path().extension() != ".toml") continue;
    ++profiles;
    const Profile profile = LoadProfile(entry.path().string());
    for (const ProfileStage& stage : profile.stages)
      for (const std::string& file : stage.project_files)
        EXPECT_TRUE(std::filesystem::is_regular_file(test::SourcePath(file))) << entry.path() << ": " << stage.name << ": " << file;
  }
  EXPECT_GE(profiles, 3);  // quick, table1, table2
  const std::string dir = test::TempDir();
  const std::string bad = WriteProfile(dir, "name = \"x\"\n[[stage]]\nname = \"a\"\n");
  const test::CliResult result = test::RunCli("run " + bad + " --out " + dir + "/run");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find(bad + ":"), std::string::npos) << result.output;
}

}  // namespace
}  // namespace rfb::tables
