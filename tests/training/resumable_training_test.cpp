// The shared training state and loop: a stopped run resumes exactly, a state of another run or a
// damaged file is refused by name, nothing half-written is left behind.
#include "methods/training/resumable_training.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::training {
namespace {

namespace fs = std::filesystem;

TEST(TrainingState, RoundTripKeepsPositionPayloadAndExactDoubles) {
  const std::string path = test::TempDir() + "/run.state";
  EXPECT_FALSE(LoadState(path, {}).has_value());  // no state: start afresh
  const RunKey key{{0.0, 1e-3, 1.0 / 3.0, 3200}, "layers 4 dim 128"};
  std::string payload("weights\0and\nmoments", 19);
  SaveState(path, key, {7, 13, 0.1 + 0.2}, payload);
  const std::optional<SavedState> state = LoadState(path, key);
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->position.epoch, 7);
  EXPECT_EQ(state->position.batch, 13);
  EXPECT_EQ(state->position.loss_sum, 0.1 + 0.2);
  EXPECT_EQ(state->payload, payload);
  // Only the state itself is in the directory: the temporary file was renamed over it.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(path).parent_path())) files += entry.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);
}

TEST(TrainingState, AnotherRunsStateOrADamagedFileIsRefusedByName) {
  const std::string path = test::TempDir() + "/run.state";
  SaveState(path, {{1.0, 2.0}, "a"}, {1, 0, 0.0}, "xyz");
  for (const RunKey& other : {RunKey{{1.0, 2.5}, "a"}, RunKey{{1.0, 2.0}, "b"}, RunKey{{1.0}, "a"}}) {
    try {
      LoadState(path, other);
      FAIL() << "a state of another run must be refused";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("different run"), std::string::npos) << e.what();
    }
  }
  // Truncated payload, a malformed header, and a file that is no state at all.
  std::string bytes = ReadFileToString(path);
  WriteFileAtomically(path, bytes.substr(0, bytes.size() - 1));
  EXPECT_THROW(LoadState(path, {{1.0, 2.0}, "a"}), InputError);
  WriteFileAtomically(path, "rfb-training-state 1\n{\"key\": 3}\n");
  EXPECT_THROW(LoadState(path, {{1.0, 2.0}, "a"}), InputError);
  WriteFileAtomically(path, "PK\x03\x04 a torch archive of an older version");
  try {
    LoadState(path, {{1.0, 2.0}, "a"});
    FAIL() << "not a training state";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a training state"), std::string::npos) << e.what();
  }
}

TEST(TrainingState, AFailedWriteLeavesNothingBehind) {
  const std::string dir = test::TempDir();
  const std::string path = dir + "/missing-folder/run.state";
  EXPECT_ANY_THROW(SaveState(path, {}, {}, "payload"));
  EXPECT_TRUE(fs::is_empty(dir));
}

// A fake trainer whose loss depends on (epoch, batch) and on everything it trained before (a
// running value, like weights), with its state in the payload.
struct FakeTrainer {
  double weights = 1.0;
  std::vector<std::pair<int, int>> trained;
  std::vector<int> epochs_begun;
  double TrainBatch(int epoch, int batch) {
    trained.emplace_back(epoch, batch);
    weights = weights * 0.9 + 0.01 * (epoch * 10 + batch);
    return weights;
  }
};

