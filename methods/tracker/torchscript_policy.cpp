// The only translation unit of the policy runner that includes libtorch.
#include "methods/tracker/torchscript_policy.h"

#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/script.h>

#include <filesystem>
#include <sstream>

#include "methods/training/torch/torch_threads.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::tracker {
namespace {

// The first line of a c10::Error message (the rest is a C++ backtrace).
std::string FirstLine(const std::string& text) {
  const size_t end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

// Runs `body`, turning torch's errors into InputError naming `where`.
template <typename Body>
auto Guard(const std::string& where, Body body) {
  try {
    return body();
  } catch (const InputError&) {
    throw;
  } catch (const c10::Error& e) {
    throw InputError(where + ": " + FirstLine(e.what_without_backtrace()));
  } catch (const std::exception& e) {
    throw InputError(where + ": " + FirstLine(e.what()));
  }
}

at::Tensor ToTensor(const TensorData& t) {
  std::int64_t count = 1;
  for (std::int64_t d : t.shape) count *= d;
  if (t.values.empty()) return torch::zeros(t.shape, torch::kFloat32);
  if (static_cast<std::int64_t>(t.values.size()) != count)
    throw InputError("tensor '" + t.name + "': " + std::to_string(t.values.size()) + " values for a shape of " + std::to_string(count));
  return torch::from_blob(const_cast<float*>(t.values.data()), t.shape, torch::kFloat32).clone();
}

}  // namespace

const char* ToString(PolicyStateKind kind) {
  switch (kind) {
    case PolicyStateKind::kStateless: return "stateless";
    case PolicyStateKind::kModuleState: return "module_state";
    case PolicyStateKind::kExplicitState: return "explicit_state";
  }
  return "?";
}

struct TorchScriptPolicy::Impl {
  std::string path;
  torch::jit::Module module;
  PolicyStateKind kind = PolicyStateKind::kStateless;
  bool has_reset_memory = false;
  std::vector<std::pair<std::string, at::Tensor>> buffers_at_load;
  c10::IValue initial_state, state;
  c10::ScalarType dtype = torch::kFloat32;
  std::vector<double> action_buffer;
};

TorchScriptPolicy::TorchScriptPolicy(const std::string& path, const TorchPolicyOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such policy file");
  if (options.threads > 0) training::SetTorchThreads(options.threads);
  // The plain interpreter: the optimising executor would run its first calls unfused and the
  // later ones fused, and a policy must give the same numbers in every episode.
  torch::jit::setGraphExecutorOptimize(false);
  Guard(path + ": not a TorchScript module", [&] {
    m.module = torch::jit::load(path, torch::kCPU);
    return 0;
  });
  m.module.eval();
  for (const at::Tensor& p : m.module.parameters()) {
    if (p.is_floating_point()) m.dtype = p.scalar_type();
    break;
  }
  const auto forward = m.module.find_method("forward");
  if (!forward) throw InputError(path + ": the module has no forward method");
  const size_t arguments = forward->function().getSchema().arguments().size() - 1;  // without self
  m.has_reset_memory = m.module.find_method("reset_memory").has_value();
  for (const auto& b : m.module.named_buffers(/*recurse=*/true)) m.buffers_at_load.emplace_back(b.name, b.value.clone());
  if (arguments == 1) {
    m.kind = (m.has_reset_memory || !m.buffers_at_load.empty()) ? PolicyStateKind::kModuleState : PolicyStateKind::kStateless;
  } else if (arguments == 2) {
    m.kind = PolicyStateKind::kExplicitState;
    if (auto init = m.module.find_method("initial_state")) {
      m.initial_state = Guard(path + ": initial_state() failed", [&] { return (*init)(std::vector<c10::IValue>{}); });
    } else if (!options.state_shapes.empty()) {
      std::vector<c10::IValue> zeros;
      for (const auto& shape : options.state_shapes) zeros.emplace_back(torch::zeros(shape, m.dtype));
      m.initial_state = zeros.size() == 1 ? zeros[0] : c10::IValue(c10::ivalue::Tuple::create(zeros));
    } else {
      throw InputError(path + ": forward takes (obs, state) but the module has no initial_state() method; give the state's "
                              "shapes in the deploy file: [policy_state] shapes = [[1, 64]]");
    }
  } else {
    throw InputError(path + ": forward takes " + std::to_string(arguments) +
                     " arguments; expected forward(obs) or forward(obs, state)");
  }
  Reset();
}

TorchScriptPolicy::~TorchScriptPolicy() = default;

void TorchScriptPolicy::Reset() {
  Impl& m = *impl_;
  torch::NoGradGuard no_grad;
  if (m.kind == PolicyStateKind::kModuleState) {
    if (m.has_reset_memory) {
      Guard(m.path + ": reset_memory() failed", [&] { return m.module.get_method("reset_memory")(std::vector<c10::IValue>{}); });
    } else {
      for (const auto& b : m.module.named_buffers(true))
        for (const auto& [name, value] : m.buffers_at_load)
          if (name == b.name) b.value.copy_(value);
    }
  }
  if (m.kind == PolicyStateKind::kExplicitState) {
    // A deep copy, so that a module that changes its state in place cannot change the start.
    m.state = m.initial_state.isTensor() ? c10::IValue(m.initial_state.toTensor().clone()) : m.initial_state.deepcopy();
  }
}

void TorchScriptPolicy::Act(const sim::VecX& observation, sim::VecX* action) {
  Impl& m = *impl_;
  torch::NoGradGuard no_grad;
  const std::string where = m.path + ": forward failed for an observation of size " + std::to_string(observation.size());
  Guard(where, [&] {
    at::Tensor obs = torch::from_blob(const_cast<double*>(observation.data()), {1, static_cast<std::int64_t>(observation.size())},
                                      torch::kFloat64)
                         .to(m.dtype);
    std::vector<c10::IValue> inputs{obs};
    if (m.kind == PolicyStateKind::kExplicitState) inputs.push_back(m.state);
    c10::IValue out = m.module.forward(inputs);
    if (m.kind == PolicyStateKind::kExplicitState) {
      if (!out.isTuple() || out.toTupleRef().elements().size() != 2)
        throw InputError(m.path + ": forward(obs, state) must return (action, state)");
      m.state = out.toTupleRef().elements()[1];
      out = out.toTupleRef().elements()[0];
    }
    if (!out.isTensor()) throw InputError(m.path + ": forward must return a tensor (the action), found " + out.tagKind());
    const at::Tensor a = out.toTensor().to(torch::kFloat64).contiguous().view(-1);
    action->resize(a.numel());
    std::copy(a.data_ptr<double>(), a.data_ptr<double>() + a.numel(), action->data());
    return 0;
  });
}

std::string TorchScriptPolicy::Describe() const { return impl_->path + " (" + ToString(impl_->kind) + ")"; }
PolicyStateKind TorchScriptPolicy::state_kind() const { return impl_->kind; }
const std::string& TorchScriptPolicy::path() const { return impl_->path; }

void SaveTorchScriptModule(const TorchScriptModuleSpec& spec, const std::string& path) {
  torch::jit::Module module(c10::QualifiedName("__torch__.rfb." + spec.class_name));
  Guard("TorchScript module '" + spec.class_name + "'", [&] {
    for (const TensorData& t : spec.parameters) module.register_parameter(t.name, ToTensor(t), /*is_buffer=*/false);
    for (const TensorData& t : spec.buffers) module.register_buffer(t.name, ToTensor(t));
    module.define(spec.source);
    return 0;
  });
  WriteFileAtomically(path, [&](std::ostream& out) { module.save(out); });
}

}  // namespace rfb::tracker
