// The motion generator's networks (text encoder and denoiser), its training on precomputed VAE
// latents, DDIM sampling with classifier-free guidance, and its checkpoints. The only file of
// the latent diffusion that includes libtorch.
#include "methods/generator/latent_diffusion.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <future>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <string_view>

#include "methods/evaluator/training_record.h"
#include "methods/generator/torch_support.h"
#include "methods/training/torch/torch_state.h"
#include "methods/training/torch/torch_threads.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/random.h"

namespace rfb::generator {
namespace {

using torch_support::FromEigen;
using torch_support::MatrixFromTensor;
using torch_support::Positions;
using torch_support::RowsToTensor;
using torch_support::VectorFromTensor;

constexpr std::int64_t kCheckpointFormat = 1;
// The longest training caption range after the cut to a multiple of 4 (kMaxClipFrames - 1 = 199
// rows -> 196): the window a global VAE needs to give every training caption one latent set.
constexpr int kLongestGlobalFrames = (kMaxClipFrames - 1) / kFramesPerLatent * kFramesPerLatent;
constexpr const char* kCheckpointKind = "motion_generator";

// Sinusoidal embedding of diffusion timesteps: t (B) -> (B, d), [sin(t f_i), cos(t f_i)] with
// f_i = 10000^(-i / (d/2)).
torch::Tensor TimestepEmbedding(const torch::Tensor& t, std::int64_t d) {
  const std::int64_t half = d / 2;
  const torch::Tensor freqs =
      torch::exp(torch::arange(half, torch::kFloat) * (-std::log(10000.0) / static_cast<double>(half)));
  const torch::Tensor args = t.to(torch::kFloat).unsqueeze(1) * freqs.unsqueeze(0);
  return torch::cat({torch::sin(args), torch::cos(args)}, 1);
}

torch::nn::TransformerEncoderLayer Layer(const DenoiserConfig& c) {
  return torch::nn::TransformerEncoderLayer(torch::nn::TransformerEncoderLayerOptions(c.model_dim, c.heads)
                                                .dim_feedforward(c.ff_dim)
                                                .dropout(c.dropout)
                                                .activation(torch::kGELU));
}

struct GeneratorNetImpl : torch::nn::Module {
  GeneratorNetImpl(int word_dim, int latent_dim, const DenoiserConfig& c)
      : d(c.model_dim),
        word_in(word_dim, c.model_dim),
        text_norm(torch::nn::LayerNormOptions({c.model_dim})),
        time_in(c.model_dim, c.model_dim),
        time_out(c.model_dim, c.model_dim),
        latent_in(latent_dim, c.model_dim),
        out_norm(torch::nn::LayerNormOptions({c.model_dim})),
        out(c.model_dim, latent_dim) {
    register_module("word_in", word_in);
    begin = register_parameter("begin", 0.02 * torch::randn({c.model_dim}));
    for (int i = 0; i < c.text_layers; ++i)
      text_layers.push_back(register_module("text" + std::to_string(i), Layer(c)));
    register_module("text_norm", text_norm);
    register_module("time_in", time_in);
    register_module("time_out", time_out);
    register_module("latent_in", latent_in);
    text_segment = register_parameter("text_segment", 0.02 * torch::randn({c.model_dim}));
    latent_segment = register_parameter("latent_segment", 0.02 * torch::randn({c.model_dim}));
    for (int i = 0; i < c.layers; ++i) layers.push_back(register_module("layer" + std::to_string(i), Layer(c)));
    register_module("out_norm", out_norm);
    register_module("out", out);
  }

  // The text encoder: words (B, W, word_dim), word_valid (B, W) float 1/0 -> the text tokens
  // [begin, words] (B, W + 1, d) and their key padding (B, W + 1) bool (the begin token never
  // padded). It depends on neither x nor t, so the sampler encodes once for all its steps.
  std::pair<torch::Tensor, torch::Tensor> EncodeText(const torch::Tensor& words, const torch::Tensor& word_valid) {
    const std::int64_t b = words.size(0), w = words.size(1);
    torch::Tensor text =
        torch::cat({begin.view({1, 1, d}).expand({b, 1, d}), word_in(words)}, 1) + Positions(w + 1, d).unsqueeze(0);
    const torch::Tensor text_padding = torch::cat({torch::zeros({b, 1}, torch::kBool), word_valid.lt(0.5)}, 1);
    torch::Tensor h = text.transpose(0, 1);
    for (auto& layer : text_layers) h = layer->forward(h, torch::Tensor(), text_padding);
    return {text_norm(h).transpose(0, 1) + text_segment, text_padding};
  }

  // The denoiser: encoded text (EncodeText); x (B, L, latent) noised, normalised; latent_valid
  // (B, L) float; t (B) timesteps -> predicted noise (B, L, latent).
  torch::Tensor Denoise(const torch::Tensor& text, const torch::Tensor& text_padding, const torch::Tensor& x,
                        const torch::Tensor& latent_valid, const torch::Tensor& t) {
    const std::int64_t b = x.size(0), l = x.size(1);
    const torch::Tensor time = time_out(torch::silu(time_in(TimestepEmbedding(t, d)))).unsqueeze(1);  // (B, 1, d)
    const torch::Tensor latents = latent_in(x) + Positions(l, d).unsqueeze(0) + latent_segment;
    torch::Tensor h = torch::cat({time, text, latents}, 1).transpose(0, 1);
    const torch::Tensor padding =
        torch::cat({torch::zeros({b, 1}, torch::kBool), text_padding, latent_valid.lt(0.5)}, 1);
    for (auto& layer : layers) h = layer->forward(h, torch::Tensor(), padding);
    return out(out_norm(h.transpose(0, 1).narrow(1, 1 + text.size(1), l)));
  }

