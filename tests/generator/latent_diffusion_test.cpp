// The motion generator's latent diffusion: the caption words and their unknown ones, the DDIM
// sampler against a step-by-step loop over the schedule, classifier-free guidance from one
// batched forward, determinism, resuming, fine-tuning, and that the denoiser learns; the same over
// MLD's global latent (one token per clip). Tiny networks on a tiny captioned corpus, so that
// each test takes seconds.
#include "methods/generator/latent_diffusion.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <functional>

#include "methods/evaluator/word_vectors.h"
#include "methods/motion/corpus.h"
#include "methods/training/torch/torch_threads.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::generator {
namespace {

const evaluator::WordVectors& Vectors() {
  static const evaluator::WordVectors vectors =
      evaluator::WordVectors::Load(test::SourcePath(evaluator::kDefaultWordVectors));
  return vectors;
}

// 60 clips with captions (about 48 train), and tiny VAEs trained on them once per process: the
// temporal one (8-d per 4 frames) and MLD's global one (one 16-d latent per clip, window 196).
struct TinySetup {
  std::string dir;
  motion::Dataset dataset;
  std::string vae, global_vae;
};
const TinySetup& Tiny() {
  static const TinySetup setup = [] {
    TinySetup s;
    s.dir = std::string(RFB_BINARY_DIR) + "/test_tmp/generator_diffusion." +
            std::to_string(::getpid());  // per process (ctest runs tests concurrently)
    std::filesystem::create_directories(s.dir);
    motion::CorpusOptions options;
    options.clips = 60;
    options.seed = 6;
    motion::WriteCorpus(s.dir + "/corpus", options, /*overwrite=*/true);
    motion::LoadOptions load;
    load.joints = false;
    s.dataset = motion::LoadHumanML3D(s.dir + "/corpus", load);
    VaeTrainOptions vae;
    vae.epochs = 1;
    vae.batch_size = 8;
    vae.window = 32;
    vae.learning_rate = 1e-3;
    s.vae = s.dir + "/vae.ckpt";
    MotionVae::Train(s.dataset, {32, 1, 2, 64, 8, 0.1}, vae, s.vae);
    vae.window = 196;
    s.global_vae = s.dir + "/global_vae.ckpt";
    MotionVae::Train(s.dataset, {32, 1, 2, 64, 16, 0.1, 1}, vae, s.global_vae);
    return s;
  }();
  return setup;
}

DenoiserConfig TinyConfig() {
  DenoiserConfig c;
  c.model_dim = 32;
  c.layers = 2;
  c.text_layers = 1;
  c.heads = 2;
  c.ff_dim = 64;
  return c;
}

DiffusionTrainOptions TinyOptions(std::uint64_t seed, int epochs = 2) {
  DiffusionTrainOptions o;
  o.loop.epochs = epochs;
  o.seed = seed;
  o.batch_size = 8;
  o.learning_rate = 1e-3;
  return o;
}

DiffusionTrainSummary TrainTiny(const DiffusionTrainOptions& options, const std::string& out,
                                const DenoiserConfig& config = TinyConfig()) {
  return MotionGenerator::Train(Tiny().dataset, Tiny().vae, Vectors(), config, options, out);
}
DiffusionTrainSummary TrainTinyGlobal(const DiffusionTrainOptions& options, const std::string& out) {
  return MotionGenerator::Train(Tiny().dataset, Tiny().global_vae, Vectors(), TinyConfig(), options, out);
}

// A few short samples (8 DDIM steps) of fixed seeds, stacked (a global MG: one token each).
Eigen::MatrixXd Probe(const MotionGenerator& mg) {
  SamplingOptions sampling;
  sampling.steps = 8;
  const std::vector<Eigen::MatrixXd> samples =
      mg.Sample({{"a person walks forward", 6, 1}, {"someone jumps", 4, 2}, {"", 5, 3}}, sampling);
  Eigen::MatrixXd all(samples[0].rows() + samples[1].rows() + samples[2].rows(), mg.vae().config().latent_dim);
  all << samples[0], samples[1], samples[2];
  return all;
}

// The worst relative difference between Sample (fused denoiser, batched) and the step loop over
// GuidedNoise (the modules) for each request; each request alone must give its batched sample.
double FusedSamplerVsModules(const MotionGenerator& mg, const std::vector<SampleRequest>& requests, int steps) {
  const NoiseSchedule schedule = NoiseSchedule::ScaledLinear(1000);
  SamplingOptions options;
  options.steps = steps;
  double worst = 0.0;
  const std::vector<Eigen::MatrixXd> batched = mg.Sample(requests, options);
  for (size_t i = 0; i < requests.size(); ++i) {
    Eigen::MatrixXd x = mg.InitialNoise(requests[i].rows, requests[i].noise_seed);
    const std::vector<int> timesteps = DdimTimesteps(1000, options.steps);
    for (size_t k = 0; k < timesteps.size(); ++k) {
      const DdimStep step = DdimStepCoefficients(schedule, timesteps[k], k + 1 < timesteps.size() ? timesteps[k + 1] : -1);
      x = step.x_scale * x + step.eps_scale * mg.GuidedNoise({x, timesteps[k], requests[i].text});
    }
    const Eigen::MatrixXd expected =
        (x.array().rowwise() * mg.latent_std().transpose().array()).rowwise() + mg.latent_mean().transpose().array();
    EXPECT_EQ(batched[i].rows(), mg.LatentTokens(requests[i].rows));
    if (batched[i].rows() != expected.rows()) return 1.0;
    worst = std::max(worst, (batched[i] - expected).cwiseAbs().maxCoeff() / (1.0 + expected.cwiseAbs().maxCoeff()));
    EXPECT_TRUE(mg.Sample({requests[i]}, options)[0].isApprox(batched[i], 1e-4)) << "request " << i << " alone";
  }
  return worst;
}

TEST(CaptionWords, WordsAreLowerCasedPunctuationDroppedAndUnknownWordsListed) {
  EXPECT_EQ(SplitCaptionWords("A person walks, then JUMPS!  "),
            (std::vector<std::string>{"a", "person", "walks", "then", "jumps"}));
  EXPECT_EQ(SplitCaptionWords("the person's 'arm'"), (std::vector<std::string>{"the", "person's", "arm"}));
  const CaptionWords words = EmbedCaption("the person zorblaxes forward and zorblaxes back", Vectors());
  ASSERT_EQ(words.words.size(), 7u);
  EXPECT_EQ(words.unknown, std::vector<std::string>{"zorblaxes"}) << "listed once";
  // "a" is not in the committed vectors (data/wordvec/README.md): reported like any other.
  EXPECT_EQ(EmbedCaption("a person walks", Vectors()).unknown, std::vector<std::string>{"a"});
  ASSERT_EQ(words.vectors.rows(), 7);
  EXPECT_EQ(words.vectors.cols(), Vectors().dim());
  EXPECT_EQ(words.vectors.row(2).squaredNorm(), 0.0f) << "the word vectors' fallback for an unknown word: zeros";
  EXPECT_GT(words.vectors.row(1).squaredNorm(), 0.0f);
  EXPECT_TRUE(words.vectors.row(1) == Vectors().Vector("person").transpose());
  EXPECT_THROW(EmbedCaption("", Vectors()), InputError);
  EXPECT_THROW(EmbedCaption("  ?! ", Vectors()), InputError);
  // Tokens for texts/<id>.txt: lemma/POS where the grammar's lexicon knows the word.
  const std::vector<motion::CaptionToken> tokens = TagCaptionWords({"a", "person", "zorblaxes"});
  EXPECT_EQ(tokens[0].pos, "DET");
  EXPECT_EQ(tokens[1].word, "person");
  EXPECT_EQ(tokens[1].pos, "NOUN");
  EXPECT_EQ(tokens[2].word, "zorblaxes");
  EXPECT_EQ(tokens[2].pos, "X");
}

// MLD's global latent: the denoiser over the VAE's N tokens per clip (here 1 x 16); a sample of
// any length is N tokens, decoded through the global VAE to 4 x rows frames, up to its window.
TEST(LatentDiffusion, AGlobalLatentGeneratorSamplesTheVaesTokensAndDecodesThemToTheRequestedLength) {
  const std::string dir = test::TempDir();
  const DiffusionTrainSummary summary = TrainTinyGlobal(TinyOptions(1, 1), dir + "/mg.ckpt");
  EXPECT_EQ(summary.epochs_done, 1);
  const MotionGenerator mg = MotionGenerator::Load(dir + "/mg.ckpt", Vectors());
  EXPECT_TRUE(mg.global());
  EXPECT_EQ(mg.LatentTokens(6), 1);
  EXPECT_EQ(mg.max_rows(), 49) << "the VAE's window, 196 frames";
  EXPECT_EQ(mg.latent_mean().size(), 16);
  // The training lengths are the captions' (rows of 4 frames), the same as the temporal MG's.
  const DiffusionTrainSummary temporal = TrainTiny(TinyOptions(1, 1), dir + "/temporal.ckpt");
  const MotionGenerator t = MotionGenerator::Load(dir + "/temporal.ckpt", Vectors());
  EXPECT_FALSE(t.global());
  EXPECT_EQ(t.LatentTokens(6), 6);
  EXPECT_TRUE(mg.train_rows() == t.train_rows());
  EXPECT_EQ(summary.captions, temporal.captions);

  const Eigen::MatrixXd probe = Probe(mg);
  ASSERT_EQ(probe.rows(), 3) << "one token per sample, whatever its length";
  EXPECT_TRUE(probe.allFinite());
  EXPECT_TRUE(probe == Probe(mg)) << "same seed, same sample";
  SamplingOptions sampling;
  sampling.steps = 8;
  const Eigen::MatrixXd other = mg.Sample({{"a person walks forward", 6, 77}}, sampling)[0];
  EXPECT_GT((other - probe.topRows(1)).norm(), 1e-3) << "another noise seed";
  const motion::Features features = mg.Decode(probe.topRows(1), 6);
  EXPECT_EQ(features.rows(), 24);
  EXPECT_EQ(features.cols(), mg.vae().feature_dim());
  EXPECT_TRUE(features.allFinite());
  EXPECT_TRUE(features == mg.vae().Decode(probe.topRows(1), 24));
  EXPECT_EQ(mg.Decode(probe.topRows(1), 49).rows(), 196);
  EXPECT_THROW(mg.Sample({{"a person walks", 50, 1}}), InputError) << "longer than the VAE's window";
  EXPECT_THROW(mg.Decode(probe.topRows(1), 50), InputError);
  EXPECT_THROW(mg.Decode(probe.topRows(2), 6), InputError) << "two tokens for a one-token VAE";

  // The fused sampler over one token, masked (mixed word counts) and unmasked.
  const double worst = FusedSamplerVsModules(
      mg, {{"a person walks in a circle and then sits down", 7, 9}, {"", 3, 4}, {"someone jumps", 49, 2}}, 10);
  const double unmasked = FusedSamplerVsModules(mg, {{"a person walks forward", 6, 1}, {"a person walks backward", 20, 2}}, 10);
  std::printf("global MG, fused sampler vs the modules' step loop: worst relative difference %.2e / %.2e\n", worst, unmasked);
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(unmasked, 1e-4);

  // A global VAE whose window does not hold every training caption (196 frames) is refused.
  VaeTrainOptions vae;
  vae.epochs = 1;
  vae.batch_size = 8;
  vae.window = 64;
  MotionVae::Train(Tiny().dataset, {32, 1, 2, 64, 16, 0.1, 1}, vae, dir + "/short_window.ckpt");
  EXPECT_THROW(MotionGenerator::Train(Tiny().dataset, dir + "/short_window.ckpt", Vectors(), TinyConfig(), TinyOptions(1, 1),
                                      dir + "/refused.ckpt"),
               InputError);
}

TEST(LatentDiffusion, CheckpointHoldsTheVaeTheLatentStatsAndTheTrainingLengths) {
  const std::string dir = test::TempDir();
  const DiffusionTrainSummary summary = TrainTiny(TinyOptions(1, 1), dir + "/mg.ckpt");
  EXPECT_EQ(summary.epochs_done, 1);
  EXPECT_GT(summary.clips, 30);
  EXPECT_EQ(summary.captions, static_cast<int>(MotionGenerator::Load(dir + "/mg.ckpt", Vectors()).train_rows().size()));
  const MotionGenerator mg = MotionGenerator::Load(dir + "/mg.ckpt", Vectors());
  EXPECT_EQ(mg.vae().config().latent_dim, 8);
  EXPECT_EQ(mg.latent_mean().size(), 8);
  EXPECT_GT(mg.latent_std().minCoeff(), 0.0);
  for (int rows : mg.train_rows()) {
    EXPECT_GE(rows, kMinClipFrames / kFramesPerLatent);
    EXPECT_LT(rows, kMaxClipFrames / kFramesPerLatent);
  }
  EXPECT_EQ(mg.trained_clips().size(), static_cast<size_t>(summary.clips));
  // The VAE inside decodes as the file it came from.
  const Eigen::MatrixXd z = Eigen::MatrixXd::Random(5, 8);
  EXPECT_TRUE(mg.vae().Decode(z) == MotionVae::Load(Tiny().vae).Decode(z));
  EXPECT_EQ(MotionGenerator::RowsForSeconds(10.0), 50);
  EXPECT_THROW(MotionGenerator::RowsForSeconds(0.0), InputError);
  // Other word vectors than the training ones are refused.
  const evaluator::WordVectors other = evaluator::WordVectors::FromMap(100, {{"walk", std::vector<float>(100, 1.0f)}});
  EXPECT_THROW(MotionGenerator::Load(dir + "/mg.ckpt", other), InputError);
  EXPECT_THROW(MotionGenerator::Load(Tiny().vae, Vectors()), InputError) << "a VAE checkpoint is not a generator";
  EXPECT_THROW(MotionGenerator::Load(dir + "/missing.ckpt", Vectors()), InputError);
}

TEST(LatentDiffusion, GuidanceFromOneBatchedForwardEqualsSeparateCondAndUncondForwards) {
  const std::string dir = test::TempDir();
  TrainTiny(TinyOptions(2, 1), dir + "/mg.ckpt");
  const MotionGenerator mg = MotionGenerator::Load(dir + "/mg.ckpt", Vectors());
  const Eigen::MatrixXd x = mg.InitialNoise(7, 42);
  for (int t : {981, 500, 1}) {
    const NoisyLatents cond{x, t, "a person walks forward slowly"}, uncond{x, t, ""};
    const Eigen::MatrixXd eps_c = mg.PredictNoise({cond})[0], eps_u = mg.PredictNoise({uncond})[0];
    const Eigen::MatrixXd separate = eps_u + kGuidanceScale * (eps_c - eps_u);
    const Eigen::MatrixXd batched = mg.GuidedNoise(cond);
    EXPECT_LT((batched - separate).cwiseAbs().maxCoeff(), 1e-4) << "t " << t;
    EXPECT_GT((eps_c - eps_u).cwiseAbs().maxCoeff(), 1e-6) << "the text must change the prediction";
    EXPECT_LT((mg.GuidedNoise(cond, 1.0) - eps_c).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LT((mg.GuidedNoise(cond, 0.0) - eps_u).cwiseAbs().maxCoeff(), 1e-5);
  }
  // A batch of inputs of different lengths and texts: each as if alone.
  const NoisyLatents a{x, 300, "a person jumps"}, b{x.topRows(3), 700, "someone waves"};
  const std::vector<Eigen::MatrixXd> both = mg.PredictNoise({a, b});
  EXPECT_LT((both[0] - mg.PredictNoise({a})[0]).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((both[1] - mg.PredictNoise({b})[0]).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(LatentDiffusion, SamplingIsDdimOverTheScheduleWithGuidance) {
  const std::string dir = test::TempDir();
  TrainTiny(TinyOptions(3, 1), dir + "/mg.ckpt");
  const MotionGenerator mg = MotionGenerator::Load(dir + "/mg.ckpt", Vectors());
  const NoiseSchedule schedule = NoiseSchedule::ScaledLinear(1000);
  const std::string text = "a person walks in a circle";
  for (int steps : {50, 10}) {
    // The loop written out with the schedule's own functions.
    Eigen::MatrixXd x = mg.InitialNoise(6, 9);
    const std::vector<int> timesteps = DdimTimesteps(1000, steps);
    ASSERT_EQ(static_cast<int>(timesteps.size()), steps);
    for (size_t k = 0; k < timesteps.size(); ++k) {
      const DdimStep step =
          DdimStepCoefficients(schedule, timesteps[k], k + 1 < timesteps.size() ? timesteps[k + 1] : -1);
      x = step.x_scale * x + step.eps_scale * mg.GuidedNoise({x, timesteps[k], text});
    }
    const Eigen::MatrixXd expected =
        (x.array().rowwise() * mg.latent_std().transpose().array()).rowwise() + mg.latent_mean().transpose().array();
    SamplingOptions options;
    options.steps = steps;
    const Eigen::MatrixXd sampled = mg.Sample({{text, 6, 9}}, options)[0];
    ASSERT_EQ(sampled.rows(), 6);
    EXPECT_LT((sampled - expected).cwiseAbs().maxCoeff(), 1e-3 * (1.0 + expected.cwiseAbs().maxCoeff()))
        << steps << " steps";
  }
  EXPECT_THROW(mg.Sample({{"?!", 4, 1}}), InputError);
  EXPECT_THROW(mg.Sample({{"a person walks", 0, 1}}), InputError);
  SamplingOptions bad;
  bad.steps = 0;
  EXPECT_THROW(mg.Sample({{"a person walks", 4, 1}}, bad), InputError);
}

// Sample runs each transformer layer as one fused ATen op over precomputed timestep tokens,
// masked in a batch of mixed lengths and texts, unmasked in two forwards (cond, uncond) when the
// requests have equal lengths; PredictNoise/GuidedNoise run the modules. Either way each sample
// equals the step loop over GuidedNoise to float rounding, and the same sample alone.
TEST(LatentDiffusion, TheSamplersFusedDenoiserEqualsTheModules) {
  const std::string dir = test::TempDir();
  TrainTiny(TinyOptions(3, 1), dir + "/mg.ckpt");
  const MotionGenerator mg = MotionGenerator::Load(dir + "/mg.ckpt", Vectors());
  const double masked =
      FusedSamplerVsModules(mg, {{"a person walks in a circle and then sits down", 7, 9}, {"", 3, 4}, {"someone jumps", 5, 2}}, 10);
  const double unmasked = FusedSamplerVsModules(
      mg, {{"a person walks forward", 6, 1}, {"someone jumps up high", 6, 2}, {"a person walks forward", 6, 3}}, 10);
  const double worst = std::max(masked, unmasked);
  std::printf("fused sampler vs the modules' step loop: worst relative difference %.2e\n", worst);
  EXPECT_LT(worst, 1e-4);
}

// A batch split over sampling threads gives each request its own sample, in the request order,
// equal to the one-thread batch to float rounding, and the same bits for the same split.
TEST(LatentDiffusion, ABatchSplitOverThreadsSamplesWhatOneThreadDoes) {
  const std::string dir = test::TempDir();
  TrainTiny(TinyOptions(3, 1), dir + "/mg.ckpt");
  const MotionGenerator mg = MotionGenerator::Load(dir + "/mg.ckpt", Vectors());
  const std::vector<SampleRequest> mixed{
      {"a person walks in a circle", 7, 1}, {"", 3, 2}, {"someone jumps", 5, 3}, {"a person waves", 6, 4}, {"a person sits", 4, 5}};
  const std::vector<SampleRequest> uniform(5, SampleRequest{"a person walks forward", 6, 1});
  for (const std::vector<SampleRequest>* requests : {&mixed, &uniform}) {
    SamplingOptions options;
    options.steps = 8;
    const std::vector<Eigen::MatrixXd> one = mg.Sample(*requests, options);
    for (int threads : {2, 3}) {
      options.threads = threads;
      const std::vector<Eigen::MatrixXd> split = mg.Sample(*requests, options);
      ASSERT_EQ(split.size(), one.size());
      for (size_t i = 0; i < one.size(); ++i) {
        ASSERT_EQ(split[i].rows(), (*requests)[i].rows) << i;
        EXPECT_LT((split[i] - one[i]).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + one[i].cwiseAbs().maxCoeff())) << threads << " threads, " << i;
      }
      const std::vector<Eigen::MatrixXd> again = mg.Sample(*requests, options);
      for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(again[i] == split[i]) << threads << " threads, " << i;
    }
  }
  SamplingOptions none;
  none.threads = 0;
  EXPECT_THROW(mg.Sample(mixed, none), InputError);
}

// The same at the committed generator's sizes, where the matrix products are large enough for
// BLAS's shared buffers to matter: OpenBLAS's serial build, called from two sampling threads at
// once, returned samples off by up to 5.7 (values up to 15.6) and different in every run.
TEST(LatentDiffusion, TheCommittedGeneratorSamplesOnTwoThreadsAsOnOne) {
  EXPECT_TRUE(training::BlasAllowsConcurrentCalls()) << "OpenBLAS's serial build is loaded: .ci/install-deps.sh installs libopenblas0-pthread";
  const MotionGenerator mg = MotionGenerator::Load(test::SourcePath("data/generator/mg_quick.ckpt"), Vectors());
  MotionGenerator::SetThreads(1);
  const std::vector<SampleRequest> requests(16, SampleRequest{"a person walks forward and then turns around", 50, 3});
  SamplingOptions options;
  options.steps = 10;
  const std::vector<Eigen::MatrixXd> one = mg.Sample(requests, options);
  options.threads = 2;
  const std::vector<Eigen::MatrixXd> two = mg.Sample(requests, options), again = mg.Sample(requests, options);
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_LT((two[i] - one[i]).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + one[i].cwiseAbs().maxCoeff())) << i;
    EXPECT_TRUE(again[i] == two[i]) << i;
  }
}

TEST(LatentDiffusion, SameSeedSameSamplesOtherSeedOtherSamples) {
  const std::string dir = test::TempDir();
  TrainTiny(TinyOptions(4), dir + "/a.ckpt");
  TrainTiny(TinyOptions(4), dir + "/b.ckpt");
  TrainTiny(TinyOptions(5), dir + "/c.ckpt");
  const MotionGenerator a = MotionGenerator::Load(dir + "/a.ckpt", Vectors());
  const Eigen::MatrixXd pa = Probe(a);
  EXPECT_TRUE(pa == Probe(a)) << "sampling twice";
  EXPECT_TRUE(pa == Probe(MotionGenerator::Load(dir + "/b.ckpt", Vectors()))) << "same training seed";
  EXPECT_GT((pa - Probe(MotionGenerator::Load(dir + "/c.ckpt", Vectors()))).norm(), 1e-3);
  EXPECT_TRUE(pa.allFinite());
  // Another noise seed, another sample; the same seed in another batch, the same sample.
  SamplingOptions sampling;
  sampling.steps = 8;
  const Eigen::MatrixXd s1 = a.Sample({{"a person walks forward", 6, 1}}, sampling)[0];
  EXPECT_GT((s1 - a.Sample({{"a person walks forward", 6, 77}}, sampling)[0]).norm(), 1e-3);
  EXPECT_LT((s1 - pa.topRows(6)).cwiseAbs().maxCoeff(), 1e-3 * (1.0 + s1.cwiseAbs().maxCoeff()));
  EXPECT_EQ(a.DrawRows(11), a.DrawRows(11));
}

// Stopped mid-epoch and run again, a training ends with the weights of an uninterrupted one; a
// state of another run is refused.
void ExpectInterruptedRunResumesToTheSameWeights(
    const std::function<DiffusionTrainSummary(const DiffusionTrainOptions&, const std::string&)>& train) {
  const std::string dir = test::TempDir();
  train(TinyOptions(7), dir + "/straight.ckpt");

  std::atomic<bool> stop{false};
  DiffusionTrainOptions options = TinyOptions(7);
  options.loop.stop = &stop;
  options.loop.progress_every = 1;
  options.loop.progress = [&](int epoch, int, int batch, int, double, double) {
    if (epoch == 1 && batch == 3) stop = true;  // mid-epoch: the state holds epoch and batch
  };
  const DiffusionTrainSummary first = train(options, dir + "/resumed.ckpt");
  EXPECT_TRUE(first.stopped);
  EXPECT_TRUE(std::filesystem::exists(dir + "/resumed.ckpt.state"));
  stop = false;
  options.loop.progress = nullptr;
  const DiffusionTrainSummary second = train(options, dir + "/resumed.ckpt");
  EXPECT_FALSE(second.stopped);
  EXPECT_EQ(second.resumed_epoch, 0);
  EXPECT_EQ(second.resumed_batch, 3);
  EXPECT_TRUE(Probe(MotionGenerator::Load(dir + "/straight.ckpt", Vectors())) ==
              Probe(MotionGenerator::Load(dir + "/resumed.ckpt", Vectors())));

  DiffusionTrainOptions other = TinyOptions(7, 3);
  other.learning_rate = 5e-4;
  EXPECT_THROW(train(other, dir + "/resumed.ckpt"), InputError) << "another run's state is refused";
}

TEST(LatentDiffusion, InterruptedRunResumesToTheSameWeights) {
  ExpectInterruptedRunResumesToTheSameWeights([](const DiffusionTrainOptions& o, const std::string& out) { return TrainTiny(o, out); });
}

TEST(LatentDiffusion, InterruptedGlobalLatentRunResumesToTheSameWeights) {
  ExpectInterruptedRunResumesToTheSameWeights(TrainTinyGlobal);
}

TEST(LatentDiffusion, ACosineDecayRunResumesExactlyAndOnlyWithItsEpochs) {
  const std::string dir = test::TempDir();
  DiffusionTrainOptions cosine = TinyOptions(7);
  cosine.cosine_decay = true;
  TrainTiny(cosine, dir + "/straight.ckpt");
  TrainTiny(TinyOptions(7), dir + "/constant.ckpt");
  const auto straight = Probe(MotionGenerator::Load(dir + "/straight.ckpt", Vectors()));
  EXPECT_FALSE(straight == Probe(MotionGenerator::Load(dir + "/constant.ckpt", Vectors()))) << "the decay changed nothing";

  std::atomic<bool> stop{false};
  DiffusionTrainOptions options = cosine;
  options.loop.stop = &stop;
  options.loop.progress_every = 1;
  options.loop.progress = [&](int epoch, int, int batch, int, double, double) {
    if (epoch == 2 && batch == 1) stop = true;  // progress counts epochs from 1: in the second, at half the first rate
  };
  EXPECT_TRUE(TrainTiny(options, dir + "/resumed.ckpt").stopped);
  stop = false;
  options.loop.progress = nullptr;
  EXPECT_EQ(TrainTiny(options, dir + "/resumed.ckpt").resumed_epoch, 1);
  EXPECT_TRUE(straight == Probe(MotionGenerator::Load(dir + "/resumed.ckpt", Vectors())));
  DiffusionTrainOptions longer = cosine;
  longer.loop.epochs = 3;
  EXPECT_THROW(TrainTiny(longer, dir + "/resumed.ckpt"), InputError) << "every epoch's rate depends on the number of epochs";
}

TEST(LatentDiffusion, DenoiserLossFallsOnATinyOverfitSet) {
  const std::string dir = test::TempDir();
  DiffusionTrainOptions options = TinyOptions(8, 1);
  options.batch_size = 4;
  options.learning_rate = 2e-3;
  const DiffusionTrainSummary one = TrainTiny(options, dir + "/mg.ckpt");
  options.loop.epochs = 12;
  const DiffusionTrainSummary more = TrainTiny(options, dir + "/mg.ckpt");  // resumes from epoch 1
  EXPECT_EQ(more.resumed_epoch, 1);
  std::printf("denoiser eps MSE: %.4f in epoch 1, %.4f in epoch 12\n", one.last_epoch_loss, more.last_epoch_loss);
  EXPECT_LT(more.last_epoch_loss, 0.8 * one.last_epoch_loss);
}

TEST(LatentDiffusion, FinetuneContinuesFromTheCheckpointOnOtherClips) {
  const std::string dir = test::TempDir();
  TrainTiny(TinyOptions(9, 1), dir + "/base.ckpt");
  motion::CorpusOptions corpus;
  corpus.clips = 20;
  corpus.seed = 31;
  motion::WriteCorpus(dir + "/refined", corpus);
  motion::LoadOptions load;
  load.joints = false;
  const motion::Dataset refined = motion::LoadHumanML3D(dir + "/refined", load);
  DiffusionTrainOptions options = TinyOptions(1, 2);
  options.batch_size = 4;
  const DiffusionTrainSummary summary =
      MotionGenerator::Finetune(dir + "/base.ckpt", refined, Vectors(), options, dir + "/tuned.ckpt");
  EXPECT_EQ(summary.epochs_done, 2);
  EXPECT_GT(summary.clips, 15) << "every clip of the directory, not only its train split";
  // The same call again finds the finished state of the same run (nothing left to train).
  const DiffusionTrainSummary again = MotionGenerator::Finetune(dir + "/base.ckpt", refined, Vectors(), options, dir + "/tuned.ckpt");
  EXPECT_EQ(again.resumed_epoch, 2);
  const MotionGenerator base = MotionGenerator::Load(dir + "/base.ckpt", Vectors());
  const MotionGenerator tuned = MotionGenerator::Load(dir + "/tuned.ckpt", Vectors());
  EXPECT_TRUE(base.latent_mean() == tuned.latent_mean()) << "the latents keep their meaning";
  EXPECT_TRUE(base.train_rows() == tuned.train_rows());
  const Eigen::MatrixXd z = Eigen::MatrixXd::Random(4, 8);
  EXPECT_TRUE(base.vae().Decode(z) == tuned.vae().Decode(z)) << "the VAE stays frozen";
  EXPECT_GT(tuned.trained_clips().size(), base.trained_clips().size());
  const Eigen::MatrixXd pb = Probe(base), pt = Probe(tuned);
  EXPECT_GT((pb - pt).norm(), 1e-4) << "the weights moved";
  EXPECT_TRUE(pt.allFinite());
}

}  // namespace
}  // namespace rfb::generator
