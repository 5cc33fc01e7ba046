// How fast does the motion generator sample on the CPU? DDIM 50 steps with classifier-free
// guidance 7.5 (cond + uncond in one forward) of 10 s motions (50 latent rows of 64): batches of
// 1 (the single-sample latency) and of 8 and 32 requests (counter time_per_sample), on 1 and 2
// torch threads; and the VAE decoding of a sampled sequence. Uses the committed generator
// (data/generator/mg_quick.ckpt, the quick sizes), or the file named by RFB_MG; run from the
// source tree or from build/<dir>/bin. The weights do not change the work, only its result.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>

#include "methods/generator/latent_diffusion.h"
#include "sim/util/project_file.h"

namespace {

using rfb::generator::MotionGenerator;

constexpr const char* kCommittedGenerator = "data/generator/mg_quick.ckpt";
constexpr int kTenSecondsRows = 50;  // 10 s x 20 fps / 4 frames per latent

struct Shared {
  rfb::evaluator::WordVectors vectors = rfb::evaluator::WordVectors::Load(rfb::evaluator::FindWordVectors(""));
  std::optional<MotionGenerator> mg;
  Shared() {
    const char* given = std::getenv("RFB_MG");
    mg.emplace(MotionGenerator::Load(given ? std::string(given) : rfb::FindProjectFile(kCommittedGenerator), vectors));
  }
};

Shared& Get() {
  static Shared shared;
  return shared;
}

void BM_SampleTenSecondsDdim50Guided(benchmark::State& state) {
  Shared& s = Get();
  MotionGenerator::SetThreads(static_cast<int>(state.range(1)));
  const int batch = static_cast<int>(state.range(0));
  std::vector<rfb::generator::SampleRequest> requests;
  for (int i = 0; i < batch; ++i)
    requests.push_back(
        {"a person walks forward and then turns around", kTenSecondsRows, static_cast<std::uint64_t>(i)});
  rfb::generator::SamplingOptions options;
  options.max_batch = batch;
  for (auto _ : state) {
    const std::vector<Eigen::MatrixXd> latents = s.mg->Sample(requests, options);
    benchmark::DoNotOptimize(latents.front().data());
  }
  // Printed as a time (the inverse of a rate): wall time per sample of the batch.
  state.counters["time_per_sample"] = benchmark::Counter(batch * static_cast<double>(state.iterations()),
                                                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["samples_per_s"] =
      benchmark::Counter(batch * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SampleTenSecondsDdim50Guided)
    ->ArgsProduct({{1, 8, 32}, {1, 2}})
    ->ArgNames({"batch", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_DecodeTenSeconds(benchmark::State& state) {
  Shared& s = Get();
  MotionGenerator::SetThreads(1);
  const Eigen::MatrixXd latents = s.mg->Sample({{"a person walks forward", kTenSecondsRows, 1}}).front();
  for (auto _ : state) {
    const rfb::motion::Features f = s.mg->vae().Decode(latents);
    benchmark::DoNotOptimize(f.data());
  }
}
BENCHMARK(BM_DecodeTenSeconds)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
