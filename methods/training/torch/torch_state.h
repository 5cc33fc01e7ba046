// The torch side of the training state of methods/training/resumable_training.h: a model's
// weights and its optimizer's moments (and optional named series of doubles, e.g. the learning
// rate of every epoch trained) as the payload of a state file, and the trainer's checkpoint (its
// header and the weights) written atomically. One layout for every torch trainer (the evaluator,
// the motion VAE, the motion generator): the state's payload is a torch archive holding the
// sub-archives "model" and "optimizer" and one double tensor per series, under the series' name.
//
// The header names the torch types it takes only by declaration, so including it does not bring
// in libtorch; the caller's .cpp has them.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "methods/training/resumable_training.h"

namespace torch {
namespace nn {
class Module;
}
namespace optim {
class Optimizer;
}
namespace serialize {
class OutputArchive;
}
}  // namespace torch

namespace rfb::training {

// Named series of doubles kept beside the weights (series name -> values).
using StateSeries = std::map<std::string, std::vector<double>>;

// Writes `model`, `optimizer` and `series` as the payload of SaveState (atomically).
void SaveModelState(const std::string& path, const RunKey& key, const Position& position, torch::nn::Module& model,
                    torch::optim::Optimizer& optimizer, const StateSeries& series = {});

struct LoadedModelState {
  Position position;
  StateSeries series;  // the series asked for
};
// Loads the state at `path` into `model` and `optimizer`, std::nullopt when there is none (the
// model and optimizer are then untouched). `series_names`: the series to read back. Throws
// InputError naming the file for another run's state (LoadState) or a payload that is not a
// model state or lacks a series.
std::optional<LoadedModelState> LoadModelState(const std::string& path, const RunKey& key, torch::nn::Module& model,
                                               torch::optim::Optimizer& optimizer, const std::vector<std::string>& series_names = {});

// A trainer's checkpoint: what `write_header` writes (sizes, normalisation, ...) and the model's
// weights as the sub-archive "model", written to `path` atomically (a temporary file renamed
// over it).
void SaveModelCheckpoint(const std::string& path, torch::nn::Module& model,
                         const std::function<void(torch::serialize::OutputArchive& archive)>& write_header);

// Sets the learning rate of every parameter group of `optimizer` (a schedule's rate of the epoch).
void SetLearningRate(torch::optim::Optimizer& optimizer, double learning_rate);

}  // namespace rfb::training
