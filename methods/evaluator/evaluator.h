// The text-motion evaluator: a T2M-style pair of encoders (Guo et al. 2022; REFERENCES.md §7)
// that map a motion and a caption to 512-d embeddings, close for matching pairs. Trained once on
// a dataset's train split, then frozen: every generation table scores with the same weights, and
// no generator may train against it. libtorch lives in evaluator.cpp only.
//
// Motion encoder: input (frames x 259, inputs.h) -> Conv1d(259, conv_hidden, k4, s2, p1) ->
//   LeakyReLU(0.2) -> Conv1d(conv_hidden, movement_dim, k4, s2, p1) -> LeakyReLU(0.2) ->
//   Linear(movement_dim, movement_dim) [one step per 4 frames] -> Linear(movement_dim,
//   motion_hidden) -> bidirectional GRU(motion_hidden) over the valid steps -> the two final
//   hidden states -> Linear(2h, h) -> LayerNorm -> LeakyReLU(0.2) -> Linear(h, 512).
// Text encoder: word vector + Linear(15, word_dim)(POS one-hot) -> Linear(word_dim, text_hidden)
//   -> bidirectional GRU(text_hidden) -> the same MLP to 512.
// Loss (T2M): contrastive with margin 10 on Euclidean distances, positives = the batch's pairs,
//   negatives = the motions shifted by a random 1..B-1 within the batch (a negative that has the
//   same caption text as the positive is skipped).
//
// TorchScript ("--evaluator FILE.pt", e.g. the original T2M evaluator converted by the user): a
// scripted module with two methods, called in eval mode under no_grad, on CPU, float32:
//   encode_motion(motion: Tensor[B, T, D], lengths: Tensor[B] int64) -> Tensor[B, E]
//       motion: features without the 4 contact columns (D = 259 for HumanML3D), normalised as
//       (x - mean) / std, T a multiple of 4 (<= 196), zero-padded after each clip's length.
//   encode_text(word_vectors: Tensor[B, L, W], pos_one_hot: Tensor[B, L, 15], lengths: Tensor[B]
//       int64) -> Tensor[B, E]
//       word vectors of the caption's lemma tokens (at most 20, zero-padded; W = the dimension
//       of the --word-vectors file: 300 for GloVe), POS one-hot in T2M's 15-class scheme.
// mean/std: the module's attributes `mean` and `std` (Tensor[D] or Tensor[D + 4]) when it has
// them (the T2M evaluator normalises with its own meta/mean.npy, std.npy, not the dataset's),
// else the values given to Load (the dataset's Mean/Std).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "methods/evaluator/inputs.h"
#include "methods/evaluator/word_vectors.h"
#include "methods/motion/dataset.h"

