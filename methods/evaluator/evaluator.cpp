// The evaluator's networks, training loop, checkpoints and the TorchScript path (the only file
// of the evaluator that includes libtorch).
#include "methods/evaluator/evaluator.h"

#include <torch/script.h>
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

#include "methods/evaluator/training_record.h"
#include "methods/training/resumable_training.h"
#include "methods/training/torch/torch_state.h"
#include "methods/training/torch/torch_threads.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/random.h"

namespace rfb::evaluator {
namespace {

constexpr std::int64_t kCheckpointFormat = 1;

// The step schedule's rate for 0-based `epoch`.
double ScheduledRate(const TrainOptions& options, int epoch) {
  double rate = options.learning_rate;
  for (int drop : options.lr_drop_epochs) {
    if (epoch >= drop) rate *= options.lr_drop_factor;
  }
  return rate;
}

torch::nn::Linear Linear(int in, int out) { return torch::nn::Linear(torch::nn::LinearOptions(in, out)); }

// Linear(2h, h) -> LayerNorm -> LeakyReLU(0.2) -> Linear(h, 512), as T2M's output nets.
struct HeadImpl : torch::nn::Module {
  HeadImpl(int hidden) : first(Linear(2 * hidden, hidden)), norm(torch::nn::LayerNormOptions({hidden})), last(Linear(hidden, kEmbeddingDim)) {
    register_module("first", first);
    register_module("norm", norm);
    register_module("last", last);
  }
  torch::Tensor forward(const torch::Tensor& x) { return last(torch::leaky_relu(norm(first(x)), 0.2)); }
  torch::nn::Linear first;
  torch::nn::LayerNorm norm;
  torch::nn::Linear last;
};
TORCH_MODULE(Head);

torch::nn::GRU BiGru(int hidden) {
  return torch::nn::GRU(torch::nn::GRUOptions(hidden, hidden).batch_first(true).bidirectional(true));
}

// The final hidden states of both directions over the first `lengths` steps of each row.
torch::Tensor BiGruLast(torch::nn::GRU& gru, const torch::Tensor& x, const torch::Tensor& lengths) {
  auto packed = torch::nn::utils::rnn::pack_padded_sequence(x, lengths, /*batch_first=*/true, /*enforce_sorted=*/false);
  auto [output, hidden] = gru->forward_with_packed_input(packed);
  (void)output;
  return torch::cat({hidden[0], hidden[1]}, -1);  // hidden: (2, B, H), back in the batch's order
}

struct MotionEncoderImpl : torch::nn::Module {
  MotionEncoderImpl(int input_dim, const EvaluatorConfig& c, double dropout_p)
      : conv1(torch::nn::Conv1dOptions(input_dim, c.conv_hidden, 4).stride(2).padding(1)),
        conv2(torch::nn::Conv1dOptions(c.conv_hidden, c.movement_dim, 4).stride(2).padding(1)),
        movement(Linear(c.movement_dim, c.movement_dim)),
        input(Linear(c.movement_dim, c.motion_hidden)),
        gru(BiGru(c.motion_hidden)),
        head(c.motion_hidden),
        dropout(dropout_p) {
    register_module("conv1", conv1);
    register_module("conv2", conv2);
    register_module("movement", movement);
    register_module("input", input);
    register_module("gru", gru);
    register_module("head", head);
    register_module("dropout", dropout);
  }
  // x: (B, T, D) with T a multiple of 4; frames: (B) int64, multiples of 4.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& frames) {
    auto h = torch::leaky_relu(conv1(x.transpose(1, 2)), 0.2);  // (B, C, T/2)
    // Zero the half-rate steps past each clip, so that the second convolution sees the same
    // zeros at a clip's end whatever else is in the batch.
    const auto half = torch::arange(h.size(2), torch::kLong).unsqueeze(0) < (frames / 2).unsqueeze(1);
    h = dropout(h) * half.unsqueeze(1).to(h.dtype());
    h = torch::leaky_relu(conv2(h), 0.2).transpose(1, 2);  // (B, T/4, M)
    h = input(movement(h));
    return head(BiGruLast(gru, h, frames / kFramesPerStep));
  }
  torch::nn::Conv1d conv1, conv2;
  torch::nn::Linear movement, input;
  torch::nn::GRU gru;
  Head head;
  torch::nn::Dropout dropout;
};
TORCH_MODULE(MotionEncoder);

struct TextEncoderImpl : torch::nn::Module {
  TextEncoderImpl(int word_dim, const EvaluatorConfig& c)
      : pos(Linear(kPosClasses, word_dim)), input(Linear(word_dim, c.text_hidden)), gru(BiGru(c.text_hidden)), head(c.text_hidden) {
    register_module("pos", pos);
    register_module("input", input);
    register_module("gru", gru);
    register_module("head", head);
  }
  torch::Tensor forward(const torch::Tensor& words, const torch::Tensor& pos_one_hot, const torch::Tensor& lengths) {
    return head(BiGruLast(gru, input(words + pos(pos_one_hot)), lengths));
  }
  torch::nn::Linear pos, input;
  torch::nn::GRU gru;
  Head head;
};
TORCH_MODULE(TextEncoder);

struct NetImpl : torch::nn::Module {
  NetImpl(int input_dim, int word_dim, const EvaluatorConfig& c, double dropout_p)
      : motion(input_dim, c, dropout_p), text(word_dim, c) {
    register_module("motion", motion);
    register_module("text", text);
  }
  MotionEncoder motion;
  TextEncoder text;
};
TORCH_MODULE(Net);

// --- Batches ------------------------------------------------------------------------------

struct MotionBatch {
  torch::Tensor motion;  // (B, T, D) float32, zero-padded
  torch::Tensor frames;  // (B) int64
};
MotionBatch MakeMotionBatch(const std::vector<const MatrixRXf*>& motions) {
  std::int64_t longest = 0;
  for (const MatrixRXf* m : motions) longest = std::max<std::int64_t>(longest, m->rows());
  const std::int64_t b = static_cast<std::int64_t>(motions.size());
  const std::int64_t d = motions.front()->cols();
  MotionBatch batch{torch::zeros({b, longest, d}), torch::empty({b}, torch::kLong)};
  float* out = batch.motion.data_ptr<float>();
  for (std::int64_t i = 0; i < b; ++i) {
    const MatrixRXf& m = *motions[static_cast<size_t>(i)];
    std::memcpy(out + i * longest * d, m.data(), sizeof(float) * static_cast<size_t>(m.size()));
    batch.frames[i] = static_cast<std::int64_t>(m.rows());
  }
  return batch;
}

struct TextBatch {
  torch::Tensor words;    // (B, L, W)
  torch::Tensor pos;      // (B, L, 15)
  torch::Tensor lengths;  // (B) int64
};
TextBatch MakeTextBatch(const std::vector<const TextInput*>& texts) {
  std::int64_t longest = 0;
  for (const TextInput* t : texts) longest = std::max<std::int64_t>(longest, t->tokens());
  const std::int64_t b = static_cast<std::int64_t>(texts.size());
  const std::int64_t w = texts.front()->word_vectors.cols();
  TextBatch batch{torch::zeros({b, longest, w}), torch::zeros({b, longest, kPosClasses}), torch::empty({b}, torch::kLong)};
  for (std::int64_t i = 0; i < b; ++i) {
    const TextInput& t = *texts[static_cast<size_t>(i)];
    std::memcpy(batch.words.data_ptr<float>() + i * longest * w, t.word_vectors.data(), sizeof(float) * static_cast<size_t>(t.word_vectors.size()));
    std::memcpy(batch.pos.data_ptr<float>() + i * longest * kPosClasses, t.pos_one_hot.data(),
                sizeof(float) * static_cast<size_t>(t.pos_one_hot.size()));
    batch.lengths[i] = static_cast<std::int64_t>(t.tokens());
  }
  return batch;
}

Eigen::MatrixXd ToEigen(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kDouble).contiguous();
  Eigen::MatrixXd out(c.size(0), c.size(1));
  const double* p = c.data_ptr<double>();
  for (std::int64_t i = 0; i < c.size(0); ++i) {
    for (std::int64_t j = 0; j < c.size(1); ++j) out(i, j) = p[i * c.size(1) + j];
  }
  return out;
}
torch::Tensor FromEigen(const Eigen::VectorXd& v) {
  torch::Tensor t = torch::empty({v.size()}, torch::kDouble);
  std::copy_n(v.data(), v.size(), t.data_ptr<double>());
  return t;
}
Eigen::VectorXd VectorFromTensor(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kDouble).contiguous().view({-1});
  Eigen::VectorXd v(c.size(0));
  std::copy_n(c.data_ptr<double>(), c.size(0), v.data());
  return v;
}

