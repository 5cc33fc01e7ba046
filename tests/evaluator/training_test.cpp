// Training the evaluator: same seed -> identical weights, an interrupted run resumes to the same
// weights, rate drops resume but never rewrite trained epochs, encoding does not depend on the batch, the checkpoint refuses other word vectors.
// Tiny networks on a tiny corpus so that each test takes seconds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "bench/tables/torch/evaluator_checks.h"
#include "methods/evaluator/evaluator.h"
#include "methods/motion/corpus.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

const WordVectors& Vectors() {
  static const WordVectors vectors = WordVectors::Load(test::SourcePath(kDefaultWordVectors));
  return vectors;
}

// 80 clips: 64 train (192 caption pairs, 6 batches of 32), 12 test.
const motion::Dataset& TinyCorpus() {
  static const motion::Dataset dataset = [] {
    const std::string dir = std::string(RFB_BINARY_DIR) + "/test_tmp/evaluator_tiny_corpus." + std::to_string(::getpid());  // per process: ctest runs tests concurrently
    motion::CorpusOptions options;
    options.clips = 80;
    options.seed = 5;
    motion::WriteCorpus(dir, options, /*overwrite=*/true);
    motion::LoadOptions load;
    load.joints = false;
    return motion::LoadHumanML3D(dir, load);
  }();
  return dataset;
}

EvaluatorConfig Tiny() { return {8, 16, 16, 16}; }

TrainOptions TinyOptions(std::uint64_t seed) {
  TrainOptions options;
  options.epochs = 2;
  options.seed = seed;
  return options;
}

// Embeddings of a few test captions and motions.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> Probe(const Evaluator& evaluator) {
  std::vector<const motion::Features*> motions;
  std::vector<const std::vector<motion::CaptionToken>*> texts;
  for (const std::string& id : TinyCorpus().splits.at("test")) {
    const motion::MotionClip* clip = TinyCorpus().Find(id);
    motions.push_back(&clip->features);
    texts.push_back(&clip->captions.front().tokens);
  }
  return {evaluator.EncodeMotions(motions), evaluator.EncodeTexts(texts)};
}

TEST(EvaluatorTraining, SameSeedSameWeightsOtherSeedOtherWeights) {
  const std::string dir = test::TempDir();
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), TinyOptions(3), dir + "/a.ckpt");
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), TinyOptions(3), dir + "/b.ckpt");
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), TinyOptions(4), dir + "/c.ckpt");
  const auto a = Probe(Evaluator::Load(dir + "/a.ckpt", Vectors()));
  const auto b = Probe(Evaluator::Load(dir + "/b.ckpt", Vectors()));
  const auto c = Probe(Evaluator::Load(dir + "/c.ckpt", Vectors()));
  EXPECT_EQ(a.first.cols(), kEmbeddingDim);
  EXPECT_TRUE(a.first == b.first && a.second == b.second) << "same seed, different embeddings";
  EXPECT_GT((a.first - c.first).norm(), 1e-3);
}

TEST(EvaluatorTraining, InterruptedRunResumesToTheSameWeights) {
  const std::string dir = test::TempDir();
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), TinyOptions(7), dir + "/straight.ckpt");

  std::atomic<bool> stop{false};
  TrainOptions options = TinyOptions(7);
  options.stop = &stop;
  options.progress_every = 1;
  options.progress = [&](int epoch, int, int batch, int, double, double) {
    if (epoch == 1 && batch == 3) stop = true;  // mid-epoch: the state holds epoch and batch
  };
  const TrainSummary first = Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), options, dir + "/resumed.ckpt");
  EXPECT_TRUE(first.stopped);
  EXPECT_TRUE(std::filesystem::exists(dir + "/resumed.ckpt.state"));
  stop = false;
  options.progress = nullptr;
  const TrainSummary second = Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), options, dir + "/resumed.ckpt");
  EXPECT_FALSE(second.stopped);
  EXPECT_EQ(second.resumed_epoch, 0);
  EXPECT_EQ(second.resumed_batch, 3);
  const auto a = Probe(Evaluator::Load(dir + "/straight.ckpt", Vectors()));
  const auto b = Probe(Evaluator::Load(dir + "/resumed.ckpt", Vectors()));
  EXPECT_TRUE(a.first == b.first && a.second == b.second) << "resumed run differs from the uninterrupted one by "
                                                          << (a.first - b.first).norm();
  // A state of another run is refused rather than silently mixed in.
  TrainOptions other = TinyOptions(8);
  EXPECT_THROW(Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), other, dir + "/resumed.ckpt"), InputError);
}

// The step schedule: a drop changes the weights; a run resumed with a drop still to come equals
// the straight run under that schedule; a schedule that rewrites a trained epoch's rate is refused.
TEST(EvaluatorTraining, RateDropsAreResumableButNeverRewriteTrainedEpochs) {
  const std::string dir = test::TempDir();
  TrainOptions dropped = TinyOptions(9);
  dropped.epochs = 3;
  dropped.lr_drop_epochs = {2};
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), dropped, dir + "/straight.ckpt");
  TrainOptions constant = dropped;
  constant.lr_drop_epochs.clear();
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), constant, dir + "/constant.ckpt");

  // Two epochs at the constant rate, then on to three with the drop after epoch two.
  TrainOptions first = constant;
  first.epochs = 2;
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), first, dir + "/resumed.ckpt");
  TrainOptions rewrite = dropped;
  rewrite.lr_drop_epochs = {1};  // epoch 2 was trained at the full rate
  EXPECT_THROW(Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), rewrite, dir + "/resumed.ckpt"), InputError);
  const TrainSummary resumed = Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), dropped, dir + "/resumed.ckpt");
  EXPECT_EQ(resumed.resumed_epoch, 2);

  const auto straight = Probe(Evaluator::Load(dir + "/straight.ckpt", Vectors()));
  const auto again = Probe(Evaluator::Load(dir + "/resumed.ckpt", Vectors()));
  const auto undropped = Probe(Evaluator::Load(dir + "/constant.ckpt", Vectors()));
  EXPECT_TRUE(straight.first == again.first && straight.second == again.second)
      << "resumed run differs from the straight one by " << (straight.first - again.first).norm();
  EXPECT_GT((straight.first - undropped.first).norm(), 1e-4) << "the drop changed nothing";
}

TEST(EvaluatorTraining, EncodingDoesNotDependOnTheBatch) {
  const std::string dir = test::TempDir();
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), TinyOptions(1), dir + "/e.ckpt");
  const Evaluator evaluator = Evaluator::Load(dir + "/e.ckpt", Vectors());
  std::vector<const motion::Features*> motions;
  for (const std::string& id : TinyCorpus().splits.at("test")) motions.push_back(&TinyCorpus().Find(id)->features);
  const Eigen::MatrixXd together = evaluator.EncodeMotions(motions, 64);
  const Eigen::MatrixXd alone = evaluator.EncodeMotions(motions, 1);
  EXPECT_LT((together - alone).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(EvaluatorTraining, CheckpointRefusesOtherWordVectors) {
  const std::string dir = test::TempDir();
  Evaluator::Train(TinyCorpus(), Vectors(), Tiny(), TinyOptions(1), dir + "/w.ckpt");
  const WordVectors other = WordVectors::FromMap(100, {{"walk", std::vector<float>(100, 1.0f)}});
  EXPECT_THROW(Evaluator::Load(dir + "/w.ckpt", other), InputError);
  EXPECT_THROW(Evaluator::Load(dir + "/missing.ckpt", Vectors()), InputError);
}

}  // namespace
}  // namespace rfb::evaluator
