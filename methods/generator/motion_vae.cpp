// The motion VAE's networks, loss, training loop and checkpoints (the only file of the motion
// VAE that includes libtorch).
#include "methods/generator/motion_vae.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <string_view>
#include <vector>

#include "methods/generator/torch_support.h"
#include "methods/training/resumable_training.h"
#include "methods/training/torch/torch_state.h"
#include "methods/training/torch/torch_threads.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/random.h"

namespace rfb::generator {
namespace {

constexpr std::int64_t kCheckpointFormat = 1;
constexpr const char* kCheckpointKind = "motion_vae";

using torch_support::FromEigen;
using torch_support::MatrixFromTensor;
using torch_support::Positions;
using torch_support::RowsToTensor;
using torch_support::VectorFromTensor;

// recover_from_ric on (B, T, dim) features (de-normalised) -> (B, T, J, 3). Mirrors
// motion::JointsFromFeatures: the half yaw of frame t is the sum of rows < t of column 0; the
// root's xz at t sums, for u = 1..t, row u-1's velocity turned into the world by frame u's
// heading; each ric position is turned by the inverse heading and put around the root's xz.
torch::Tensor RecoverJoints(const torch::Tensor& f) {
  using torch::indexing::Slice;
  const std::int64_t b = f.size(0), t = f.size(1), joints = (f.size(2) + 1) / 12;
  const torch::Tensor half_yaw = torch::cat({torch::zeros({b, 1}, f.options()), torch::cumsum(f.index({Slice(), Slice(0, t - 1), 0}), 1)}, 1);
  const torch::Tensor c = torch::cos(2 * half_yaw), s = torch::sin(2 * half_yaw);  // (B, T)
  const torch::Tensor vx = f.index({Slice(), Slice(0, t - 1), 1}), vz = f.index({Slice(), Slice(0, t - 1), 2});
  const torch::Tensor cu = c.index({Slice(), Slice(1, t)}), su = s.index({Slice(), Slice(1, t)});
  const torch::Tensor zero = torch::zeros({b, 1}, f.options());
  const torch::Tensor root_x = torch::cat({zero, torch::cumsum(cu * vx - su * vz, 1)}, 1);
  const torch::Tensor root_z = torch::cat({zero, torch::cumsum(su * vx + cu * vz, 1)}, 1);
  const torch::Tensor local = f.index({Slice(), Slice(), Slice(4, 4 + 3 * (joints - 1))}).reshape({b, t, joints - 1, 3});
  const torch::Tensor lx = local.select(3, 0), ly = local.select(3, 1), lz = local.select(3, 2);
  const torch::Tensor c3 = c.unsqueeze(2), s3 = s.unsqueeze(2);
  const torch::Tensor others = torch::stack({c3 * lx - s3 * lz + root_x.unsqueeze(2), ly, s3 * lx + c3 * lz + root_z.unsqueeze(2)}, 3);
  const torch::Tensor root = torch::stack({root_x, f.select(2, 3), root_z}, 2).unsqueeze(2);
  return torch::cat({root, others}, 2);
}

// A stack of transformer encoder layers with MLD's long skips (see the header).
struct SkipStackImpl : torch::nn::Module {
  SkipStackImpl(const VaeConfig& c) : norm(torch::nn::LayerNormOptions({c.model_dim})) {
    for (int i = 0; i < c.layers; ++i) {
      layers.push_back(register_module("layer" + std::to_string(i),
                                       torch::nn::TransformerEncoderLayer(torch::nn::TransformerEncoderLayerOptions(c.model_dim, c.heads)
                                                                              .dim_feedforward(c.ff_dim)
                                                                              .dropout(c.dropout)
                                                                              .activation(torch::kGELU))));
    }
    for (int i = 0; i < c.layers / 2; ++i) {
      merges.push_back(register_module("merge" + std::to_string(i), torch::nn::Linear(2 * c.model_dim, c.model_dim)));
    }
    register_module("norm", norm);
  }
  // x: (T, B, d); padding: (B, T) bool, true = a padded frame (or undefined).
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& padding) {
    const size_t half = layers.size() / 2;
    std::vector<torch::Tensor> kept;
    size_t i = 0;
    for (; i < half; ++i) {
      x = layers[i]->forward(x, torch::Tensor(), padding);
      kept.push_back(x);
    }
    if (layers.size() % 2 == 1) x = layers[i++]->forward(x, torch::Tensor(), padding);
    for (size_t j = 0; j < half; ++j, ++i) {
      x = merges[j](torch::cat({x, kept.back()}, -1));
      kept.pop_back();
      x = layers[i]->forward(x, torch::Tensor(), padding);
    }
    return norm(x);
  }
  std::vector<torch::nn::TransformerEncoderLayer> layers;
  std::vector<torch::nn::Linear> merges;
  torch::nn::LayerNorm norm;
};
TORCH_MODULE(SkipStack);

torch::nn::Conv1d Down(int d) { return torch::nn::Conv1d(torch::nn::Conv1dOptions(d, d, 4).stride(2).padding(1)); }
torch::nn::ConvTranspose1d Up(int d) {
  return torch::nn::ConvTranspose1d(torch::nn::ConvTranspose1dOptions(d, d, 4).stride(2).padding(1));
}

// valid: (B, T) float 1/0 -> every other (B, T/2), every fourth (B, T/4).
torch::Tensor Subsample(const torch::Tensor& valid, int factor) {
  return valid.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, factor)});
}

