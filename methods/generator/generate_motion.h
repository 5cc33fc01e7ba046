// `rfb generate`'s work as a library function: samples K motions for one text with the motion
// generator and writes them, with everything needed to use and to look at them, to a directory
// that appears complete or not at all (a staging directory renamed into place):
//
//   DIR/new_joint_vecs/<id>.npy  decoded HumanML3D features, frames x 263, float32
//   DIR/new_joints/<id>.npy      joints recovered from them (motion::JointsFromFeatures), frames x 22 x 3
//   DIR/latents/<id>.npy         the sampled latents, float32: a temporal MG's sequence, frames/4
//                                x 64 (one row per 4 frames: what the latent-driven policy reads);
//                                a global MG's N x 256 tokens for the whole motion (MLD: 1 x 256)
//   DIR/texts/<id>.txt           the text as a HumanML3D caption line (caption#word/POS ...#0.0#0.0)
//   DIR/filmstrip/<id>.svg       the stick figure, side view (motion/stick_figure_svg.h)
//   DIR/manifest.json            text, words, unknown words, seed, checkpoint, sampling settings,
//                                and per sample its id, length and seeds
//
// Ids are 000, 001, ... Sample k's initial noise comes from BatchSeed(seed, 0, k) and, without a
// given duration, its length from BatchSeed(seed, 1, k) (a draw from the training captions'
// lengths), so the same seed writes the same files.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "methods/generator/latent_diffusion.h"
#include "methods/motion/dataset.h"

namespace rfb::generator {

struct GenerateOptions {
  std::string text;
  int count = 1;
  double seconds = 0.0;  // 0 = each sample's length drawn from the training captions' lengths
  std::uint64_t seed = 0;
  SamplingOptions sampling;
  std::string checkpoint;  // recorded in the manifest
  bool overwrite = false;  // replace an existing output directory
};

struct GeneratedSample {
  std::string id;
  int latent_rows = 0;  // rows of the latents (temporal: frames / 4; global: the VAE's N tokens)
  int frames = 0;       // feature rows
  std::uint64_t noise_seed = 0;
};

struct GenerateSummary {
  std::vector<GeneratedSample> samples;
  std::vector<std::string> words, unknown_words;
  double sampling_seconds = 0.0;  // the DDIM loop of all samples
  double decoding_seconds = 0.0;  // VAE decoding, joints and files
};

// Throws InputError for a text without words or with '#' or a line break (before anything is
// written), count < 1, a bad
// duration or an existing `out_dir` without `overwrite`.
GenerateSummary GenerateMotions(const MotionGenerator& generator, const GenerateOptions& options,
                                const std::string& out_dir);

// --- Generations for every caption of a split (`rfb generate --dataset DIR --split test`) -----
//
// What `rfb eval gen` scores as a method's row, with R draws per clip so that replication r of
// the table scores draw r mod R (bench/tables/torch/generation_harness.h):
//
//   DIR/new_joint_vecs/<id>.npy, new_joints/<id>.npy, latents/<id>.npy, texts/<id>.txt
//                                  draw 0: one generation per clip of the split, for one of its
//                                  captions (texts/: that caption's line with the range 0#0)
//   DIR/draws/<r>/...              draws r = 1..R-1, the same four folders
//   DIR/multimodal/<id>/<k>.npy    features of mm_samples generations (k = 0..) of draw 0's
//                                  caption of mm_texts clips (MultiModality)
//   DIR/manifest.json              settings, checkpoint, and per draw and clip the caption index,
//                                  length and noise seed
//
// Draw r of the split's clip c (split order): a caption drawn uniformly among the clip's captions
// whose frame range has at least 8 frames (clips without one are left out, as the harness does),
// from BatchSeed(seed ^ kCaptionStream, r, c); its length the caption's range cut to a multiple of
// 4 frames, at most 196 (HumanML3D's longest); its noise from BatchSeed(seed, r, c). MultiModality
// clips: mm_texts of them drawn without replacement from seed; generation k of clip c has the
// noise BatchSeed(seed ^ kMultimodalStream, k, c) and draw 0's caption and length.
//
// Long work resumes: the requests are sampled in a fixed order in chunks of sampling.max_batch
// within each draw and within the MultiModality generations (so a draw's files do not depend on
// the number of draws), each chunk's files written to DIR.partial/ (the settings recorded there,
// all but the number of draws; other settings are refused), so a run stopped by `stop` or killed
// resumes at the first unfinished chunk with the same files, and a run with more draws reuses a
// partial one's; DIR.partial is renamed to DIR when every chunk is done.
struct SplitGenerateOptions {
  std::string split = "test";
  int draws = 1;          // R
  int mm_texts = 100;     // 0 = no multimodal/
  int mm_samples = 30;
  std::uint64_t seed = 0;
  SamplingOptions sampling;
  std::string checkpoint;  // recorded in the manifest
  bool overwrite = false;  // replace an existing DIR
  std::atomic<bool>* stop = nullptr;  // checked before every chunk
  std::function<void(int done, int total, double seconds)> progress;  // after every chunk (samples)
};

struct SplitGenerateSummary {
  int clips = 0;           // clips of the split with generations
  int samples = 0;         // all generations (draws and MultiModality)
  int resumed_samples = 0;  // found done in DIR.partial
  bool stopped = false;    // `stop` was set: DIR.partial holds the chunks done
  double seconds = 0.0;
};

// Throws InputError for an unknown split, a split without a clip with captions, draws < 1,
// mm_samples < 2 or more mm_texts than clips, an existing DIR without overwrite, or a DIR.partial
// of other settings.
SplitGenerateSummary GenerateForSplit(const MotionGenerator& generator, const motion::Dataset& dataset,
                                      const SplitGenerateOptions& options, const std::string& out_dir);

}  // namespace rfb::generator