  // The sampler's denoiser: the same network as Denoise, for inference only (no autograd, no
  // dropout), with what does not change over the DDIM steps computed once by the caller and each
  // transformer layer run as ONE fused op (ATen's _transformer_encoder_layer_fwd: in-projection,
  // masked softmax attention, out-projection, residuals, LayerNorms and feed-forward, batch
  // first), instead of libtorch's MultiheadAttention that re-derives the masks and transposes
  // in every layer. Equal to Denoise to float rounding (tested). `prefix`: the rows' [timestep
  // token, text tokens] (B, 1 + W, d); `positions`: the latent tokens' (L, d) positions;
  // `padding` (B, 1 + W + L) bool, or undefined when no row has a padded token (the op then
  // takes its unmasked softmax).
  torch::Tensor DenoiseForSampling(const torch::Tensor& prefix, const torch::Tensor& x, const torch::Tensor& positions,
                                   const torch::Tensor& padding) {
    const std::int64_t l = x.size(1);
    torch::Tensor h = torch::cat({prefix, latent_in(x) + positions + latent_segment}, 1);  // (2B, S, d)
    for (auto& layer : layers) {
      const auto& attention = layer->self_attn;
      h = at::_transformer_encoder_layer_fwd(
          h, d, attention->options.num_heads(), attention->in_proj_weight, attention->in_proj_bias,
          attention->out_proj->weight, attention->out_proj->bias, /*use_gelu=*/true, /*norm_first=*/false,
          layer->norm1->options.eps(), layer->norm1->weight, layer->norm1->bias, layer->norm2->weight,
          layer->norm2->bias, layer->linear1->weight, layer->linear1->bias, layer->linear2->weight,
          layer->linear2->bias, padding.defined() ? c10::optional<at::Tensor>(padding) : c10::nullopt,
          /*mask_type: a (B, S) key padding mask=*/1);
    }
    return out(out_norm(h.narrow(1, prefix.size(1), l)));
  }

  // The timestep tokens of the timesteps t (n) -> (n, d), as Denoise computes them.
  torch::Tensor TimeTokens(const torch::Tensor& t) { return time_out(torch::silu(time_in(TimestepEmbedding(t, d)))); }

  torch::Tensor forward(const torch::Tensor& words, const torch::Tensor& word_valid, const torch::Tensor& x,
                        const torch::Tensor& latent_valid, const torch::Tensor& t) {
    const auto [text, text_padding] = EncodeText(words, word_valid);
    return Denoise(text, text_padding, x, latent_valid, t);
  }

  std::int64_t d;
  torch::nn::Linear word_in;
  torch::Tensor begin, text_segment, latent_segment;
  std::vector<torch::nn::TransformerEncoderLayer> text_layers, layers;
  torch::nn::LayerNorm text_norm;
  torch::nn::Linear time_in, time_out, latent_in;
  torch::nn::LayerNorm out_norm;
  torch::nn::Linear out;
};
TORCH_MODULE(GeneratorNet);

// Word vectors of a batch of captions, padded: nullptr = the empty condition (no words).
struct TextBatch {
  torch::Tensor words;  // (B, W, word_dim)
  torch::Tensor valid;  // (B, W) float
};
TextBatch MakeTextBatch(const std::vector<const MatrixRXf*>& captions, int word_dim) {
  std::int64_t longest = 0;
  for (const MatrixRXf* c : captions) longest = std::max<std::int64_t>(longest, c ? c->rows() : 0);
  const auto b = static_cast<std::int64_t>(captions.size());
  TextBatch batch{torch::zeros({b, longest, word_dim}), torch::zeros({b, longest})};
  for (std::int64_t i = 0; i < b; ++i) {
    const MatrixRXf* c = captions[static_cast<size_t>(i)];
    if (!c || c->rows() == 0) continue;
    std::memcpy(batch.words[i].data_ptr<float>(), c->data(), sizeof(float) * static_cast<size_t>(c->size()));
    batch.valid[i].narrow(0, 0, c->rows()).fill_(1.0);
  }
  return batch;
}

// TextBatch through the text encoder.
struct EncodedText {
  torch::Tensor tokens;   // (B, W + 1, d)
  torch::Tensor padding;  // (B, W + 1) bool
};

// Latent sequences (rows x latent, normalised) padded into (B, L, latent) and their mask.
struct LatentBatch {
  torch::Tensor x;      // (B, L, latent)
  torch::Tensor valid;  // (B, L) float
};
LatentBatch PadLatents(const std::vector<torch::Tensor>& sequences, std::int64_t latent_dim) {
  std::int64_t longest = 0;
  for (const torch::Tensor& s : sequences) longest = std::max(longest, s.size(0));
  const auto b = static_cast<std::int64_t>(sequences.size());
  LatentBatch batch{torch::zeros({b, longest, latent_dim}), torch::zeros({b, longest})};
  for (std::int64_t i = 0; i < b; ++i) {
    const torch::Tensor& s = sequences[static_cast<size_t>(i)];
    batch.x[i].narrow(0, 0, s.size(0)).copy_(s);
    batch.valid[i].narrow(0, 0, s.size(0)).fill_(1.0);
  }
  return batch;
}

// --- Checkpoints --------------------------------------------------------------------------

struct Header {
  DenoiserConfig config;
  int word_dim = 0, latent_dim = 0;
  Eigen::VectorXd latent_mean, latent_std;
  std::vector<int> train_rows;
  std::uint64_t word_vectors_checksum = 0;
  std::vector<std::uint64_t> trained_clips;
  std::string vae_bytes;  // the VAE checkpoint file, embedded
};

torch::Tensor BytesTensor(const std::string& bytes) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(bytes.size())}, torch::kUInt8);
  std::memcpy(t.data_ptr<std::uint8_t>(), bytes.data(), bytes.size());
  return t;
}
torch::Tensor HashesTensor(const std::vector<std::uint64_t>& hashes) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(hashes.size())}, torch::kLong);
  std::memcpy(t.data_ptr<std::int64_t>(), hashes.data(), sizeof(std::uint64_t) * hashes.size());  // bits kept
  return t;
}