// --- Checkpoints --------------------------------------------------------------------------

struct Header {
  EvaluatorConfig config;
  int input_dim = 0, word_dim = 0;
  std::uint64_t word_checksum = 0;
  Eigen::VectorXd mean, std;
  std::optional<std::vector<std::uint64_t>> training_clips;  // training_record.h; absent in old checkpoints
};

void WriteHeader(torch::serialize::OutputArchive& archive, const Header& h) {
  archive.write("format", torch::tensor({kCheckpointFormat}));
  archive.write("config", torch::tensor(std::vector<std::int64_t>{h.config.conv_hidden, h.config.movement_dim, h.config.motion_hidden,
                                                                   h.config.text_hidden, h.input_dim, h.word_dim}));
  std::int64_t checksum;
  std::memcpy(&checksum, &h.word_checksum, sizeof checksum);
  archive.write("word_vectors_checksum", torch::tensor({checksum}));
  archive.write("mean", FromEigen(h.mean));
  archive.write("std", FromEigen(h.std));
  if (h.training_clips) {
    torch::Tensor hashes = torch::empty({static_cast<std::int64_t>(h.training_clips->size())}, torch::kLong);
    if (!h.training_clips->empty()) {
      std::memcpy(hashes.data_ptr<std::int64_t>(), h.training_clips->data(), sizeof(std::uint64_t) * h.training_clips->size());
    }
    archive.write("training_clip_hashes", hashes);
  }
}

