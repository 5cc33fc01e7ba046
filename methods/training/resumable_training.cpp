#include "methods/training/resumable_training.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::training {
namespace {

constexpr const char* kMagic = "rfb-training-state 1";

}  // namespace

void SaveState(const std::string& path, const RunKey& key, const Position& position, const std::string& payload) {
  const nlohmann::json header = {{"key", {{"numbers", key.numbers}, {"text", key.text}}},
                                 {"epoch", position.epoch},
                                 {"batch", position.batch},
                                 {"loss_sum", position.loss_sum},
                                 {"payload_bytes", payload.size()}};
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << kMagic << "\n" << header.dump() << "\n";
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  });
}

namespace {

// `key` null: any run's state.
std::optional<SavedState> ReadState(const std::string& path, const RunKey* key) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  const std::string bytes = ReadFileToString(path);
  const std::size_t first = bytes.find('\n');
  const std::size_t second = first == std::string::npos ? first : bytes.find('\n', first + 1);
  if (second == std::string::npos || bytes.compare(0, first, kMagic) != 0)
    ThrowInputError(path, 1, std::string("not a training state (expected the line \"") + kMagic + "\"); delete it to start afresh");
  SavedState state;
  RunKey saved;
  std::size_t payload_bytes = 0;
  try {
    const nlohmann::json header = nlohmann::json::parse(bytes.substr(first + 1, second - first - 1));
    saved.numbers = header.at("key").at("numbers").get<std::vector<double>>();
    saved.text = header.at("key").at("text").get<std::string>();
    state.position.epoch = header.at("epoch").get<int>();
    state.position.batch = header.at("batch").get<int>();
    state.position.loss_sum = header.at("loss_sum").get<double>();
    payload_bytes = header.at("payload_bytes").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError(path, 2, std::string("malformed training-state header: ") + e.what());
  }
  if (bytes.size() - (second + 1) != payload_bytes)
    ThrowInputError(path, 0, "truncated training state: expected " + std::to_string(payload_bytes) + " payload bytes, found " +
                                 std::to_string(bytes.size() - (second + 1)));
  if (key && !(saved == *key))
    ThrowInputError(path, 0, "a training state of a different run (other data, sizes or options); delete it to start afresh");
  state.payload = bytes.substr(second + 1);
  return state;
}

}  // namespace

std::optional<SavedState> LoadState(const std::string& path, const RunKey& key) { return ReadState(path, &key); }

SavedState LoadStateOfAnyRun(const std::string& path) {
  std::optional<SavedState> state = ReadState(path, nullptr);
  if (!state) ThrowInputError(path, 0, "no such training state");
  return *state;
}

LoopResult RunEpochs(const LoopOptions& options, const Position& start, const std::function<void(int epoch)>& begin_epoch,
                     const std::function<double(int epoch, int batch)>& train_batch,
                     const std::function<void(const Position& position, bool epoch_finished)>& save) {
  const auto start_time = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count(); };
  LoopResult result;
  result.epochs_done = start.epoch;
  bool first_full_epoch = true;
  for (int epoch = start.epoch; epoch < options.epochs; ++epoch) {
    begin_epoch(epoch);
    const bool partial = epoch == start.epoch && start.batch > 0;
    double loss_sum = partial ? start.loss_sum : 0.0;
    for (int b = partial ? start.batch : 0; b < options.batches; ++b) {
      if (options.stop && options.stop->load()) {
        save({epoch, b, loss_sum}, false);
        result.stopped = true;
        result.seconds = elapsed();
        return result;
      }
      loss_sum += train_batch(epoch, b);
      const bool epoch_end = b + 1 == options.batches;
      if (options.progress && (epoch_end || (options.progress_every > 0 && (b + 1) % options.progress_every == 0)))
        options.progress(epoch + 1, options.epochs, b + 1, options.batches, loss_sum / (b + 1), elapsed());
    }
    result.last_epoch_loss = loss_sum / options.batches;
    if (first_full_epoch && !partial) {
      result.first_epoch_loss = result.last_epoch_loss;
      first_full_epoch = false;
    }
    result.epochs_done = epoch + 1;
    save({epoch + 1, 0, 0.0}, true);
  }
  result.seconds = elapsed();
  return result;
}

double CosineDecayLearningRate(double base, int epoch, int epochs) {
  if (epochs < 1) return base;
  return base * 0.5 * (1.0 + std::cos(M_PI * static_cast<double>(epoch) / static_cast<double>(epochs)));
}

}  // namespace rfb::training