TEST(TrainingLoop, AStoppedRunResumesToTheUninterruptedResult) {
  LoopOptions options;
  options.epochs = 3;
  options.batches = 5;
  options.progress_every = 2;

  FakeTrainer whole;
  std::vector<Position> whole_saves;
  const LoopResult uninterrupted = RunEpochs(
      options, {}, [&](int e) { whole.epochs_begun.push_back(e); }, [&](int e, int b) { return whole.TrainBatch(e, b); },
      [&](const Position& p, bool finished) {
        EXPECT_TRUE(finished);
        whole_saves.push_back(p);
      });
  EXPECT_EQ(uninterrupted.epochs_done, 3);
  EXPECT_FALSE(uninterrupted.stopped);
  EXPECT_EQ(whole.trained.size(), 15u);
  EXPECT_EQ(whole.epochs_begun, (std::vector<int>{0, 1, 2}));
  ASSERT_EQ(whole_saves.size(), 3u);
  EXPECT_EQ(whole_saves[2].epoch, 3);

  // Stop before epoch 1's batch 3, save to a file, resume in a "new process" from it.
  const std::string path = test::TempDir() + "/run.state";
  const RunKey key{{3, 5}, "fake"};
  std::atomic<bool> stop{false};
  FakeTrainer first;
  options.stop = &stop;
  std::vector<std::pair<int, int>> progress;
  options.progress = [&](int epoch, int, int batch, int, double, double) { progress.emplace_back(epoch, batch); };
  const LoopResult stopped = RunEpochs(
      options, {}, [](int) {},
      [&](int e, int b) {
        if (e == 1 && b == 2) stop = true;
        return first.TrainBatch(e, b);
      },
      [&](const Position& p, bool) { SaveState(path, key, p, std::string(reinterpret_cast<const char*>(&first.weights), sizeof(double))); });
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.epochs_done, 1);
  EXPECT_EQ(first.trained.size(), 8u);  // epoch 0 and batches 0-2 of epoch 1
  // Reports after batches 2 and 4 and at each epoch end (5): epoch 1 stopped after batch 3.
  EXPECT_EQ(progress, (std::vector<std::pair<int, int>>{{1, 2}, {1, 4}, {1, 5}, {2, 2}}));

  const std::optional<SavedState> state = LoadState(path, key);
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->position.epoch, 1);
  EXPECT_EQ(state->position.batch, 3);
  FakeTrainer second;
  ASSERT_EQ(state->payload.size(), sizeof(double));
  std::memcpy(&second.weights, state->payload.data(), sizeof(double));
  stop = false;
  const LoopResult resumed = RunEpochs(
      options, state->position, [](int) {}, [&](int e, int b) { return second.TrainBatch(e, b); }, [](const Position&, bool) {});
  EXPECT_EQ(resumed.epochs_done, 3);
  EXPECT_EQ(second.trained.front(), std::make_pair(1, 3));
  EXPECT_EQ(first.trained.size() + second.trained.size(), 15u);
  EXPECT_EQ(second.weights, whole.weights);  // exactly: the payload carried the weights' bytes
  // The epoch's loss counts the batches trained before the stop (loss_sum in the position).
  EXPECT_NEAR(resumed.last_epoch_loss, uninterrupted.last_epoch_loss, 1e-12);
  // The first epoch trained whole in the resumed run is epoch 2.
  EXPECT_NEAR(resumed.first_epoch_loss, uninterrupted.last_epoch_loss, 1e-12);
}

TEST(TrainingLoop, AStateAtOrBeyondTheEpochsTrainsNothing) {
  LoopOptions options;
  options.epochs = 2;
  options.batches = 3;
  int batches = 0;
  const LoopResult result =
      RunEpochs(options, {4, 0, 0.0}, [](int) {}, [&](int, int) { return ++batches, 1.0; }, [](const Position&, bool) {});
  EXPECT_EQ(batches, 0);
  EXPECT_EQ(result.epochs_done, 4);
}

TEST(TrainingLoop, CosineDecayStartsAtTheBaseRateAndHalvesAtMidway) {
  // base * (1 + cos(pi * e / E)) / 2 for E = 4: 1, (1 + 1/sqrt 2) / 2, 1/2, (1 - 1/sqrt 2) / 2.
  EXPECT_DOUBLE_EQ(CosineDecayLearningRate(2e-4, 0, 4), 2e-4);
  EXPECT_NEAR(CosineDecayLearningRate(2e-4, 1, 4), 2e-4 * 0.8535533905932737, 1e-18);
  EXPECT_NEAR(CosineDecayLearningRate(2e-4, 2, 4), 1e-4, 1e-18);
  EXPECT_NEAR(CosineDecayLearningRate(2e-4, 3, 4), 2e-4 * 0.1464466094067262, 1e-18);
}

}  // namespace
}  // namespace rfb::training