void WriteHeader(torch::serialize::OutputArchive& archive, const Header& h) {
  archive.write("format", torch::tensor({kCheckpointFormat}));
  archive.write("kind", BytesTensor(kCheckpointKind));
  const DenoiserConfig& c = h.config;
  archive.write("config", torch::tensor(std::vector<std::int64_t>{c.model_dim, c.layers, c.text_layers, c.heads,
                                                                  c.ff_dim, h.word_dim, h.latent_dim}));
  archive.write("dropout", torch::tensor(std::vector<double>{c.dropout}, torch::kDouble));
  archive.write("latent_mean", FromEigen(h.latent_mean));
  archive.write("latent_std", FromEigen(h.latent_std));
  archive.write("train_rows", torch::tensor(std::vector<std::int64_t>(h.train_rows.begin(), h.train_rows.end())));
  archive.write("word_vectors_checksum", HashesTensor({h.word_vectors_checksum}));
  archive.write("trained_clips", HashesTensor(h.trained_clips));
  archive.write("vae", BytesTensor(h.vae_bytes));
}

Header ReadHeader(torch::serialize::InputArchive& archive, const std::string& path) {
  torch::Tensor format, kind, config, dropout, mean, std, rows, checksum, clips, vae;
  const std::string expected_kind = kCheckpointKind;
  if (!archive.try_read("format", format) || !archive.try_read("kind", kind) || kind.scalar_type() != torch::kUInt8 ||
      std::string(reinterpret_cast<const char*>(kind.data_ptr<std::uint8_t>()), static_cast<size_t>(kind.numel())) !=
          expected_kind) {
    ThrowInputError(path, 0, "not a motion generator checkpoint (rfb generator train-mg writes them)");
  }
  if (format.numel() != 1 || format.item<std::int64_t>() != kCheckpointFormat) {
    ThrowInputError(path, 0, "expected a motion generator checkpoint of format " + std::to_string(kCheckpointFormat));
  }
  const std::vector<std::pair<const char*, torch::Tensor*>> fields = {
      {"config", &config},       {"dropout", &dropout}, {"latent_mean", &mean},
      {"latent_std", &std},      {"train_rows", &rows}, {"word_vectors_checksum", &checksum},
      {"trained_clips", &clips}, {"vae", &vae}};
  for (const auto& [name, tensor] : fields) {
    if (!archive.try_read(name, *tensor))
      ThrowInputError(path, 0, std::string("motion generator checkpoint without '") + name + "'");
  }
  Header h;
  const auto c = config.accessor<std::int64_t, 1>();
  h.config = {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2]),
              static_cast<int>(c[3]), static_cast<int>(c[4]), dropout.item<double>()};
  h.word_dim = static_cast<int>(c[5]);
  h.latent_dim = static_cast<int>(c[6]);
  h.latent_mean = VectorFromTensor(mean);
  h.latent_std = VectorFromTensor(std);
  const torch::Tensor r = rows.contiguous();
  for (std::int64_t i = 0; i < r.numel(); ++i) h.train_rows.push_back(static_cast<int>(r.data_ptr<std::int64_t>()[i]));
  std::memcpy(&h.word_vectors_checksum, checksum.data_ptr<std::int64_t>(), sizeof(std::uint64_t));
  h.trained_clips.resize(static_cast<size_t>(clips.numel()));
  std::memcpy(h.trained_clips.data(), clips.contiguous().data_ptr<std::int64_t>(),
              sizeof(std::uint64_t) * h.trained_clips.size());
  h.vae_bytes.assign(reinterpret_cast<const char*>(vae.contiguous().data_ptr<std::uint8_t>()),
                     static_cast<size_t>(vae.numel()));
  return h;
}

void CheckConfig(const DenoiserConfig& c) {
  if (c.model_dim < 2 || c.model_dim % 2 != 0 || c.heads < 1 || c.model_dim % c.heads != 0) {
    ThrowInputError("--model-dim", 0, "expected an even model dimension divisible by --heads");
  }
  if (c.layers < 1 || c.text_layers < 1 || c.ff_dim < 1)
    ThrowInputError("--layers", 0, "expected at least one layer of each kind and --ff-dim >= 1");
  if (!(c.dropout >= 0.0 && c.dropout < 1.0)) ThrowInputError("--dropout", 0, "expected a dropout in [0, 1)");
}

// --- Training data ------------------------------------------------------------------------

struct TrainingCaption {
  int sequence = 0;  // index into TrainingSet::sequences
  MatrixRXf words;   // word vectors
};
struct TrainingSet {
  std::vector<torch::Tensor> sequences;  // the VAE's latent means (rows x latent, float), raw units
  std::vector<std::vector<TrainingCaption>> clips;
  std::vector<int> rows;  // length of every caption, rows of 4 frames
  std::vector<std::uint64_t> clip_hashes;
  int skipped_clips = 0;
  int captions = 0;
};