Header ReadHeader(torch::serialize::InputArchive& archive, const std::string& path) {
  torch::Tensor format, config, checksum, mean, std;
  archive.read("format", format);
  if (format.numel() != 1 || format.item<std::int64_t>() != kCheckpointFormat) {
    ThrowInputError(path, 0, "expected an evaluator checkpoint of format " + std::to_string(kCheckpointFormat));
  }
  archive.read("config", config);
  archive.read("word_vectors_checksum", checksum);
  archive.read("mean", mean);
  archive.read("std", std);
  Header h;
  const auto c = config.accessor<std::int64_t, 1>();
  h.config = {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2]), static_cast<int>(c[3])};
  h.input_dim = static_cast<int>(c[4]);
  h.word_dim = static_cast<int>(c[5]);
  const std::int64_t sum = checksum.item<std::int64_t>();
  std::memcpy(&h.word_checksum, &sum, sizeof sum);
  h.mean = VectorFromTensor(mean);
  h.std = VectorFromTensor(std);
  torch::Tensor hashes;
  if (archive.try_read("training_clip_hashes", hashes)) {
    const torch::Tensor c = hashes.to(torch::kLong).contiguous();
    std::vector<std::uint64_t> values(static_cast<size_t>(c.numel()));
    if (!values.empty()) std::memcpy(values.data(), c.data_ptr<std::int64_t>(), sizeof(std::uint64_t) * values.size());
    if (!std::is_sorted(values.begin(), values.end())) ThrowInputError(path, 0, "training_clip_hashes: expected sorted hashes");
    h.training_clips = std::move(values);
  }
  return h;
}

std::string ConfigText(const EvaluatorConfig& c) {
  return "conv " + std::to_string(c.conv_hidden) + ", movement " + std::to_string(c.movement_dim) + ", motion GRU " +
         std::to_string(c.motion_hidden) + ", text GRU " + std::to_string(c.text_hidden);
}

// A training pair: a caption and the feature rows it describes (normalised, no contacts).
struct TrainPair {
  int motion = 0;  // index into the normalised clips
  int begin = 0, end = 0;
  TextInput text;
  int clip = 0;
  std::string caption;
};

}  // namespace

struct Evaluator::Impl {
  const WordVectors* vectors = nullptr;
  Eigen::VectorXd mean, std;
  int feature_dim = 0;
  std::string description;
  std::optional<std::vector<std::uint64_t>> training_clips;
  Net net{nullptr};
  std::optional<torch::jit::Module> script;

  torch::Tensor Motion(const MotionBatch& b) {
    if (script) return script->get_method("encode_motion")({b.motion, b.frames}).toTensor();
    return net->motion->forward(b.motion, b.frames);
  }
  torch::Tensor Text(const TextBatch& b) {
    if (script) return script->get_method("encode_text")({b.words, b.pos, b.lengths}).toTensor();
    return net->text->forward(b.words, b.pos, b.lengths);
  }
};

