#include "bench/tables/torch/generation_harness.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <random>

#include "methods/evaluator/inputs.h"
#include "sim/util/error.h"

namespace rfb::tables {
namespace {

using evaluator::Evaluator;
using evaluator::kFramesPerStep;

// The stream of a replication's caption and crop draws, apart from the metrics' own draws.
std::mt19937_64 DrawStream(std::uint64_t seed, int replication) { return std::mt19937_64(metrics::ReplicationSeed(seed ^ 0xca97105ull, replication)); }

// Random crops (T2M's rule) of `ranges` of `features`, encoded.
Eigen::MatrixXd EncodeRandomCrops(const Evaluator& evaluator, const std::vector<const motion::Features*>& features,
                                  const std::vector<std::pair<int, int>>& ranges, std::mt19937_64& rng) {
  std::vector<motion::Features> crops;
  crops.reserve(features.size());
  for (size_t i = 0; i < features.size(); ++i) {
    const auto [begin, end] = evaluator::RandomCrop(ranges[i].first, ranges[i].second, rng);
    crops.push_back(features[i]->middleRows(begin, end - begin));
  }
  std::vector<const motion::Features*> pointers;
  for (const motion::Features& c : crops) pointers.push_back(&c);
  return evaluator.EncodeMotions(pointers);
}

std::string CI(const metrics::MeanCI& m, int digits = 3) { return fmt::format("{:.{}f} ± {:.{}f}", m.mean, digits, m.ci95, digits); }

}  // namespace

std::vector<int> DrawCaptionPerClip(const EncodedSplit& split, std::mt19937_64& rng) {
  std::vector<int> pairs;
  for (const std::vector<int>& clip : split.clip_pairs) pairs.push_back(clip[metrics::UniformIndex(rng, clip.size())]);
  return pairs;
}

int DiversityPairs(Eigen::Index samples) { return static_cast<int>(std::min<Eigen::Index>(300, samples - 1)); }

EncodedSplit EncodeSplit(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split) {
  auto it = dataset.splits.find(split);
  if (it == dataset.splits.end()) ThrowInputError(dataset.root + "/" + split + ".txt", 0, "no such split");
  const double fps = dataset.skeleton ? dataset.skeleton->fps : 20.0;
  EncodedSplit out;
  out.dataset = &dataset;
  std::vector<evaluator::MatrixRXf> motions;
  std::vector<evaluator::TextInput> texts;
  for (const std::string& id : it->second) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "clip of the split without features");
    if (clip->captions.empty()) ThrowInputError(dataset.root + "/texts/" + id + ".txt", 0, "clip of the split without captions");
    std::vector<int> pairs;
    std::map<std::pair<int, int>, int> ranges;  // (begin, end) -> reference row
    for (size_t c = 0; c < clip->captions.size(); ++c) {
      const auto range = motion::CaptionFrameRange(clip->captions[c], static_cast<int>(clip->features.rows()), fps);
      if (range.second - range.first < 2 * kFramesPerStep) continue;
      auto [slot, fresh] = ranges.emplace(range, static_cast<int>(motions.size()));
      if (fresh) {
        const motion::Features crop = clip->features.middleRows(range.first, range.second - range.first);
        motions.push_back(evaluator::MakeMotionInput(crop, evaluator.mean(), evaluator.std(), dataset.root + "/new_joint_vecs/" + id + ".npy"));
      }
      pairs.push_back(static_cast<int>(texts.size()));
      texts.push_back(evaluator::MakeTextInput(clip->captions[c].tokens, evaluator.word_vectors()));
      out.pair_clip.push_back(static_cast<int>(out.clip_ids.size()));
      out.pair_caption.push_back(static_cast<int>(c));
      out.pair_motion.push_back(slot->second);
      out.pair_range.push_back(range);
    }
    if (pairs.empty()) continue;
    out.clip_ids.push_back(id);
    out.clip_pairs.push_back(std::move(pairs));
  }
  out.reference_motion = evaluator.EncodeMotionInputs(motions);
  out.text = evaluator.EncodeTextInputs(texts);
  return out;
}

