#include "sim/env/start_sampler.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rfb::sim {
namespace {

// Per-bin values summed over each clip's bins [first_bin[c], first_bin[c + 1]).
std::vector<double> SumPerClip(const std::vector<int>& first_bin, const std::vector<double>& per_bin) {
  std::vector<double> out(first_bin.size() - 1, 0.0);
  for (size_t c = 0; c + 1 < first_bin.size(); ++c)
    for (int b = first_bin[c]; b < first_bin[c + 1]; ++b) out[c] += per_bin[b];
  return out;
}

}  // namespace

StartSampler::StartSampler(const std::vector<double>& durations, double bin_seconds, double alpha, double uniform_ratio,
                           const std::vector<std::string>& clip_categories, const std::map<std::string, double>& category_share,
                           FailureWeight weight)
    : durations_(durations), bin_seconds_(bin_seconds), alpha_(alpha), uniform_ratio_(uniform_ratio), weight_(weight) {
  if (durations.empty()) throw std::invalid_argument("StartSampler: no clips");
  if (!(bin_seconds > 0.0) || !(alpha > 0.0 && alpha <= 1.0) || !(uniform_ratio >= 0.0))
    throw std::invalid_argument("StartSampler: bin_seconds > 0, 0 < alpha <= 1, uniform_ratio >= 0 expected");
  int bins = 0;
  for (double d : durations) {
    if (!(d >= 0.0)) throw std::invalid_argument("StartSampler: a clip has a negative duration");
    first_bin_.push_back(bins);
    bins += std::max(1, static_cast<int>(std::ceil(d / bin_seconds - 1e-9)));
  }
  first_bin_.push_back(bins);
  level_.assign(bins, 0.0);
  pending_.assign(bins, 0.0);
  if (weight_ == FailureWeight::kRate) {
    visit_level_.assign(bins, 0.0);
    visit_pending_.assign(bins, 0.0);
  }
  bin_group_.assign(bins, -1);
  if (category_share.empty()) return;
  if (clip_categories.size() != durations.size())
    throw std::invalid_argument("StartSampler: category shares need a category for every clip");
  double total = 0.0;
  for (const auto& [category, share] : category_share) {
    if (!(share > 0.0)) throw std::invalid_argument("StartSampler: the share of '" + category + "' is not > 0");
    total += share;
    const int group = static_cast<int>(group_share_.size());
    group_share_.push_back(share);
    bool found = false;
    for (size_t c = 0; c < durations.size(); ++c) {
      if (clip_categories[c] != category) continue;
      found = true;
      for (int b = first_bin_[c]; b < first_bin_[c + 1]; ++b) bin_group_[b] = group;
    }
    if (!found) throw std::invalid_argument("StartSampler: no clip of category '" + category + "' for its share");
  }
  if (total > 1.0 + 1e-12) throw std::invalid_argument("StartSampler: the category shares sum to more than 1");
}

int StartSampler::BinOf(int clip, double time) const {
  const int n = first_bin_[clip + 1] - first_bin_[clip];
  const int k = std::clamp(static_cast<int>(std::floor(time / bin_seconds_)), 0, n - 1);
  return first_bin_[clip] + k;
}

void StartSampler::RecordFailure(int clip, double time) { pending_[BinOf(clip, time)] += 1.0; }

void StartSampler::RecordVisit(int clip, double time) {
  if (weight_ == FailureWeight::kRate) visit_pending_[BinOf(clip, time)] += 1.0;
}

void StartSampler::EndStep() {
  for (size_t b = 0; b < level_.size(); ++b) {
    level_[b] = alpha_ * pending_[b] + (1.0 - alpha_) * level_[b];
    pending_[b] = 0.0;
  }
  for (size_t b = 0; b < visit_level_.size(); ++b) {
    visit_level_[b] = alpha_ * visit_pending_[b] + (1.0 - alpha_) * visit_level_[b];
    visit_pending_[b] = 0.0;
  }
}

std::vector<double> StartSampler::RuleWeights() const {
  if (weight_ == FailureWeight::kCount) return level_;
  const double n = static_cast<double>(level_.size());
  double failures = 0.0, visits = 0.0;
  for (size_t b = 0; b < level_.size(); ++b) {
    failures += level_[b];
    visits += visit_level_[b];
  }
  if (!(failures > 0.0 && visits > 0.0)) return level_;
  std::vector<double> w(level_.size());
  double sum = 0.0;
  for (size_t b = 0; b < w.size(); ++b) sum += (w[b] = (level_[b] + failures / n) / (visit_level_[b] + visits / n));
  for (double& x : w) x *= failures / sum;
  return w;
}

std::vector<double> StartSampler::Probabilities() const {
  std::vector<double> p = RuleWeights();
  const double floor = uniform_ratio_ / static_cast<double>(level_.size());
  double sum = 0.0;
  for (size_t b = 0; b < p.size(); ++b) sum += (p[b] += floor);
  if (!(sum > 0.0)) {  // uniform_ratio 0 and no failure yet: uniform
    std::fill(p.begin(), p.end(), 1.0 / static_cast<double>(p.size()));
    return p;
  }
  for (double& x : p) x /= sum;
  if (group_share_.empty()) return p;
  std::vector<double> group_mass(group_share_.size(), 0.0), group_bins(group_share_.size(), 0.0);
  for (size_t b = 0; b < p.size(); ++b) {
    if (bin_group_[b] < 0) continue;
    group_mass[bin_group_[b]] += p[b];
    group_bins[bin_group_[b]] += 1.0;
  }
  double rest = 1.0;
  for (double share : group_share_) rest -= share;
  rest = std::max(0.0, rest);
  for (size_t b = 0; b < p.size(); ++b) {
    const int g = bin_group_[b];
    // A group's mass is 0 only with uniform_ratio 0 and no failure in it yet: then uniform within it.
    const double within = g < 0 ? 0.0 : group_mass[g] > 0.0 ? p[b] / group_mass[g] : 1.0 / group_bins[g];
    p[b] = rest * p[b] + (g < 0 ? 0.0 : group_share_[g] * within);
  }
  return p;
}

StartSampler::Start StartSampler::Draw(SplitMix64Stream& rng) const {
  const std::vector<double> p = Probabilities();
  const double u = rng.Uniform();
  double cumulative = 0.0;
  int bin = static_cast<int>(p.size()) - 1;
  for (size_t b = 0; b < p.size(); ++b) {
    cumulative += p[b];
    if (u < cumulative) {
      bin = static_cast<int>(b);
      break;
    }
  }
  const int clip = static_cast<int>(std::upper_bound(first_bin_.begin(), first_bin_.end(), bin) - first_bin_.begin()) - 1;
  const double begin = (bin - first_bin_[clip]) * bin_seconds_;
  const double end = std::min(durations_[clip], begin + bin_seconds_);
  return {clip, begin + (end - begin) * rng.Uniform()};
}

void StartSampler::set_levels(const Levels& levels) {
  if (levels.level.size() != level_.size() || levels.pending.size() != pending_.size() ||
      levels.visit_level.size() != visit_level_.size() || levels.visit_pending.size() != visit_pending_.size())
    throw std::invalid_argument("StartSampler::set_levels: another clip set or failure weight (bin count differs)");
  level_ = levels.level;
  pending_ = levels.pending;
  visit_level_ = levels.visit_level;
  visit_pending_ = levels.visit_pending;
}

std::vector<double> StartSampler::ClipProbabilities() const { return SumPerClip(first_bin_, Probabilities()); }

std::vector<double> StartSampler::ClipFailureLevels() const { return SumPerClip(first_bin_, level_); }

}  // namespace rfb::sim
