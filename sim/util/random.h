// Seeds and integer draws whose values are fixed by this project, not by a standard library, so
// that a seed gives the same results everywhere (the committed evaluator depends on them).
#pragma once

#include <cstdint>
#include <random>

namespace rfb {

// SplitMix64's output function: a well-mixed 64-bit value of x.
inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// A SplitMix64 stream (Steele, Lea, Flood 2014): output n is SplitMix64(seed + n * golden gamma).
// The one small generator of the project (corpus clips, dataset splits, configuration samples).
class SplitMix64Stream {
 public:
  explicit SplitMix64Stream(std::uint64_t seed) : state_(seed) {}
  // The stream's position: SplitMix64Stream(s.state()) continues exactly where s is.
  std::uint64_t state() const { return state_; }
  std::uint64_t Next() {
    const std::uint64_t out = SplitMix64(state_);
    state_ += 0x9e3779b97f4a7c15ull;
    return out;
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // [0, 1), 53 random bits
  double Uniform(double low, double high) { return low + (high - low) * Uniform(); }
  // Uniform in [0, n), n >= 1, by rejection (as UniformBelow).
  std::uint64_t Below(std::uint64_t n) {
    const std::uint64_t limit = ~0ull - (~0ull % n);
    std::uint64_t x;
    do x = Next();
    while (x >= limit);
    return x % n;
  }

 private:
  std::uint64_t state_;
};

// Independent seeds for (seed, epoch, batch) of a training run, so that any batch can be replayed
// (batch -1: the epoch's own seed, e.g. for its order).
inline std::uint64_t BatchSeed(std::uint64_t seed, int epoch, int batch) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ static_cast<std::uint64_t>(epoch)) ^
                    static_cast<std::uint64_t>(batch + 1) * 0x51ed27ull);
}

// A uniform integer in [0, n), n >= 1, by rejection of the raw draws at or above the largest
// multiple of n (the training loops' rule; bench/metrics keeps its own UniformIndex, whose draws
// its tests pin).
inline std::uint64_t UniformBelow(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t limit = ~0ull - (~0ull % n);
  std::uint64_t x;
  do x = rng();
  while (x >= limit);
  return x % n;
}

}  // namespace rfb