struct VaeNetImpl : torch::nn::Module {
  VaeNetImpl(int dim, const VaeConfig& c)
      : d(c.model_dim),
        tokens(c.global_tokens),
        embed(dim, c.model_dim),
        encoder(c),
        to_distribution(c.model_dim, 2 * c.latent_dim),
        from_latent(c.latent_dim, c.model_dim),
        decoder(c),
        to_features(c.model_dim, dim) {
    register_module("embed", embed);
    register_module("encoder", encoder);
    if (tokens > 0) {
      distribution_tokens = register_parameter("distribution_tokens", 0.02 * torch::randn({tokens, c.model_dim}));
    } else {
      down1 = register_module("down1", Down(c.model_dim));
      down2 = register_module("down2", Down(c.model_dim));
      up1 = register_module("up1", Up(c.model_dim));
      up2 = register_module("up2", Up(c.model_dim));
    }
    register_module("to_distribution", to_distribution);
    register_module("from_latent", from_latent);
    register_module("decoder", decoder);
    register_module("to_features", to_features);
  }
  // x: (B, T, dim) normalised; valid: (B, T) float, 1 on frames of the clip, each clip's length a
  // multiple of 4. Temporal: padded frames are zeroed before each convolution, so that a clip's
  // end sees the same zeros as the convolution's own padding when it is encoded alone.
  // Returns mean, log-variance: (B, T/4, latent), or (B, N, latent) for the global latent.
  std::pair<torch::Tensor, torch::Tensor> Encode(const torch::Tensor& x, const torch::Tensor& valid) {
    const std::int64_t b = x.size(0), t = x.size(1);
    torch::Tensor h = embed(x) + Positions(t, d).unsqueeze(0);
    if (tokens > 0) {
      h = torch::cat({distribution_tokens.unsqueeze(0).expand({b, tokens, d}), h}, 1);
      const torch::Tensor padding = torch::cat({torch::zeros({b, tokens}, torch::kBool), valid.lt(0.5)}, 1);
      h = encoder(h.transpose(0, 1), padding).narrow(0, 0, tokens).transpose(0, 1);  // (B, N, d)
    } else {
      h = encoder(h.transpose(0, 1), valid.lt(0.5)).transpose(0, 1);  // (B, T, d)
      h = (h * valid.unsqueeze(2)).transpose(1, 2);                      // (B, d, T)
      h = torch::gelu(down1(h)) * Subsample(valid, 2).unsqueeze(1);      // (B, d, T/2)
      h = down2(h).transpose(1, 2);                                      // (B, T/4, d)
    }
    const auto parts = to_distribution(h).chunk(2, -1);
    return {parts[0], parts[1]};
  }
  // z: (B, T/4, latent) (global: (B, N, latent)); valid: (B, T) float.
  torch::Tensor Decode(const torch::Tensor& z, const torch::Tensor& valid) {
    const std::int64_t b = valid.size(0), t = valid.size(1);
    torch::Tensor h;
    if (tokens > 0) {
      h = torch::cat({from_latent(z), Positions(t, d).unsqueeze(0).expand({b, t, d})}, 1);
      const torch::Tensor padding = torch::cat({torch::zeros({b, tokens}, torch::kBool), valid.lt(0.5)}, 1);
      h = decoder(h.transpose(0, 1), padding).narrow(0, tokens, t).transpose(0, 1);  // (B, T, d)
    } else {
      h = (from_latent(z) * Subsample(valid, 4).unsqueeze(2)).transpose(1, 2);  // (B, d, T/4)
      h = torch::gelu(up1(h)) * Subsample(valid, 2).unsqueeze(1);                 // (B, d, T/2)
      h = up2(h).transpose(1, 2) + Positions(t, d).unsqueeze(0);                 // (B, T, d)
      h = decoder(h.transpose(0, 1), valid.lt(0.5)).transpose(0, 1);
    }
    return to_features(h);
  }
  int d;
  std::int64_t tokens;  // 0 = temporal latent
  torch::nn::Linear embed;
  SkipStack encoder;
  torch::Tensor distribution_tokens;                       // (N, d), global latent only
  torch::nn::Conv1d down1{nullptr}, down2{nullptr};        // temporal latent only
  torch::nn::Linear to_distribution, from_latent;
  torch::nn::ConvTranspose1d up1{nullptr}, up2{nullptr};  // temporal latent only
  SkipStack decoder;
  torch::nn::Linear to_features;
};
TORCH_MODULE(VaeNet);

