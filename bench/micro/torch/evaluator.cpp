// How fast does the evaluator encode on the CPU? Counters: clips_per_s (motions: synthetic
// corpus clips of ~5.8 s, cut to at most 196 frames) and captions_per_s, for torch threads 1 and
// 2 and batches of 64. Uses the committed evaluator (data/evaluator/evaluator_quick.ckpt, the
// "quick" sizes); run from the source tree or from build/<dir>/bin.
#include <benchmark/benchmark.h>

#include "methods/evaluator/evaluator.h"
#include "methods/motion/corpus.h"
#include "methods/motion/features.h"
#include "sim/util/project_file.h"

namespace {

using rfb::evaluator::Evaluator;

struct Inputs {
  rfb::evaluator::WordVectors vectors = rfb::evaluator::WordVectors::Load(rfb::evaluator::FindWordVectors(""));
  Evaluator evaluator = Evaluator::Load(rfb::FindProjectFile(rfb::evaluator::kDefaultEvaluator), vectors);
  std::vector<rfb::motion::Features> features;
  std::vector<rfb::motion::Caption> captions;
  long frames = 0;

  Inputs() {
    for (int i = 0; i < 64; ++i) {
      const rfb::motion::CorpusClip clip = rfb::motion::GenerateCorpusClip(2, i);
      features.push_back(rfb::motion::FeaturesFromJoints(clip.joints));
      frames += std::min<long>(196, features.back().rows());
      captions.push_back(rfb::motion::ToDatasetCaption(clip.captions.front()));
    }
  }
};

Inputs& Shared() {
  static Inputs inputs;
  return inputs;
}

void BM_EncodeMotions(benchmark::State& state) {
  Inputs& in = Shared();
  Evaluator::SetThreads(static_cast<int>(state.range(0)));
  std::vector<const rfb::motion::Features*> batch;
  for (const auto& f : in.features) batch.push_back(&f);
  for (auto _ : state) {
    const Eigen::MatrixXd e = in.evaluator.EncodeMotions(batch, 64);
    benchmark::DoNotOptimize(e.data());
  }
  state.counters["clips_per_s"] = benchmark::Counter(static_cast<double>(batch.size()) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(in.frames) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EncodeMotions)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EncodeTexts(benchmark::State& state) {
  Inputs& in = Shared();
  Evaluator::SetThreads(static_cast<int>(state.range(0)));
  std::vector<const std::vector<rfb::motion::CaptionToken>*> batch;
  for (const auto& c : in.captions) batch.push_back(&c.tokens);
  for (auto _ : state) {
    const Eigen::MatrixXd e = in.evaluator.EncodeTexts(batch, 64);
    benchmark::DoNotOptimize(e.data());
  }
  state.counters["captions_per_s"] = benchmark::Counter(static_cast<double>(batch.size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EncodeTexts)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
