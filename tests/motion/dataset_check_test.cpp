// `rfb motion check DIR` on a clean corpus, on copies with one defect each, on unreadable input
// and on the real HumanML3D sample; the progress lines of `rfb corpus make`.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <string>

#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

namespace fs = std::filesystem;

// A small corpus made once per test binary run, in the first test's temporary directory.
const std::string& CleanCorpus() {
  static const std::string dir = [] {
    const std::string d = test::TempDir() + "/corpus";
    const test::CliResult made = test::RunCli("corpus make --clips 30 --seed 5 --out " + d);
    EXPECT_EQ(made.exit_code, 0) << made.output;
    return d;
  }();
  return dir;
}

// A copy of the clean corpus to damage.
std::string CopyOfCorpus(const std::string& name) {
  const std::string dir = test::TempDir() + "/" + name;
  fs::copy(CleanCorpus(), dir, fs::copy_options::recursive);
  return dir;
}

std::string FirstId(const std::string& dir, const std::string& split = "train") {
  const std::string text = ReadFileToString(dir + "/" + split + ".txt");
  return text.substr(0, text.find('\n'));
}

bool Has(const std::string& output, const std::string& fragment) { return output.find(fragment) != std::string::npos; }

TEST(CorpusMake, ProgressShowsStageCountRateAndEta) {
  const std::string dir = test::TempDir() + "/progress";
  const test::CliResult made = test::RunCli("corpus make --clips 40 --seed 2 --out " + dir);
  ASSERT_EQ(made.exit_code, 0) << made.output;
  // Both stages report i/N with a rate and an ETA; the write stage per clip, not only 0 and N.
  EXPECT_TRUE(Has(made.output, "corpus: generate 40/40 (100%, ")) << made.output;
  EXPECT_TRUE(Has(made.output, "corpus: generate 20/40 (50%, ")) << made.output;
  EXPECT_TRUE(Has(made.output, "corpus: write 0/40 (0%, - clips/s")) << made.output;
  EXPECT_TRUE(Has(made.output, "corpus: write 20/40 (50%, ")) << made.output;
  EXPECT_TRUE(Has(made.output, "corpus: write 40/40 (100%, ")) << made.output;
  EXPECT_TRUE(Has(made.output, " clips/s, ")) << made.output;
  EXPECT_TRUE(Has(made.output, "ETA 0.0 s)")) << made.output;
}

TEST(MotionCheck, CleanCorpusPasses) {
  const test::CliResult result = test::RunCli("motion check " + CleanCorpus());
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(Has(result.output, "humanml3d skeleton (263-d features, 22 joints, 20 fps)")) << result.output;
  EXPECT_TRUE(Has(result.output, "clips: 30 (30 complete: features, joints and captions)")) << result.output;
  EXPECT_TRUE(Has(result.output, "90 captions")) << result.output;
  EXPECT_TRUE(Has(result.output, "check: 0 errors")) << result.output;
  EXPECT_TRUE(Has(result.output, "check: clips 30/30")) << result.output;  // progress on stderr
}

TEST(MotionCheck, MissingFilesAreNamed) {
  const std::string dir = CopyOfCorpus("missing");
  const std::string id = FirstId(dir);
  fs::remove(dir + "/new_joints/" + id + ".npy");
  fs::remove(dir + "/texts/" + FirstId(dir, "test") + ".txt");
  fs::remove(dir + "/val.txt");
  const test::CliResult result = test::RunCli("motion check " + dir);
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/new_joints/" + id + ".npy: missing (the clip has new_joint_vecs/" + id + ")"))
      << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/texts/" + FirstId(dir, "test") + ".txt: missing")) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/val.txt: missing split file")) << result.output;
  EXPECT_TRUE(Has(result.output, "check: 3 errors")) << result.output;
  EXPECT_TRUE(Has(result.output, "-> FAIL")) << result.output;
}