Evaluator::Evaluator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Evaluator::~Evaluator() = default;
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;

void Evaluator::SetThreads(int threads) { training::SetTorchThreads(threads); }
int Evaluator::Threads() { return torch::get_num_threads(); }

const Eigen::VectorXd& Evaluator::mean() const { return impl_->mean; }
const Eigen::VectorXd& Evaluator::std() const { return impl_->std; }
const WordVectors& Evaluator::word_vectors() const { return *impl_->vectors; }
std::string Evaluator::Describe() const { return impl_->description; }
int Evaluator::feature_dim() const { return impl_->feature_dim; }
const std::optional<std::vector<std::uint64_t>>& Evaluator::training_clips() const { return impl_->training_clips; }

Evaluator Evaluator::Load(const std::string& path, const WordVectors& vectors, const Eigen::VectorXd& mean,
                          const Eigen::VectorXd& std) {
  if (!std::filesystem::is_regular_file(path)) ThrowInputError(path, 0, "evaluator file not found");
  auto impl = std::make_unique<Impl>();
  impl->vectors = &vectors;
  bool checkpoint = false;
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
    torch::Tensor format;
    checkpoint = archive.try_read("format", format);
  } catch (const c10::Error& e) {
    ThrowInputError(path, 0, std::string("not a TorchScript/torch archive: ") + e.what_without_backtrace());
  }
  if (checkpoint) {
    const Header h = ReadHeader(archive, path);
    if (h.word_checksum != vectors.checksum() || h.word_dim != vectors.dim()) {
      ThrowInputError(path, 0, "the checkpoint was trained with other word vectors (dimension " + std::to_string(h.word_dim) +
                                   "); pass the --word-vectors file it was trained with");
    }
    impl->mean = h.mean;
    impl->std = h.std;
    impl->training_clips = h.training_clips;
    impl->feature_dim = static_cast<int>(h.mean.size());
    impl->net = Net(h.input_dim, h.word_dim, h.config, 0.0);
    torch::serialize::InputArchive model;
    archive.read("model", model);
    impl->net->load(model);
    impl->net->eval();
    impl->description = "checkpoint " + path + " (" + ConfigText(h.config) + ")";
    return Evaluator(std::move(impl));
  }
  torch::jit::Module module;
  try {
    module = torch::jit::load(path);
  } catch (const c10::Error& e) {
    ThrowInputError(path, 0, std::string("cannot load the TorchScript module: ") + e.what_without_backtrace());
  }
  for (const char* method : {"encode_motion", "encode_text"}) {
    if (!module.find_method(method)) ThrowInputError(path, 0, std::string("the TorchScript module has no method ") + method);
  }
  module.eval();
  if (module.hasattr("mean") && module.hasattr("std")) {
    impl->mean = VectorFromTensor(module.attr("mean").toTensor());
    impl->std = VectorFromTensor(module.attr("std").toTensor());
  } else {
    impl->mean = mean;
    impl->std = std;
  }
  if (impl->mean.size() == 0 || impl->mean.size() != impl->std.size()) {
    ThrowInputError(path, 0, "no normalisation: the module has no mean/std attributes and none were given");
  }
  // Stored without the contact columns: pad them back (they are dropped again before encoding).
  if (impl->mean.size() == motion::kHumanML3DFeatureDim - 4 || impl->mean.size() == motion::kKitFeatureDim - 4) {
    impl->mean.conservativeResize(impl->mean.size() + 4);
    impl->std.conservativeResize(impl->std.size() + 4);
    impl->mean.tail(4).setZero();
    impl->std.tail(4).setOnes();
  }
  impl->feature_dim = static_cast<int>(impl->mean.size());
  impl->script = std::move(module);
  impl->description = "TorchScript " + path;
  return Evaluator(std::move(impl));
}

Eigen::MatrixXd Evaluator::EncodeMotionInputs(const std::vector<MatrixRXf>& motions, int batch_size) const {
  torch::NoGradGuard no_grad;
  Eigen::MatrixXd out(static_cast<Eigen::Index>(motions.size()), kEmbeddingDim);
  for (size_t start = 0; start < motions.size(); start += static_cast<size_t>(batch_size)) {
    std::vector<const MatrixRXf*> chunk;
    for (size_t i = start; i < std::min(motions.size(), start + static_cast<size_t>(batch_size)); ++i) chunk.push_back(&motions[i]);
    const Eigen::MatrixXd e = ToEigen(impl_->Motion(MakeMotionBatch(chunk)));
    if (e.cols() != kEmbeddingDim && start == 0) out.resize(out.rows(), e.cols());
    out.middleRows(static_cast<Eigen::Index>(start), e.rows()) = e;
  }
  return out;
}

