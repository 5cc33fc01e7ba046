// How fast is the synthetic corpus generated? Counter: clips_per_s (clips of the default mix:
// single actions, compositions and flagged clips, ~5.8 s of motion each), one thread, joints and
// captions only (no features, no files).
#include <benchmark/benchmark.h>

#include "methods/motion/corpus.h"

namespace {

void BM_CorpusClips(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  int next = 0;
  long frames = 0;
  for (auto _ : state) {
    for (int i = 0; i < batch; ++i) {
      const rfb::motion::CorpusClip clip = rfb::motion::GenerateCorpusClip(1, next++);
      frames += clip.joints.rows();
      benchmark::DoNotOptimize(clip.joints.data());
    }
  }
  const double clips = static_cast<double>(batch) * state.iterations();
  state.counters["clips_per_s"] = benchmark::Counter(clips, benchmark::Counter::kIsRate);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
// Five repetitions; the report gives their mean, median and spread.
BENCHMARK(BM_CorpusClips)->Arg(100)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
