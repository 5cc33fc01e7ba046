// The motion generator (MG): text -> motion latents -> motion, MLD's latent diffusion
// (REFERENCES.md §9) over the latent of the motion VAE (motion_vae.h): the temporal latent (one
// 64-d latent per 4 frames, the sequence the latent-driven policy reads) or MLD's own global
// latent (N latent tokens for the whole clip, MLD: 1 x 256), whichever VAE it was trained with.
// libtorch lives in latent_diffusion.cpp only.
//
// Lengths: a sample's length is given in rows of 4 frames (SampleRequest::rows). A temporal MG
//   samples that many latent rows; a global MG always samples the VAE's N latent tokens
//   (LatentTokens) and decodes them to 4 x rows frames (Decode), at most the VAE's window (one
//   latent set per clip: 196 frames for the committed global VAE). The length is not an input
//   of the denoiser (as in MLD): a global MG's latent is drawn for the text alone.
//
// Text encoder (the generator's own; no weights or training shared with the evaluator): the
//   caption's words (caption_words.h) -> their frozen pretrained vectors (W-d) -> Linear(W -> d),
//   after a learned begin token that every caption has (an empty condition is that token alone)
//   -> + sinusoidal positions -> `text_layers` transformer encoder layers over the valid words ->
//   LayerNorm. Trained jointly with the denoiser.
// Denoiser: a transformer encoder over the sequence [timestep token, text tokens, latent tokens]
//   (prefix conditioning); the timestep token is an MLP (Linear, SiLU, Linear) of the sinusoidal
//   embedding of t; latent tokens are Linear(latent_dim -> d)(x_t) + sinusoidal positions (a
//   global MG: its N tokens at positions 0..N-1); text and latent tokens each get a learned
//   segment vector. Padded text words and latent rows are masked as keys. The latent tokens'
//   outputs -> LayerNorm -> Linear(d -> latent_dim) = the predicted noise eps.
// Latents: the VAE encoder's means of each training clip (the caption's frame range; a global VAE:
//   its N tokens of the range, which is at most 199 frames and so one window), precomputed
//   once with the VAE frozen, normalised per dimension by the training latents' mean and std
//   (stored in the checkpoint), so that the diffusion works on roughly unit-variance data.
// Training: x_t = sqrt(a_t) x_0 + sqrt(1 - a_t) eps with t uniform over the 1000 steps of the
//   scaled-linear schedule (diffusion_schedule.h), MSE between eps and its prediction over the
//   valid latent rows; 10% of the captions dropped (the empty condition) for classifier-free
//   guidance, and each word's vector replaced by the unknown-word zero with `word_dropout`.
// Sampling: DDIM (eta 0, 50 steps by default) from x_T ~ N(0, I) drawn from the request's seed;
//   each step predicts the conditional and the unconditional noise and guides with
//   eps_u + s (eps_c - eps_u), s = 7.5. The text is encoded once for all steps, the timestep
//   tokens of all steps in one batch, and each denoiser layer runs as one fused ATen op
//   (inference only; equal to the modules' forward to float rounding). A batch of B requests of
//   mixed lengths is one forward of 2B rows (texts, then the empty condition) under a key padding
//   mask; B requests of equal word count and length (K samples of a text) are two unmasked
//   forwards, cond and uncond (the empty condition without its padded words).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "methods/evaluator/word_vectors.h"
#include "methods/generator/caption_words.h"
#include "methods/generator/diffusion_schedule.h"
#include "methods/generator/motion_vae.h"
#include "methods/motion/dataset.h"
#include "methods/training/resumable_training.h"

namespace rfb::generator {

// The committed quick-profile generator (data/generator/README.md), relative to the source tree's root.
constexpr const char* kDefaultGenerator = "data/generator/mg_quick.ckpt";
constexpr int kDiffusionTrainSteps = 1000;
constexpr int kDdimSampleSteps = 50;

// Network sizes. Defaults = the quick CPU profile (minutes an epoch on 2 cores); MLD's denoiser is
// 9 layers of d 256 over a CLIP text encoding.
struct DenoiserConfig {
  int model_dim = 128;
  int layers = 4;       // denoiser transformer layers
  int text_layers = 2;  // text encoder transformer layers
  int heads = 4;
  int ff_dim = 256;
  double dropout = 0.1;
  std::string Text() const;  // "d 128, 4 layers (text 2), 4 heads, ff 256"
};

struct DiffusionTrainOptions {
  // Epochs, stop flag (the state is saved at the next batch boundary; the same call resumes) and
  // progress of the shared loop; `loop.batches` is set by the trainer (clips / batch_size).
  training::LoopOptions loop;
  std::uint64_t seed = 0;
  int batch_size = 32;
  double learning_rate = 2e-4;  // AdamW (MLD: 1e-4 over thousands of GPU epochs)
  bool cosine_decay = false;    // the rate decays along a cosine over loop.epochs (training::CosineDecayLearningRate)
  double weight_decay = 0.0;
  double caption_dropout = kCaptionDropout;
  double word_dropout = 0.1;
  int threads = 1;  // torch intra-op threads; 1 = bit-identical results
  bool resume = true;
};

struct DiffusionTrainSummary {
  int epochs_done = 0;
  int resumed_epoch = -1;  // -1 = started fresh
  int resumed_batch = 0;
  bool stopped = false;
  double first_epoch_loss = 0.0;  // of this run's first full epoch (0 when it trained none)
  double last_epoch_loss = 0.0;
  double seconds = 0.0;         // the whole call, latents included
  double latent_seconds = 0.0;  // encoding the training clips with the VAE
  int clips = 0;                // clips trained on
  int captions = 0;             // (clip, caption) pairs trained on
  int skipped_clips = 0;        // no caption whose range has 40 to 199 frames
};

// One sample to draw: its text ("" = unconditional), length in latent rows of 4 frames and the
// seed of its initial noise (the sample does not depend on the other requests' seeds).
struct SampleRequest {
  std::string text;
  int rows = 0;  // 4 x rows frames (a temporal MG: its latent rows; a global MG: its N tokens)
  std::uint64_t noise_seed = 0;
};

struct SamplingOptions {
  int steps = kDdimSampleSteps;
  double guidance = kGuidanceScale;
  int max_batch = 32;  // requests per batched sampling run (2x that many rows per forward)
  // Threads a batch is split over (contiguous shares sampled side by side; torch's own
  // intra-op threads are best left at 1 then). A sample may differ in its last float bits with
  // another split, as with another batch around it. One share on OpenBLAS's serial build, which
  // is not safe from two threads (training::BlasAllowsConcurrentCalls).
  int threads = 1;
};

// A noised latent sequence (normalised units, rows x latent_dim) at timestep t, for PredictNoise.
struct NoisyLatents {
  Eigen::MatrixXd x;
  int timestep = 0;
  std::string text;  // "" = the empty condition
};

class MotionGenerator {
 public:
  // Trains text encoder and denoiser on the dataset's "train" split (features, Mean/Std and
  // captions needed) with the VAE of `vae_checkpoint` frozen, and writes the generator checkpoint
  // (which embeds the VAE) to `out` after every epoch; "<out>.state" resumes an interrupted run.
  // Deterministic for a seed with threads = 1: batch (e, b) draws only from seeds of (seed, e, b).
  static DiffusionTrainSummary Train(const motion::Dataset& dataset, const std::string& vae_checkpoint,
                                     const evaluator::WordVectors& vectors, const DenoiserConfig& config,
                                     const DiffusionTrainOptions& options, const std::string& out);

