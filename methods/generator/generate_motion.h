// `rfb generate`'s work as a library function: samples K motions for one text with the motion
// generator and writes them, with everything needed to use and to look at them, to a directory
// that appears complete or not at all (a staging directory renamed into place):
//
//   DIR/new_joint_vecs/<id>.npy  decoded HumanML3D features, (4 rows per latent) x 263, float32
//   DIR/new_joints/<id>.npy      joints recovered from them (motion::JointsFromFeatures), frames x 22 x 3
//   DIR/latents/<id>.npy         the sampled latent sequence, rows x 64, float32 (one row per 4
//                                frames: what the latent-driven policy reads)
//   DIR/texts/<id>.txt           the text as a HumanML3D caption line (caption#word/POS ...#0.0#0.0)
//   DIR/filmstrip/<id>.svg       the stick figure, side view (motion/stick_figure_svg.h)
//   DIR/manifest.json            text, words, unknown words, seed, checkpoint, sampling settings,
//                                and per sample its id, length and seeds
//
// Ids are 000, 001, ... Sample k's initial noise comes from BatchSeed(seed, 0, k) and, without a
// given duration, its length from BatchSeed(seed, 1, k) (a draw from the training captions'
// lengths), so the same seed writes the same files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "methods/generator/latent_diffusion.h"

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
  int latent_rows = 0;
  int frames = 0;  // feature rows (4 per latent row)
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

}  // namespace rfb::generator
