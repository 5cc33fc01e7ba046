// Adaptive start-time sampling over many reference clips (BeyondMimic's rule, REFERENCES.md
// §4a, extended from one clip to many by putting every clip's bins in one distribution): each
// clip is cut into bins of `bin_seconds`; a failed episode counts in the bin where it failed;
// after every environment step each bin's failure level moves as f = alpha * failures_this_step
// + (1 - alpha) f; a start is drawn with p(bin) proportional to f + uniform_ratio / n_bins, its
// time uniform inside the bin. Clips with more failures are therefore drawn more often, and no
// bin is ever starved. Deterministic: the caller passes the random stream.
//
// A category share s_c keeps a category in training while the failures move elsewhere (a
// curriculum that must not forget what it learned first): that share of the starts comes from
// the category's own bins, by the same rule restricted to them, so p = (1 - sum s) p_rule +
// sum_c s_c p_rule(. | c).
//
// Counts favour what is drawn often: over thousands of clips a rarely drawn category rarely
// fails, so it stays rarely drawn. FailureWeight::kRate weighs each bin by its failure rate
// instead: failures per step spent in it, with visits averaged like the failures, h = (f + F/n) /
// (v + V/n) (F, V: the totals over all n bins; the added average bin keeps a bin never or rarely
// visited at the mean rate), rescaled to sum to F so that uniform_ratio keeps its meaning.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sim/util/random.h"

namespace rfb::sim {

enum class FailureWeight { kCount, kRate };

class StartSampler {
 public:
  // durations: each clip's length (s, >= 0); clip_categories: each clip's category (or empty
  // when category_share is). Throws std::invalid_argument for bad settings, for shares summing
  // over 1 and for a shared category no clip has.
  StartSampler(const std::vector<double>& durations, double bin_seconds, double alpha, double uniform_ratio,
               const std::vector<std::string>& clip_categories = {}, const std::map<std::string, double>& category_share = {},
               FailureWeight weight = FailureWeight::kCount);

  int bins() const { return static_cast<int>(level_.size()); }
  // Counts a failure of clip `clip` at time t (s into the clip) for the current step.
  void RecordFailure(int clip, double time);
  // Counts a step that a world spent at time t of clip `clip` (used by FailureWeight::kRate only).
  void RecordVisit(int clip, double time);
  // Ends an environment step: applies the exponential average to every bin.
  void EndStep();

  struct Start {
    int clip = 0;
    double time = 0.0;  // s
  };
  Start Draw(SplitMix64Stream& rng) const;

  // p(bin) of every bin, in clip order (sums to 1).
  std::vector<double> Probabilities() const;
  // p(clip): the sum of Probabilities() over each clip's bins (where the starts go), for logs.
  std::vector<double> ClipProbabilities() const;
  // The failure level per clip (sum over its bins), for logs.
  std::vector<double> ClipFailureLevels() const;
  int BinOf(int clip, double time) const;

  // The failure levels and this step's pending failures, per bin, and with kRate the same for
  // visits (empty with kCount), to save and restore a run.
  struct Levels {
    std::vector<double> level, pending, visit_level, visit_pending;
  };
  Levels levels() const { return {level_, pending_, visit_level_, visit_pending_}; }
  FailureWeight failure_weight() const { return weight_; }
  void set_levels(const Levels& levels);  // std::invalid_argument unless sizes match bins()

 private:
  std::vector<double> RuleWeights() const;  // per bin, before the uniform floor and the shares

  std::vector<double> durations_;
  std::vector<int> first_bin_;  // per clip, plus one past the end
  double bin_seconds_, alpha_, uniform_ratio_;
  FailureWeight weight_;
  std::vector<double> level_, pending_;
  std::vector<double> visit_level_, visit_pending_;  // kRate only
  std::vector<int> bin_group_;       // per bin: index into group_share_, or -1
  std::vector<double> group_share_;  // per shared category
};

}  // namespace rfb::sim
