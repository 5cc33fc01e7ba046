// rfb generator train-vae / reconstruct: the reconstructed split is a HumanML3D-layout dataset
// that `rfb eval gen` scores; bad input exits 2. A tiny VAE on a small corpus.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "methods/motion/corpus.h"
#include "methods/motion/dataset.h"
#include "tests/test_support.h"

namespace rfb::generator {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(GeneratorCli, ReconstructWritesADatasetThatEvalGenScores) {
  const std::string dir = test::TempDir();
  motion::CorpusOptions options;
  options.clips = 300;  // 45 test clips: R-Precision's batches of 32 fit
  options.seed = 11;
  motion::WriteCorpus(dir + "/corpus", options);

  const std::string tiny = " --model-dim 32 --layers 1 --heads 2 --ff-dim 64 --latent-dim 8 --window 32 --batch 16 --lr 1e-3";
  test::CliResult result =
      test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir + "/vae.ckpt --epochs 1 --seed 3" + tiny);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("motion VAE trained: 1 epochs"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("ETA"), std::string::npos) << result.output;

  result = test::RunCli("generator reconstruct --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --out " + dir + "/recon");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("reconstruction MPJPE"), std::string::npos) << result.output;

  motion::LoadOptions load;
  const motion::Dataset real = motion::LoadHumanML3D(dir + "/corpus", load);
  const motion::Dataset recon = motion::LoadHumanML3D(dir + "/recon", load);
  ASSERT_EQ(recon.clips.size(), real.splits.at("test").size());
  for (const motion::MotionClip& clip : recon.clips) {
    const motion::MotionClip* source = real.Find(clip.id);
    ASSERT_NE(source, nullptr) << clip.id;
    EXPECT_EQ(clip.features.rows(), source->features.rows() / 4 * 4) << clip.id;
    EXPECT_EQ(clip.joints.rows(), clip.features.rows());
    ASSERT_EQ(clip.captions.size(), 1u);
    EXPECT_EQ(clip.captions.front().text, source->captions.front().text);
  }
  // No staging directory left behind.
  for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".stage"), std::string::npos);

  result = test::RunCli("eval gen --dataset " + dir + "/corpus --motions " + dir + "/recon --out " + dir + "/table --replications 2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(ReadText(dir + "/table/table1.json").find("recon"), std::string::npos);

  // An existing output directory is not replaced without --overwrite.
  result = test::RunCli("generator reconstruct --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --out " + dir + "/recon");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("--overwrite"), std::string::npos) << result.output;
}

TEST(GeneratorCli, BadInputExitsTwo) {
  const std::string dir = test::TempDir();
  motion::CorpusOptions options;
  options.clips = 40;
  options.seed = 12;
  motion::WriteCorpus(dir + "/corpus", options);
  test::CliResult result = test::RunCli("generator reconstruct --vae " + dir + "/missing.ckpt --dataset " + dir + "/corpus --out " + dir + "/r");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("missing.ckpt"), std::string::npos) << result.output;
  result = test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir + "/v.ckpt --window 30");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("--window"), std::string::npos) << result.output;
  result = test::RunCli("generator train-vae --dataset " + dir + "/nowhere --out " + dir + "/v.ckpt");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  result = test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir + "/v.ckpt --epochs 0");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/r"));
}

}  // namespace
}  // namespace rfb::generator