// Every caption of the clips `ids` whose frame range has 40 to 199 feature rows, its words and
// the VAE latents of that range (one encoding per distinct range of a clip).
TrainingSet BuildTrainingSet(const motion::Dataset& dataset, const std::vector<std::string>& ids, const MotionVae& vae,
                             const evaluator::WordVectors& vectors) {
  TrainingSet set;
  std::vector<std::string> used;
  for (const std::string& id : ids) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0)
      ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "clip without features");
    if (clip->features.cols() != vae.feature_dim()) {
      ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0,
                      "expected " + std::to_string(vae.feature_dim()) + "-d features (the VAE's), got " +
                          std::to_string(clip->features.cols()));
    }
    std::map<std::pair<int, int>, int> ranges;
    std::vector<TrainingCaption> captions;
    const int frames = static_cast<int>(clip->features.rows());
    for (const motion::Caption& caption : clip->captions) {
      const auto [begin, end] = motion::CaptionFrameRange(caption, frames, motion::kHumanML3DFps);
      if (end - begin < kMinClipFrames || end - begin >= kMaxClipFrames) continue;
      if (SplitCaptionWords(caption.text).empty()) continue;
      auto [it, fresh] = ranges.emplace(std::pair{begin, end}, static_cast<int>(set.sequences.size()));
      if (fresh) {
        const Eigen::MatrixXd z = vae.Encode(clip->features.middleRows(begin, end - begin));
        set.sequences.push_back(RowsToTensor(torch_support::RowMatrixXd(z)));
      }
      TrainingCaption tc{it->second,
                         EmbedCaption(caption.text, vectors, dataset.root + "/texts/" + id + ".txt").vectors};
      set.rows.push_back((end - begin) / kFramesPerLatent);  // = a temporal VAE's latent rows of the range
      captions.push_back(std::move(tc));
    }
    if (captions.empty()) {
      ++set.skipped_clips;
      continue;
    }
    set.captions += static_cast<int>(captions.size());
    set.clips.push_back(std::move(captions));
    used.push_back(id);
  }
  set.clip_hashes = evaluator::ClipContentHashes(dataset, used);
  return set;
}

// Per-dimension mean and std (N - 1 divisor, floored at 1e-6) of every latent row.
std::pair<Eigen::VectorXd, Eigen::VectorXd> LatentStats(const std::vector<torch::Tensor>& sequences) {
  const torch::Tensor all = torch::cat(sequences, 0).to(torch::kDouble);
  const torch::Tensor std = all.size(0) > 1 ? all.std(0) : torch::ones({all.size(1)}, torch::kDouble);
  return {VectorFromTensor(all.mean(0)), VectorFromTensor(std.clamp_min(1e-6))};
}

std::uint64_t HashVector(const Eigen::VectorXd& v) {
  return Fnv1a(
      std::string_view(reinterpret_cast<const char*>(v.data()), sizeof(double) * static_cast<size_t>(v.size())));
}

// x_T of a sample: rows x latent standard normal draws of a generator seeded with `seed` alone.
torch::Tensor NoiseRows(int rows, int latent_dim, std::uint64_t seed) {
  at::Generator generator = at::detail::createCPUGenerator(seed);
  return at::randn({rows, latent_dim}, generator, torch::kFloat);
}

