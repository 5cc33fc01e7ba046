// How fast are the generation metrics on evaluator-sized embeddings (N x 512)?
// Arg: N samples per set. Counters: samples_per_s (embeddings of one set per second), dims.
// Target (issue 5): FID and R-Precision over 4,000 embeddings well under a second, one thread.
#include <benchmark/benchmark.h>

#include <random>

#include "bench/metrics/generation_metrics.h"
#include "bench/tables/generation_table.h"

namespace {

using rfb::metrics::Embeddings;

constexpr int kDims = 512;

// Correlated Gaussian-like embeddings: uniform noise mixed by a fixed random matrix, so that the
// covariance is full and not diagonal (as real evaluator embeddings are).
Embeddings Sample(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5; };
  Embeddings noise(n, kDims), mix(kDims, kDims);
  for (Eigen::Index i = 0; i < noise.size(); ++i) noise.data()[i] = uniform();
  for (Eigen::Index i = 0; i < mix.size(); ++i) mix.data()[i] = uniform();
  return noise * mix;
}

void SetCounters(benchmark::State& state, int n) {
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["dims"] = kDims;
}

// Whole FID: two Gaussian fits (mean, N-1 covariance) and the Fréchet distance.
void BM_Fid(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Embeddings a = Sample(n, 1), b = Sample(n, 2);
  double fid = 0.0;
  for (auto _ : state) {
    fid = rfb::metrics::Fid(a, b);
    benchmark::DoNotOptimize(fid);
  }
  SetCounters(state, n);
  state.counters["fid"] = fid;
}
BENCHMARK(BM_Fid)->Arg(1000)->Arg(4000)->Unit(benchmark::kMillisecond);

// The parts of FID: one Gaussian fit, and the distance between two given fits (512-d).
void BM_FitGaussian(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Embeddings a = Sample(n, 1);
  for (auto _ : state) {
    auto fit = rfb::metrics::FitGaussian(a);
    benchmark::DoNotOptimize(fit.covariance.data());
  }
  SetCounters(state, n);
}
BENCHMARK(BM_FitGaussian)->Arg(4000)->Unit(benchmark::kMillisecond);

void BM_FrechetDistance(benchmark::State& state) {
  const auto a = rfb::metrics::FitGaussian(Sample(4000, 1)), b = rfb::metrics::FitGaussian(Sample(4000, 2));
  for (auto _ : state) benchmark::DoNotOptimize(rfb::metrics::FrechetDistance(a, b));
  state.counters["dims"] = kDims;
}
BENCHMARK(BM_FrechetDistance)->Unit(benchmark::kMillisecond);

// R-Precision top-1/2/3 and MM-Dist: shuffle, batches of 32, 32 x 32 distance matrices.
void BM_RPrecision(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Embeddings text = Sample(n, 3), motion = Sample(n, 4);
  std::mt19937_64 rng(0);
  for (auto _ : state) {
    auto r = rfb::metrics::RPrecisionAndMMDist(text, motion, rng);
    benchmark::DoNotOptimize(r.mm_dist);
  }
  SetCounters(state, n);
}
BENCHMARK(BM_RPrecision)->Arg(1000)->Arg(4000)->Unit(benchmark::kMillisecond);

void BM_Diversity(benchmark::State& state) {
  const Embeddings motion = Sample(4000, 5);
  std::mt19937_64 rng(0);
  for (auto _ : state) benchmark::DoNotOptimize(rfb::metrics::Diversity(motion, rng));
  SetCounters(state, 4000);
}
BENCHMARK(BM_Diversity)->Unit(benchmark::kMicrosecond);

// 100 texts x 30 generations.
void BM_MultiModality(benchmark::State& state) {
  const Embeddings all = Sample(3000, 6);
  std::vector<Embeddings> groups;
  for (int t = 0; t < 100; ++t) groups.push_back(all.middleRows(30 * t, 30));
  std::mt19937_64 rng(0);
  for (auto _ : state) benchmark::DoNotOptimize(rfb::metrics::MultiModality(groups, rng));
  SetCounters(state, 3000);
}
BENCHMARK(BM_MultiModality)->Unit(benchmark::kMicrosecond);

// A whole table row's metrics over embeddings: 20 replications of R-Precision, MM-Dist, FID
// against a fixed reference, Diversity and MultiModality (100 x 30) over N pairs (the same
// embeddings every replication: the evaluator's encoding of fresh crops, which `rfb eval gen`
// adds, is bench_evaluator's).
void BM_EvaluateGeneration(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  rfb::tables::GenerationDraw d;
  d.text = Sample(n, 7);
  d.generated = Sample(n, 8);
  const Embeddings reference = Sample(n, 9);
  const Embeddings all = Sample(3000, 10);
  for (int t = 0; t < 100; ++t) d.multimodality.push_back(all.middleRows(30 * t, 30));
  for (auto _ : state) {
    auto m = rfb::tables::EvaluateGeneration([&](int) { return d; }, reference);
    benchmark::DoNotOptimize(m.top1.mean);
  }
  SetCounters(state, n);
}
BENCHMARK(BM_EvaluateGeneration)->Arg(4000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
