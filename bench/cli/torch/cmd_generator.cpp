// rfb generator train-vae --dataset DIR --out CKPT [--epochs N] [--seed S] [--batch B] [--lr X] [--cosine-decay]
//     [--weight-decay X] [--window W] [--joint-weight X] [--kl-weight X] [--threads T]
//     [--model-dim N --layers N --heads N --ff-dim N --latent-dim N --dropout X | --paper-sizes]
//     [--global-tokens N] [--no-resume] [--init-from VAE_CKPT]
//   trains the motion VAE (methods/generator/motion_vae.h) on DIR's train split; progress on
//   stderr; Ctrl-C (SIGINT/SIGTERM) saves CKPT.state, exit 130, and the same command resumes.
//   --init-from: a fresh run starts from that checkpoint's weights (same sizes and dataset
//   statistics) with a fresh optimizer, e.g. to go on from a committed checkpoint.
// rfb generator reconstruct --vae CKPT --dataset DIR [--split test] --out OUT [--overwrite]
//     [--threads T]
//   encodes and decodes every clip of the split (latent means) and writes, in HumanML3D layout,
//   OUT/new_joint_vecs/<id>.npy (reconstructed features, float32), OUT/new_joints/<id>.npy
//   (joints recovered from them), OUT/texts/<id>.txt (the clip's first caption line), all at
//   once (a staging directory renamed into place); prints the reconstruction MPJPE (mm) against
//   the dataset's joints over every frame and joint of the split, both of the global joints (the
//   root trajectory integrated from the reconstructed velocities, drift included) and of the
//   joints relative to the root joint. OUT can be scored with `rfb eval gen --dataset DIR --motions OUT`.
// rfb generator train-mg --vae VAE --dataset DIR --out CKPT [--epochs N] [--seed S] [--batch B]
//     [--lr X] [--cosine-decay] [--weight-decay X] [--caption-dropout X] [--word-dropout X] [--threads T]
//     [--model-dim N --layers N --text-layers N --heads N --ff-dim N --dropout X]
//     [--word-vectors FILE] [--no-resume]
//   trains the motion generator's text encoder and latent denoiser (methods/generator/
//   latent_diffusion.h) on DIR's train split with the VAE frozen; CKPT embeds the VAE. The VAE's
//   latent decides the MG's: temporal (one latent per 4 frames) or MLD's global latent (a VAE of
//   --global-tokens N, window 196: the denoiser works on its N tokens per clip). Progress,
//   Ctrl-C and resuming as train-vae.
// rfb generator finetune --mg CKPT --data DIR --out CKPT2 [--epochs N] [--seed S] [--batch B]
//     [--lr X] ... [--no-resume]
//   continues the training of CKPT on every clip of DIR (HumanML3D layout with captions, e.g.
//   refined motions), VAE and latent normalisation kept.
// rfb generate "TEXT" [--mg CKPT] --out DIR [--n K] [--seconds S] [--seed S] [--steps N]
//     [--guidance X] [--overwrite] [--threads T] [--word-vectors FILE]
//   samples K motions for TEXT (DDIM with classifier-free guidance) and writes them as
//   methods/generator/generate_motion.h says (features, joints, latents, texts, SVG filmstrips,
//   manifest.json); prints the words the word vectors do not know. An empty text exits 2. The
//   latents .npy of a temporal MG are frames/4 x 64 (one row per 4 frames), of a global-latent MG
//   its N x 256 tokens for the whole motion (1 x 256 for MLD's); a global MG makes at most its
//   VAE's window (196 frames, 9.8 s) per motion.
// rfb generate --dataset DIR [--split test] [--mg CKPT] --out OUT [--replications R] [--seed S]
//     [--mm-texts 100] [--mm-samples 30] [--steps N] [--guidance X] [--overwrite] [--threads T]
//   generates for every clip of the split (a caption of it per draw, its range's length), R draws
//   per clip and the MultiModality repeats, as a folder `rfb eval gen` scores (layout in
//   methods/generator/generate_motion.h); progress on stderr, Ctrl-C (exit 130) or a kill keeps
//   OUT.partial and the same command resumes.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "bench/cli/commands.h"
#include "bench/cli/torch/training_cli.h"
#include "methods/evaluator/word_vectors.h"
#include "methods/generator/generate_motion.h"
#include "methods/generator/latent_diffusion.h"
#include "methods/generator/motion_vae.h"
#include "methods/motion/dataset.h"
#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/project_file.h"