double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// The shared training of Train and Finetune: `net` starts from its current weights (or from the
// state file, when there is one of the same run).
DiffusionTrainSummary RunTraining(const Header& header, GeneratorNet net, const TrainingSet& set,
                                  const DiffusionTrainOptions& options, const std::string& run_text,
                                  const std::string& out, DiffusionTrainSummary summary,
                                  std::chrono::steady_clock::time_point start_time) {
  if (options.batch_size < 1) ThrowInputError("--batch", 0, "expected a batch of at least 1");
  if (static_cast<int>(set.clips.size()) < options.batch_size) {
    ThrowInputError(out, 0,
                    "expected at least one batch of " + std::to_string(options.batch_size) +
                        " clips with a caption of 40 to 199 frames, got " + std::to_string(set.clips.size()));
  }
  if (!(options.learning_rate > 0.0)) ThrowInputError("--lr", 0, "expected a positive learning rate");
  if (!(options.caption_dropout >= 0.0 && options.caption_dropout < 1.0))
    ThrowInputError("--caption-dropout", 0, "expected a value in [0, 1)");
  if (!(options.word_dropout >= 0.0 && options.word_dropout < 1.0))
    ThrowInputError("--word-dropout", 0, "expected a value in [0, 1)");
  summary.clips = static_cast<int>(set.clips.size());
  summary.captions = set.captions;
  summary.skipped_clips = set.skipped_clips;

  const torch::Tensor mean = FromEigen(header.latent_mean).to(torch::kFloat),
                      std = FromEigen(header.latent_std).to(torch::kFloat);
  std::vector<torch::Tensor> normalised;
  for (const torch::Tensor& s : set.sequences) normalised.push_back((s - mean) / std);
  const NoiseSchedule schedule = NoiseSchedule::ScaledLinear(kDiffusionTrainSteps);

  torch::optim::AdamW optimizer(net->parameters(),
                                torch::optim::AdamWOptions(options.learning_rate).weight_decay(options.weight_decay));
  training::RunKey run_key;
  run_key.numbers = {static_cast<double>(options.seed),
                     options.learning_rate,
                     options.weight_decay,
                     static_cast<double>(options.batch_size),
                     options.caption_dropout,
                     options.word_dropout,
                     static_cast<double>(set.clips.size()),
                     static_cast<double>(set.captions),
                     static_cast<double>(header.word_dim)};
  if (options.cosine_decay) run_key.numbers.push_back(options.loop.epochs);  // every epoch's rate depends on it (a constant-rate key is unchanged)
  run_key.text = header.config.Text() + " " + run_text + " latents " +
                 HashText(HashVector(header.latent_mean) ^ HashVector(header.latent_std)) + " vae " +
                 HashText(Fnv1a(header.vae_bytes));
  const std::string state_path = out + ".state";
  training::Position start;
  if (options.resume) {
    if (std::optional<training::LoadedModelState> state = training::LoadModelState(state_path, run_key, *net, optimizer)) {
      start = state->position;
      summary.resumed_epoch = start.epoch;
      summary.resumed_batch = start.batch;
    }
  }
  auto write_checkpoint = [&] {
    training::SaveModelCheckpoint(out, *net, [&](torch::serialize::OutputArchive& archive) { WriteHeader(archive, header); });
  };
  auto save = [&](const training::Position& position, bool epoch_finished) {
    training::SaveModelState(state_path, run_key, position, *net, optimizer);
    if (epoch_finished) write_checkpoint();  // the latest finished epoch is always usable
  };

  net->train();
  std::vector<int> order(set.clips.size());
  auto begin_epoch = [&](int epoch) {
    if (options.cosine_decay) training::SetLearningRate(optimizer, training::CosineDecayLearningRate(options.learning_rate, epoch, options.loop.epochs));
    std::mt19937_64 order_rng(BatchSeed(options.seed, epoch, -1));
    std::iota(order.begin(), order.end(), 0);
    for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[UniformBelow(order_rng, i + 1)]);
  };
  auto train_batch = [&](int epoch, int b) {
    const std::uint64_t batch_seed = BatchSeed(options.seed, epoch, b);
    std::mt19937_64 rng(batch_seed);
    torch::manual_seed(batch_seed);
    std::vector<torch::Tensor> x0;
    std::vector<MatrixRXf> words;  // after caption and word dropout
    std::vector<std::int64_t> timesteps;
    for (int i = 0; i < options.batch_size; ++i) {
      const std::vector<TrainingCaption>& captions =
          set.clips[static_cast<size_t>(order[static_cast<size_t>(b * options.batch_size + i)])];
      const TrainingCaption& caption = captions[UniformBelow(rng, captions.size())];
      x0.push_back(normalised[static_cast<size_t>(caption.sequence)]);
      timesteps.push_back(static_cast<std::int64_t>(UniformBelow(rng, kDiffusionTrainSteps)));
      const bool dropped = Uniform01(rng) < options.caption_dropout;
      MatrixRXf w = dropped ? MatrixRXf(0, header.word_dim) : caption.words;
      for (Eigen::Index r = 0; r < w.rows(); ++r) {
        if (Uniform01(rng) < options.word_dropout) w.row(r).setZero();  // the unknown-word fallback
      }
      words.push_back(std::move(w));
    }
    std::vector<const MatrixRXf*> pointers;
    for (const MatrixRXf& w : words) pointers.push_back(&w);
    const TextBatch text = MakeTextBatch(pointers, header.word_dim);
    const LatentBatch batch = PadLatents(x0, header.latent_dim);
    std::vector<float> a_t;
    for (std::int64_t t : timesteps) a_t.push_back(static_cast<float>(schedule.alphas_cumprod[static_cast<size_t>(t)]));
    const torch::Tensor alpha = torch::tensor(a_t).view({-1, 1, 1});
    const torch::Tensor eps = torch::randn_like(batch.x);
    const torch::Tensor x_t = torch::sqrt(alpha) * batch.x + torch::sqrt(1 - alpha) * eps;
    const torch::Tensor pred = net->forward(text.words, text.valid, x_t, batch.valid, torch::tensor(timesteps));
    const torch::Tensor loss = ((pred - eps).pow(2).mean(-1) * batch.valid).sum() / batch.valid.sum();
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    return loss.item<double>();
  };
  training::LoopOptions loop = options.loop;
  loop.batches = static_cast<int>(set.clips.size()) / options.batch_size;
  const training::LoopResult result = training::RunEpochs(loop, start, begin_epoch, train_batch, save);
  summary.stopped = result.stopped;
  summary.first_epoch_loss = result.first_epoch_loss;
  summary.last_epoch_loss = result.last_epoch_loss;
  summary.epochs_done = result.epochs_done;
  if (!result.stopped) {
    net->eval();
    write_checkpoint();
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

std::vector<std::uint64_t> MergeHashes(std::vector<std::uint64_t> a, const std::vector<std::uint64_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  return a;
}

}  // namespace

std::string DenoiserConfig::Text() const {
  return "d " + std::to_string(model_dim) + ", " + std::to_string(layers) + " layers (text " +
         std::to_string(text_layers) + "), " + std::to_string(heads) + " heads, ff " + std::to_string(ff_dim);
}

struct MotionGenerator::Impl {
  Header header;
  std::optional<MotionVae> vae;
  GeneratorNet net{nullptr};
  const evaluator::WordVectors* vectors = nullptr;
  NoiseSchedule schedule = NoiseSchedule::ScaledLinear(kDiffusionTrainSteps);
  std::string description;

  // Guided noise of B latent sequences (B, L, latent) at timestep t: cond and uncond in one
  // forward of 2B rows (`text` holds the B captions, then B empty conditions, encoded).
  torch::Tensor Guided(const LatentBatch& x, const EncodedText& text, int t, double scale) {
    const std::int64_t b = x.x.size(0);
    const torch::Tensor eps = net->Denoise(text.tokens, text.padding, torch::cat({x.x, x.x}, 0),
                                           torch::cat({x.valid, x.valid}, 0), torch::full({2 * b}, t, torch::kLong));
    const torch::Tensor cond = eps.narrow(0, 0, b), uncond = eps.narrow(0, b, b);
    return uncond + scale * (cond - uncond);
  }
  EncodedText Encode(const TextBatch& text) {
    auto [tokens, padding] = net->EncodeText(text.words, text.valid);
    return {tokens, padding};
  }
  int LatentTokens(int rows) const { return vae->config().global() ? vae->config().global_tokens : rows; }
  // One batch of Sample: requests[first, first + count), on the calling thread.
  std::vector<Eigen::MatrixXd> SampleBatch(const std::vector<SampleRequest>& requests, size_t first, size_t count,
                                           const SamplingOptions& options);
  // The words of each text ("" = no words, the empty condition).
  std::vector<MatrixRXf> TextWords(const std::vector<std::string>& texts) const {
    std::vector<MatrixRXf> out;
    for (const std::string& text : texts)
      out.push_back(text.empty() ? MatrixRXf(0, header.word_dim) : EmbedCaption(text, *vectors).vectors);
    return out;
  }
};

