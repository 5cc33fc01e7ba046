// What every trainer of the project shares (the evaluator, the motion VAE, and the PPO and
// diffusion trainers to come): the epoch/batch loop that stops at a batch boundary when asked,
// reports progress and saves its state; and the training-state file that lets the same command
// resume exactly where it stopped. Plain types only: a trainer keeps its model and optimizer in
// its own bytes (a torch archive written to a string), so no torch type crosses this header.
//
// Resuming exactly: a batch's random draws must depend only on (seed, epoch, batch)
// (BatchSeed in sim/util/random.h), and the state holds everything else (weights, optimizer
// moments, the position and the epoch's running loss).
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace rfb::training {

// Where a run stands: the next batch to train, and the loss summed over the batches of that
// epoch already trained.
struct Position {
  int epoch = 0;
  int batch = 0;
  double loss_sum = 0.0;
};

// What identifies a run: a state is only resumed by a run with the same key (the seed, rates,
// sizes and data that decide every batch). `text` holds what is not a number (e.g. the model's
// layer sizes as a string).
struct RunKey {
  std::vector<double> numbers;
  std::string text;
  bool operator==(const RunKey&) const = default;
};

// --- The state file ------------------------------------------------------------------------
//
// Layout: the line "rfb-training-state 1", one line of JSON {"key": {"numbers": [...], "text":
// ...}, "epoch": e, "batch": b, "loss_sum": l, "payload_bytes": n}, then the trainer's n bytes.

// Writes the state atomically (a temporary file named after the process, renamed over `path`,
// removed on failure).
void SaveState(const std::string& path, const RunKey& key, const Position& position, const std::string& payload);

struct SavedState {
  Position position;
  std::string payload;
};
// The state at `path`, std::nullopt when there is none. Throws InputError naming the file when it
// is not a training state or belongs to another run (its key differs: "delete it to start
// afresh").
std::optional<SavedState> LoadState(const std::string& path, const RunKey& key);
// The state of whatever run wrote `path` (a warm start from another run's weights); InputError
// when it is missing or not a training state.
SavedState LoadStateOfAnyRun(const std::string& path);

// --- The loop --------------------------------------------------------------------------------

struct LoopOptions {
  int epochs = 1;           // train until this many epochs are done
  int batches = 1;          // batches per epoch
  std::atomic<bool>* stop = nullptr;  // checked before every batch
  int progress_every = 20;  // report after every this many batches, and at each epoch end
  std::function<void(int epoch, int epochs, int batch, int batches, double mean_loss, double seconds)> progress;
};

struct LoopResult {
  int epochs_done = 0;
  bool stopped = false;           // `stop` was set: the state was saved at the next batch boundary
  double first_epoch_loss = 0.0;  // mean batch loss of the first epoch trained whole in this run
  double last_epoch_loss = 0.0;   // of the last finished epoch
  double seconds = 0.0;
};

// Trains from `start` to `options.epochs`: for each epoch begin_epoch(epoch) (its order, its
// learning rate), then train_batch(epoch, batch) -> the batch's loss for each remaining batch.
// save(position, epoch_finished) is called with the position to resume from: after every
// finished epoch (epoch_finished = true; the trainer also writes its checkpoint then) and when
// `stop` ends the run early (false).
LoopResult RunEpochs(const LoopOptions& options, const Position& start, const std::function<void(int epoch)>& begin_epoch,
                     const std::function<double(int epoch, int batch)>& train_batch,
                     const std::function<void(const Position& position, bool epoch_finished)>& save);

// The learning rate of epoch `epoch` (0-based) of `epochs` under a cosine decay from `base`
// towards 0: base * (1 + cos(pi * epoch / epochs)) / 2, so base in the first epoch and about
// base * 2.5 / epochs^2 in the last. A run with it ends with small steps, where a constant rate
// leaves the loss at the noise floor that rate allows. The rate depends on `epochs`: a trainer
// puts it in its RunKey, so such a state resumes only with the same number of epochs.
double CosineDecayLearningRate(double base, int epoch, int epochs);

}  // namespace rfb::training
