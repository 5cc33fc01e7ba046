// How fast does the motion generator sample on the CPU? DDIM 50 steps with classifier-free
// guidance 7.5 (a cond and an uncond prediction per step) of 10 s motions (50 latent rows of 64): batches of
// 1 (the single-sample latency) and of 8 and 32 requests (counters ms_per_sample, wall, and
// cpu_ms_per_sample, the process's CPU time: all sampling threads), on 1 and 2 sampling threads (a batch split
// in shares side by side, SamplingOptions::threads; torch's intra-op threads at 1); the latents only:
// the VAE decoding of a sampled sequence (to features) is BM_DecodeTenSeconds. Uses the committed generator
// (data/generator/mg_quick.ckpt, the quick sizes), or the file named by RFB_MG; run from the
// source tree or from build/<dir>/bin. The weights do not change the work, only its result.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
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

double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

Shared& Get() {
  static Shared shared;
  return shared;
}

void BM_SampleTenSecondsDdim50Guided(benchmark::State& state) {
  Shared& s = Get();
  MotionGenerator::SetThreads(1);
  const int batch = static_cast<int>(state.range(0));
  std::vector<rfb::generator::SampleRequest> requests;
  for (int i = 0; i < batch; ++i)
    requests.push_back(
        {"a person walks forward and then turns around", kTenSecondsRows, static_cast<std::uint64_t>(i)});
  rfb::generator::SamplingOptions options;
  options.max_batch = batch;
  options.threads = static_cast<int>(state.range(1));
  double wall_ms = 0.0, cpu_ms = 0.0;
  for (auto _ : state) {
    const auto wall0 = std::chrono::steady_clock::now();
    const double cpu0 = ProcessCpuMs();
    const std::vector<Eigen::MatrixXd> latents = s.mg->Sample(requests, options);
    benchmark::DoNotOptimize(latents.front().data());
    cpu_ms += ProcessCpuMs() - cpu0;
    wall_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  }
  // Per sample of the batch: wall time, and the process's CPU time (which on a loaded machine
  // says what the work costs; with 2 threads, both threads' shares).
  const double samples = batch * static_cast<double>(state.iterations());
  state.counters["ms_per_sample"] = wall_ms / samples;
  state.counters["cpu_ms_per_sample"] = cpu_ms / samples;
  state.counters["samples_per_s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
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