// --- Checkpoints --------------------------------------------------------------------------

struct Header {
  VaeConfig config;
  int feature_dim = 0;
  int window = 0;
  Eigen::VectorXd mean, std;
};

void WriteHeader(torch::serialize::OutputArchive& archive, const Header& h) {
  archive.write("format", torch::tensor({kCheckpointFormat}));
  archive.write("kind", torch::tensor(std::vector<std::int64_t>(kCheckpointKind, kCheckpointKind + std::strlen(kCheckpointKind))));
  const VaeConfig& c = h.config;
  archive.write("config", torch::tensor(std::vector<std::int64_t>{c.model_dim, c.layers, c.heads, c.ff_dim, c.latent_dim, h.feature_dim, h.window}));
  archive.write("dropout", torch::tensor(std::vector<double>{c.dropout}, torch::kDouble));
  // Written only for a global latent: the files of temporal VAEs stay as they were.
  if (c.global()) archive.write("global_tokens", torch::tensor(std::vector<std::int64_t>{c.global_tokens}));
  archive.write("mean", FromEigen(h.mean));
  archive.write("std", FromEigen(h.std));
}

Header ReadHeader(torch::serialize::InputArchive& archive, const std::string& path) {
  torch::Tensor format, kind, config, dropout, mean, std;
  if (!archive.try_read("format", format) || !archive.try_read("kind", kind) || kind.numel() != static_cast<std::int64_t>(std::strlen(kCheckpointKind))) {
    ThrowInputError(path, 0, "not a motion VAE checkpoint (rfb generator train-vae writes them)");
  }
  if (format.numel() != 1 || format.item<std::int64_t>() != kCheckpointFormat) {
    ThrowInputError(path, 0, "expected a motion VAE checkpoint of format " + std::to_string(kCheckpointFormat));
  }
  archive.read("config", config);
  archive.read("dropout", dropout);
  archive.read("mean", mean);
  archive.read("std", std);
  Header h;
  const auto c = config.accessor<std::int64_t, 1>();
  h.config = {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2]), static_cast<int>(c[3]), static_cast<int>(c[4]),
              dropout.item<double>()};
  h.feature_dim = static_cast<int>(c[5]);
  h.window = static_cast<int>(c[6]);
  torch::Tensor global_tokens;
  if (archive.try_read("global_tokens", global_tokens)) h.config.global_tokens = static_cast<int>(global_tokens.item<std::int64_t>());
  h.mean = VectorFromTensor(mean);
  h.std = VectorFromTensor(std);
  return h;
}

// The windows that cover `units` rows with windows of `window` rows (see the header): (start,
// first kept row within the window, rows kept). A cover of one window when units <= window.
struct Window {
  int start = 0, keep_from = 0, rows = 0;
};
std::vector<Window> Cover(int units, int window) {
  if (units <= window) return {{0, 0, units}};
  std::vector<Window> cover;
  int start = 0;
  for (; start + window <= units; start += window) cover.push_back({start, 0, window});
  const int rest = units - start;
  if (rest > 0) cover.push_back({units - window, window - rest, rest});
  return cover;
}

// A training batch: windows of normalised features padded to the batch's longest.
struct Batch {
  torch::Tensor x;      // (B, T, dim)
  torch::Tensor valid;  // (B, T) float
};

}  // namespace