namespace rfb::cli {
namespace {

namespace fs = std::filesystem;


struct TrainVaeArgs {
  std::string dataset, out;
  generator::VaeConfig config;
  generator::VaeTrainOptions options;
  bool paper_sizes = false, no_resume = false;
};

void RunTrainVae(TrainVaeArgs& args) {
  if (args.options.epochs < 1) ThrowInputError("--epochs", 0, "expected at least 1 epoch");
  if (!(args.options.learning_rate > 0.0)) ThrowInputError("--lr", 0, "expected a positive learning rate");
  if (args.paper_sizes) {
    const int global_tokens = args.config.global_tokens;
    args.config = generator::VaeConfig::Paper();
    args.config.global_tokens = global_tokens;
  }
  motion::LoadOptions load;
  load.joints = false;
  load.captions = false;
  std::fprintf(stderr, "generator: loading %s\n", args.dataset.c_str());
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  args.options.resume = !args.no_resume;
  args.options.progress = TrainingProgress("generator train-vae");
  std::fprintf(stderr, "generator train-vae: %s, window %d, batch %d, AdamW lr %g\n", args.config.Text().c_str(), args.options.window,
               args.options.batch_size, args.options.learning_rate);
  StopOnSignal signals;
  args.options.stop = signals.stop();
  const generator::VaeTrainSummary summary = generator::MotionVae::Train(dataset, args.config, args.options, args.out);
  if (summary.resumed_epoch >= 0) std::printf("resumed at epoch %d batch %d\n", summary.resumed_epoch + 1, summary.resumed_batch);
  if (summary.warm_started) std::printf("warm start: the weights of %s (fresh optimizer)\n", args.options.init_from.c_str());
  if (summary.stopped) {
    std::printf("interrupted after %d epochs: state saved to %s.state; run the same command to resume\n", summary.epochs_done,
                args.out.c_str());
    SetExitCode(130);
    return;
  }
  if (summary.resumed_epoch >= args.options.epochs) {
    std::printf("nothing left to train: the state has %d epochs (pass a larger --epochs to train on) -> %s\n", summary.resumed_epoch,
                args.out.c_str());
    return;
  }
  std::printf("motion VAE trained: %d epochs on %d clips (%d outside 40..199 frames skipped) in %.1f s, last epoch loss %.5f -> %s\n",
              summary.epochs_done, summary.clips, summary.skipped_clips, summary.seconds, summary.last_epoch_loss, args.out.c_str());
}

struct ReconstructArgs {
  std::string vae, dataset, split = "test", out;
  bool overwrite = false;
  int threads = 1;
};

void RunReconstruct(const ReconstructArgs& args) {
  generator::MotionVae::SetThreads(args.threads);
  const generator::MotionVae vae = generator::MotionVae::Load(args.vae);
  std::fprintf(stderr, "generator: %s\n", vae.Describe().c_str());
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset);
  const auto split = dataset.splits.find(args.split);
  if (split == dataset.splits.end() || split->second.empty()) {
    ThrowInputError(args.dataset + "/" + args.split + ".txt", 0, "expected a non-empty split '" + args.split + "'");
  }
  if (dataset.skeleton && vae.feature_dim() != dataset.skeleton->FeatureDim()) {
    ThrowInputError(args.vae, 0, "the VAE was trained on " + std::to_string(vae.feature_dim()) + "-d features, the dataset has " +
                                     std::to_string(dataset.skeleton->FeatureDim()));
  }
  if (fs::exists(args.out) && !args.overwrite) ThrowInputError(args.out, 0, "output directory exists (pass --overwrite to replace it)");
  const fs::path stage = fs::path(args.out).string() + ".stage." + std::to_string(::getpid());
  fs::remove_all(stage);
  for (const char* sub : {"new_joint_vecs", "new_joints", "texts"}) fs::create_directories(stage / sub);

