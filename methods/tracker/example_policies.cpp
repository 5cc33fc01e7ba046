// Example TorchScript policies as source and seeded tensors (no torch include: compiled by
// SaveTorchScriptModule in torchscript_policy.cpp).
#include <cmath>
#include <random>
#include <stdexcept>

#include "methods/tracker/torchscript_policy.h"
#include "sim/util/error.h"

namespace rfb::tracker {
namespace {

TensorData Uniform(const std::string& name, std::vector<std::int64_t> shape, double bound, std::mt19937_64& rng) {
  TensorData t{name, std::move(shape), {}};
  std::int64_t count = 1;
  for (std::int64_t d : t.shape) count *= d;
  std::uniform_real_distribution<double> u(-bound, bound);
  t.values.reserve(static_cast<size_t>(count));
  for (std::int64_t i = 0; i < count; ++i) t.values.push_back(static_cast<float>(u(rng)));
  return t;
}

TensorData Zeros(const std::string& name, std::vector<std::int64_t> shape) { return {name, std::move(shape), {}}; }

// The output layer: drawn, then scaled by the gain; zero bias.
void AddOutput(TorchScriptModuleSpec& spec, int in, int out, double gain, std::mt19937_64& rng) {
  TensorData w = Uniform("w_out", {out, in}, 1.0 / std::sqrt(static_cast<double>(in)), rng);
  for (float& v : w.values) v = static_cast<float>(v * gain);
  spec.parameters.push_back(std::move(w));
  spec.parameters.push_back(Zeros("b_out", {out}));
}

}  // namespace

ExamplePolicyKind ParseExamplePolicyKind(const std::string& name) {
  if (name == "mlp") return ExamplePolicyKind::kMlp;
  if (name == "gru") return ExamplePolicyKind::kGru;
  if (name == "lstm") return ExamplePolicyKind::kLstm;
  if (name == "gru-explicit") return ExamplePolicyKind::kGruExplicit;
  throw InputError("--kind: expected mlp, gru, lstm or gru-explicit, found '" + name + "'");
}

const char* ToString(ExamplePolicyKind kind) {
  switch (kind) {
    case ExamplePolicyKind::kMlp: return "mlp";
    case ExamplePolicyKind::kGru: return "gru";
    case ExamplePolicyKind::kLstm: return "lstm";
    case ExamplePolicyKind::kGruExplicit: return "gru-explicit";
  }
  return "?";
}

TorchScriptModuleSpec ExamplePolicySpec(const ExamplePolicyOptions& o) {
  if (o.observation_size < 1 || o.action_size < 1 || o.hidden < 1)
    throw InputError("example policy: observation, action and hidden sizes must be >= 1");
  if (!std::isfinite(o.output_gain)) throw InputError("example policy: the output gain must be finite");
  std::mt19937_64 rng(o.seed);
  const int n = o.observation_size, h = o.hidden, a = o.action_size;
  const double in_bound = 1.0 / std::sqrt(static_cast<double>(n)), h_bound = 1.0 / std::sqrt(static_cast<double>(h));
  TorchScriptModuleSpec spec;
  const std::string H = std::to_string(h);
  switch (o.kind) {
    case ExamplePolicyKind::kMlp:
      spec.class_name = "ExampleMlpPolicy";
      spec.parameters.push_back(Uniform("w0", {h, n}, in_bound, rng));
      spec.parameters.push_back(Uniform("b0", {h}, in_bound, rng));
      spec.parameters.push_back(Uniform("w1", {h, h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b1", {h}, h_bound, rng));
      AddOutput(spec, h, a, o.output_gain, rng);
      spec.source = R"(
def forward(self, obs):
    x = torch.tanh(torch.matmul(obs, self.w0.t()) + self.b0)
    x = torch.tanh(torch.matmul(x, self.w1.t()) + self.b1)
    return torch.matmul(x, self.w_out.t()) + self.b_out
)";
      break;
    case ExamplePolicyKind::kGru:
      spec.class_name = "ExampleGruPolicy";
      spec.parameters.push_back(Uniform("w_ih", {3 * h, n}, h_bound, rng));
      spec.parameters.push_back(Uniform("w_hh", {3 * h, h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b_ih", {3 * h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b_hh", {3 * h}, h_bound, rng));
      AddOutput(spec, h, a, o.output_gain, rng);
      spec.buffers.push_back(Zeros("hidden_state", {1, h}));
      spec.source = R"(
def forward(self, obs):
    h = torch.gru_cell(obs, self.hidden_state, self.w_ih, self.w_hh, self.b_ih, self.b_hh)
    self.hidden_state.copy_(h)
    return torch.matmul(h, self.w_out.t()) + self.b_out

def reset_memory(self):
    self.hidden_state.zero_()
)";
      break;
    case ExamplePolicyKind::kLstm:
      spec.class_name = "ExampleLstmPolicy";
      spec.parameters.push_back(Uniform("w_ih", {4 * h, n}, h_bound, rng));
      spec.parameters.push_back(Uniform("w_hh", {4 * h, h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b_ih", {4 * h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b_hh", {4 * h}, h_bound, rng));
      AddOutput(spec, h, a, o.output_gain, rng);
      spec.buffers.push_back(Zeros("hidden_state", {1, h}));
      spec.buffers.push_back(Zeros("cell_state", {1, h}));
      spec.source = R"(
def forward(self, obs):
    hc = torch.lstm_cell(obs, [self.hidden_state, self.cell_state], self.w_ih, self.w_hh, self.b_ih, self.b_hh)
    self.hidden_state.copy_(hc[0])
    self.cell_state.copy_(hc[1])
    return torch.matmul(hc[0], self.w_out.t()) + self.b_out

def reset_memory(self):
    self.hidden_state.zero_()
    self.cell_state.zero_()
)";
      break;
    case ExamplePolicyKind::kGruExplicit:
      spec.class_name = "ExampleGruExplicitPolicy";
      spec.parameters.push_back(Uniform("w_ih", {3 * h, n}, h_bound, rng));
      spec.parameters.push_back(Uniform("w_hh", {3 * h, h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b_ih", {3 * h}, h_bound, rng));
      spec.parameters.push_back(Uniform("b_hh", {3 * h}, h_bound, rng));
      AddOutput(spec, h, a, o.output_gain, rng);
      spec.source = R"(
def forward(self, obs, state):
    h = torch.gru_cell(obs, state, self.w_ih, self.w_hh, self.b_ih, self.b_hh)
    return torch.matmul(h, self.w_out.t()) + self.b_out, h

def initial_state(self):
    return torch.zeros(1, )" + H + R"()
)";
      break;
  }
  return spec;
}

}  // namespace rfb::tracker
