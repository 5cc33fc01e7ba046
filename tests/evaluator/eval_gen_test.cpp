// rfb eval gen on the test split of a small corpus, with the committed evaluator: its protocol
// (FID against the split's own motions for every row, redrawn crops, ties at chance, draw r mod
// R of --motions/draws/ in replication r, several --motions rows in one table), and
// MultiModality from repeated generations in --motions/multimodal/<id>/<k>.npy.
// For MultiModality The "generated" motions are the test split's real ones,
// their repeats noisy copies (feature noise in units of the feature std, a seed per copy):
// identical copies score 0, and the score grows with the noise. Too few repeats or captions is
// an InputError (exit code 2) naming multimodal/.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/tables/generation_table.h"
#include "bench/tables/torch/evaluator_checks.h"
#include "methods/motion/corpus.h"
#include "methods/motion/dataset.h"
#include "methods/motion/npy.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

using tables::AddFeatureNoise;

namespace fs = std::filesystem;

constexpr int kTexts = 10;    // --mm-texts for the small set
constexpr int kSamples = 20;  // --mm-samples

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
  tables::GenerationTableRow EvalGen(const std::string& motions) { return EvalGenTable(motions).rows.back(); }

  tables::GenerationTable EvalGenTable(const std::string& motions) {
    const std::string out = motions + "_out";
    const test::CliResult result = test::RunCli("eval gen --dataset " + dir_ + "/corpus --motions " + motions +
                                                " --out " + out + " --replications 5 --mm-texts " +
                                                std::to_string(kTexts) + " --mm-samples " + std::to_string(kSamples));
    EXPECT_EQ(result.exit_code, 0) << result.output;
    std::printf("%s", result.output.c_str());
    const tables::GenerationTable table = tables::GenerationTableFromJsonText(ReadText(out + "/table1.json"));
    EXPECT_EQ(table.rows.size(), 2u);
    EXPECT_FALSE(table.rows.front().metrics.multimodality.has_value());  // Ground-Truth has no repeats
    return table;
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
    // One draw of the generations (the repeats are MultiModality's only): crops are redrawn.
    EXPECT_EQ(row.metrics.protocol.redrawn, "crops of the generated motions");
    EXPECT_EQ(row.metrics.protocol.generation_draws, 1);
    scores.push_back(row.metrics.multimodality->mean);
    ASSERT_TRUE(std::isfinite(scores.back()));
    std::printf("noise %.2f std: MultiModality %.4f ± %.4f\n", sigmas[i], scores.back(),
                row.metrics.multimodality->ci95);
  }
  // Identical repeats: 0 up to float round-off (an optimised BLAS may round a row differently at
  // another position of a batch: ~1e-6 here), far below what noise of 0.1 std gives.
  EXPECT_LT(scores[0], 1e-4);
  EXPECT_GT(scores[1], 100 * scores[0] + 1e-3);
  EXPECT_GT(scores[2], scores[1]);
}