  double error_sum = 0.0, aligned_sum = 0.0;  // global joints; joints relative to the root joint
  std::int64_t error_count = 0, frames = 0;
  const auto start = std::chrono::steady_clock::now();
  const int total = static_cast<int>(split->second.size());
  int done = 0, last_tenth = -1;
  for (const std::string& id : split->second) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) ThrowInputError(args.dataset + "/new_joint_vecs/" + id + ".npy", 0, "split clip without features");
    if (clip->features.rows() < generator::kFramesPerLatent) {
      ThrowInputError(args.dataset + "/new_joint_vecs/" + id + ".npy", 0, "expected at least 4 frames");
    }
    const motion::Features reconstructed = vae.Reconstruct(clip->features);
    const motion::JointPositions joints = motion::JointsFromFeatures(reconstructed, id);
    const int rows = static_cast<int>(reconstructed.rows());
    if (clip->joints.rows() >= rows) {
      const int num_joints = static_cast<int>(joints.cols()) / 3;
      for (int t = 0; t < rows; ++t) {
        const Eigen::RowVector3d root = joints.row(t).segment<3>(0), real_root = clip->joints.row(t).segment<3>(0);
        for (int j = 0; j < num_joints; ++j) {
          error_sum += (joints.row(t).segment<3>(3 * j) - clip->joints.row(t).segment<3>(3 * j)).norm();
          aligned_sum += ((joints.row(t).segment<3>(3 * j) - root) - (clip->joints.row(t).segment<3>(3 * j) - real_root)).norm();
        }
      }
      error_count += static_cast<std::int64_t>(rows) * num_joints;
    }
    frames += rows;
    const int num_joints = static_cast<int>(joints.cols()) / 3;
    motion::WriteNpy((stage / "new_joint_vecs" / (id + ".npy")).string(), motion::NpyFromMatrix(reconstructed, motion::NpyDType::kFloat32));
    motion::WriteNpy((stage / "new_joints" / (id + ".npy")).string(),
                     motion::NpyFromMatrix(joints, motion::NpyDType::kFloat32, {rows, num_joints, 3}));
    if (!clip->captions.empty()) WriteFileAtomically((stage / "texts" / (id + ".txt")).string(), motion::FormatCaptionLine(clip->captions.front()) + "\n");
    ++done;
    const int tenth = done * 10 / total;
    if (tenth != last_tenth) {
      last_tenth = tenth;
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = seconds > 0 ? done / seconds : 0.0;
      std::fprintf(stderr, "generator reconstruct: %d/%d clips (%.0f clips/s, ETA %.0f s)\n", done, total, rate,
                   rate > 0 ? (total - done) / rate : 0.0);
    }
  }
  if (args.overwrite) fs::remove_all(args.out);
  fs::rename(stage, args.out);
  if (error_count > 0) {
    std::printf("reconstruction MPJPE %.2f mm (root-relative %.2f mm) over %lld frames of %d clips (%s split) -> %s\n",
                1000.0 * error_sum / static_cast<double>(error_count), 1000.0 * aligned_sum / static_cast<double>(error_count),
                static_cast<long long>(frames), total, args.split.c_str(), args.out.c_str());
  } else {
    std::printf("reconstructed %d clips (%s split; no dataset joints to compare) -> %s\n", total, args.split.c_str(), args.out.c_str());
  }
}

// What train-mg and finetune share.
struct DiffusionTrainArgs {
  std::string vae, dataset, mg, out, word_vectors;
  generator::DenoiserConfig config;
  generator::DiffusionTrainOptions options;
  int epochs = 20;
  bool no_resume = false;
};

void PrintDiffusionSummary(const char* what, const generator::DiffusionTrainSummary& summary, const DiffusionTrainArgs& args) {
  if (summary.resumed_epoch >= 0) std::printf("resumed at epoch %d batch %d\n", summary.resumed_epoch + 1, summary.resumed_batch);
  if (summary.stopped) {
    std::printf("interrupted after %d epochs: state saved to %s.state; run the same command to resume\n", summary.epochs_done,
                args.out.c_str());
    SetExitCode(130);
    return;
  }
  if (summary.resumed_epoch >= args.epochs) {
    std::printf("nothing left to train: the state has %d epochs (pass a larger --epochs to train on) -> %s\n", summary.resumed_epoch,
                args.out.c_str());
    return;
  }
  std::printf("%s: %d epochs on %d clips (%d captions; %d clips without a caption of 40..199 frames skipped) in %.1f s "
              "(latents %.1f s), last epoch loss %.5f -> %s\n",
              what, summary.epochs_done, summary.clips, summary.captions, summary.skipped_clips, summary.seconds, summary.latent_seconds,
              summary.last_epoch_loss, args.out.c_str());
}