MotionGenerator::MotionGenerator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MotionGenerator::~MotionGenerator() = default;
MotionGenerator::MotionGenerator(MotionGenerator&&) noexcept = default;
MotionGenerator& MotionGenerator::operator=(MotionGenerator&&) noexcept = default;

void MotionGenerator::SetThreads(int threads) { training::SetTorchThreads(threads); }
const MotionVae& MotionGenerator::vae() const { return *impl_->vae; }
const DenoiserConfig& MotionGenerator::config() const { return impl_->header.config; }
const Eigen::VectorXd& MotionGenerator::latent_mean() const { return impl_->header.latent_mean; }
const Eigen::VectorXd& MotionGenerator::latent_std() const { return impl_->header.latent_std; }
const std::vector<int>& MotionGenerator::train_rows() const { return impl_->header.train_rows; }
const std::vector<std::uint64_t>& MotionGenerator::trained_clips() const { return impl_->header.trained_clips; }
std::string MotionGenerator::Describe() const { return impl_->description; }

CaptionWords MotionGenerator::Words(const std::string& text) const { return EmbedCaption(text, *impl_->vectors); }

int MotionGenerator::RowsForSeconds(double seconds) {
  if (!(seconds > 0.0 && seconds <= 60.0)) ThrowInputError("--seconds", 0, "expected a duration in (0, 60] seconds");
  return std::max(1, static_cast<int>(std::lround(seconds * motion::kHumanML3DFps / kFramesPerLatent)));
}

Eigen::MatrixXd MotionGenerator::InitialNoise(int rows, std::uint64_t noise_seed) const {
  CheckRows(rows);
  return MatrixFromTensor(NoiseRows(LatentTokens(rows), impl_->header.latent_dim, noise_seed));
}

bool MotionGenerator::global() const { return impl_->vae->config().global(); }
int MotionGenerator::LatentTokens(int rows) const { return impl_->LatentTokens(rows); }
int MotionGenerator::max_rows() const {
  return global() ? impl_->vae->window() / kFramesPerLatent : std::numeric_limits<int>::max();
}

void MotionGenerator::CheckRows(int rows) const {
  if (rows < 1) ThrowInputError("length", 0, "expected at least one latent row (4 frames)");
  if (rows > max_rows()) {
    ThrowInputError("length", 0,
                    "a global-latent generator makes at most " + std::to_string(max_rows() * kFramesPerLatent) +
                        " frames (its VAE's window), asked for " + std::to_string(rows * kFramesPerLatent));
  }
}

motion::Features MotionGenerator::Decode(const Eigen::MatrixXd& latents, int rows) const {
  CheckRows(rows);
  if (latents.rows() != LatentTokens(rows)) {
    ThrowInputError("latents", 0,
                    "expected " + std::to_string(LatentTokens(rows)) + " latent rows for " +
                        std::to_string(rows * kFramesPerLatent) + " frames, got " + std::to_string(latents.rows()));
  }
  return impl_->vae->Decode(latents, global() ? rows * kFramesPerLatent : 0);
}

int MotionGenerator::DrawRows(std::uint64_t seed) const {
  const std::vector<int>& rows = impl_->header.train_rows;
  SplitMix64Stream stream(seed);
  return rows[static_cast<size_t>(stream.Below(rows.size()))];
}

MotionGenerator MotionGenerator::Load(const std::string& path, const evaluator::WordVectors& vectors) {
  if (!std::filesystem::is_regular_file(path)) ThrowInputError(path, 0, "motion generator checkpoint not found");
  auto impl = std::make_unique<Impl>();
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    ThrowInputError(path, 0, std::string("not a torch archive: ") + e.what_without_backtrace());
  }
  impl->header = ReadHeader(archive, path);
  if (impl->header.word_vectors_checksum != vectors.checksum() || impl->header.word_dim != vectors.dim()) {
    ThrowInputError(path, 0,
                    "trained with other word vectors (checksum " + HashText(impl->header.word_vectors_checksum) + ", " +
                        std::to_string(impl->header.word_dim) + "-d) than the ones given (" +
                        HashText(vectors.checksum()) + ", " + std::to_string(vectors.dim()) + "-d)");
  }
  if (impl->header.train_rows.empty()) ThrowInputError(path, 0, "motion generator checkpoint without training lengths");
  impl->vae.emplace(MotionVae::FromCheckpointBytes(impl->header.vae_bytes, path + " (embedded VAE)"));
  impl->vectors = &vectors;
  impl->net = GeneratorNet(impl->header.word_dim, impl->header.latent_dim, impl->header.config);
  torch::serialize::InputArchive model;
  archive.read("model", model);
  impl->net->load(model);
  impl->net->eval();
  impl->description =
      "motion generator " + path + " (" + impl->header.config.Text() + "; " + impl->vae->config().Text() + ")";
  return MotionGenerator(std::move(impl));
}