std::string VaeConfig::Text() const {
  const std::string latent = global() ? std::to_string(global_tokens) + " x " + std::to_string(latent_dim) + " per clip (global)"
                                      : std::to_string(latent_dim) + " per " + std::to_string(kFramesPerLatent) + " frames";
  return "d " + std::to_string(model_dim) + ", " + std::to_string(layers) + " layers, " + std::to_string(heads) + " heads, ff " +
         std::to_string(ff_dim) + ", latent " + latent;
}

motion::JointPositions RecoverJointsWithTorch(const motion::Features& features) {
  torch::NoGradGuard no_grad;
  const torch::Tensor joints = RecoverJoints(RowsToTensor(features).unsqueeze(0))[0];
  return MatrixFromTensor(joints.reshape({joints.size(0), -1}));
}

struct MotionVae::Impl {
  Header header;
  VaeNet net{nullptr};
  std::string description;

  torch::Tensor Normalise(const motion::Features& f) const {
    const Eigen::ArrayXd inv = header.std.array().inverse();
    motion::Features n = ((f.array().rowwise() - header.mean.transpose().array()).rowwise() * inv.transpose()).matrix();
    return RowsToTensor(n);
  }
  void CheckFeatures(const motion::Features& f) const {
    if (f.cols() != header.feature_dim) {
      ThrowInputError("features", 0, "expected " + std::to_string(header.feature_dim) + " columns, got " + std::to_string(f.cols()));
    }
    if (f.rows() < kFramesPerLatent) ThrowInputError("features", 0, "expected at least 4 frames, got " + std::to_string(f.rows()));
    if (!f.allFinite()) ThrowInputError("features", 0, "non-finite feature value");
  }
};

MotionVae::MotionVae(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MotionVae::~MotionVae() = default;
MotionVae::MotionVae(MotionVae&&) noexcept = default;
MotionVae& MotionVae::operator=(MotionVae&&) noexcept = default;

void MotionVae::SetThreads(int threads) { training::SetTorchThreads(threads); }
const VaeConfig& MotionVae::config() const { return impl_->header.config; }
int MotionVae::window() const { return impl_->header.window; }
int MotionVae::feature_dim() const { return impl_->header.feature_dim; }
const Eigen::VectorXd& MotionVae::mean() const { return impl_->header.mean; }
const Eigen::VectorXd& MotionVae::std() const { return impl_->header.std; }
std::string MotionVae::Describe() const { return impl_->description; }

MotionVae MotionVae::Load(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) ThrowInputError(path, 0, "motion VAE checkpoint not found");
  return FromCheckpointBytes(ReadFileToString(path), path);
}

MotionVae MotionVae::FromCheckpointBytes(const std::string& bytes, const std::string& name) {
  auto impl = std::make_unique<Impl>();
  torch::serialize::InputArchive archive;
  try {
    std::istringstream in(bytes);
    archive.load_from(in);
  } catch (const c10::Error& e) {
    ThrowInputError(name, 0, std::string("not a torch archive: ") + e.what_without_backtrace());
  }
  impl->header = ReadHeader(archive, name);
  impl->net = VaeNet(impl->header.feature_dim, impl->header.config);
  torch::serialize::InputArchive model;
  archive.read("model", model);
  impl->net->load(model);
  impl->net->eval();
  impl->description = "motion VAE " + name + " (" + impl->header.config.Text() + ", window " + std::to_string(impl->header.window) + ")";
  return MotionVae(std::move(impl));
}

Eigen::MatrixXd MotionVae::Encode(const motion::Features& features) const {
  impl_->CheckFeatures(features);
  torch::NoGradGuard no_grad;
  const int frames = static_cast<int>(features.rows()) / kFramesPerLatent * kFramesPerLatent;
  const torch::Tensor x = impl_->Normalise(features.topRows(frames));
  const std::vector<Window> cover = Cover(frames, impl_->header.window);
  std::vector<torch::Tensor> windows;
  for (const Window& w : cover) windows.push_back(x.narrow(0, w.start, std::min(frames, impl_->header.window)));
  const torch::Tensor batch = torch::stack(windows);
  const torch::Tensor mean = impl_->net->Encode(batch, torch::ones({batch.size(0), batch.size(1)})).first;
  if (impl_->header.config.global()) return MatrixFromTensor(mean.reshape({-1, mean.size(2)}));  // N rows per window
  std::vector<torch::Tensor> kept;
  for (size_t i = 0; i < cover.size(); ++i) {
    kept.push_back(mean[static_cast<std::int64_t>(i)].narrow(0, cover[i].keep_from / kFramesPerLatent, cover[i].rows / kFramesPerLatent));
  }
  return MatrixFromTensor(torch::cat(kept, 0));
}

