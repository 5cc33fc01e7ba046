#include "methods/evaluator/word_vectors.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/project_file.h"

namespace rfb::evaluator {
namespace {

std::string Lower(std::string_view word) {
  std::string out(word);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

template <typename T>
T ReadLittle(const std::string& bytes, size_t at) {
  T value;
  std::memcpy(&value, bytes.data() + at, sizeof(T));  // the project builds for little-endian hosts only
  return value;
}

}  // namespace

WordVectors WordVectors::Load(const std::string& path) {
  const std::string bytes = ReadFileToString(path);
  if (bytes.size() < 16 || bytes.compare(0, 8, "RFBWVEC1") != 0) {
    ThrowInputError(path, 0, "expected a word-vector file starting with RFBWVEC1 (data/wordvec/convert_wink.js)");
  }
  WordVectors vectors;
  vectors.dim_ = static_cast<int>(ReadLittle<std::uint32_t>(bytes, 8));
  const std::uint32_t count = ReadLittle<std::uint32_t>(bytes, 12);
  if (vectors.dim_ <= 0 || vectors.dim_ > 4096) ThrowInputError(path, 0, "expected a dimension in 1..4096, found " + std::to_string(vectors.dim_));
  vectors.values_.reserve(static_cast<size_t>(count) * vectors.dim_);
  size_t at = 16;
  for (std::uint32_t i = 0; i < count; ++i) {
    if (at + 1 > bytes.size()) ThrowInputError(path, 0, "truncated at word " + std::to_string(i) + " of " + std::to_string(count));
    const size_t length = static_cast<unsigned char>(bytes[at]);
    const size_t record = 1 + length + 4 + static_cast<size_t>(vectors.dim_);
    if (length == 0 || at + record > bytes.size()) {
      ThrowInputError(path, 0, "truncated or empty record at word " + std::to_string(i) + " of " + std::to_string(count));
    }
    const std::string word = bytes.substr(at + 1, length);
    const float scale = ReadLittle<float>(bytes, at + 1 + length);
    const char* q = bytes.data() + at + 1 + length + 4;
    for (int d = 0; d < vectors.dim_; ++d) vectors.values_.push_back(scale * static_cast<float>(static_cast<signed char>(q[d])));
    vectors.index_.emplace(word, static_cast<int>(i));
    at += record;
  }
  if (at != bytes.size()) ThrowInputError(path, 0, "unexpected bytes after the last of " + std::to_string(count) + " words");
  vectors.checksum_ = Fnv1a(bytes);
  return vectors;
}

WordVectors WordVectors::FromMap(int dim, const std::vector<std::pair<std::string, std::vector<float>>>& words) {
  WordVectors vectors;
  vectors.dim_ = dim;
  for (const auto& [word, values] : words) {
    if (static_cast<int>(values.size()) != dim) throw std::invalid_argument("WordVectors::FromMap: '" + word + "' has the wrong size");
    vectors.index_.emplace(Lower(word), static_cast<int>(vectors.values_.size() / dim));
    vectors.values_.insert(vectors.values_.end(), values.begin(), values.end());
  }
  return vectors;
}

bool WordVectors::Lookup(std::string_view word, float* out) const {
  auto it = index_.find(Lower(word));
  if (it == index_.end()) {
    std::fill(out, out + dim_, 0.0f);
    return false;
  }
  std::copy_n(values_.data() + static_cast<size_t>(it->second) * dim_, dim_, out);
  return true;
}

bool WordVectors::Contains(std::string_view word) const { return index_.count(Lower(word)) > 0; }

Eigen::VectorXf WordVectors::Vector(std::string_view word) const {
  Eigen::VectorXf v(dim_);
  Lookup(word, v.data());
  return v;
}

std::string FindWordVectors(const std::string& given) { return given.empty() ? rfb::FindProjectFile(kDefaultWordVectors) : given; }

}  // namespace rfb::evaluator