TEST_F(EvalGenMultiModality, OneMotionForEveryCaptionScoresChanceAndBothFidsHaveASpread) {
  // A "generator" that emits the first test clip for every caption: R-Precision at chance (1/32
  // per replication; ties are no hits), far below the Ground-Truth row; FID against the same
  // reference as the Ground-Truth row, far above it; both FIDs with a spread over replications
  // (fresh crops), and the protocol of each row recorded.
  const std::string motions = dir_ + "/one_motion";
  fs::create_directories(motions + "/new_joint_vecs");
  const std::vector<std::string>& ids = dataset_.splits.at("test");
  for (const std::string& id : ids) WriteFeatures(motions + "/new_joint_vecs/" + id + ".npy", dataset_.Find(ids.front())->features);
  const tables::GenerationTable table = EvalGenTable(motions);
  const tables::GenerationMetrics& gt = table.rows.front().metrics;
  const tables::GenerationMetrics& one = table.rows.back().metrics;
  std::printf("Ground-Truth top1 %.3f FID %.4f ± %.4f; one motion top1 %.3f ± %.3f FID %.3f ± %.3f\n", gt.top1.mean, gt.fid.mean,
              gt.fid.ci95, one.top1.mean, one.top1.ci95, one.fid.mean, one.fid.ci95);
  EXPECT_GT(gt.top1.mean, 0.5);
  EXPECT_LT(one.top1.mean, 1.0 / 32.0 + 0.06);  // 32 pairs x 5 replications: sd of the mean 0.014
  EXPECT_LT(one.top3.mean, 3.0 / 32.0 + 0.1);
  EXPECT_GT(gt.fid.ci95, 0.0);
  EXPECT_GT(one.fid.ci95, 0.0);
  EXPECT_GT(one.fid.mean, 10.0 * gt.fid.mean);
  EXPECT_EQ(gt.protocol.fid_reference_samples, one.protocol.fid_reference_samples);
  EXPECT_EQ(gt.protocol.replications, 5);
  EXPECT_EQ(one.protocol.samples, static_cast<int>(ids.size()));
  EXPECT_EQ(one.protocol.r_precision_pairs, 32);
  EXPECT_EQ(one.protocol.diversity_pairs, static_cast<int>(ids.size()) - 1);  // a 45-clip split: fewer than 300
  const std::string markdown = ReadText(motions + "_out/table1.md");
  EXPECT_NE(markdown.find("one_motion †"), std::string::npos) << markdown;
  EXPECT_NE(markdown.find("Diversity over 44 pairs (protocol: 300)"), std::string::npos) << markdown;
  EXPECT_NE(markdown.find("5 replications (protocol: 20)"), std::string::npos) << markdown;
}

TEST_F(EvalGenMultiModality, ReplicationRScoresDrawRModRAndRowsShareOneTable) {
  // "two draws": draw 0 the real motions, draws/1 the first test clip for every caption, so its
  // second replication is at chance; "real": draw 0 alone. Both rows in one table.
  const std::vector<std::string>& ids = dataset_.splits.at("test");
  const std::string two = dir_ + "/two_draws", real = dir_ + "/real";
  WriteMotions(two, dataset_, 0.0, 0, 0);
  WriteMotions(real, dataset_, 0.0, 0, 0);
  fs::create_directories(two + "/draws/1/new_joint_vecs");
  for (const std::string& id : ids) WriteFeatures(two + "/draws/1/new_joint_vecs/" + id + ".npy", dataset_.Find(ids.front())->features);
  const std::string base = "eval gen --dataset " + dir_ + "/corpus --out " + dir_ + "/table --replications 2 --motions " + two +
                           " --name \"two draws\" --motions " + real + " --name real";
  const test::CliResult result = test::RunCli(base);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const tables::GenerationTable table = tables::GenerationTableFromJsonText(ReadText(dir_ + "/table/table1.json"));
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.rows[0].method, "Ground-Truth");
  EXPECT_EQ(table.rows[1].method, "two draws");
  EXPECT_EQ(table.rows[2].method, "real");
  const tables::GenerationMetrics& drawn = table.rows[1].metrics;
  const tables::GenerationMetrics& one = table.rows[2].metrics;
  std::printf("top1: two draws %.3f, real %.3f\n", drawn.top1.mean, one.top1.mean);
  EXPECT_EQ(drawn.protocol.generation_draws, 2);
  EXPECT_EQ(drawn.protocol.redrawn, "generations (draw r mod 2), crops");
  EXPECT_EQ(one.protocol.generation_draws, 1);
  EXPECT_EQ(table.rows[0].metrics.protocol.generation_draws, 0);  // real motions
  // Replication 1 of "two draws" scores the one motion at chance: its mean falls by about half.
  EXPECT_LT(drawn.top1.mean, one.top1.mean - 0.2);
  EXPECT_GT(drawn.fid.mean, 5.0 * one.fid.mean);
  EXPECT_NE(ReadText(dir_ + "/table/table1.md").find("Diversity 44 pairs; 2 generations per caption."), std::string::npos);

  // A draw without every id of draw 0 is an input error naming it; a --name too many as well.
  fs::remove(two + "/draws/1/new_joint_vecs/" + ids.back() + ".npy");
  test::CliResult bad = test::RunCli(base);
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("draws/1"), std::string::npos) << bad.output;
  bad = test::RunCli("eval gen --dataset " + dir_ + "/corpus --out " + dir_ + "/t2 --motions " + real + " --name a --name b");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--name"), std::string::npos) << bad.output;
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