void PrepareDiffusionTraining(DiffusionTrainArgs& args, const char* label) {
  if (args.epochs < 1) ThrowInputError("--epochs", 0, "expected at least 1 epoch");
  args.options.loop.epochs = args.epochs;
  args.options.loop.progress = TrainingProgress(label);
  args.options.resume = !args.no_resume;
}

void RunTrainMg(DiffusionTrainArgs& args) {
  PrepareDiffusionTraining(args, "generator train-mg");
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  motion::LoadOptions load;
  load.joints = false;
  std::fprintf(stderr, "generator: loading %s\n", args.dataset.c_str());
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  std::fprintf(stderr, "generator train-mg: %s, batch %d, AdamW lr %g; encoding the train clips with %s\n", args.config.Text().c_str(),
               args.options.batch_size, args.options.learning_rate, args.vae.c_str());
  StopOnSignal signals;
  args.options.loop.stop = signals.stop();
  PrintDiffusionSummary("motion generator trained",
                        generator::MotionGenerator::Train(dataset, args.vae, vectors, args.config, args.options, args.out), args);
}

void RunFinetune(DiffusionTrainArgs& args) {
  PrepareDiffusionTraining(args, "generator finetune");
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  motion::LoadOptions load;
  load.joints = false;
  std::fprintf(stderr, "generator: loading %s\n", args.dataset.c_str());
  const motion::Dataset data = motion::LoadHumanML3D(args.dataset, load);
  StopOnSignal signals;
  args.options.loop.stop = signals.stop();
  PrintDiffusionSummary("motion generator fine-tuned",
                        generator::MotionGenerator::Finetune(args.mg, data, vectors, args.options, args.out), args);
}

void AddDiffusionTrainingOptions(CLI::App* cmd, DiffusionTrainArgs& a) {
  cmd->add_option("--out", a.out, "checkpoint to write (its running state: <out>.state)")->required();
  cmd->add_option("--epochs", a.epochs, "epochs")->capture_default_str();
  cmd->add_option("--seed", a.options.seed, "seed (same seed and threads 1 -> identical weights)")->capture_default_str();
  cmd->add_option("--batch", a.options.batch_size, "batch size (clips)")->capture_default_str();
  cmd->add_option("--lr", a.options.learning_rate, "AdamW learning rate (MLD: 1e-4)")->capture_default_str();
  cmd->add_flag("--cosine-decay", a.options.cosine_decay, "decay the rate to 0 along a cosine over --epochs (a state then resumes only with the same --epochs)");
  cmd->add_option("--weight-decay", a.options.weight_decay, "AdamW weight decay")->capture_default_str();
  cmd->add_option("--caption-dropout", a.options.caption_dropout, "fraction of captions dropped (classifier-free guidance)")->capture_default_str();
  cmd->add_option("--word-dropout", a.options.word_dropout, "probability of a word's vector replaced by the unknown-word zero")->capture_default_str();
  cmd->add_option("--threads", a.options.threads, "torch threads (1 = bit-identical)")->capture_default_str();
  cmd->add_option("--word-vectors", a.word_vectors, "word-vector file (default data/wordvec/wink_sg100d_50k.bin)");
  cmd->add_flag("--no-resume", a.no_resume, "ignore an existing <out>.state");
}

struct GenerateArgs {
  std::string mg, out, word_vectors, dataset;
  generator::GenerateOptions options;
  generator::SplitGenerateOptions split;  // with --dataset
};

