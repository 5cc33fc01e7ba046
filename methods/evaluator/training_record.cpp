#include "methods/evaluator/training_record.h"

#include <algorithm>
#include <cstring>

#include "sim/util/error.h"
#include "sim/util/hash.h"

namespace rfb::evaluator {

std::uint64_t ClipContentHash(const motion::Features& features) {
  const std::int64_t shape[2] = {static_cast<std::int64_t>(features.rows()), static_cast<std::int64_t>(features.cols())};
  std::uint64_t hash = Fnv1a(std::string_view(reinterpret_cast<const char*>(shape), sizeof shape));
  std::vector<float> row(static_cast<size_t>(features.cols()));
  for (Eigen::Index r = 0; r < features.rows(); ++r) {
    for (Eigen::Index c = 0; c < features.cols(); ++c) row[static_cast<size_t>(c)] = static_cast<float>(features(r, c));
    hash = Fnv1a(std::string_view(reinterpret_cast<const char*>(row.data()), row.size() * sizeof(float)), hash);
  }
  return hash;
}

std::vector<std::uint64_t> ClipContentHashes(const motion::Dataset& dataset, const std::vector<std::string>& ids) {
  std::vector<std::uint64_t> hashes;
  hashes.reserve(ids.size());
  for (const std::string& id : ids) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "clip without features");
    hashes.push_back(ClipContentHash(clip->features));
  }
  std::sort(hashes.begin(), hashes.end());
  hashes.erase(std::unique(hashes.begin(), hashes.end()), hashes.end());
  return hashes;
}

TrainingOverlap FindOverlapWith(const std::vector<std::uint64_t>& trained, const motion::Dataset& dataset, const std::string& split) {
  const auto found = dataset.splits.find(split);
  if (found == dataset.splits.end()) ThrowInputError(dataset.root + "/" + split + ".txt", 0, "no such split");
  TrainingOverlap overlap;
  overlap.scored = static_cast<int>(found->second.size());
  overlap.known = true;
  for (const std::string& id : found->second) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) continue;  // EncodeSplit names such a clip
    if (std::binary_search(trained.begin(), trained.end(), ClipContentHash(clip->features))) {
      if (overlap.overlapping++ == 0) overlap.example_id = id;
    }
  }
  return overlap;
}

TrainingOverlap FindTrainingOverlap(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split) {
  const auto& trained = evaluator.training_clips();
  if (trained) return FindOverlapWith(*trained, dataset, split);
  const auto found = dataset.splits.find(split);
  if (found == dataset.splits.end()) ThrowInputError(dataset.root + "/" + split + ".txt", 0, "no such split");
  TrainingOverlap overlap;
  overlap.scored = static_cast<int>(found->second.size());
  return overlap;
}

std::string GuardTrainingOverlap(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split,
                                 bool allow_overlap) {
  const TrainingOverlap overlap = FindTrainingOverlap(evaluator, dataset, split);
  std::string problem;
  if (!overlap.known) {
    problem = "the evaluator (" + evaluator.Describe() +
              ") does not record its training clips, so the scored set cannot be shown to be disjoint from them";
  } else if (overlap.overlapping > 0) {
    problem = std::to_string(overlap.overlapping) + " of the " + std::to_string(overlap.scored) + " scored clips (e.g. " +
              overlap.example_id + ") are clips the evaluator was trained on";
  }
  if (problem.empty()) return "";
  if (!allow_overlap) {
    ThrowInputError(dataset.root + "/" + split + ".txt", 0,
                    problem + "; score a set it never saw (e.g. a corpus of another seed), or pass --allow-overlap to score anyway");
  }
  return "--allow-overlap: " + problem + "; these numbers are not a held-out evaluation.";
}

}  // namespace rfb::evaluator