GenerationMetrics GroundTruthMetrics(const Evaluator& evaluator, const EncodedSplit& split, std::uint64_t seed, int replications) {
  GenerationMetricOptions options;
  options.replications = replications;
  options.seed = seed;
  options.diversity.pairs = DiversityPairs(static_cast<Eigen::Index>(split.clip_ids.size()));
  options.redrawn = "captions, crops";
  return EvaluateGeneration(
      [&](int replication) {
        std::mt19937_64 rng = DrawStream(seed, replication);
        const std::vector<int> pairs = DrawCaptionPerClip(split, rng);
        std::vector<const motion::Features*> features;
        std::vector<std::pair<int, int>> ranges;
        for (size_t c = 0; c < pairs.size(); ++c) {
          features.push_back(&split.dataset->Find(split.clip_ids[c])->features);
          ranges.push_back(split.pair_range[static_cast<size_t>(pairs[c])]);
        }
        GenerationDraw d;
        d.text = split.text(pairs, Eigen::all);
        d.generated = EncodeRandomCrops(evaluator, features, ranges, rng);
        return d;
      },
      split.reference_motion, options);
}

GenerationMetrics MethodMetrics(const Evaluator& evaluator, const EncodedSplit& split, const std::vector<MethodDraw>& draws, std::uint64_t seed,
                                int replications, const std::vector<Eigen::MatrixXd>& multimodality,
                                const metrics::MultiModalityOptions& multimodality_options) {
  if (draws.empty()) throw std::invalid_argument("MethodMetrics: no draws of generated motions");
  for (const MethodDraw& d : draws) {
    if (static_cast<size_t>(d.text.rows()) != d.motions.size() || d.motions.size() != draws.front().motions.size())
      throw std::invalid_argument(fmt::format("MethodMetrics: a draw of {} captions and {} motions, draw 0 has {} motions", d.text.rows(),
                                              d.motions.size(), draws.front().motions.size()));
  }
  GenerationMetricOptions options;
  options.replications = replications;
  options.seed = seed;
  options.diversity.pairs = DiversityPairs(static_cast<Eigen::Index>(draws.front().motions.size()));
  options.multimodality = multimodality_options;
  options.generation_draws = static_cast<int>(draws.size());
  options.redrawn = draws.size() > 1 ? fmt::format("generations (draw r mod {}), crops", draws.size()) : "crops of the generated motions";
  return EvaluateGeneration(
      [&](int replication) {
        std::mt19937_64 rng = DrawStream(seed, replication);
        const MethodDraw& drawn = draws[static_cast<size_t>(replication) % draws.size()];
        std::vector<std::pair<int, int>> ranges;
        for (const motion::Features* f : drawn.motions) ranges.emplace_back(0, static_cast<int>(f->rows()));
        GenerationDraw d;
        d.text = drawn.text;
        d.generated = EncodeRandomCrops(evaluator, drawn.motions, ranges, rng);
        d.multimodality = multimodality;
        return d;
      },
      split.reference_motion, options);
}

std::string RowText(const GenerationMetrics& row) {
  const GenerationProtocol& p = row.protocol;
  return "Top1 " + CI(row.top1) + " | Top2 " + CI(row.top2) + " | Top3 " + CI(row.top3) + " | FID " + CI(row.fid, 4) + " | MM-Dist " +
         CI(row.mm_dist) + " | Div " + CI(row.diversity) + (row.multimodality ? " | MModality " + CI(*row.multimodality) : std::string()) +
         fmt::format(" ({} pairs, {} replications redrawing {}; FID vs {} reference motions)", p.samples, p.replications,
                     p.redrawn.empty() ? "nothing" : p.redrawn, p.fid_reference_samples);
}

}  // namespace rfb::tables
