// The generation-table harness (the paper's Table 1): the rows scored by the frozen evaluator on
// the protocol of REFERENCES.md §7. bench/tables/generation_table.h has the metrics and the
// writers; this file turns a dataset split and generated motions into rows. It links the
// evaluator (methods/evaluator, libtorch behind its pimpl), so it lives apart from the plain
// tables (bench/tables/torch/, built into rfb-learn).
//
// The real side: every (clip, caption) of the split is a pair; its motion is the caption's frame
// range of the clip (the whole clip for 0#0 captions). The FID reference of every row is the
// split's motions cropped once (each distinct range's first frames, cut to a multiple of 4, at
// most 196): FixedReference.
// Ground-Truth row: each replication draws one caption per clip (as T2M's loader), a fresh
// random crop of its range (RandomCrop in methods/evaluator/inputs.h) and a fresh shuffle, so
// its FID against the reference is the sampling floor.
// A method's row: caption i with a generated motion for it, in R draws (each a caption per clip
// and its generation, e.g. `rfb generate --dataset --replications R`); replication r scores draw
// r mod R, each motion freshly cropped, so the method's FID has a spread, and with R = 20 every
// replication scores generations of its own (MLD's protocol). MultiModality groups (repeated
// generations per caption) are encoded once; their draws are the metric's own.
// Diversity uses 300 pairs, or N - 1 for a set of N <= 300 (recorded as a shortfall).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "bench/metrics/generation_metrics.h"
#include "bench/tables/generation_table.h"
#include "methods/evaluator/evaluator.h"
#include "methods/motion/dataset.h"

namespace rfb::tables {

struct EncodedSplit {
  const motion::Dataset* dataset = nullptr;   // the split's clips (must outlive this)
  std::vector<std::string> clip_ids;          // the split's clips, in split order
  Eigen::MatrixXd text;                       // one row per pair
  Eigen::MatrixXd reference_motion;           // one row per distinct range, cropped once: the FID reference
  std::vector<int> pair_clip;                 // per pair: index into clip_ids
  std::vector<int> pair_caption;              // per pair: caption index in the clip
  std::vector<int> pair_motion;               // per pair: row of `reference_motion`
  std::vector<std::pair<int, int>> pair_range;  // per pair: the caption's frame range [begin, end)
  std::vector<std::vector<int>> clip_pairs;   // per clip: its pairs
};

// Throws InputError for an unknown split or a clip without features or captions. Captions whose
// range is shorter than 8 frames are left out (a clip left with none is skipped).
EncodedSplit EncodeSplit(const evaluator::Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split);

// One caption per clip of the split, drawn uniformly as T2M's evaluation loader does: each
// clip's pair, in clip order.
std::vector<int> DrawCaptionPerClip(const EncodedSplit& split, std::mt19937_64& rng);

// Diversity pairs for a set of `samples`: 300, or samples - 1 below 301.
int DiversityPairs(Eigen::Index samples);

// The Ground-Truth row (see the header comment).
GenerationMetrics GroundTruthMetrics(const evaluator::Evaluator& evaluator, const EncodedSplit& split, std::uint64_t seed,
                                     int replications = metrics::kDefaultReplications);

// One draw of a method's generations: row i of `text` (N x 512) is the caption that motions[i]
// (raw HumanML3D features) was generated for.
struct MethodDraw {
  Eigen::MatrixXd text;
  std::vector<const motion::Features*> motions;
};

// A method's row: replication r scores draws[r mod draws.size()] (see the header comment), FID
// against `split.reference_motion`. `multimodality`: optional groups of repeated generations
// (samples x 512 each), scored with `multimodality_options`. std::invalid_argument for no draws or
// draws of different sizes.
GenerationMetrics MethodMetrics(const evaluator::Evaluator& evaluator, const EncodedSplit& split, const std::vector<MethodDraw>& draws,
                                std::uint64_t seed, int replications = metrics::kDefaultReplications,
                                const std::vector<Eigen::MatrixXd>& multimodality = {},
                                const metrics::MultiModalityOptions& multimodality_options = {});

// "Top1 0.812 ± 0.004 | ... | MModality ..." (stdout).
std::string RowText(const GenerationMetrics& row);

}  // namespace rfb::tables