void RunGenerateSplit(GenerateArgs& args) {
  if (!args.options.text.empty()) ThrowInputError("TEXT", 0, "give either a text or --dataset, not both");
  if (args.options.seconds != 0.0) ThrowInputError("--seconds", 0, "with --dataset the lengths are the captions' ranges");
  if (args.options.count != 1) ThrowInputError("--n", 0, "with --dataset use --replications (draws per caption)");
  generator::MotionGenerator::SetThreads(1);  // the sampler's own threads split the batches
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  if (args.mg.empty()) args.mg = FindProjectFile(generator::kDefaultGenerator);
  motion::LoadOptions load;
  load.joints = false;
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  const generator::MotionGenerator mg = generator::MotionGenerator::Load(args.mg, vectors);
  std::fprintf(stderr, "generate: %s\n", mg.Describe().c_str());
  args.split.checkpoint = args.mg;
  args.split.seed = args.options.seed;
  args.split.sampling = args.options.sampling;
  args.split.overwrite = args.options.overwrite;
  StopOnSignal signals;
  args.split.stop = signals.stop();
  // The ETA from the rate since the first report (a resumed run's first report includes the
  // samples found done).
  double first_seconds = -1.0;
  int first_done = 0;
  args.split.progress = [&](int done, int total, double seconds) {
    if (first_seconds < 0) {
      first_seconds = seconds, first_done = done;
      std::fprintf(stderr, "generate: %d/%d samples  %.1f s\n", done, total, seconds);
      return;
    }
    const double rate = seconds > first_seconds ? (done - first_done) / (seconds - first_seconds) : 0.0;
    std::fprintf(stderr, "generate: %d/%d samples  %.1f s, ETA %.0f s\n", done, total, seconds, rate > 0 ? (total - done) / rate : 0.0);
  };
  const generator::SplitGenerateSummary summary = generator::GenerateForSplit(mg, dataset, args.split, args.out);
  if (summary.stopped) {
    std::printf("stopped: the samples done are in %s.partial; the same command resumes\n", args.out.c_str());
    SetExitCode(130);
    return;
  }
  const int made = summary.samples - summary.resumed_samples;
  std::printf("generated %d motions for the %d clips of the %s split (%d draws each, MultiModality %d x %d; %d found done) in %.1f s "
              "(%.3f s a sample; DDIM %d, guidance %g) -> %s\n",
              summary.samples, summary.clips, args.split.split.c_str(), args.split.draws, args.split.mm_texts, args.split.mm_samples,
              summary.resumed_samples, summary.seconds, made > 0 ? summary.seconds / made : 0.0, args.options.sampling.steps,
              args.options.sampling.guidance, args.out.c_str());
}

void RunGenerate(GenerateArgs& args) {
  if (!args.dataset.empty()) return RunGenerateSplit(args);
  // An empty text is refused before the checkpoint is read.
  if (generator::SplitCaptionWords(args.options.text).empty()) {
    ThrowInputError("TEXT", 0, "expected a text with at least one word, e.g. \"a person walks forward\"");
  }
  generator::MotionGenerator::SetThreads(1);  // the sampler's own threads split the batches
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  if (args.mg.empty()) args.mg = FindProjectFile(generator::kDefaultGenerator);
  const generator::MotionGenerator mg = generator::MotionGenerator::Load(args.mg, vectors);
  std::fprintf(stderr, "generate: %s\n", mg.Describe().c_str());
  args.options.checkpoint = args.mg;
  const generator::GenerateSummary summary = generator::GenerateMotions(mg, args.options, args.out);
  if (!summary.unknown_words.empty()) {
    std::string list;
    for (const std::string& w : summary.unknown_words) list += (list.empty() ? "" : ", ") + w;
    std::printf("words without a vector (read as the unknown-word zero vector): %s\n", list.c_str());
  }
  int frames = 0;
  for (const generator::GeneratedSample& s : summary.samples) frames += s.frames;
  std::printf("generated %zu motions (%d frames, %.1f s of motion) in %.2f s sampling (%.3f s a sample; DDIM %d, guidance %g) + %.2f s "
              "decoding and writing -> %s (pictures: %s/filmstrip/*.svg)\n",
              summary.samples.size(), frames, frames / motion::kHumanML3DFps, summary.sampling_seconds,
              summary.sampling_seconds / static_cast<double>(summary.samples.size()), args.options.sampling.steps,
              args.options.sampling.guidance, summary.decoding_seconds, args.out.c_str(), args.out.c_str());
}

