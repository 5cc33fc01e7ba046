// The motion VAE: latent shapes (one latent per 4 frames), the torch joint recovery of the loss
// against motion::JointsFromFeatures, determinism, resuming, and that training lowers the
// reconstruction error. Tiny networks on a tiny corpus so that each test takes seconds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>

#include "methods/generator/motion_vae.h"
#include "methods/motion/corpus.h"
#include "methods/motion/npy.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::generator {
namespace {

// 80 clips: 64 train (a few outside 40..199 frames are skipped), 12 test.
const motion::Dataset& TinyCorpus() {
  static const motion::Dataset dataset = [] {
    const std::string dir = std::string(RFB_BINARY_DIR) + "/test_tmp/generator_tiny_corpus." + std::to_string(::getpid());  // per process: ctest runs tests concurrently
    motion::CorpusOptions options;
    options.clips = 80;
    options.seed = 5;
    motion::WriteCorpus(dir, options, /*overwrite=*/true);
    motion::LoadOptions load;
    load.captions = false;
    return motion::LoadHumanML3D(dir, load);
  }();
  return dataset;
}

VaeConfig Tiny() { return {32, 3, 2, 64, 8, 0.1}; }

VaeTrainOptions TinyOptions(std::uint64_t seed, int epochs = 2) {
  VaeTrainOptions options;
  options.epochs = epochs;
  options.seed = seed;
  options.batch_size = 8;
  options.window = 32;
  options.learning_rate = 1e-3;
  return options;
}

// The latents of a few train clips, stacked.
Eigen::MatrixXd Probe(const MotionVae& vae) {
  Eigen::MatrixXd all(0, vae.config().latent_dim);
  for (int i = 0; i < 4; ++i) {
    const Eigen::MatrixXd z = vae.Encode(TinyCorpus().clips[static_cast<size_t>(i)].features);
    all.conservativeResize(all.rows() + z.rows(), Eigen::NoChange);
    all.bottomRows(z.rows()) = z;
  }
  return all;
}

// Mean absolute error of the normalised reconstructions of the train clips (the loss is a
// SmoothL1, closer to an absolute error than to a squared one).
double TrainReconstructionError(const MotionVae& vae) {
  double sum = 0.0;
  std::int64_t count = 0;
  const Eigen::ArrayXd inv = vae.std().array().inverse();
  for (const std::string& id : TinyCorpus().splits.at("train")) {
    const motion::Features& f = TinyCorpus().Find(id)->features;
    if (f.rows() < kMinClipFrames || f.rows() >= kMaxClipFrames) continue;
    const motion::Features r = vae.Reconstruct(f);
    sum += ((r - f.topRows(r.rows())).array().rowwise() * inv.transpose()).abs().sum();
    count += r.size();
  }
  return sum / static_cast<double>(count);
}

TEST(MotionVae, TorchJointRecoveryEqualsJointsFromFeatures) {
  double worst = 0.0;
  for (int i = 0; i < 10; ++i) {
    const motion::Features& f = TinyCorpus().clips[static_cast<size_t>(i)].features;
    const motion::JointPositions expected = motion::JointsFromFeatures(f);
    const motion::JointPositions actual = RecoverJointsWithTorch(f);
    ASSERT_EQ(actual.rows(), expected.rows());
    ASSERT_EQ(actual.cols(), expected.cols());
    worst = std::max(worst, (actual - expected).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-5) << "metres";
  // A real HumanML3D clip, when the shared data is there.
  const auto sample = test::ExternalPath("data/humanml3d_sample/new_joint_vecs/012314.npy");
  if (sample) {
    const motion::Features f = motion::MatrixFromNpy(motion::ReadNpy(*sample));
    EXPECT_LT((RecoverJointsWithTorch(f) - motion::JointsFromFeatures(f)).cwiseAbs().maxCoeff(), 1e-5);
  }
}

TEST(MotionVae, OneLatentPerFourFramesAndReconstructIsDecodeOfEncode) {
  const std::string dir = test::TempDir();
  MotionVae::Train(TinyCorpus(), Tiny(), TinyOptions(1, 1), dir + "/vae.ckpt");
  const MotionVae vae = MotionVae::Load(dir + "/vae.ckpt");
  EXPECT_EQ(vae.window(), 32);
  EXPECT_EQ(vae.feature_dim(), motion::kHumanML3DFeatureDim);
  for (int rows : {4, 31, 32, 33, 70, 150}) {
    const motion::Features f = TinyCorpus().clips.back().features.topRows(std::min<Eigen::Index>(rows, TinyCorpus().clips.back().features.rows()));
    const Eigen::MatrixXd z = vae.Encode(f);
    EXPECT_EQ(z.rows(), f.rows() / 4) << rows;
    EXPECT_EQ(z.cols(), 8);
    const motion::Features decoded = vae.Decode(z);
    EXPECT_EQ(decoded.rows(), 4 * z.rows());
    EXPECT_EQ(decoded.cols(), motion::kHumanML3DFeatureDim);
    EXPECT_TRUE(vae.Reconstruct(f) == decoded) << "Reconstruct must be Decode(Encode) and deterministic";
  }
  EXPECT_THROW(vae.Encode(TinyCorpus().clips.back().features.topRows(3)), InputError);
  EXPECT_THROW(vae.Decode(Eigen::MatrixXd::Zero(2, 7)), InputError);
}

// MLD's global latent: N latents per window (one window for a clip up to `window` frames),
// decoded to a given number of frames; the checkpoint keeps the variant.
TEST(MotionVae, GlobalLatentIsNTokensPerWindowAndDecodesToTheGivenFrames) {
  const std::string dir = test::TempDir();
  VaeConfig config = Tiny();
  config.global_tokens = 2;
  config.latent_dim = 16;
  VaeTrainOptions options = TinyOptions(1, 1);
  options.window = 64;
  MotionVae::Train(TinyCorpus(), config, options, dir + "/global.ckpt");
  const MotionVae vae = MotionVae::Load(dir + "/global.ckpt");
  EXPECT_EQ(vae.config().global_tokens, 2);
  EXPECT_TRUE(vae.config().global());
  EXPECT_NE(vae.Describe().find("2 x 16 per clip"), std::string::npos) << vae.Describe();
  const motion::Features* longest = &TinyCorpus().clips.front().features;
  for (const motion::MotionClip& c : TinyCorpus().clips) {
    if (c.features.rows() > longest->rows()) longest = &c.features;
  }
  const motion::Features& clip = *longest;
  ASSERT_GE(clip.rows(), 150);
  for (int rows : {4, 40, 64, 65, 150}) {
    const motion::Features f = clip.topRows(rows);
    const int frames = rows / 4 * 4;
    const int windows = frames <= 64 ? 1 : (frames + 63) / 64;
    const Eigen::MatrixXd z = vae.Encode(f);
    EXPECT_EQ(z.rows(), 2 * windows) << rows;
    EXPECT_EQ(z.cols(), 16);
    const motion::Features decoded = vae.Decode(z, frames);
    EXPECT_EQ(decoded.rows(), frames);
    EXPECT_EQ(decoded.cols(), motion::kHumanML3DFeatureDim);
    EXPECT_TRUE(vae.Reconstruct(f) == decoded) << "Reconstruct must be Decode(Encode) and deterministic";
    EXPECT_THROW(vae.Decode(z), InputError) << "a global latent does not say how many frames it holds";
    EXPECT_THROW(vae.Decode(z.topRows(1), frames), InputError);
  }
  // The latent is of the whole window: changing a late frame changes it (a temporal latent's
  // first rows would not see it).
  motion::Features changed = clip.topRows(64);
  changed.row(60).array() += 0.5;
  EXPECT_GT((vae.Encode(changed) - vae.Encode(clip.topRows(64))).norm(), 1e-6);
  // A temporal VAE refuses a frame count other than 4 per latent.
  MotionVae::Train(TinyCorpus(), Tiny(), TinyOptions(1, 1), dir + "/temporal.ckpt");
  const MotionVae temporal = MotionVae::Load(dir + "/temporal.ckpt");
  EXPECT_EQ(temporal.config().global_tokens, 0);
  const Eigen::MatrixXd zt = temporal.Encode(clip.topRows(40));
  EXPECT_TRUE(temporal.Decode(zt, 40) == temporal.Decode(zt));
  EXPECT_THROW(temporal.Decode(zt, 44), InputError);
}

TEST(MotionVae, GlobalLatentTrainingIsDeterministicAndLowersTheError) {
  const std::string dir = test::TempDir();
  VaeConfig config = Tiny();
  config.layers = 1;
  config.global_tokens = 1;
  config.latent_dim = 32;
  auto options = [](int epochs) {
    VaeTrainOptions o = TinyOptions(2, epochs);
    o.batch_size = 4;
    o.learning_rate = 3e-3;
    o.window = 196;
    return o;
  };
  MotionVae::Train(TinyCorpus(), config, options(1), dir + "/a.ckpt");
  MotionVae::Train(TinyCorpus(), config, options(1), dir + "/b.ckpt");
  const double after_one = TrainReconstructionError(MotionVae::Load(dir + "/a.ckpt"));
  EXPECT_TRUE(Probe(MotionVae::Load(dir + "/a.ckpt")) == Probe(MotionVae::Load(dir + "/b.ckpt"))) << "same seed, other latents";
  MotionVae::Train(TinyCorpus(), config, options(12), dir + "/a.ckpt");  // resumes from epoch 1
  const double after_more = TrainReconstructionError(MotionVae::Load(dir + "/a.ckpt"));
  std::printf("global latent: normalised reconstruction mean |error| %.4f after 1 epoch, %.4f after 12\n", after_one, after_more);
  EXPECT_LT(after_more, 0.9 * after_one);
}

// Train without the class name at every call site.
VaeTrainSummary TrainTiny(const VaeConfig& c, const VaeTrainOptions& o, const std::string& out) {
  return MotionVae::Train(TinyCorpus(), c, o, out);
}

TEST(MotionVae, SameSeedSameWeightsOtherSeedOtherWeights) {
  const std::string dir = test::TempDir();
  TrainTiny(Tiny(), TinyOptions(3), dir + "/a.ckpt");
  TrainTiny(Tiny(), TinyOptions(3), dir + "/b.ckpt");
  TrainTiny(Tiny(), TinyOptions(4), dir + "/c.ckpt");
  const Eigen::MatrixXd a = Probe(MotionVae::Load(dir + "/a.ckpt"));
  const Eigen::MatrixXd b = Probe(MotionVae::Load(dir + "/b.ckpt"));
  const Eigen::MatrixXd c = Probe(MotionVae::Load(dir + "/c.ckpt"));
  EXPECT_TRUE(a == b) << "same seed, different latents";
  EXPECT_GT((a - c).norm(), 1e-3);
}

TEST(MotionVae, InterruptedRunResumesToTheSameWeights) {
  const std::string dir = test::TempDir();
  TrainTiny(Tiny(), TinyOptions(7), dir + "/straight.ckpt");

  std::atomic<bool> stop{false};
  VaeTrainOptions options = TinyOptions(7);
  options.stop = &stop;
  options.progress_every = 1;
  options.progress = [&](int epoch, int, int batch, int, double, double) {
    if (epoch == 1 && batch == 3) stop = true;  // mid-epoch: the state holds epoch and batch
  };
  const VaeTrainSummary first = TrainTiny(Tiny(), options, dir + "/resumed.ckpt");
  EXPECT_TRUE(first.stopped);
  EXPECT_TRUE(std::filesystem::exists(dir + "/resumed.ckpt.state"));
  stop = false;
  options.progress = nullptr;
  const VaeTrainSummary second = TrainTiny(Tiny(), options, dir + "/resumed.ckpt");
  EXPECT_FALSE(second.stopped);
  EXPECT_EQ(second.resumed_epoch, 0);
  EXPECT_EQ(second.resumed_batch, 3);
  EXPECT_TRUE(Probe(MotionVae::Load(dir + "/straight.ckpt")) == Probe(MotionVae::Load(dir + "/resumed.ckpt")));

  // Other options than the state's: refused, not silently mixed.
  VaeTrainOptions other = TinyOptions(7, 3);
  other.learning_rate = 5e-4;
  EXPECT_THROW(TrainTiny(Tiny(), other, dir + "/resumed.ckpt"), InputError);
}

TEST(MotionVae, ACosineDecayRunResumesExactlyAndOnlyWithItsEpochs) {
  const std::string dir = test::TempDir();
  VaeTrainOptions cosine = TinyOptions(7);
  cosine.cosine_decay = true;
  TrainTiny(Tiny(), cosine, dir + "/straight.ckpt");
  TrainTiny(Tiny(), TinyOptions(7), dir + "/constant.ckpt");
  const Eigen::MatrixXd straight = Probe(MotionVae::Load(dir + "/straight.ckpt"));
  EXPECT_GT((straight - Probe(MotionVae::Load(dir + "/constant.ckpt"))).norm(), 1e-6) << "the decay changed nothing";

  std::atomic<bool> stop{false};
  VaeTrainOptions options = cosine;
  options.stop = &stop;
  options.progress_every = 1;
  options.progress = [&](int epoch, int, int batch, int, double, double) {
    if (epoch == 2 && batch == 2) stop = true;  // progress counts epochs from 1: in the second, at half the first rate
  };
  EXPECT_TRUE(TrainTiny(Tiny(), options, dir + "/resumed.ckpt").stopped);
  stop = false;
  options.progress = nullptr;
  EXPECT_EQ(TrainTiny(Tiny(), options, dir + "/resumed.ckpt").resumed_epoch, 1);
  EXPECT_TRUE(straight == Probe(MotionVae::Load(dir + "/resumed.ckpt")));
  // Every epoch's rate depends on the number of epochs: a state of 2 does not go on to 3.
  VaeTrainOptions longer = cosine;
  longer.epochs = 3;
  EXPECT_THROW(TrainTiny(Tiny(), longer, dir + "/resumed.ckpt"), InputError);
}

TEST(MotionVae, AWarmStartBeginsWithTheOtherCheckpointsWeights) {
  const std::string dir = test::TempDir();
  TrainTiny(Tiny(), TinyOptions(7, 3), dir + "/first.ckpt");
  // One epoch more from first.ckpt's weights: its first epoch's loss is far below a fresh run's.
  VaeTrainOptions warm = TinyOptions(8, 1);
  warm.init_from = dir + "/first.ckpt";
  const VaeTrainSummary warmed = TrainTiny(Tiny(), warm, dir + "/warm.ckpt");
  const VaeTrainSummary fresh = TrainTiny(Tiny(), TinyOptions(8, 1), dir + "/fresh.ckpt");
  EXPECT_TRUE(warmed.warm_started);
  EXPECT_FALSE(fresh.warm_started);
  EXPECT_LT(warmed.first_epoch_loss, 0.8 * fresh.first_epoch_loss);
  // A state of the run wins over --init-from: the same call resumes instead of starting again.
  VaeTrainOptions more = warm;
  more.epochs = 2;
  const VaeTrainSummary resumed = TrainTiny(Tiny(), more, dir + "/warm.ckpt");
  EXPECT_EQ(resumed.resumed_epoch, 1);
  EXPECT_FALSE(resumed.warm_started);
  // Other sizes or a missing file: input errors.
  VaeConfig wider = Tiny();
  wider.model_dim = 48;
  EXPECT_THROW(TrainTiny(wider, warm, dir + "/wider.ckpt"), InputError);
  warm.init_from = dir + "/missing.ckpt";
  EXPECT_THROW(TrainTiny(Tiny(), warm, dir + "/missing_from.ckpt"), InputError);
}

TEST(MotionVae, TrainingLowersTheReconstructionError) {
  const std::string dir = test::TempDir();
  // One layer per stack, small batches at a high rate: enough steps in a few seconds.
  VaeConfig config = Tiny();
  config.layers = 1;
  auto options = [](int epochs) {
    VaeTrainOptions o = TinyOptions(2, epochs);
    o.batch_size = 4;
    o.learning_rate = 3e-3;
    return o;
  };
  const VaeTrainSummary one = TrainTiny(config, options(1), dir + "/vae.ckpt");
  const double after_one = TrainReconstructionError(MotionVae::Load(dir + "/vae.ckpt"));
  const VaeTrainSummary more = TrainTiny(config, options(20), dir + "/vae.ckpt");  // resumes from epoch 1
  const double after_more = TrainReconstructionError(MotionVae::Load(dir + "/vae.ckpt"));
  EXPECT_EQ(more.resumed_epoch, 1);
  std::printf("normalised reconstruction mean |error| on the train clips: %.4f after 1 epoch, %.4f after 20 (epoch loss %.4f -> %.4f)\n",
              after_one, after_more, one.last_epoch_loss, more.last_epoch_loss);
  EXPECT_LT(after_more, 0.9 * after_one);
  EXPECT_LT(more.last_epoch_loss, 0.75 * one.last_epoch_loss);
  EXPECT_GT(one.skipped_clips + one.clips, 0);
}

TEST(MotionVae, BadInputIsAnInputError) {
  const std::string dir = test::TempDir();
  VaeTrainOptions options = TinyOptions(1, 1);
  options.window = 30;
  EXPECT_THROW(TrainTiny(Tiny(), options, dir + "/a.ckpt"), InputError);
  VaeConfig odd = Tiny();
  odd.heads = 5;
  EXPECT_THROW(TrainTiny(odd, TinyOptions(1, 1), dir + "/b.ckpt"), InputError);
  EXPECT_THROW(MotionVae::Load(dir + "/missing.ckpt"), InputError);
  motion::WriteNpy(dir + "/not_a_checkpoint.ckpt", motion::NpyFromVector(Eigen::VectorXd::Ones(3), motion::NpyDType::kFloat32));
  EXPECT_THROW(MotionVae::Load(dir + "/not_a_checkpoint.ckpt"), InputError);
}

}  // namespace
}  // namespace rfb::generator
