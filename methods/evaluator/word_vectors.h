// Pretrained English word vectors for the evaluator's text encoder, in the compact binary that
// data/wordvec/convert_wink.js writes (see data/wordvec/README.md):
//   "RFBWVEC1", uint32 dim, uint32 count, then per word: uint8 length, the UTF-8 bytes,
//   float32 scale, dim x int8 (value = scale * int8); little-endian.
// The project's default is data/wordvec/wink_sg100d_50k.bin (100-d, 50,030 words).
//
// Unknown words: Lookup returns false and a zero vector. The caller keeps the word's POS
// one-hot, so an unknown word still says "a verb here" but nothing about which verb.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace rfb::evaluator {

class WordVectors {
 public:
  // Throws InputError naming the file for a missing file, a bad magic string, a truncated
  // record or a zero dimension.
  static WordVectors Load(const std::string& path);
  // Built in memory (tests): every vector must have `dim` entries.
  static WordVectors FromMap(int dim, const std::vector<std::pair<std::string, std::vector<float>>>& words);

  int dim() const { return dim_; }
  int size() const { return static_cast<int>(index_.size()); }
  // FNV-1a of the file contents (0 for FromMap), recorded in evaluator checkpoints so that a
  // checkpoint is never used with other vectors than it was trained with.
  std::uint64_t checksum() const { return checksum_; }

  // Writes the vector of `word` (lower-cased first) to `out` (dim floats). Returns false and
  // writes zeros when the word is unknown.
  bool Lookup(std::string_view word, float* out) const;
  bool Contains(std::string_view word) const;
  Eigen::VectorXf Vector(std::string_view word) const;  // zeros when unknown

 private:
  int dim_ = 0;
  std::uint64_t checksum_ = 0;
  std::vector<float> values_;  // size() x dim, dequantised
  std::unordered_map<std::string, int> index_;
};

// The project's vectors, relative to the source tree's root.
constexpr const char* kDefaultWordVectors = "data/wordvec/wink_sg100d_50k.bin";
// `given` when not empty, else rfb::FindProjectFile(kDefaultWordVectors) (sim/util/project_file.h).
std::string FindWordVectors(const std::string& given);

}  // namespace rfb::evaluator