Eigen::MatrixXd Evaluator::EncodeTextInputs(const std::vector<TextInput>& texts, int batch_size) const {
  torch::NoGradGuard no_grad;
  Eigen::MatrixXd out(static_cast<Eigen::Index>(texts.size()), kEmbeddingDim);
  for (size_t start = 0; start < texts.size(); start += static_cast<size_t>(batch_size)) {
    std::vector<const TextInput*> chunk;
    for (size_t i = start; i < std::min(texts.size(), start + static_cast<size_t>(batch_size)); ++i) chunk.push_back(&texts[i]);
    const Eigen::MatrixXd e = ToEigen(impl_->Text(MakeTextBatch(chunk)));
    if (e.cols() != kEmbeddingDim && start == 0) out.resize(out.rows(), e.cols());
    out.middleRows(static_cast<Eigen::Index>(start), e.rows()) = e;
  }
  return out;
}

Eigen::MatrixXd Evaluator::EncodeMotions(const std::vector<const motion::Features*>& features, int batch_size) const {
  std::vector<MatrixRXf> inputs;
  inputs.reserve(features.size());
  for (size_t i = 0; i < features.size(); ++i) {
    inputs.push_back(MakeMotionInput(*features[i], impl_->mean, impl_->std, "motion " + std::to_string(i)));
  }
  return EncodeMotionInputs(inputs, batch_size);
}

Eigen::MatrixXd Evaluator::EncodeTexts(const std::vector<const std::vector<motion::CaptionToken>*>& captions,
                                       int batch_size) const {
  std::vector<TextInput> inputs;
  inputs.reserve(captions.size());
  for (const auto* tokens : captions) inputs.push_back(MakeTextInput(*tokens, *impl_->vectors));
  return EncodeTextInputs(inputs, batch_size);
}

TrainSummary Evaluator::Train(const motion::Dataset& dataset, const WordVectors& vectors, const EvaluatorConfig& config,
                              const TrainOptions& options, const std::string& out) {
  return Train(std::vector<const motion::Dataset*>{&dataset}, vectors, config, options, out);
}

