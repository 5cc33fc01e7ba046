// The committed evaluator (data/evaluator/evaluator_quick.ckpt) on a fresh synthetic corpus that
// it never saw (another seed): the Ground-Truth row, shuffled captions at chance, FID rising with
// feature noise, held-out paraphrases. The bounds are the issue's; the figures are printed.
#include <gtest/gtest.h>

#include <filesystem>

#include "bench/tables/torch/evaluator_checks.h"
#include "methods/evaluator/evaluator.h"
#include "methods/motion/corpus.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

using tables::EvaluatorChecks;
using tables::RunEvaluatorChecks;

TEST(CommittedEvaluator, PassesItsChecksOnAnUnseenCorpus) {
  const std::string checkpoint = test::SourcePath(kDefaultEvaluator);
  ASSERT_TRUE(std::filesystem::exists(checkpoint)) << checkpoint;
  const WordVectors vectors = WordVectors::Load(test::SourcePath(kDefaultWordVectors));
  Evaluator::SetThreads(1);
  const Evaluator evaluator = Evaluator::Load(checkpoint, vectors);

  const std::string dir = test::TempDir() + "/corpus";
  motion::CorpusOptions options;
  options.clips = 700;  // 105 test clips, 560 train
  options.seed = 21;    // the checkpoint was trained on seed 0
  motion::WriteCorpus(dir, options);
  motion::LoadOptions load;
  load.joints = false;
  const motion::Dataset dataset = motion::LoadHumanML3D(dir, load);

  const EvaluatorChecks checks = RunEvaluatorChecks(evaluator, dataset, "test", 0, 20);
  std::printf("%s", checks.report.c_str());
  EXPECT_GE(checks.ground_truth.top3.mean, 0.85);
  // Ground-Truth FID: the split re-cropped against its own motions cropped once, the sampling
  // floor of the protocol. Every replication redraws crops, so it has a spread, and it is far
  // below the distance between the split and the train motions.
  EXPECT_GT(checks.ground_truth.fid.ci95, 0.0);
  EXPECT_LT(checks.ground_truth.fid.mean, 0.5 * checks.fid_split_train);
  EXPECT_GT(checks.fid_floor, 0.0);
  EXPECT_NEAR(checks.shuffled_top3.mean, 3.0 / 32.0, 0.05);
  EXPECT_NEAR(checks.shuffled_top1.mean, 1.0 / 32.0, 0.03);
  EXPECT_EQ(checks.noise_fid.front(), 0.0);
  for (size_t i = 1; i < checks.noise_fid.size(); ++i) {
    EXPECT_GE(checks.noise_fid[i], checks.noise_fid[i - 1]) << "noise level " << checks.noise_levels[i];
    if (checks.noise_fid[i - 1] > 1e-6) {
      EXPECT_GT(checks.noise_fid[i], checks.noise_fid[i - 1]) << "noise level " << checks.noise_levels[i];
    }
  }
  EXPECT_GT(checks.noise_fid.back(), 10 * checks.noise_fid[checks.noise_fid.size() / 2]);  // 2 std vs 0.2 std
  EXPECT_GE(checks.paraphrased_clips, 32);
  EXPECT_LT(checks.original_top3.mean - checks.paraphrased_top3.mean, 0.1);
  EXPECT_TRUE(checks.passed);
}

}  // namespace
}  // namespace rfb::evaluator
