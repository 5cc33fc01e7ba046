// How fast does one thread retarget human motion to the G1? Counter: frames_per_s, output frames
// (50 Hz) per second of wall time, for whole clips of the synthetic corpus (seed 1, a fixed set of
// 16 clips of the default mix, ~5.8 s each): resampling, targets, two-stage IK, the reference's
// body poses and velocities. Not included: loading files and writing the .npz.
// Target (issue 6): at least 2,000 frames/s.
#include <benchmark/benchmark.h>

#include <vector>

#include "methods/motion/corpus.h"
#include "methods/retarget/retarget.h"
#include "sim/util/project_file.h"

namespace {

void BM_RetargetCorpusClips(benchmark::State& state) {
  rfb::retarget::RetargetOptions options;
  options.model_path = rfb::FindProjectFile("data/robots/g1/g1_29dof.xml");
  options.velocity_limit = state.range(0) != 0;
  const rfb::retarget::Retargeter retargeter(options);
  std::vector<rfb::motion::JointPositions> clips;
  for (int i = 0; i < 16; ++i) clips.push_back(rfb::motion::GenerateCorpusClip(1, i).joints);
  long long frames = 0;
  for (auto _ : state) {
    for (const auto& clip : clips) {
      const rfb::retarget::ReferenceMotion reference = retargeter.Retarget(clip);
      frames += reference.num_frames();
      benchmark::DoNotOptimize(reference.qpos.data());
    }
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
// Arg: 0 = no joint-speed limit (the default), 1 = with the 3 pi rad/s limit.
BENCHMARK(BM_RetargetCorpusClips)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
