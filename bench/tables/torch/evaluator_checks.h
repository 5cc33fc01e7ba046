// The evaluator's own sanity checks (`rfb evaluator check`, tests/evaluator): before a frozen
// evaluator judges any table, it must rank real pairs far above chance, fall to chance when the
// captions are shuffled, see feature noise (FID rising with it) and survive held-out
// paraphrases of the captions.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bench/tables/torch/generation_harness.h"

namespace rfb::tables {

// --- Held-out paraphrases ----------------------------------------------------------------------

// The caption with words swapped for synonyms that the corpus grammar never or rarely uses
// (walk -> stroll, person -> fellow, ...; the table is in evaluator_checks.cpp), tokens and text
// alike; std::nullopt when no word of the caption has a substitute.
std::optional<motion::Caption> HeldOutParaphrase(const motion::Caption& caption);
// The substitutes the table uses (for counting how often the training captions contain them).
std::vector<std::string> ParaphraseSubstitutes();

// --- The checks ----------------------------------------------------------------------------------

struct EvaluatorChecks {
  GenerationMetrics ground_truth;                // the split re-cropped against its motions cropped once
  metrics::MeanCI shuffled_top1, shuffled_top3;  // motions permuted against their captions
  double fid_split_train = 0.0;  // FID(split motions, train motions): how far the split is from train
  double fid_floor = 0.0;        // mean FID(train subset of the split's size, rest of train), 10 subsets
  double fid_floor_max = 0.0;    // the largest of the 10
  std::vector<double> noise_levels;              // feature noise, in units of the feature std
  std::vector<double> noise_fid;                 // FID(noisy split motions, the same clean)
  int paraphrased_clips = 0;
  double substitute_caption_fraction = 0.0;      // train captions that contain any substitute
  metrics::MeanCI original_top3, paraphrased_top3;  // on the clips that have a paraphrase
  metrics::MeanCI original_top1, paraphrased_top1;
  bool passed = false;  // top-3 >= 0.85, shuffled within chance bounds, noise FID rising, drop < 0.1
  std::string report;   // the figures, one per line
};
EvaluatorChecks RunEvaluatorChecks(const evaluator::Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split,
                                   std::uint64_t seed, int replications = metrics::kDefaultReplications);

// Features with Gaussian noise of `sigma` x the column's std added (seeded; contacts untouched).
motion::Features AddFeatureNoise(const motion::Features& features, const Eigen::VectorXd& std, double sigma, std::uint64_t seed);

}  // namespace rfb::tables
