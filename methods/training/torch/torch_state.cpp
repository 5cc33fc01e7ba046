#include "methods/training/torch/torch_state.h"

#include <torch/torch.h>

#include <sstream>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::training {

void SaveModelState(const std::string& path, const RunKey& key, const Position& position, torch::nn::Module& model,
                    torch::optim::Optimizer& optimizer, const StateSeries& series) {
  torch::serialize::OutputArchive archive, model_archive, optimizer_archive;
  model.save(model_archive);
  optimizer.save(optimizer_archive);
  archive.write("model", model_archive);
  archive.write("optimizer", optimizer_archive);
  for (const auto& [name, values] : series) archive.write(name, torch::tensor(values, torch::kDouble));
  std::ostringstream payload;
  archive.save_to(payload);
  SaveState(path, key, position, payload.str());
}

std::optional<LoadedModelState> LoadModelState(const std::string& path, const RunKey& key, torch::nn::Module& model,
                                               torch::optim::Optimizer& optimizer, const std::vector<std::string>& series_names) {
  std::optional<SavedState> state = LoadState(path, key);
  if (!state) return std::nullopt;
  LoadedModelState out;
  out.position = state->position;
  try {
    std::istringstream bytes(state->payload);
    torch::serialize::InputArchive archive, model_archive, optimizer_archive;
    archive.load_from(bytes);
    archive.read("model", model_archive);
    archive.read("optimizer", optimizer_archive);
    model.load(model_archive);
    optimizer.load(optimizer_archive);
    for (const std::string& name : series_names) {
      torch::Tensor values;
      archive.read(name, values);
      const torch::Tensor c = values.to(torch::kDouble).contiguous();
      out.series[name].assign(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
    }
  } catch (const c10::Error& e) {
    ThrowInputError(path, 0, std::string("not a model training state of this trainer (delete it to start afresh): ") + e.what_without_backtrace());
  }
  return out;
}

void SaveModelCheckpoint(const std::string& path, torch::nn::Module& model,
                         const std::function<void(torch::serialize::OutputArchive& archive)>& write_header) {
  torch::serialize::OutputArchive archive, model_archive;
  write_header(archive);
  model.save(model_archive);
  archive.write("model", model_archive);
  WriteFileAtomically(path, [&](std::ostream& stream) { archive.save_to(stream); });
}

void SetLearningRate(torch::optim::Optimizer& optimizer, double learning_rate) {
  for (auto& group : optimizer.param_groups()) group.options().set_lr(learning_rate);
}

}  // namespace rfb::training
