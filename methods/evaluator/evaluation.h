// Scoring with the evaluator: embeddings of a dataset split, the Ground-Truth row, the row of a
// set of generated motions, and the evaluator's own sanity checks. No torch here (evaluator.h
// hides it); the metrics are bench/metrics/generation_metrics.h.
//
// Pairs: every (clip, caption) of the split is a pair; its motion is the caption's crop of the
// clip (the whole clip for 0#0 captions, so the pairs of such a clip share one motion row).
// One replication (of 20) draws one caption per clip at random, as T2M's evaluation loader does,
// then computes R-Precision/MM-Dist (batches of 32), FID against the reference motions and
// Diversity (300 pairs, fewer when the split has under 600 clips: min(300, clips / 2)), through
// bench/tables' EvaluateGeneration.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bench/metrics/generation_metrics.h"
#include "bench/metrics/physics_artifacts.h"
#include "bench/tables/generation_table.h"
#include "methods/evaluator/evaluator.h"
#include "methods/motion/dataset.h"

namespace rfb::evaluator {

struct EncodedSplit {
  std::vector<std::string> clip_ids;          // the split's clips, in split order
  Eigen::MatrixXd text;                       // one row per pair
  Eigen::MatrixXd motion;                     // one row per distinct crop
  std::vector<int> pair_clip;                 // per pair: index into clip_ids
  std::vector<int> pair_caption;              // per pair: caption index in the clip
  std::vector<int> pair_motion;               // per pair: row of `motion`
  std::vector<std::vector<int>> clip_pairs;   // per clip: its pairs
};

// Throws InputError for an unknown split or a clip without features or captions. Captions whose
// crop is shorter than 8 frames are left out (a clip left with none is skipped).
EncodedSplit EncodeSplit(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split);

// The generation part of a Table-1 row is bench/tables' GenerationMetrics (its
// EvaluateGeneration does the replications); these two feed it.
//
// Ground-Truth: per replication one caption per clip (DrawPairs), the split's real motions as
// the "generated" ones, FID against `reference_motion` (the train split's motions).
tables::GenerationMetrics GroundTruthMetrics(const EncodedSplit& split, const Eigen::MatrixXd& reference_motion, std::uint64_t seed,
                                             int replications = metrics::kDefaultReplications);
// One text and one motion per sample, matched by row (generated motions and their captions),
// FID against `reference_motion` (the test split's real motions). `multimodality`: optional
// groups of repeated generations, one matrix per caption (samples x 512), scored with
// `multimodality_options` (empty = no MultiModality).
tables::GenerationMetrics MatchedMetrics(const Eigen::MatrixXd& text, const Eigen::MatrixXd& motion,
                                         const Eigen::MatrixXd& reference_motion, std::uint64_t seed,
                                         int replications = metrics::kDefaultReplications,
                                         const std::vector<Eigen::MatrixXd>& multimodality = {},
                                         const metrics::MultiModalityOptions& multimodality_options = {});
// Diversity pairs for a set of `samples`: 300, or samples / 2 for a set under 600.
int DiversityPairs(Eigen::Index samples);

std::string RowText(const tables::GenerationMetrics& row);  // "Top1 0.812 ± 0.004 | ... | MModality ..." (stdout)

// --- Held-out paraphrases ----------------------------------------------------------------------

// The caption with words swapped for synonyms that the corpus grammar never or rarely uses
// (walk -> stroll? no: walk -> hike, person -> fellow, ...; the table is in evaluation.cpp),
// tokens and text alike; std::nullopt when no word of the caption has a substitute.
std::optional<motion::Caption> HeldOutParaphrase(const motion::Caption& caption);
// The substitutes the table uses (for counting how often the training captions contain them).
std::vector<std::string> ParaphraseSubstitutes();

// --- The evaluator's sanity checks (rfb evaluator check, tests/evaluator) ----------------------

struct EvaluatorChecks {
  tables::GenerationMetrics ground_truth;
  metrics::MeanCI shuffled_top1, shuffled_top3;  // motions permuted against their captions
  double fid_floor = 0.0;      // mean FID(train subset of the split's size, rest of train), 10 subsets
  double fid_floor_max = 0.0;  // the largest of the 10
  std::vector<double> noise_levels;              // feature noise, in units of the feature std
  std::vector<double> noise_fid;                 // FID(noisy split motions, the same clean)
  int paraphrased_clips = 0;
  double substitute_caption_fraction = 0.0;      // train captions that contain any substitute
  metrics::MeanCI original_top3, paraphrased_top3;  // on the clips that have a paraphrase
  metrics::MeanCI original_top1, paraphrased_top1;
  bool passed = false;  // top-3 >= 0.85, shuffled within chance bounds, noise FID rising, drop < 0.1
  std::string report;   // the figures, one per line
};
EvaluatorChecks RunEvaluatorChecks(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split,
                                   std::uint64_t seed, int replications = metrics::kDefaultReplications);

// Features with Gaussian noise of `sigma` x the column's std added (seeded; contacts untouched).
motion::Features AddFeatureNoise(const motion::Features& features, const Eigen::VectorXd& std, double sigma, std::uint64_t seed);

}  // namespace rfb::evaluator