motion::Features MotionVae::Decode(const Eigen::MatrixXd& latents, int frames) const {
  const VaeConfig& config = impl_->header.config;
  if (latents.cols() != config.latent_dim || latents.rows() < 1) {
    ThrowInputError("latents", 0, "expected n >= 1 rows of " + std::to_string(config.latent_dim) + " columns, got " +
                                      std::to_string(latents.rows()) + " x " + std::to_string(latents.cols()));
  }
  torch::NoGradGuard no_grad;
  const torch::Tensor z = RowsToTensor(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(latents));
  std::vector<Window> cover;  // in frames
  torch::Tensor decoded;
  if (config.global()) {
    if (frames < kFramesPerLatent || frames % kFramesPerLatent != 0) {
      ThrowInputError("frames", 0, "a global-latent VAE decodes to a given number of frames, a multiple of 4 (got " + std::to_string(frames) + ")");
    }
    cover = Cover(frames, impl_->header.window);
    const auto expected = static_cast<Eigen::Index>(cover.size()) * config.global_tokens;
    if (latents.rows() != expected) {
      ThrowInputError("latents", 0, "expected " + std::to_string(expected) + " latent rows for " + std::to_string(frames) + " frames, got " +
                                        std::to_string(latents.rows()));
    }
    const int length = std::min(frames, impl_->header.window);
    const auto windows = static_cast<std::int64_t>(cover.size());
    decoded = impl_->net->Decode(z.view({windows, config.global_tokens, config.latent_dim}), torch::ones({windows, length}));
  } else {
    const int units = static_cast<int>(latents.rows()), window = impl_->header.window / kFramesPerLatent;
    if (frames != 0 && frames != kFramesPerLatent * units) {
      ThrowInputError("frames", 0, std::to_string(units) + " temporal latents decode to " + std::to_string(kFramesPerLatent * units) +
                                       " frames, not " + std::to_string(frames));
    }
    std::vector<torch::Tensor> windows;
    for (const Window& w : Cover(units, window)) {
      windows.push_back(z.narrow(0, w.start, std::min(units, window)));
      cover.push_back({w.start * kFramesPerLatent, w.keep_from * kFramesPerLatent, w.rows * kFramesPerLatent});
    }
    const torch::Tensor batch = torch::stack(windows);
    decoded = impl_->net->Decode(batch, torch::ones({batch.size(0), batch.size(1) * kFramesPerLatent}));
  }
  std::vector<torch::Tensor> kept;
  for (size_t i = 0; i < cover.size(); ++i) kept.push_back(decoded[static_cast<std::int64_t>(i)].narrow(0, cover[i].keep_from, cover[i].rows));
  const Eigen::MatrixXd normalised = MatrixFromTensor(torch::cat(kept, 0));
  motion::Features out = ((normalised.array().rowwise() * impl_->header.std.transpose().array()).rowwise() +
                          impl_->header.mean.transpose().array())
                             .matrix();
  return out;
}

motion::Features MotionVae::Reconstruct(const motion::Features& features) const {
  return Decode(Encode(features), static_cast<int>(features.rows()) / kFramesPerLatent * kFramesPerLatent);
}

