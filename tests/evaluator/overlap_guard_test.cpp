// The train/test overlap guard: a checkpoint records a content hash of every clip it trained on;
// `rfb evaluator score` / `check` / `rfb eval gen` refuse (exit 2) a scored set that shares clips
// with it, naming how many and one id, unless --allow-overlap, which the table then records. An
// evaluator without the record (a TorchScript module) is refused alike. Tiny networks, seconds.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "bench/tables/generation_table.h"
#include "methods/evaluator/evaluator.h"
#include "methods/evaluator/training_record.h"
#include "methods/motion/corpus.h"
#include "methods/motion/npy.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

const WordVectors& Vectors() {
  static const WordVectors vectors = WordVectors::Load(test::SourcePath(kDefaultWordVectors));
  return vectors;
}

motion::Dataset WriteAndLoad(const std::string& dir, int clips, std::uint64_t seed) {
  motion::CorpusOptions options;
  options.clips = clips;
  options.seed = seed;
  motion::WriteCorpus(dir, options, /*overwrite=*/true);
  motion::LoadOptions load;
  load.joints = false;
  return motion::LoadHumanML3D(dir, load);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// One tiny evaluator trained on an 80-clip corpus of seed 5 (64 train clips), shared by the tests.
class OverlapGuard : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::TempDir());
    train_ = new motion::Dataset(WriteAndLoad(*dir_ + "/train_corpus", 80, 5));
    TrainOptions options;
    options.epochs = 1;
    Evaluator::Train(*train_, Vectors(), {8, 16, 16, 16}, options, *dir_ + "/tiny.ckpt");
  }
  static void TearDownTestSuite() {
    delete train_;
    delete dir_;
  }
  static std::string* dir_;
  static motion::Dataset* train_;
};
std::string* OverlapGuard::dir_ = nullptr;
motion::Dataset* OverlapGuard::train_ = nullptr;

TEST(ClipContentHash, DependsOnTheValuesAndTheShapeOnly) {
  motion::Features a = motion::Features::Random(40, 263);
  motion::Features b = a;
  EXPECT_EQ(ClipContentHash(a), ClipContentHash(b));
  b(17, 100) += 1e-3;
  EXPECT_NE(ClipContentHash(a), ClipContentHash(b));
  EXPECT_NE(ClipContentHash(a), ClipContentHash(a.topRows(39)));
  // A float32 round trip (as new_joint_vecs/*.npy stores clips) keeps the hash.
  const motion::Features rounded = a.cast<float>().cast<double>();
  EXPECT_EQ(ClipContentHash(rounded), ClipContentHash(rounded.cast<float>().cast<double>()));
}

TEST_F(OverlapGuard, TheCheckpointRecordsItsTrainingClips) {
  const Evaluator evaluator = Evaluator::Load(*dir_ + "/tiny.ckpt", Vectors());
  ASSERT_TRUE(evaluator.training_clips().has_value());
  EXPECT_EQ(*evaluator.training_clips(), ClipContentHashes(*train_, train_->splits.at("train")));
  EXPECT_EQ(evaluator.training_clips()->size(), train_->splits.at("train").size());
  // Its own test split is clean; its train split is all overlap.
  const TrainingOverlap test = FindTrainingOverlap(evaluator, *train_, "test");
  EXPECT_TRUE(test.known);
  EXPECT_EQ(test.overlapping, 0);
  const TrainingOverlap train = FindTrainingOverlap(evaluator, *train_, "train");
  EXPECT_EQ(train.overlapping, static_cast<int>(train_->splits.at("train").size()));
}

// Trained on several datasets, the record holds the train clips of all of them; each one's test
// split stays clean, and a dataset of other features is an InputError.
TEST_F(OverlapGuard, SeveralDatasetsAreAllRecorded) {
  const motion::Dataset second = WriteAndLoad(*dir_ + "/second", 60, 8);
  TrainOptions options;
  options.epochs = 1;
  Evaluator::Train({train_, &second}, Vectors(), {8, 16, 16, 16}, options, *dir_ + "/two.ckpt");
  const Evaluator evaluator = Evaluator::Load(*dir_ + "/two.ckpt", Vectors());
  std::vector<std::uint64_t> both = ClipContentHashes(*train_, train_->splits.at("train"));
  const std::vector<std::uint64_t> more = ClipContentHashes(second, second.splits.at("train"));
  both.insert(both.end(), more.begin(), more.end());
  std::sort(both.begin(), both.end());
  ASSERT_TRUE(evaluator.training_clips().has_value());
  EXPECT_EQ(*evaluator.training_clips(), both);
  EXPECT_EQ(evaluator.mean(), train_->mean);  // normalised with the first dataset's statistics
  EXPECT_EQ(FindTrainingOverlap(evaluator, second, "test").overlapping, 0);
  EXPECT_EQ(FindTrainingOverlap(evaluator, second, "train").overlapping, static_cast<int>(second.splits.at("train").size()));
}

