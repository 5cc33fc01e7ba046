// rfb eval gen's MultiModality: repeated generations in --motions/multimodal/<id>/<k>.npy,
// embedded by the committed evaluator. The "generated" motions are the test split's real ones,
// their repeats noisy copies (feature noise in units of the feature std, a seed per copy):
// identical copies score 0, and the score grows with the noise. Too few repeats or captions is
// an InputError (exit code 2) naming multimodal/.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/tables/generation_table.h"
#include "methods/evaluator/evaluation.h"
#include "methods/motion/corpus.h"
#include "methods/motion/dataset.h"
#include "methods/motion/npy.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

namespace fs = std::filesystem;

constexpr int kTexts = 10;    // --mm-texts for the small set
constexpr int kSamples = 20;  // --mm-samples (10 disjoint pairs need 20)

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteFeatures(const std::string& path, const motion::Features& features) {
  motion::WriteNpy(path, motion::NpyFromMatrix(features, motion::NpyDType::kFloat32));
}

// A --motions directory: the test split's real features as the generated motions, and for the
// first `texts` ids `samples` noisy copies each in multimodal/<id>/.
void WriteMotions(const std::string& dir, const motion::Dataset& dataset, double sigma, int texts, int samples) {
  fs::create_directories(dir + "/new_joint_vecs");
  const std::vector<std::string>& ids = dataset.splits.at("test");
  for (size_t i = 0; i < ids.size(); ++i) {
    const motion::MotionClip* clip = dataset.Find(ids[i]);
    WriteFeatures(dir + "/new_joint_vecs/" + ids[i] + ".npy", clip->features);
    if (static_cast<int>(i) >= texts) continue;
    fs::create_directories(dir + "/multimodal/" + ids[i]);
    for (int k = 0; k < samples; ++k) {
      const motion::Features copy =
          AddFeatureNoise(clip->features, dataset.std, sigma, 1000 * i + static_cast<std::uint64_t>(k));
      WriteFeatures(dir + "/multimodal/" + ids[i] + "/" + std::to_string(k) + ".npy", copy);
    }
  }
}

class EvalGenMultiModality : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir();
    motion::CorpusOptions options;
    options.clips = 300;  // 45 test clips: R-Precision's batches of 32 fit
    options.seed = 23;
    motion::WriteCorpus(dir_ + "/corpus", options);
    motion::LoadOptions load;
    load.joints = false;
    dataset_ = motion::LoadHumanML3D(dir_ + "/corpus", load);
  }

  // Runs rfb eval gen on `motions` with the small MultiModality setting; the method's row.
  tables::GenerationTableRow EvalGen(const std::string& motions) {
    const std::string out = motions + "_out";
    const test::CliResult result = test::RunCli("eval gen --dataset " + dir_ + "/corpus --motions " + motions +
                                                " --out " + out + " --replications 5 --mm-texts " +
                                                std::to_string(kTexts) + " --mm-samples " + std::to_string(kSamples));
    EXPECT_EQ(result.exit_code, 0) << result.output;
    std::printf("%s", result.output.c_str());
    const tables::GenerationTable table = tables::GenerationTableFromJsonText(ReadText(out + "/table1.json"));
    EXPECT_EQ(table.rows.size(), 2u);
    EXPECT_FALSE(table.rows.front().metrics.multimodality.has_value());  // Ground-Truth has no repeats
    return table.rows.back();
  }

  std::string dir_;
  motion::Dataset dataset_;
};

TEST_F(EvalGenMultiModality, ZeroForIdenticalRepeatsAndGrowsWithNoise) {
  std::vector<double> sigmas = {0.0, 0.1, 0.5};
  std::vector<double> scores;
  for (size_t i = 0; i < sigmas.size(); ++i) {
    const std::string motions = dir_ + "/motions_" + std::to_string(i);
    WriteMotions(motions, dataset_, sigmas[i], kTexts, kSamples);
    const tables::GenerationTableRow row = EvalGen(motions);
    ASSERT_TRUE(row.metrics.multimodality.has_value());
    scores.push_back(row.metrics.multimodality->mean);
    ASSERT_TRUE(std::isfinite(scores.back()));
    std::printf("noise %.2f std: MultiModality %.4f ± %.4f\n", sigmas[i], scores.back(),
                row.metrics.multimodality->ci95);
  }
  // Identical repeats: identical embeddings up to float32 rounding, which depends on the batch a
  // motion is padded into (EvaluatorTraining.EncodingDoesNotDependOnTheBatch: < 1e-4).
  EXPECT_NEAR(scores[0], 0.0, 1e-4);
  EXPECT_GT(scores[1], 1e-3);
  EXPECT_GT(scores[2], scores[1]);
}

TEST_F(EvalGenMultiModality, NoMultimodalDirectoryLeavesTheColumnOut) {
  const std::string motions = dir_ + "/motions";
  WriteMotions(motions, dataset_, 0.1, 0, 0);
  const tables::GenerationTableRow row = EvalGen(motions);
  EXPECT_FALSE(row.metrics.multimodality.has_value());
}

TEST_F(EvalGenMultiModality, TooFewRepeatsOrCaptionsIsExitCode2) {
  const std::string motions = dir_ + "/motions";
  WriteMotions(motions, dataset_, 0.1, kTexts, kSamples - 1);
  const std::string base =
      "eval gen --dataset " + dir_ + "/corpus --motions " + motions + " --out " + dir_ + "/out --replications 2";

  // 19 repeats per caption where 20 are asked for.
  test::CliResult result =
      test::RunCli(base + " --mm-texts " + std::to_string(kTexts) + " --mm-samples " + std::to_string(kSamples));
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("multimodal/"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("found " + std::to_string(kSamples - 1)), std::string::npos) << result.output;

  // 10 captions where the default 100 are asked for.
  result = test::RunCli(base + " --mm-samples " + std::to_string(kSamples - 1) + " --mm-pairs 9");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("needs 100 captions"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("found " + std::to_string(kTexts)), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(dir_ + "/out/table1.json"));
}

}  // namespace
}  // namespace rfb::evaluator