void AddGenerateCommand(CLI::App& app) {
  auto args = std::make_shared<GenerateArgs>();
  auto* cmd = app.add_subcommand("generate", LearnedCommandDescription("generate"));
  cmd->add_option("text", args->options.text, "what the motion shows, e.g. \"a person walks forward\" (or --dataset)");
  cmd->add_option("--dataset", args->dataset, "instead of a text: generate for every clip of a split of this HumanML3D-layout dataset");
  cmd->add_option("--split", args->split.split, "with --dataset: the split")->capture_default_str();
  cmd->add_option("--replications", args->split.draws, "with --dataset: draws per clip (rfb eval gen's replication r scores draw r mod this)")
      ->capture_default_str();
  cmd->add_option("--mm-texts", args->split.mm_texts, "with --dataset: clips with repeated generations for MultiModality (0 = none)")
      ->capture_default_str();
  cmd->add_option("--mm-samples", args->split.mm_samples, "with --dataset: generations per MultiModality clip")->capture_default_str();
  cmd->add_option("--mg", args->mg, "motion generator checkpoint (rfb generator train-mg; default: the committed data/generator/mg_quick.ckpt)");
  cmd->add_option("--out", args->out, "output directory (must not exist unless --overwrite)")->required();
  cmd->add_option("--n", args->options.count, "motions to sample")->capture_default_str();
  cmd->add_option("--seconds", args->options.seconds,
                  "duration of each motion (default: drawn from the training captions' lengths; a global-latent MG: at most 9.8 s)");
  cmd->add_option("--seed", args->options.seed, "seed (same seed -> identical files)")->capture_default_str();
  cmd->add_option("--steps", args->options.sampling.steps, "DDIM steps")->capture_default_str();
  cmd->add_option("--guidance", args->options.sampling.guidance, "classifier-free guidance scale")->capture_default_str();
  cmd->add_option("--threads", args->options.sampling.threads, "sampling threads (each batch split over them)")->capture_default_str();
  cmd->add_option("--word-vectors", args->word_vectors, "word-vector file (default data/wordvec/wink_sg100d_50k.bin; must be the one the checkpoint was trained with)");
  cmd->add_flag("--overwrite", args->options.overwrite, "replace an existing output directory");
  cmd->callback([args] { RunGenerate(*args); });
}

