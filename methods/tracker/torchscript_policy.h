// TorchScript policies for sim::Policy (sim/env/policy_episode.h), and TorchScript modules built
// from C++ source (torch::jit::Module::define) for examples and tests. Plain types only here; torch
// lives in the .cpp.
//
// Three module conventions are recognised from the loaded module:
//   stateless      forward(obs) -> action                      (an MLP)
//   module state   forward(obs) -> action, the recurrent state kept in module buffers and a
//                  reset_memory() method (unitree_rl_gym's LSTM export); Reset() calls it. A
//                  module with buffers and no reset_memory() gets its buffers restored to their
//                  values at load instead, so episodes do not leak into each other either way.
//   explicit state forward(obs, state) -> (action, state); the state is a tensor or a tuple of
//                  tensors, initially from an initial_state() method, else zeros of
//                  TorchPolicyOptions::state_shapes.
// obs is a [1, n] tensor of the module's floating-point type (that of its first parameter,
// float32 if it has none); the action is any tensor with one value per policy joint.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/env/policy_episode.h"

namespace rfb::tracker {

enum class PolicyStateKind { kStateless, kModuleState, kExplicitState };
const char* ToString(PolicyStateKind kind);  // "stateless", "module_state", "explicit_state"

struct TorchPolicyOptions {
  std::vector<std::vector<std::int64_t>> state_shapes;  // explicit-state zeros (one per tensor)
  int threads = 1;  // intra-op threads (at::set_num_threads); <= 0 leaves torch's setting
};

class TorchScriptPolicy : public sim::Policy {
 public:
  // Throws InputError naming the file when it is missing or not a TorchScript module, or when
  // its forward has a signature none of the conventions above has.
  explicit TorchScriptPolicy(const std::string& path, const TorchPolicyOptions& options = {});
  ~TorchScriptPolicy() override;
  TorchScriptPolicy(const TorchScriptPolicy&) = delete;
  TorchScriptPolicy& operator=(const TorchScriptPolicy&) = delete;

  void Reset() override;
  // Throws InputError naming the file when forward fails (e.g. the observation has the wrong size).
  void Act(const sim::VecX& observation, sim::VecX* action) override;
  std::string Describe() const override;  // "FILE (explicit_state)"

  PolicyStateKind state_kind() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A TorchScript module written as source and tensors: parameters and buffers (float32,
// row-major values) and the TorchScript source of its methods, compiled by
// torch::jit::Module::define.
struct TensorData {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> values;           // product of shape, or empty for zeros
};
struct TorchScriptModuleSpec {
  std::string class_name = "Policy";
  std::vector<TensorData> parameters, buffers;
  std::string source;
};

// Compiles the module and saves it (atomically) as a TorchScript archive loadable by
// torch::jit::load and Python's torch.jit.load. Throws InputError when the source does not compile.
void SaveTorchScriptModule(const TorchScriptModuleSpec& spec, const std::string& path);

// Example policies that need no outside weights (methods/tracker/example_policies.cpp).
enum class ExamplePolicyKind { kMlp, kGru, kLstm, kGruExplicit };
ExamplePolicyKind ParseExamplePolicyKind(const std::string& name);  // mlp | gru | lstm | gru-explicit
const char* ToString(ExamplePolicyKind kind);

struct ExamplePolicyOptions {
  ExamplePolicyKind kind = ExamplePolicyKind::kMlp;
  int observation_size = 0;
  int action_size = 0;
  int hidden = 64;
  std::uint64_t seed = 0;
  // The output layer's weights are drawn and multiplied by this (its bias is zero): 0 gives a
  // policy that always outputs zero actions (the robot holds its default pose on the PD).
  double output_gain = 0.0;
};
// Random hidden layers (uniform +-1/sqrt(fan_in), seeded), tanh; GRU/LSTM cells via
// torch.gru_cell / torch.lstm_cell. gru and lstm keep their state in buffers hidden_state (and
// cell_state) with reset_memory(); gru-explicit takes and returns its state and has initial_state().
TorchScriptModuleSpec ExamplePolicySpec(const ExamplePolicyOptions& options);

}  // namespace rfb::tracker