DiffusionTrainSummary MotionGenerator::Train(const motion::Dataset& dataset, const std::string& vae_checkpoint,
                                             const evaluator::WordVectors& vectors, const DenoiserConfig& config,
                                             const DiffusionTrainOptions& options, const std::string& out) {
  const auto start_time = std::chrono::steady_clock::now();
  CheckConfig(config);
  auto split = dataset.splits.find("train");
  if (split == dataset.splits.end() || split->second.empty())
    ThrowInputError(dataset.root + "/train.txt", 0, "expected a non-empty train split");
  if (!std::filesystem::is_regular_file(vae_checkpoint))
    ThrowInputError(vae_checkpoint, 0, "motion VAE checkpoint not found");
  training::SetTorchThreads(options.threads);
  Header header;
  header.vae_bytes = ReadFileToString(vae_checkpoint);
  const MotionVae vae = MotionVae::FromCheckpointBytes(header.vae_bytes, vae_checkpoint);
  if (vae.config().global() && vae.window() < kLongestGlobalFrames) {
    ThrowInputError(vae_checkpoint, 0,
                    "a global-latent VAE of window " + std::to_string(vae.window()) + " frames: the generator needs one latent set "
                    "per training caption (up to " + std::to_string(kLongestGlobalFrames) + " frames; train-vae --window 196)");
  }
  DiffusionTrainSummary summary;
  const TrainingSet set = BuildTrainingSet(dataset, split->second, vae, vectors);
  summary.latent_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  if (set.sequences.empty())
    ThrowInputError(dataset.root + "/texts", 0, "no train clip has a caption of 40 to 199 frames");
  header.config = config;
  header.word_dim = vectors.dim();
  header.latent_dim = vae.config().latent_dim;
  std::tie(header.latent_mean, header.latent_std) = LatentStats(set.sequences);
  header.train_rows = set.rows;
  header.word_vectors_checksum = vectors.checksum();
  header.trained_clips = set.clip_hashes;
  torch::manual_seed(options.seed);
  GeneratorNet net(header.word_dim, header.latent_dim, config);
  return RunTraining(header, net, set, options, "train", out, summary, start_time);
}

DiffusionTrainSummary MotionGenerator::Finetune(const std::string& mg_checkpoint, const motion::Dataset& data,
                                                const evaluator::WordVectors& vectors,
                                                const DiffusionTrainOptions& options, const std::string& out) {
  const auto start_time = std::chrono::steady_clock::now();
  training::SetTorchThreads(options.threads);
  MotionGenerator base = Load(mg_checkpoint, vectors);
  std::vector<std::string> ids;
  for (const motion::MotionClip& clip : data.clips) ids.push_back(clip.id);
  if (ids.empty()) ThrowInputError(data.root, 0, "expected clips to fine-tune on");
  DiffusionTrainSummary summary;
  const TrainingSet set = BuildTrainingSet(data, ids, base.vae(), vectors);
  summary.latent_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  if (set.sequences.empty()) ThrowInputError(data.root + "/texts", 0, "no clip has a caption of 40 to 199 frames");
  Header header = base.impl_->header;
  header.trained_clips = MergeHashes(header.trained_clips, set.clip_hashes);
  // The base weights identify the run: a state of a fine-tune from other weights is refused.
  std::ostringstream weights;
  {
    torch::serialize::OutputArchive model;
    base.impl_->net->save(model);
    model.save_to(weights);
  }
  return RunTraining(header, base.impl_->net, set, options, "finetune " + HashText(Fnv1a(weights.str())), out, summary,
                     start_time);
}

std::vector<Eigen::MatrixXd> MotionGenerator::PredictNoise(const std::vector<NoisyLatents>& inputs) const {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> xs;
  std::vector<std::string> texts;
  std::vector<std::int64_t> timesteps;
  for (const NoisyLatents& in : inputs) {
    if (in.x.rows() < 1 || in.x.cols() != impl_->header.latent_dim)
      ThrowInputError("latents", 0, "expected rows of " + std::to_string(impl_->header.latent_dim) + " columns");
    if (in.timestep < 0 || in.timestep >= kDiffusionTrainSteps) ThrowInputError("timestep", 0, "expected 0..999");
    xs.push_back(RowsToTensor(torch_support::RowMatrixXd(in.x)));
    texts.push_back(in.text);
    timesteps.push_back(in.timestep);
  }
  const std::vector<MatrixRXf> words = impl_->TextWords(texts);
  std::vector<const MatrixRXf*> pointers;
  for (const MatrixRXf& w : words) pointers.push_back(&w);
  const TextBatch text = MakeTextBatch(pointers, impl_->header.word_dim);
  const LatentBatch batch = PadLatents(xs, impl_->header.latent_dim);
  const torch::Tensor eps = impl_->net->forward(text.words, text.valid, batch.x, batch.valid, torch::tensor(timesteps));
  std::vector<Eigen::MatrixXd> out;
  for (size_t i = 0; i < inputs.size(); ++i)
    out.push_back(MatrixFromTensor(eps[static_cast<std::int64_t>(i)].narrow(0, 0, inputs[i].x.rows())));
  return out;
}

Eigen::MatrixXd MotionGenerator::GuidedNoise(const NoisyLatents& input, double scale) const {
  torch::NoGradGuard no_grad;
  if (input.x.rows() < 1 || input.x.cols() != impl_->header.latent_dim)
    ThrowInputError("latents", 0, "expected rows of " + std::to_string(impl_->header.latent_dim) + " columns");
  const std::vector<MatrixRXf> words = impl_->TextWords({input.text});
  const TextBatch text = MakeTextBatch({&words.front(), nullptr}, impl_->header.word_dim);
  const LatentBatch x = PadLatents({RowsToTensor(torch_support::RowMatrixXd(input.x))}, impl_->header.latent_dim);
  return MatrixFromTensor(impl_->Guided(x, impl_->Encode(text), input.timestep, scale)[0]);
}