TrainSummary Evaluator::Train(const std::vector<const motion::Dataset*>& datasets, const WordVectors& vectors,
                              const EvaluatorConfig& config, const TrainOptions& options, const std::string& out) {
  const auto start_time = std::chrono::steady_clock::now();
  if (datasets.empty()) throw std::invalid_argument("Evaluator::Train: no dataset");
  const motion::Dataset& first = *datasets.front();
  if (first.mean.size() == 0) ThrowInputError(first.root + "/Mean.npy", 0, "expected the dataset's Mean.npy and Std.npy");
  if (options.batch_size < 2) ThrowInputError("--batch", 0, "expected a batch of at least 2");

  // Normalised clips (all with the first dataset's Mean/Std) and their (caption, crop) pairs.
  std::vector<MatrixRXf> clips;
  std::vector<TrainPair> pairs;
  std::vector<std::uint64_t> training_clips;
  for (const motion::Dataset* data : datasets) {
    const motion::Dataset& dataset = *data;
    auto split = dataset.splits.find("train");
    if (split == dataset.splits.end() || split->second.empty()) ThrowInputError(dataset.root + "/train.txt", 0, "expected a non-empty train split");
    const double fps = dataset.skeleton ? dataset.skeleton->fps : 20.0;
    for (const std::string& id : split->second) {
      const motion::MotionClip* clip = dataset.Find(id);
      if (!clip || clip->features.rows() == 0) ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "train clip without features");
      if (clip->captions.empty()) ThrowInputError(dataset.root + "/texts/" + id + ".txt", 0, "train clip without captions");
      if (clip->features.cols() != first.mean.size()) {
        ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0,
                        "expected " + std::to_string(first.mean.size()) + " feature columns as " + first.root + "'s Mean.npy, got " +
                            std::to_string(clip->features.cols()));
      }
      const int rows = static_cast<int>(clip->features.rows());
      training_clips.push_back(ClipContentHash(clip->features));
      clips.push_back(MakeMotionInput(clip->features, first.mean, first.std, id, rows / kFramesPerStep * kFramesPerStep));
      for (const motion::Caption& caption : clip->captions) {
        auto [begin, end] = motion::CaptionFrameRange(caption, static_cast<int>(clips.back().rows()), fps);
        if (end - begin < 2 * kFramesPerStep) continue;  // too short a crop to encode
        pairs.push_back({static_cast<int>(clips.size()) - 1, begin, end, MakeTextInput(caption.tokens, vectors),
                         static_cast<int>(clips.size()) - 1, caption.text});
      }
    }
  }
  std::sort(training_clips.begin(), training_clips.end());
  training_clips.erase(std::unique(training_clips.begin(), training_clips.end()), training_clips.end());
  if (static_cast<int>(pairs.size()) < options.batch_size) {
    ThrowInputError(first.root + "/train.txt", 0, "expected at least one batch of " + std::to_string(options.batch_size) + " caption pairs");
  }

  training::SetTorchThreads(options.threads);
  torch::manual_seed(options.seed);
  Header header{config, static_cast<int>(clips.front().cols()), vectors.dim(), vectors.checksum(), first.mean, first.std, training_clips};
  Net net(header.input_dim, header.word_dim, config, options.dropout);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(options.learning_rate));
  // Everything that decides the batches; a state of another run is refused.
  training::RunKey run_key;
  run_key.numbers = {static_cast<double>(options.seed), options.learning_rate, static_cast<double>(options.batch_size), options.margin,
                     options.word_dropout, options.word_noise, options.dropout, static_cast<double>(pairs.size()),
                     options.feature_offset, options.feature_noise, static_cast<double>(header.input_dim),
                     static_cast<double>(header.word_dim)};
  std::uint64_t data_hash = Fnv1a(std::string_view(reinterpret_cast<const char*>(first.mean.data()), sizeof(double) * first.mean.size()));
  data_hash = Fnv1a(std::string_view(reinterpret_cast<const char*>(training_clips.data()), sizeof(std::uint64_t) * training_clips.size()),
                    data_hash);
  run_key.text = ConfigText(config) + " words " + HashText(header.word_checksum) + " data " + HashText(data_hash);
  const int batches = static_cast<int>(pairs.size()) / options.batch_size;
  TrainSummary summary;
  summary.pairs = static_cast<int>(pairs.size());
  const std::string state_path = out + ".state";
  training::Position start;
  if (options.resume) {
    if (std::optional<training::LoadedModelState> state = training::LoadModelState(state_path, run_key, *net, optimizer, {"lr_history"})) {
      start = state->position;
      // The epochs the state has trained (a partial one included) must keep their rates.
      const int trained = start.epoch + (start.batch > 0 ? 1 : 0);
      const std::vector<double>& history = state->series["lr_history"];
      if (static_cast<int>(history.size()) < trained) ThrowInputError(state_path, 0, "lr_history: fewer rates than epochs trained");
      for (int e = 0; e < trained; ++e) {
        const double before = history[static_cast<size_t>(e)], now = ScheduledRate(options, e);
        if (std::abs(before - now) > 1e-12 * before) {
          ThrowInputError(state_path, 0, "epoch " + std::to_string(e + 1) + " was trained at learning rate " + std::to_string(before) +
                                             " but this schedule gives it " + std::to_string(now) +
                                             "; a resumed run may only change the rate of epochs still to come");
        }
      }
      summary.resumed_epoch = start.epoch;
      summary.resumed_batch = start.batch;
    }
  }
  auto write_checkpoint = [&] {
    training::SaveModelCheckpoint(out, *net, [&](torch::serialize::OutputArchive& archive) { WriteHeader(archive, header); });
  };
  auto save = [&](const training::Position& position, bool epoch_finished) {
    std::vector<double> history;
    for (int e = 0; e < position.epoch + (position.batch > 0 ? 1 : 0); ++e) history.push_back(ScheduledRate(options, e));
    training::SaveModelState(state_path, run_key, position, *net, optimizer, {{"lr_history", history}});
    if (epoch_finished) write_checkpoint();  // the latest finished epoch is always usable
  };

  net->train();
  std::vector<int> order(pairs.size());
  auto begin_epoch = [&](int epoch) {
    // The epoch's order depends only on (seed, epoch).
    std::mt19937_64 order_rng(BatchSeed(options.seed, epoch, -1));
    std::iota(order.begin(), order.end(), 0);
    for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[UniformBelow(order_rng, i + 1)]);
    training::SetLearningRate(optimizer, ScheduledRate(options, epoch));
  };
  auto train_batch = [&](int epoch, int b) {
    const std::uint64_t batch_seed = BatchSeed(options.seed, epoch, b);
    std::mt19937_64 rng(batch_seed);
    torch::manual_seed(batch_seed);
    // Random crops as T2M (RandomCrop, inputs.h).
    std::vector<MatrixRXf> crops;
    std::vector<const TextInput*> texts;
    std::vector<int> clip_of;
    std::vector<const std::string*> caption_of;
    for (int i = 0; i < options.batch_size; ++i) {
      const TrainPair& p = pairs[static_cast<size_t>(order[static_cast<size_t>(b * options.batch_size + i)])];
      const auto [crop_begin, crop_end] = RandomCrop(p.begin, p.end, rng);
      crops.push_back(clips[static_cast<size_t>(p.motion)].middleRows(crop_begin, crop_end - crop_begin));
      texts.push_back(&p.text);
      clip_of.push_back(p.clip);
      caption_of.push_back(&p.caption);
    }
    std::vector<const MatrixRXf*> crop_ptrs;
    for (const MatrixRXf& c : crops) crop_ptrs.push_back(&c);
    MotionBatch motion_batch = MakeMotionBatch(crop_ptrs);
    if (options.feature_offset > 0.0 || options.feature_noise > 0.0) {
      const auto& m = motion_batch.motion;  // (B, T, D); padding past each crop stays zero
      const auto valid = (torch::arange(m.size(1), torch::kLong).unsqueeze(0) < motion_batch.frames.unsqueeze(1)).to(m.dtype()).unsqueeze(2);
      const auto offset = torch::randn({m.size(0), 1, m.size(2)}) * options.feature_offset;
      motion_batch.motion = m + (offset + torch::randn_like(m) * options.feature_noise) * valid;
    }
    TextBatch text_batch = MakeTextBatch(texts);
    // Word dropout and noise (torch's generator, reseeded for the batch above).
    {
      auto words = text_batch.words;
      const auto rms = words.pow(2).mean(-1, true).sqrt();
      const auto keep = (torch::rand({words.size(0), words.size(1), 1}) >= options.word_dropout).to(torch::kFloat);
      text_batch.words = (words + torch::randn_like(words) * rms * options.word_noise) * keep;
    }
    const int shift = 1 + static_cast<int>(UniformBelow(rng, static_cast<std::uint64_t>(options.batch_size - 1)));
    std::vector<std::int64_t> shifted(static_cast<size_t>(options.batch_size));
    std::vector<float> negative_mask(static_cast<size_t>(options.batch_size));
    for (int i = 0; i < options.batch_size; ++i) {
      const int j = (i + shift) % options.batch_size;
      shifted[static_cast<size_t>(i)] = j;
      negative_mask[static_cast<size_t>(i)] =
          (clip_of[static_cast<size_t>(i)] != clip_of[static_cast<size_t>(j)] && *caption_of[static_cast<size_t>(i)] != *caption_of[static_cast<size_t>(j)])
              ? 1.0f : 0.0f;
    }
    const torch::Tensor text_embedding = net->text->forward(text_batch.words, text_batch.pos, text_batch.lengths);
    const torch::Tensor motion_embedding = net->motion->forward(motion_batch.motion, motion_batch.frames);
    const torch::Tensor positive = (text_embedding - motion_embedding).pow(2).sum(-1);
    const torch::Tensor negative_distance =
        (text_embedding - motion_embedding.index_select(0, torch::tensor(shifted))).pow(2).sum(-1).add(1e-12).sqrt();
    const torch::Tensor mask = torch::tensor(negative_mask);
    const torch::Tensor negative = (torch::clamp_min(options.margin - negative_distance, 0.0).pow(2) * mask).sum() / mask.sum().clamp_min(1.0);
    const torch::Tensor loss = positive.mean() + negative;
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
  summary.last_epoch_loss = result.last_epoch_loss;
  summary.epochs_done = result.epochs_done;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  if (result.stopped) return summary;
  // The state stays: the same command with a larger --epochs trains on from it. `out` is
  // (re)written here too, so that a state resumed with nothing left to train still yields it.
  net->eval();
  write_checkpoint();
  return summary;
}

}  // namespace rfb::evaluator
