// The motion VAE of the generator: MLD's VAE (REFERENCES.md §9) with a TEMPORAL latent, one
// `latent_dim` vector per 4 frames instead of MLD's single global token, so that a policy can
// read the latent step by step. libtorch lives in motion_vae.cpp only.
//
// Input: HumanML3D features (T x 263, or KIT-ML's 251), normalised with the dataset's Mean/Std,
// T a multiple of 4.
// Encoder: Linear(dim -> d) + sinusoidal positions -> `layers` transformer encoder layers
//   (GELU, `heads` heads, feed-forward `ff_dim`) with MLD's long skips -> Conv1d(d, d, k4, s2,
//   p1) -> GELU -> Conv1d(d, d, k4, s2, p1) [T/4 tokens] -> Linear(d -> 2 latent_dim): mean and
//   log-variance of each token's latent.
// Decoder: latents (T/4 x latent_dim) -> Linear(latent_dim -> d) -> ConvTranspose1d(d, d, k4,
//   s2, p1) -> GELU -> ConvTranspose1d(d, d, k4, s2, p1) [T frames] -> + positions -> `layers`
//   transformer layers with long skips -> Linear(d -> dim).
// Long skips (MLD's SkipTransformerEncoder): of L layers, the first L/2 keep their outputs, the
//   middle one (L odd) runs plain, and each of the last L/2 first merges the matching kept output
//   back in with Linear(2d -> d) on the concatenation; a LayerNorm ends each stack.
// Loss: SmoothL1(normalised features) + joint_weight * SmoothL1(joint positions, metres, from
//   the de-normalised features by HumanML3D's recover_from_ric, differentiable in torch) +
//   kl_weight * KL(q(z|x) || N(0, I)), each a mean over valid frames (tokens for KL) and columns.
//
// Windows: the network is trained on crops of `window` frames (a clip shorter than that is used
// whole, padded and masked in the batch). Encode/Decode/Reconstruct of a whole clip: the clip is
// cut to a multiple of 4 frames; a clip of at most `window` frames is one window; a longer one
// is covered by windows [0, W), [W, 2W), ... and, for the rest r < W, the window [T-W, T) of
// which only the last r frames (r/4 latents) are kept. Decode uses the same cover over the latent
// rows, so Reconstruct(x) == Decode(Encode(x)). Inference uses each latent's mean (deterministic).
//
// Global latent (VaeConfig::global_tokens = N > 0): MLD's own design, the comparison the temporal
// latent is measured against. The encoder runs its stack over [N learned distribution tokens,
// embedded frames + positions] (frames padded in a batch are masked as keys, the tokens never) and
// Linear(d -> 2 latent_dim) of the N tokens' outputs gives the mean and log-variance of N latents
// for the whole window (MLD: N = 1, 256-d); no convolutions. The decoder runs its stack over
// [Linear(latent_dim -> d)(z) for the N latents, one query per frame = sinusoidal positions] and
// Linear(d -> dim) of the frame outputs gives the features (MLD's "all-encoder" decoder: the
// frame queries attend to the latent tokens and to each other). The window is then the longest
// clip one latent covers (196 frames for MLD-like use: every clip of 40 to 199 rows is one window);
// a longer clip gets one latent set per window of the same cover as above, so Encode returns N
// rows per window and Decode needs the number of frames.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "methods/motion/dataset.h"