void AddGeneratorCommands(CLI::App& app) {
  auto* group = app.add_subcommand("generator", LearnedCommandDescription("generator"));
  group->require_subcommand(1);

  auto train_args = std::make_shared<TrainVaeArgs>();
  auto* train = group->add_subcommand("train-vae", "train the motion VAE on a dataset's train split");
  train->add_option("--dataset", train_args->dataset, "HumanML3D-layout dataset directory")->required();
  train->add_option("--out", train_args->out, "checkpoint to write (its running state: <out>.state)")->required();
  train->add_option("--epochs", train_args->options.epochs, "epochs")->capture_default_str();
  train->add_option("--seed", train_args->options.seed, "seed (same seed and threads 1 -> identical weights)")->capture_default_str();
  train->add_option("--batch", train_args->options.batch_size, "batch size (clips)")->capture_default_str();
  train->add_option("--lr", train_args->options.learning_rate, "AdamW learning rate (MLD: 1e-4)")->capture_default_str();
  train->add_flag("--cosine-decay", train_args->options.cosine_decay,
                  "decay the rate to 0 along a cosine over --epochs (a state then resumes only with the same --epochs)");
  train->add_option("--weight-decay", train_args->options.weight_decay, "AdamW weight decay")->capture_default_str();
  train->add_option("--window", train_args->options.window, "frames per training crop (a multiple of 4)")->capture_default_str();
  train->add_option("--joint-weight", train_args->options.joint_weight, "weight of the joint-position loss")->capture_default_str();
  train->add_option("--kl-weight", train_args->options.kl_weight, "weight of the KL term")->capture_default_str();
  train->add_option("--threads", train_args->options.threads, "torch threads (1 = bit-identical)")->capture_default_str();
  train->add_option("--model-dim", train_args->config.model_dim, "transformer width d")->capture_default_str();
  train->add_option("--layers", train_args->config.layers, "transformer layers per stack")->capture_default_str();
  train->add_option("--heads", train_args->config.heads, "attention heads")->capture_default_str();
  train->add_option("--ff-dim", train_args->config.ff_dim, "feed-forward width")->capture_default_str();
  train->add_option("--latent-dim", train_args->config.latent_dim, "latent size (per 4 frames; per token with --global-tokens)")->capture_default_str();
  train->add_option("--global-tokens", train_args->config.global_tokens,
                    "0 = the temporal latent; N > 0 = MLD's global latent, N tokens per clip (MLD-like: --global-tokens 1 "
                    "--latent-dim 256 --window 196)")
      ->capture_default_str();
  train->add_option("--dropout", train_args->config.dropout, "dropout in the transformer layers")->capture_default_str();
  train->add_flag("--paper-sizes", train_args->paper_sizes, "MLD-like sizes: d 256, 9 layers, ff 1024");
  train->add_flag("--no-resume", train_args->no_resume, "ignore an existing <out>.state");
  train->add_option("--init-from", train_args->options.init_from,
                    "a fresh run starts from this VAE checkpoint's weights (same sizes and dataset statistics; fresh optimizer)");
  train->callback([train_args] { RunTrainVae(*train_args); });

  auto rec_args = std::make_shared<ReconstructArgs>();
  auto* rec = group->add_subcommand("reconstruct", "encode and decode a split; write it in HumanML3D layout; print the MPJPE");
  rec->add_option("--vae", rec_args->vae, "motion VAE checkpoint (train-vae)")->required();
  rec->add_option("--dataset", rec_args->dataset, "HumanML3D-layout dataset directory")->required();
  rec->add_option("--split", rec_args->split, "split to reconstruct")->capture_default_str();
  rec->add_option("--out", rec_args->out, "output directory (must not exist unless --overwrite)")->required();
  rec->add_flag("--overwrite", rec_args->overwrite, "replace an existing output directory");
  rec->add_option("--threads", rec_args->threads, "torch threads")->capture_default_str();
  rec->callback([rec_args] { RunReconstruct(*rec_args); });

  auto mg_args = std::make_shared<DiffusionTrainArgs>();
  auto* mg = group->add_subcommand("train-mg", "train the motion generator (text encoder + latent denoiser) with a frozen VAE");
  mg->add_option("--vae", mg_args->vae,
                 "motion VAE checkpoint (train-vae; temporal, or global-latent with --window 196: the MG works on its latent); "
                 "embedded in the output")
      ->required();
  mg->add_option("--dataset", mg_args->dataset, "HumanML3D-layout dataset directory (train split, captions)")->required();
  AddDiffusionTrainingOptions(mg, *mg_args);
  mg->add_option("--model-dim", mg_args->config.model_dim, "transformer width d")->capture_default_str();
  mg->add_option("--layers", mg_args->config.layers, "denoiser transformer layers")->capture_default_str();
  mg->add_option("--text-layers", mg_args->config.text_layers, "text encoder transformer layers")->capture_default_str();
  mg->add_option("--heads", mg_args->config.heads, "attention heads")->capture_default_str();
  mg->add_option("--ff-dim", mg_args->config.ff_dim, "feed-forward width")->capture_default_str();
  mg->add_option("--dropout", mg_args->config.dropout, "dropout in the transformer layers")->capture_default_str();
  mg->callback([mg_args] { RunTrainMg(*mg_args); });

  auto ft_args = std::make_shared<DiffusionTrainArgs>();
  auto* ft = group->add_subcommand("finetune", "continue a motion generator's training on (caption, motion) clips, VAE frozen");
  ft->add_option("--mg", ft_args->mg, "motion generator checkpoint to start from (train-mg)")->required();
  ft->add_option("--data", ft_args->dataset, "HumanML3D-layout directory; every clip with its captions is used")->required();
  AddDiffusionTrainingOptions(ft, *ft_args);
  ft->callback([ft_args] { RunFinetune(*ft_args); });
}

}  // namespace

const CommandRegistrar kRegisterGenerator("generator", &AddGeneratorCommands);
const CommandRegistrar kRegisterGenerate("generate", &AddGenerateCommand);

}  // namespace rfb::cli