TEST(MotionCheck, BadArraysAreNamed) {
  const std::string dir = CopyOfCorpus("arrays");
  const std::string a = FirstId(dir), b = FirstId(dir, "test");
  // A NaN in one clip's features.
  NpyArray features = ReadNpy(dir + "/new_joint_vecs/" + a + ".npy");
  features.floats[100] = std::numeric_limits<double>::quiet_NaN();
  WriteNpy(dir + "/new_joint_vecs/" + a + ".npy", features);
  // Another clip's joints moved by 1 cm: no longer those its features give.
  NpyArray joints = ReadNpy(dir + "/new_joints/" + b + ".npy");
  for (double& v : joints.floats) v += 0.01;
  WriteNpy(dir + "/new_joints/" + b + ".npy", joints);
  // A third with a feature column missing.
  const std::string c = FirstId(dir, "val");
  const NpyArray wide = ReadNpy(dir + "/new_joint_vecs/" + c + ".npy");
  const RowMatrixXd narrow = MatrixFromNpy(wide).leftCols(262);
  WriteNpy(dir + "/new_joint_vecs/" + c + ".npy", NpyFromMatrix(narrow, NpyDType::kFloat32));

  const test::CliResult result = test::RunCli("motion check " + dir);
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/new_joint_vecs/" + a + ".npy: non-finite feature value")) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/new_joints/" + b + ".npy: differs from the joints recovered from")) << result.output;
  EXPECT_TRUE(Has(result.output, "by up to 0.01")) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/new_joint_vecs/" + c + ".npy: feature width 262, expected 263")) << result.output;
  EXPECT_TRUE(Has(result.output, "check: 3 errors")) << result.output;
}

TEST(MotionCheck, BadCaptionsAndSplitsAreNamed) {
  const std::string dir = CopyOfCorpus("texts");
  const std::string a = FirstId(dir), b = FirstId(dir, "test");
  WriteFileAtomically(dir + "/texts/" + a + ".txt", "a person walks forward without tokens or times\n");
  WriteFileAtomically(dir + "/texts/" + b + ".txt", "a person waves.#a/DET person/noun wave/VERB#0.0#0.0\n");
  // test.txt names a clip that does not exist and one that is also in train.
  WriteFileAtomically(dir + "/test.txt", ReadFileToString(dir + "/test.txt") + "no_such_clip\n" + a + "\n");

  const test::CliResult result = test::RunCli("motion check " + dir);
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/texts/" + a + ".txt:1: expected 'caption#word/POS")) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/texts/" + b + ".txt: caption 1: token 'person/noun' has no upper-case"))
      << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/test.txt: 1 of ")) << result.output;
  EXPECT_TRUE(Has(result.output, "ids have no clip in new_joint_vecs/ or new_joints/ (no_such_clip)")) << result.output;
  EXPECT_TRUE(Has(result.output, dir + "/test.txt: 1 ids are also in train.txt (" + a + ")")) << result.output;
  EXPECT_TRUE(Has(result.output, "check: 4 errors")) << result.output;
}

TEST(MotionCheck, UnreadableInputExitsTwo) {
  const std::string dir = test::TempDir();
  test::CliResult result = test::RunCli("motion check " + dir + "/does_not_exist");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_TRUE(Has(result.output, "expected a dataset directory")) << result.output;
  fs::create_directories(dir + "/empty/texts");
  result = test::RunCli("motion check " + dir + "/empty");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_TRUE(Has(result.output, "expected new_joint_vecs/ or new_joints/")) << result.output;
  result = test::RunCli("motion check " + CleanCorpus() + " --skeleton smpl");
  EXPECT_EQ(result.exit_code, 2) << result.output;
}

TEST(MotionCheck, RealSampleClipIsConsistentButTheSampleIsIncomplete) {
  RFB_REQUIRE_EXTERNAL(sample, "data/humanml3d_sample");
  const test::CliResult result = test::RunCli("motion check " + sample + " --max-errors 10");
  // Clip 012314's stored joints are those its features give (to 2e-7 m): no error names them.
  EXPECT_FALSE(Has(result.output, "new_joints/012314.npy")) << result.output;
  EXPECT_FALSE(Has(result.output, "new_joint_vecs/012314.npy")) << result.output;
  EXPECT_TRUE(Has(result.output, "clips: 1 (0 complete")) << result.output;
  // The sample has no captions and its split files list the whole dataset.
  EXPECT_TRUE(Has(result.output, sample + "/texts: missing directory")) << result.output;
  EXPECT_TRUE(Has(result.output, sample + "/train.txt: 23383 of 23384 ids have no clip")) << result.output;
  EXPECT_EQ(result.exit_code, 1) << result.output;
}

}  // namespace
}  // namespace rfb::motion
