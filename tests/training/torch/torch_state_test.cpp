// The torch side of the training state: a model and its optimizer come back exactly (the next
// step matches a run that never stopped), the payload layout the trainers wrote before this
// helper still loads, and a payload that is not a model state is refused by name.
#include "methods/training/torch/torch_state.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <sstream>
#include <string>
#include <vector>

#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::training {
namespace {

const RunKey kKey{{0.0, 1e-3}, "tiny linear"};

struct Tiny {
  torch::nn::Linear net{nullptr};
  std::unique_ptr<torch::optim::AdamW> optimizer;
  explicit Tiny(std::uint64_t seed) {
    torch::manual_seed(seed);
    net = torch::nn::Linear(4, 3);
    optimizer = std::make_unique<torch::optim::AdamW>(net->parameters(), torch::optim::AdamWOptions(1e-2));
  }
  void Step(int i) {
    torch::manual_seed(100 + i);
    const torch::Tensor x = torch::randn({8, 4});
    optimizer->zero_grad();
    net->forward(x).pow(2).sum().backward();
    optimizer->step();
  }
  std::vector<float> Weights() const {
    std::vector<float> out;
    for (const torch::Tensor& p : net->parameters()) {
      const torch::Tensor c = p.detach().contiguous();
      out.insert(out.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    }
    return out;
  }
};

TEST(TorchTrainingState, ModelAndOptimizerResumeToTheSameNextStep) {
  const std::string path = test::TempDir() + "/run.state";
  Tiny straight(1);
  for (int i = 0; i < 3; ++i) straight.Step(i);
  Tiny stopped(1);
  for (int i = 0; i < 2; ++i) stopped.Step(i);
  SaveModelState(path, kKey, {0, 2, 0.5}, *stopped.net, *stopped.optimizer, {{"lr_history", {1e-2, 1.0 / 3.0}}});

  Tiny resumed(7);  // other initial weights, fresh moments
  const std::optional<LoadedModelState> state = LoadModelState(path, kKey, *resumed.net, *resumed.optimizer, {"lr_history"});
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->position.batch, 2);
  EXPECT_EQ(state->position.loss_sum, 0.5);
  EXPECT_EQ(state->series.at("lr_history"), (std::vector<double>{1e-2, 1.0 / 3.0}));
  EXPECT_EQ(resumed.Weights(), stopped.Weights());
  resumed.Step(2);  // needs the Adam moments to match the run that never stopped
  EXPECT_EQ(resumed.Weights(), straight.Weights());

  Tiny untouched(3);
  EXPECT_FALSE(LoadModelState(test::TempDir() + "/none.state", kKey, *untouched.net, *untouched.optimizer).has_value());
}

TEST(TorchTrainingState, PayloadOfTheTrainersEarlierCodeStillLoads) {
  // The layout the evaluator, VAE and generator trainers wrote themselves before sharing this
  // helper: sub-archives "model" and "optimizer", the evaluator's rates as a double tensor.
  Tiny before(1);
  before.Step(0);
  torch::serialize::OutputArchive archive, model, adam;
  before.net->save(model);
  before.optimizer->save(adam);
  archive.write("model", model);
  archive.write("optimizer", adam);
  archive.write("lr_history", torch::tensor(std::vector<double>{1e-4}, torch::kDouble));
  std::ostringstream payload;
  archive.save_to(payload);
  const std::string path = test::TempDir() + "/old.state";
  SaveState(path, kKey, {1, 0, 0.0}, payload.str());

  Tiny after(9);
  const std::optional<LoadedModelState> state = LoadModelState(path, kKey, *after.net, *after.optimizer, {"lr_history"});
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->series.at("lr_history"), std::vector<double>{1e-4});
  EXPECT_EQ(after.Weights(), before.Weights());
  before.Step(1);
  after.Step(1);
  EXPECT_EQ(after.Weights(), before.Weights());
}

TEST(TorchTrainingState, APayloadThatIsNoModelStateIsRefusedByName) {
  const std::string path = test::TempDir() + "/bad.state";
  Tiny tiny(1);
  SaveState(path, kKey, {1, 0, 0.0}, "not a torch archive");
  try {
    LoadModelState(path, kKey, *tiny.net, *tiny.optimizer);
    FAIL() << "a payload that is not a torch archive must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  SaveModelState(path, kKey, {1, 0, 0.0}, *tiny.net, *tiny.optimizer);
  EXPECT_THROW(LoadModelState(path, kKey, *tiny.net, *tiny.optimizer, {"lr_history"}), InputError) << "a missing series";
  torch::nn::GRU other(4, 3);  // parameters of other names
  torch::optim::AdamW other_optimizer(other->parameters());
  EXPECT_THROW(LoadModelState(path, kKey, *other, other_optimizer), InputError) << "another model's weights";
}

}  // namespace
}  // namespace rfb::training