namespace rfb::evaluator {

constexpr int kEmbeddingDim = 512;
// The project's frozen evaluator (data/evaluator/README.md), relative to the source tree's root.
constexpr const char* kDefaultEvaluator = "data/evaluator/evaluator_quick.ckpt";

// Layer sizes. Defaults = the "quick" CPU profile; T2M's are conv_hidden 512, movement_dim 512,
// motion_hidden 1024, text_hidden 512 (EvaluatorConfig::Paper()).
struct EvaluatorConfig {
  int conv_hidden = 128;
  int movement_dim = 128;
  int motion_hidden = 128;
  int text_hidden = 128;
  static EvaluatorConfig Paper() { return {512, 512, 1024, 512}; }
};

struct TrainOptions {
  int epochs = 40;
  std::uint64_t seed = 0;
  int batch_size = 32;
  double learning_rate = 1e-3;  // Adam (T2M: 1e-4, for many more steps than a CPU run affords)
  // Step schedule: after each listed number of finished epochs the rate is multiplied by
  // `lr_drop_factor` (e.g. {12} with 0.1: epochs 13 on at 1e-4). The state remembers the rate
  // of every epoch it trained, so a resumed run may add a later drop but never rewrite history.
  std::vector<int> lr_drop_epochs;
  double lr_drop_factor = 0.1;
  double margin = 10.0;
  // Regularisers that keep unseen paraphrases close to what the grammar taught: each token's
  // vector is dropped (set to the unknown-word zero) with this probability, and Gaussian noise
  // of this std (relative to the vector's RMS) is added to the others.
  double word_dropout = 0.1;
  double word_noise = 0.3;
  double dropout = 0.1;  // after the first convolution
  // Domain randomisation of the motions (in units of the normalised features): each training crop
  // gets a constant random offset of this std per feature column (a posture or rig bias: real
  // captures differ from the synthetic corpus mostly by such per-clip biases of bone directions)
  // and per-frame Gaussian noise of `feature_noise`. 0 = off.
  double feature_offset = 0.0;
  double feature_noise = 0.0;
  int threads = 1;       // torch intra-op threads; 1 = bit-identical results
  // Checkpoint of the running state ("<out>.state"): written at every epoch end and when `stop`
  // becomes true (at the next batch boundary); a run finds it and resumes from it (a larger
  // `epochs` than before trains on). `out` itself is rewritten at every epoch end.
  bool resume = true;
  std::atomic<bool>* stop = nullptr;
  // Called after every `progress_every` batches and at each epoch end.
  int progress_every = 20;
  std::function<void(int epoch, int epochs, int batch, int batches, double mean_loss, double seconds)> progress;
};

struct TrainSummary {
  int epochs_done = 0;
  int resumed_epoch = -1;  // -1 = started fresh; else the epoch it resumed in
  int resumed_batch = 0;
  bool stopped = false;    // stopped by `stop` before the end (the state file is kept)
  double last_epoch_loss = 0.0;
  double seconds = 0.0;
  int pairs = 0;           // (clip, caption) training pairs
};

class Evaluator {
 public:
  // A checkpoint written by Train or a TorchScript module (see the header comment); detected
  // from the file. `mean`/`std` are only used for a TorchScript module without its own.
  // Throws InputError for an unreadable file, word vectors of another checksum (checkpoints) or
  // a module without the two methods.
  static Evaluator Load(const std::string& path, const WordVectors& vectors, const Eigen::VectorXd& mean = {},
                        const Eigen::VectorXd& std = {});

  // Trains on the dataset's "train" split (features and captions needed) and writes the
  // checkpoint to `out` atomically after every epoch. Deterministic for a given seed and threads = 1.
  // The checkpoint records the content hash (ClipContentHash) of every training clip.
  static TrainSummary Train(const motion::Dataset& dataset, const WordVectors& vectors, const EvaluatorConfig& config,
                            const TrainOptions& options, const std::string& out);
  // The same on the train splits of several datasets together (e.g. the synthetic corpus and a
  // real one). Features are normalised with the first dataset's Mean/Std, which the checkpoint
  // keeps; every dataset must have the same feature dimension.
  static TrainSummary Train(const std::vector<const motion::Dataset*>& datasets, const WordVectors& vectors,
                            const EvaluatorConfig& config, const TrainOptions& options, const std::string& out);

  // Embeddings, one row per input (N x 512), in batches of `batch_size`. Features are raw
  // (unnormalised, with contacts); each is cut to a multiple of 4 frames, at most 196.
  Eigen::MatrixXd EncodeMotions(const std::vector<const motion::Features*>& features, int batch_size = 64) const;
  Eigen::MatrixXd EncodeTexts(const std::vector<const std::vector<motion::CaptionToken>*>& captions,
                              int batch_size = 64) const;
  // The same from prepared inputs.
  Eigen::MatrixXd EncodeMotionInputs(const std::vector<MatrixRXf>& motions, int batch_size = 64) const;
  Eigen::MatrixXd EncodeTextInputs(const std::vector<TextInput>& texts, int batch_size = 64) const;

  // torch's intra-op threads for encoding and training in this process. Embeddings are
  // bit-identical run to run for a fixed count; the CLI uses 1 when scoring.
  static void SetThreads(int threads);
  static int Threads();

  const Eigen::VectorXd& mean() const;
  const Eigen::VectorXd& std() const;
  const WordVectors& word_vectors() const;
  std::string Describe() const;  // "checkpoint (quick: conv 128 ...)" or "TorchScript FILE"
  int feature_dim() const;       // 263 for HumanML3D
  // ClipContentHash of every clip it was trained on, sorted; nullopt when unknown (a TorchScript
  // module, or a checkpoint written before checkpoints recorded it).
  const std::optional<std::vector<std::uint64_t>>& training_clips() const;

  ~Evaluator();
  Evaluator(Evaluator&&) noexcept;
  Evaluator& operator=(Evaluator&&) noexcept;

 private:
  struct Impl;
  explicit Evaluator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace rfb::evaluator