namespace rfb::generator {

constexpr int kFramesPerLatent = 4;
// HumanML3D's loader keeps clips with 40 <= feature rows < 200; training does the same.
constexpr int kMinClipFrames = 40;
constexpr int kMaxClipFrames = 200;

// Network sizes. Defaults = the quick CPU profile; MLD's are d 256, 9 layers (VaeConfig::Paper()).
struct VaeConfig {
  int model_dim = 128;
  int layers = 3;       // per stack (encoder and decoder each)
  int heads = 4;
  int ff_dim = 256;
  int latent_dim = 64;  // per 4 frames (the latent-driven policy's 64-d step latent)
  double dropout = 0.1;
  // 0 = the temporal latent (one latent_dim vector per 4 frames); N > 0 = MLD's global latent,
  // N latent_dim vectors per window (clip) from N distribution tokens (see the header).
  int global_tokens = 0;
  static VaeConfig Paper() { return {256, 9, 4, 1024, 64, 0.1}; }
  // MLD's global-token VAE at the quick sizes: one 256-d latent per clip.
  static VaeConfig QuickGlobal() { return {128, 3, 4, 256, 256, 0.1, 1}; }
  bool global() const { return global_tokens > 0; }
  // "d 128, 3 layers, 4 heads, ff 256, latent 64 per 4 frames" (or "..., latent 1 x 256 per clip")
  std::string Text() const;
};

struct VaeTrainOptions {
  int epochs = 20;
  std::uint64_t seed = 0;
  int batch_size = 32;
  // AdamW (MLD: 1e-4 for thousands of epochs on a GPU); a CPU run affords tens of epochs, so the
  // default is higher.
  double learning_rate = 3e-4;
  // The rate decays along a cosine over `epochs` (training::CosineDecayLearningRate) instead of
  // staying constant: how a run ends converged rather than at a constant rate's noise floor.
  bool cosine_decay = false;
  double weight_decay = 0.0;
  int window = 64;  // frames per training crop, a multiple of 4
  double joint_weight = 1.0;
  double kl_weight = 1e-4;
  int threads = 1;  // torch intra-op threads; 1 = bit-identical results
  // "<out>.state" is written at every epoch end and when `stop` becomes true (at the next batch
  // boundary); a run finds it and resumes (a larger `epochs` trains on). `out` is rewritten at
  // every epoch end.
  bool resume = true;
  // A fresh run (no state resumed) may start from this VAE checkpoint's weights instead of a
  // random initialisation, with a fresh optimizer: how a long training goes on from a committed
  // checkpoint when its state is gone. Its sizes, feature statistics and (global latent) window
  // must be this run's.
  std::string init_from;
  std::atomic<bool>* stop = nullptr;
  int progress_every = 20;  // batches between progress calls (and one at each epoch end)
  std::function<void(int epoch, int epochs, int batch, int batches, double mean_loss, double seconds)> progress;
};

struct VaeTrainSummary {
  int epochs_done = 0;
  int resumed_epoch = -1;  // -1 = started fresh
  int resumed_batch = 0;
  bool warm_started = false;  // started from options.init_from
  bool stopped = false;
  double first_epoch_loss = 0.0;  // of this run's first full epoch (0 when it trained none)
  double last_epoch_loss = 0.0;
  double seconds = 0.0;
  int clips = 0;          // train clips used
  int skipped_clips = 0;  // outside 40 <= rows < 200
};

class MotionVae {
 public:
  // Throws InputError for a missing file or one that is not a motion VAE checkpoint.
  static MotionVae Load(const std::string& path);
  // The same from a checkpoint file's bytes (the motion generator's checkpoint embeds its VAE's);
  // `name` stands for the file in messages.
  static MotionVae FromCheckpointBytes(const std::string& bytes, const std::string& name);

  // Trains on the dataset's "train" split (features and Mean/Std needed) and writes the
  // checkpoint (config, window, mean/std, weights) to `out` atomically after every epoch.
  // Deterministic for a given seed with threads = 1: batch (e, b) draws its crops and noise from
  // seeds of (seed, e, b) only.
  static VaeTrainSummary Train(const motion::Dataset& dataset, const VaeConfig& config, const VaeTrainOptions& options,
                               const std::string& out);

  // Raw (unnormalised) features, T x dim, T >= 4 -> latents (T/4 x latent_dim, the means; a global
  // VAE: N rows per window of the cover of floor(T/4)*4 frames).
  Eigen::MatrixXd Encode(const motion::Features& features) const;
  // Latents (n x latent_dim) -> raw features (4n x dim). `frames` = 0 means 4n (temporal); a
  // global VAE needs the frame count (a multiple of 4) that the latents were encoded from.
  motion::Features Decode(const Eigen::MatrixXd& latents, int frames = 0) const;
  // Decode(Encode(features)): floor(T/4)*4 rows.
  motion::Features Reconstruct(const motion::Features& features) const;

  static void SetThreads(int threads);

  const VaeConfig& config() const;
  int window() const;
  int feature_dim() const;
  const Eigen::VectorXd& mean() const;
  const Eigen::VectorXd& std() const;
  std::string Describe() const;

  ~MotionVae();
  MotionVae(MotionVae&&) noexcept;
  MotionVae& operator=(MotionVae&&) noexcept;

 private:
  struct Impl;
  explicit MotionVae(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The training loss's joint recovery (recover_from_ric in torch, float32), exposed so that tests
// can hold it against motion::JointsFromFeatures. Features T x 263 (or 251) -> T x 3J.
motion::JointPositions RecoverJointsWithTorch(const motion::Features& features);

}  // namespace rfb::generator