VaeTrainSummary MotionVae::Train(const motion::Dataset& dataset, const VaeConfig& config, const VaeTrainOptions& options,
                                 const std::string& out) {
  const auto start_time = std::chrono::steady_clock::now();
  auto split = dataset.splits.find("train");
  if (split == dataset.splits.end() || split->second.empty()) ThrowInputError(dataset.root + "/train.txt", 0, "expected a non-empty train split");
  if (dataset.mean.size() == 0) ThrowInputError(dataset.root + "/Mean.npy", 0, "expected the dataset's Mean.npy and Std.npy");
  if (options.batch_size < 1) ThrowInputError("--batch", 0, "expected a batch of at least 1");
  if (options.window < 2 * kFramesPerLatent || options.window % kFramesPerLatent != 0) {
    ThrowInputError("--window", 0, "expected a multiple of 4 frames, at least 8, got " + std::to_string(options.window));
  }
  if (config.model_dim % config.heads != 0 || config.model_dim % 2 != 0) {
    ThrowInputError("--model-dim", 0, "expected an even model dimension divisible by --heads");
  }
  if (config.layers < 1 || config.latent_dim < 1 || config.ff_dim < 1) ThrowInputError("--layers", 0, "expected positive sizes");
  if (config.global_tokens < 0) ThrowInputError("--global-tokens", 0, "expected 0 (temporal latent) or a positive number of tokens");

  // Normalised train clips with 40 <= rows < 200, cut to a multiple of 4 frames.
  VaeTrainSummary summary;
  std::vector<torch::Tensor> clips;
  const Eigen::ArrayXd inv_std = dataset.std.array().inverse();
  for (const std::string& id : split->second) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "train clip without features");
    const int rows = static_cast<int>(clip->features.rows());
    if (rows < kMinClipFrames || rows >= kMaxClipFrames) {
      ++summary.skipped_clips;
      continue;
    }
    const int frames = rows / kFramesPerLatent * kFramesPerLatent;
    const motion::Features n =
        ((clip->features.topRows(frames).array().rowwise() - dataset.mean.transpose().array()).rowwise() * inv_std.transpose()).matrix();
    clips.push_back(RowsToTensor(n));
  }
  if (static_cast<int>(clips.size()) < options.batch_size) {
    ThrowInputError(dataset.root + "/train.txt", 0, "expected at least one batch of " + std::to_string(options.batch_size) +
                                                        " train clips with 40 to 199 frames, got " + std::to_string(clips.size()));
  }
  summary.clips = static_cast<int>(clips.size());
  const int dim = static_cast<int>(clips.front().size(1));
  const torch::Tensor mean_t = FromEigen(dataset.mean).to(torch::kFloat), std_t = FromEigen(dataset.std).to(torch::kFloat);

  training::SetTorchThreads(options.threads);
  torch::manual_seed(options.seed);
  Header header{config, dim, options.window, dataset.mean, dataset.std};
  VaeNet net(dim, config);
  torch::optim::AdamW optimizer(net->parameters(), torch::optim::AdamWOptions(options.learning_rate).weight_decay(options.weight_decay));
  // Everything that decides the batches; a state of another run is refused.
  training::RunKey run_key;
  run_key.numbers = {static_cast<double>(options.seed), options.learning_rate, options.weight_decay, static_cast<double>(options.batch_size),
                     static_cast<double>(options.window), options.joint_weight, options.kl_weight, static_cast<double>(clips.size()),
                     static_cast<double>(dim), config.dropout};
  if (options.cosine_decay) run_key.numbers.push_back(options.epochs);  // every epoch's rate depends on it (a constant-rate key is unchanged)
  run_key.text = config.Text() + " mean " +
                 HashText(Fnv1a(std::string_view(reinterpret_cast<const char*>(dataset.mean.data()), sizeof(double) * dataset.mean.size())));
  const int batches = static_cast<int>(clips.size()) / options.batch_size;
  const std::string state_path = out + ".state";
  training::Position start;
  if (options.resume) {
    if (std::optional<training::LoadedModelState> state = training::LoadModelState(state_path, run_key, *net, optimizer)) {
      start = state->position;
      summary.resumed_epoch = start.epoch;
      summary.resumed_batch = start.batch;
    }
  }
  if (summary.resumed_epoch < 0 && !options.init_from.empty()) {
    const MotionVae other = Load(options.init_from);
    const Header& h = other.impl_->header;
    if (h.config.Text() != config.Text() || h.config.dropout != config.dropout || h.feature_dim != dim)
      ThrowInputError(options.init_from, 0, "its VAE (" + h.config.Text() + ", " + std::to_string(h.feature_dim) +
                                                " features) has other sizes than this run's (" + config.Text() + ", " + std::to_string(dim) + ")");
    if (h.mean != dataset.mean || h.std != dataset.std)
      ThrowInputError(options.init_from, 0, "trained with other feature statistics (Mean.npy/Std.npy) than " + dataset.root + "'s");
    if (config.global() && h.window != options.window)
      ThrowInputError(options.init_from, 0, "a global-latent VAE of window " + std::to_string(h.window) + ", this run's is " +
                                                std::to_string(options.window));
    torch::NoGradGuard no_grad;
    const auto source = other.impl_->net->named_parameters();
    for (auto& p : net->named_parameters()) p.value().copy_(source[p.key()]);
    summary.warm_started = true;
  }
  auto write_checkpoint = [&] {
    training::SaveModelCheckpoint(out, *net, [&](torch::serialize::OutputArchive& archive) { WriteHeader(archive, header); });
  };
  auto save = [&](const training::Position& position, bool epoch_finished) {
    training::SaveModelState(state_path, run_key, position, *net, optimizer);
    if (epoch_finished) write_checkpoint();  // the latest finished epoch is always usable
  };

  net->train();
  std::vector<int> order(clips.size());
  auto begin_epoch = [&](int epoch) {
    if (options.cosine_decay) training::SetLearningRate(optimizer, training::CosineDecayLearningRate(options.learning_rate, epoch, options.epochs));
    // The epoch's order depends only on (seed, epoch).
    std::mt19937_64 order_rng(BatchSeed(options.seed, epoch, -1));
    std::iota(order.begin(), order.end(), 0);
    for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[UniformBelow(order_rng, i + 1)]);
  };
  auto train_batch = [&](int epoch, int b) {
    const std::uint64_t batch_seed = BatchSeed(options.seed, epoch, b);
    std::mt19937_64 rng(batch_seed);
    torch::manual_seed(batch_seed);
    // A random crop of `window` frames from each clip (the whole clip when it is shorter).
    std::vector<torch::Tensor> crops;
    std::vector<std::int64_t> lengths;
    std::int64_t longest = 0;
    for (int i = 0; i < options.batch_size; ++i) {
      const torch::Tensor& clip = clips[static_cast<size_t>(order[static_cast<size_t>(b * options.batch_size + i)])];
      const std::int64_t frames = clip.size(0), length = std::min<std::int64_t>(frames, options.window);
      const std::int64_t offset = static_cast<std::int64_t>(UniformBelow(rng, static_cast<std::uint64_t>(frames - length + 1)));
      crops.push_back(clip.narrow(0, offset, length));
      lengths.push_back(length);
      longest = std::max(longest, length);
    }
    Batch batch{torch::zeros({options.batch_size, longest, dim}), torch::zeros({options.batch_size, longest})};
    for (int i = 0; i < options.batch_size; ++i) {
      batch.x[i].narrow(0, 0, lengths[static_cast<size_t>(i)]).copy_(crops[static_cast<size_t>(i)]);
      batch.valid[i].narrow(0, 0, lengths[static_cast<size_t>(i)]).fill_(1.0);
    }
    const auto [mu, logvar] = net->Encode(batch.x, batch.valid);
    const torch::Tensor z = mu + torch::exp(0.5 * logvar) * torch::randn_like(mu);
    const torch::Tensor pred = net->Decode(z, batch.valid);
    const torch::Tensor frames = batch.valid.sum();
    const torch::Tensor feature_loss = (torch::smooth_l1_loss(pred, batch.x, at::Reduction::None).mean(-1) * batch.valid).sum() / frames;
    torch::Tensor loss = feature_loss;
    if (options.joint_weight > 0) {
      const torch::Tensor joints_pred = RecoverJoints(pred * std_t + mean_t);
      const torch::Tensor joints_true = RecoverJoints(batch.x * std_t + mean_t);
      const torch::Tensor joint_loss =
          (torch::smooth_l1_loss(joints_pred, joints_true, at::Reduction::None).mean({2, 3}) * batch.valid).sum() / frames;
      loss = loss + options.joint_weight * joint_loss;
    }
    const torch::Tensor tokens = config.global() ? torch::ones({options.batch_size, config.global_tokens}) : Subsample(batch.valid, kFramesPerLatent);
    const torch::Tensor kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).mean(-1);
    loss = loss + options.kl_weight * (kl * tokens).sum() / tokens.sum();
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    return loss.item<double>();
  };
  training::LoopOptions loop;
  loop.epochs = options.epochs;
  loop.batches = batches;
  loop.stop = options.stop;
  loop.progress_every = options.progress_every;
  loop.progress = options.progress;
  const training::LoopResult result = training::RunEpochs(loop, start, begin_epoch, train_batch, save);
  summary.stopped = result.stopped;
  summary.first_epoch_loss = result.first_epoch_loss;
  summary.last_epoch_loss = result.last_epoch_loss;
  summary.epochs_done = result.epochs_done;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  if (result.stopped) return summary;
  net->eval();
  write_checkpoint();
  return summary;
}

}  // namespace rfb::generator