// The quick profile's old leak: a smaller corpus of the same seed has the same clips under the
// same ids, so its test split holds clips of the bigger corpus's train split.
TEST_F(OverlapGuard, FindsTheClipsASameSeedCorpusShares) {
  const motion::Dataset other = WriteAndLoad(*dir_ + "/same_seed", 200, 5);
  const std::set<std::string> trained(train_->splits.at("train").begin(), train_->splits.at("train").end());
  int expected = 0;
  for (const std::string& id : other.splits.at("test")) expected += trained.count(id) ? 1 : 0;
  ASSERT_GT(expected, 0) << "the fixture should leak";
  const Evaluator evaluator = Evaluator::Load(*dir_ + "/tiny.ckpt", Vectors());
  const TrainingOverlap overlap = FindTrainingOverlap(evaluator, other, "test");
  EXPECT_EQ(overlap.overlapping, expected);
  EXPECT_TRUE(trained.count(overlap.example_id)) << overlap.example_id;
  EXPECT_THROW(GuardTrainingOverlap(evaluator, other, "test", false), InputError);
  EXPECT_NE(GuardTrainingOverlap(evaluator, other, "test", true), "");
  // Another seed shares nothing.
  const motion::Dataset fresh = WriteAndLoad(*dir_ + "/other_seed", 80, 6);
  EXPECT_EQ(FindTrainingOverlap(evaluator, fresh, "test").overlapping, 0);
  EXPECT_EQ(GuardTrainingOverlap(evaluator, fresh, "test", false), "");
}

TEST_F(OverlapGuard, ScoreRefusesALeakedSplitAndAllowOverlapIsRecorded) {
  const std::string base = "evaluator score --evaluator " + *dir_ + "/tiny.ckpt --dataset " + *dir_ + "/train_corpus --split train";
  const test::CliResult refused = test::RunCli(base + " --replications 2");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  const std::string count = std::to_string(train_->splits.at("train").size());
  EXPECT_NE(refused.output.find(count + " of the " + count + " scored clips"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("train.txt"), std::string::npos) << refused.output;

  const std::string out = *dir_ + "/allowed";
  const test::CliResult allowed = test::RunCli(base + " --replications 2 --allow-overlap --out " + out);
  ASSERT_EQ(allowed.exit_code, 0) << allowed.output;
  const tables::GenerationTable table = tables::GenerationTableFromJsonText(ReadText(out + "/ground_truth.json"));
  ASSERT_EQ(table.notes.size(), 1u);
  EXPECT_NE(table.notes[0].find("--allow-overlap"), std::string::npos) << table.notes[0];
  EXPECT_NE(table.notes[0].find(count + " of the " + count), std::string::npos) << table.notes[0];
  EXPECT_NE(ReadText(out + "/ground_truth.md").find("Note: --allow-overlap"), std::string::npos);

  const test::CliResult check = test::RunCli("evaluator check --evaluator " + *dir_ + "/tiny.ckpt --dataset " + *dir_ +
                                             "/train_corpus --split train --replications 2");
  EXPECT_EQ(check.exit_code, 2) << check.output;
}

TEST_F(OverlapGuard, EvalGenRefusesALeakedTestSplit) {
  // The test split of a 200-clip corpus of the training seed, "generated" as its own features.
  const std::string corpus = *dir_ + "/gen_corpus";
  const motion::Dataset dataset = WriteAndLoad(corpus, 200, 5);
  const std::string motions = *dir_ + "/gen_motions";
  std::filesystem::create_directories(motions + "/new_joint_vecs");
  for (const std::string& id : dataset.splits.at("test")) {
    motion::WriteNpy(motions + "/new_joint_vecs/" + id + ".npy",
                     motion::NpyFromMatrix(dataset.Find(id)->features, motion::NpyDType::kFloat32));
  }
  const std::string base = "eval gen --evaluator " + *dir_ + "/tiny.ckpt --dataset " + corpus + " --motions " + motions +
                           " --replications 2 --out " + *dir_ + "/gen_out";
  const test::CliResult refused = test::RunCli(base);
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("are clips the evaluator was trained on"), std::string::npos) << refused.output;
  EXPECT_FALSE(std::filesystem::exists(*dir_ + "/gen_out/table1.json"));
}

TEST(OverlapGuardUnknown, AnEvaluatorWithoutTheRecordIsRefusedUnlessAllowed) {
  const std::string dir = test::TempDir();
  torch::jit::Module module("NoRecord");
  module.register_buffer("mean", torch::zeros({259}));
  module.register_buffer("std", torch::ones({259}));
  module.define(R"JIT(
def encode_motion(self, motion, lengths):
    return motion.sum(1)

def encode_text(self, word_vectors, pos_one_hot, lengths):
    return word_vectors.sum(1)
)JIT");
  module.save(dir + "/m.pt");
  const Evaluator evaluator = Evaluator::Load(dir + "/m.pt", Vectors());
  EXPECT_FALSE(evaluator.training_clips().has_value());
  const motion::Dataset dataset = WriteAndLoad(dir + "/corpus", 40, 9);
  EXPECT_FALSE(FindTrainingOverlap(evaluator, dataset, "test").known);
  try {
    GuardTrainingOverlap(evaluator, dataset, "test", false);
    FAIL() << "an evaluator of unknown training data was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not record its training clips"), std::string::npos) << e.what();
  }
  EXPECT_NE(GuardTrainingOverlap(evaluator, dataset, "test", true).find("does not record"), std::string::npos);
}

}  // namespace
}  // namespace rfb::evaluator