std::vector<Eigen::MatrixXd> MotionGenerator::Impl::SampleBatch(const std::vector<SampleRequest>& requests, size_t first,
                                                                size_t count, const SamplingOptions& options) {
  c10::InferenceMode inference;  // per thread
  const std::vector<int> timesteps = DdimTimesteps(kDiffusionTrainSteps, options.steps);
  const int latent_dim = header.latent_dim;
  const torch::Tensor mean = FromEigen(header.latent_mean).to(torch::kFloat),
                      std = FromEigen(header.latent_std).to(torch::kFloat);
  std::vector<Eigen::MatrixXd> out;
  std::vector<torch::Tensor> noise;
  std::vector<std::string> texts;
  for (size_t i = first; i < first + count; ++i) {
    noise.push_back(NoiseRows(LatentTokens(requests[i].rows), latent_dim, requests[i].noise_seed));
    texts.push_back(requests[i].text);
  }
  const std::vector<MatrixRXf> words = TextWords(texts);
  std::vector<const MatrixRXf*> pointers;
  for (const MatrixRXf& w : words) pointers.push_back(&w);
  pointers.resize(2 * count, nullptr);  // the empty conditions
  const EncodedText text = Encode(MakeTextBatch(pointers, header.word_dim));
  LatentBatch x = PadLatents(noise, latent_dim);
  // What every step shares: the latents' positions, the timestep tokens of all the steps (one
  // batch) and the rows' text tokens with their key padding (timestep and latent tokens added).
  // When every request of the batch has as many words and latent rows as the others (e.g. K
  // samples of one text), nothing is padded but the empty condition's words: the cond rows and
  // the uncond rows (the begin token alone; its padded words never reached it) then run as two
  // unmasked forwards, without computing padded tokens. Otherwise one forward of 2B rows with
  // the key padding mask.
  GeneratorNetImpl& model = *net;
  const auto b = static_cast<std::int64_t>(count), l = x.x.size(1);
  bool uniform = true;
  for (size_t i = 1; i < count; ++i) {
    uniform = uniform && words[i].rows() == words[0].rows() && noise[i].size(0) == noise[0].size(0);
  }
  const torch::Tensor positions = Positions(l, model.d);
  const torch::Tensor time_tokens =
      model.TimeTokens(torch::tensor(std::vector<std::int64_t>(timesteps.begin(), timesteps.end())));  // (steps, d)
  const torch::Tensor cond_text = text.tokens.narrow(0, 0, b), uncond_text = text.tokens.narrow(0, b, b).narrow(1, 0, 1);
  const torch::Tensor padding =
      uniform ? torch::Tensor()
              : torch::cat({torch::zeros({2 * b, 1}, torch::kBool), text.padding, torch::cat({x.valid, x.valid}, 0).lt(0.5)}, 1);
  for (size_t k = 0; k < timesteps.size(); ++k) {
    const int t = timesteps[k], t_prev = k + 1 < timesteps.size() ? timesteps[k + 1] : -1;
    const DdimStep step = DdimStepCoefficients(schedule, t, t_prev);
    const torch::Tensor time = time_tokens[static_cast<std::int64_t>(k)].view({1, 1, model.d});
    torch::Tensor cond, uncond;
    if (uniform) {
      cond = model.DenoiseForSampling(torch::cat({time.expand({b, 1, model.d}), cond_text}, 1), x.x, positions, padding);
      uncond = model.DenoiseForSampling(torch::cat({time.expand({b, 1, model.d}), uncond_text}, 1), x.x, positions, padding);
    } else {
      const torch::Tensor eps = model.DenoiseForSampling(torch::cat({time.expand({2 * b, 1, model.d}), text.tokens}, 1),
                                                       torch::cat({x.x, x.x}, 0), positions, padding);
      cond = eps.narrow(0, 0, b);
      uncond = eps.narrow(0, b, b);
    }
    x.x = step.x_scale * x.x + step.eps_scale * (uncond + options.guidance * (cond - uncond));
  }
  for (size_t i = 0; i < count; ++i) {
    const torch::Tensor z = x.x[static_cast<std::int64_t>(i)].narrow(0, 0, noise[i].size(0)) * std + mean;
    out.push_back(MatrixFromTensor(z));
  }
  return out;
}

std::vector<Eigen::MatrixXd> MotionGenerator::Sample(const std::vector<SampleRequest>& requests,
                                                     const SamplingOptions& options) const {
  if (options.steps < 1 || options.steps > kDiffusionTrainSteps / 2)
    ThrowInputError("--steps", 0, "expected 1 to 500 DDIM steps");
  if (!std::isfinite(options.guidance)) ThrowInputError("--guidance", 0, "expected a finite guidance scale");
  if (options.max_batch < 1) ThrowInputError("--batch", 0, "expected a sampling batch of at least 1");
  if (options.threads < 1) ThrowInputError("--threads", 0, "expected at least 1 sampling thread");
  for (const SampleRequest& r : requests) CheckRows(r.rows);
  std::vector<Eigen::MatrixXd> out;
  for (size_t first = 0; first < requests.size(); first += static_cast<size_t>(options.max_batch)) {
    const size_t count = std::min(requests.size() - first, static_cast<size_t>(options.max_batch));
    // The batch in options.threads contiguous shares side by side, the first on this thread
    // (BLAS runs one thread: training/torch/torch_threads.h). On a BLAS that is not safe to call
    // from two threads, one share.
    const size_t shares = training::BlasAllowsConcurrentCalls() ? std::min(count, static_cast<size_t>(options.threads)) : 1;
    std::vector<std::future<std::vector<Eigen::MatrixXd>>> others;
    std::vector<size_t> bounds{first};
    for (size_t k = 1; k <= shares; ++k) bounds.push_back(first + count * k / shares);
    for (size_t k = 1; k < shares; ++k) {
      others.push_back(std::async(std::launch::async, [&, k] {
        return impl_->SampleBatch(requests, bounds[k], bounds[k + 1] - bounds[k], options);
      }));
    }
    std::vector<Eigen::MatrixXd> mine = impl_->SampleBatch(requests, bounds[0], bounds[1] - bounds[0], options);
    std::move(mine.begin(), mine.end(), std::back_inserter(out));
    for (auto& share : others) {
      std::vector<Eigen::MatrixXd> theirs = share.get();
      std::move(theirs.begin(), theirs.end(), std::back_inserter(out));
    }
  }
  return out;
}

}  // namespace rfb::generator
