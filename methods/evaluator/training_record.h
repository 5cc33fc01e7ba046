// What an evaluator was trained on, and the guard that keeps a scored set disjoint from it
// (REFERENCES.md §7: the reference evaluator never saw the test split).
//
// A checkpoint written by Evaluator::Train records one content hash per training clip
// (ClipContentHash: 8 bytes a clip). Clips are compared by content, not by id: the synthetic
// corpus makes clip i of a seed identically whatever the corpus size, so two corpora of one seed
// share clips under the same ids, while a real dataset and the synthetic one may share ids but
// no clips. The scorers (`rfb evaluator score`, `rfb evaluator check`, `rfb eval gen`) hash the
// real motions they score and refuse an overlap unless --allow-overlap is given; then the table
// says so (GenerationTable::note).
//
// An evaluator that does not record its training clips (a TorchScript module, a checkpoint from
// before the record) is treated like an overlapping one: refused unless --allow-overlap, since
// nothing shows its test set is clean.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "methods/evaluator/evaluator.h"
#include "methods/motion/dataset.h"

namespace rfb::evaluator {

// FNV-1a (sim/util/hash.h) over the clip's shape (rows, cols as int64) and its feature values as
// little-endian float32, row-major: the bytes of its new_joint_vecs/<id>.npy data when it was
// written as float32, so the same clip loaded from any copy hashes alike.
std::uint64_t ClipContentHash(const motion::Features& features);

// The sorted, distinct hashes of the clips of `ids` (all must be in `dataset`, with features).
std::vector<std::uint64_t> ClipContentHashes(const motion::Dataset& dataset, const std::vector<std::string>& ids);

struct TrainingOverlap {
  bool known = false;      // the evaluator records its training clips
  int scored = 0;          // clips of the scored set
  int overlapping = 0;     // of them, clips the evaluator trained on (0 when unknown)
  std::string example_id;  // one overlapping clip ("" when none)
};

// Which clips of `dataset`'s split `split` the evaluator trained on. InputError for an unknown split.
TrainingOverlap FindTrainingOverlap(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split);
// Which clips of the split are among `trained` (sorted content hashes, e.g. the record of a
// generator's checkpoint); `known` is true. InputError for an unknown split.
TrainingOverlap FindOverlapWith(const std::vector<std::uint64_t>& trained, const motion::Dataset& dataset, const std::string& split);

// The guard of the scorers: throws InputError naming the dataset's split, how many clips overlap
// and one example id (or that the training set is unknown) unless `allow_overlap`; returns the
// note for the table: "" when the scored set is disjoint from the training clips, else a sentence
// saying what was allowed.
std::string GuardTrainingOverlap(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split,
                                 bool allow_overlap);

}  // namespace rfb::evaluator