  // Continues the denoiser's (and text encoder's) training from the checkpoint `mg_checkpoint` on
  // every clip of `data` (HumanML3D layout with captions; e.g. refined motions), VAE frozen and the
  // latent normalisation kept, so that the latents keep their meaning. Sizes come from the
  // checkpoint; resumable like Train.
  static DiffusionTrainSummary Finetune(const std::string& mg_checkpoint, const motion::Dataset& data,
                                        const evaluator::WordVectors& vectors, const DiffusionTrainOptions& options,
                                        const std::string& out);

  // Throws InputError for a missing file, one that is not a generator checkpoint, or word vectors
  // other than the ones it was trained with. `vectors` must outlive the generator.
  static MotionGenerator Load(const std::string& path, const evaluator::WordVectors& vectors);
  static void SetThreads(int threads);

  // The caption's words and their vectors (unknown words listed); InputError for a text without words.
  CaptionWords Words(const std::string& text) const;

  // Samples every request (latents in the VAE's units, LatentTokens(rows) x latent_dim), in
  // batches of options.max_batch (a sample may differ in the last float bits with another batch
  // around it). "" samples unconditionally; InputError for a text without words, rows < 1,
  // rows > max_rows() or bad options.
  std::vector<Eigen::MatrixXd> Sample(const std::vector<SampleRequest>& requests,
                                      const SamplingOptions& options = {}) const;

  // The denoiser's eps prediction of each input (normalised units), all in one forward.
  std::vector<Eigen::MatrixXd> PredictNoise(const std::vector<NoisyLatents>& inputs) const;
  // The guided prediction the sampler uses: eps_u + scale (eps_c - eps_u), both from one
  // forward of a batch of two (input.text and the empty condition).
  Eigen::MatrixXd GuidedNoise(const NoisyLatents& input, double scale = kGuidanceScale) const;

  // The sampler's x_T of a request of `rows` length: LatentTokens(rows) x latent_dim standard
  // normal draws from noise_seed.
  Eigen::MatrixXd InitialNoise(int rows, std::uint64_t noise_seed) const;

  // Whether the VAE's latent is MLD's global one (N tokens per clip) rather than temporal.
  bool global() const;
  // Latent rows of a sample of `rows` length (4 x rows frames): rows (temporal) or N (global).
  int LatentTokens(int rows) const;
  // The longest sample in rows of 4 frames: unlimited (INT_MAX) for a temporal MG, the VAE's
  // window / 4 for a global one (its N tokens describe one window).
  int max_rows() const;
  // A sample's latents (Sample's output for a request of `rows` length) -> raw features, 4 x rows
  // frames, through the VAE.
  motion::Features Decode(const Eigen::MatrixXd& latents, int rows) const;

  // A length (latent rows) drawn from the training captions' lengths with a seed.
  int DrawRows(std::uint64_t seed) const;
  // Latent rows for a duration: round(seconds * 20 fps / 4), at least 1. InputError unless 0 < seconds <= 60.
  static int RowsForSeconds(double seconds);

  const MotionVae& vae() const;
  const DenoiserConfig& config() const;
  const Eigen::VectorXd& latent_mean() const;
  const Eigen::VectorXd& latent_std() const;
  const std::vector<int>& train_rows() const;  // length (rows of 4 frames) of every training caption
  // Content hashes (methods/evaluator/training_record.h) of the clips the generator trained on.
  const std::vector<std::uint64_t>& trained_clips() const;
  std::string Describe() const;

  ~MotionGenerator();
  MotionGenerator(MotionGenerator&&) noexcept;
  MotionGenerator& operator=(MotionGenerator&&) noexcept;

 private:
  struct Impl;
  explicit MotionGenerator(std::unique_ptr<Impl> impl);
  void CheckRows(int rows) const;  // InputError unless 1 <= rows <= max_rows()
  std::unique_ptr<Impl> impl_;
};

}  // namespace rfb::generator
