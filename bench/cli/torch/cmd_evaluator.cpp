// rfb evaluator train --dataset DIR [--dataset DIR2 ...] --out CKPT [--epochs N] [--seed S] [--batch B] [--lr X]
//     [--lr-drop-epochs E1,E2.. [--lr-drop F]] [--feature-offset X] [--feature-noise X]
//     [--threads T] [--word-vectors FILE] [--conv-hidden N --movement-dim N --motion-hidden N
//     --text-hidden N | --paper-sizes] [--no-resume]
//   trains the text-motion evaluator on DIR's train split (methods/evaluator/evaluator.h); with
//   several --dataset, on their train splits together, normalised with the first one's Mean/Std;
//   progress on stderr; Ctrl-C (SIGINT/SIGTERM) saves CKPT.state and the same command resumes.
//   CKPT records a content hash of every training clip (methods/evaluator/training_record.h).
// rfb evaluator score --evaluator CKPT|FILE.pt --dataset DIR [--split test] [--out DIR]
//     [--replications 20] [--seed S] [--word-vectors FILE] [--json] [--allow-overlap]
//   embeddings of the split (written to --out as .npy, pairs.txt) and the Ground-Truth row
//   (stdout; --out also gets ground_truth.json/.md in bench/tables' generation-table format).
// rfb evaluator check --evaluator CKPT --dataset DIR [--split test] [--allow-overlap]
//   the evaluator's sanity figures: Ground-Truth row, shuffled captions (chance), FID under
//   growing feature noise, held-out paraphrases; exit 1 when one misses its bound.
// score and check refuse (exit 2) a split that shares clips with the evaluator's training clips,
// or an evaluator that does not record them, unless --allow-overlap (then the output says so).
#include <filesystem>
#include <cstdio>
#include <string>

#include "bench/cli/commands.h"
#include "bench/cli/torch/training_cli.h"
#include "bench/tables/generation_table.h"
#include "bench/tables/torch/evaluator_checks.h"
#include "bench/tables/torch/generation_harness.h"
#include "methods/evaluator/evaluator.h"
#include "methods/evaluator/training_record.h"
#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {


struct TrainArgs {
  std::vector<std::string> datasets;
  std::string out, word_vectors;
  evaluator::EvaluatorConfig config;
  evaluator::TrainOptions options;
  bool paper_sizes = false, no_resume = false;
};

void RunTrain(TrainArgs& args) {
  if (args.options.epochs < 1) ThrowInputError("--epochs", 0, "expected at least 1 epoch");
  for (int drop : args.options.lr_drop_epochs) {
    if (drop < 1) ThrowInputError("--lr-drop-epochs", 0, "expected epoch counts of at least 1, got " + std::to_string(drop));
  }
  if (!(args.options.lr_drop_factor > 0.0 && args.options.lr_drop_factor <= 1.0)) {
    ThrowInputError("--lr-drop", 0, "expected a factor in (0, 1]");
  }
  if (args.paper_sizes) args.config = evaluator::EvaluatorConfig::Paper();
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  motion::LoadOptions load;
  load.joints = false;
  std::vector<motion::Dataset> datasets;
  for (const std::string& dir : args.datasets) {
    std::fprintf(stderr, "evaluator: loading %s\n", dir.c_str());
    datasets.push_back(motion::LoadHumanML3D(dir, load));
  }
  std::vector<const motion::Dataset*> inputs;
  for (const motion::Dataset& d : datasets) inputs.push_back(&d);
  args.options.resume = !args.no_resume;
  args.options.progress = TrainingProgress("evaluator train");
  StopOnSignal signals;
  args.options.stop = signals.stop();
  const evaluator::TrainSummary summary = evaluator::Evaluator::Train(inputs, vectors, args.config, args.options, args.out);
  if (summary.resumed_epoch >= 0) {
    std::printf("resumed at epoch %d batch %d\n", summary.resumed_epoch + 1, summary.resumed_batch);
  }
  if (summary.stopped) {
    std::printf("interrupted after %d epochs: state saved to %s.state; run the same command to resume\n", summary.epochs_done,
                args.out.c_str());
    SetExitCode(130);
    return;
  }
  std::printf("evaluator trained: %d epochs on %d caption pairs in %.1f s, last epoch loss %.4f -> %s\n", summary.epochs_done,
              summary.pairs, summary.seconds, summary.last_epoch_loss, args.out.c_str());
}

struct ScoreArgs {
  std::string evaluator, dataset, split = "test", out, word_vectors;
  int replications = metrics::kDefaultReplications;
  int threads = 1;
  std::uint64_t seed = 0;
  bool json = false;
  bool allow_overlap = false;
};

void WriteEmbeddings(const std::string& path, const Eigen::MatrixXd& m) {
  motion::WriteNpy(path, motion::NpyFromMatrix(motion::RowMatrixXd(m), motion::NpyDType::kFloat32));
}

void RunScore(const ScoreArgs& args) {
  evaluator::Evaluator::SetThreads(args.threads);
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  motion::LoadOptions load;
  load.joints = false;
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  const evaluator::Evaluator model = evaluator::Evaluator::Load(args.evaluator, vectors, dataset.mean, dataset.std);
  std::fprintf(stderr, "evaluator: %s\n", model.Describe().c_str());
  const std::string note = evaluator::GuardTrainingOverlap(model, dataset, args.split, args.allow_overlap);
  if (!note.empty()) std::fprintf(stderr, "evaluator: %s\n", note.c_str());
  const tables::EncodedSplit test = tables::EncodeSplit(model, dataset, args.split);
  const tables::GenerationMetrics row = tables::GroundTruthMetrics(model, test, args.seed, args.replications);
  tables::GenerationTable table;
  table.title = "Ground-Truth of " + args.dataset + " (" + args.split + " split re-cropped, FID against its motions cropped once; evaluator " +
                model.Describe() + ")";
  table.rows.push_back({"Ground-Truth", row, std::nullopt});
  if (!note.empty()) table.notes.push_back(note);
  if (!args.out.empty()) {
    std::filesystem::create_directories(args.out);
    WriteEmbeddings(args.out + "/text_embeddings.npy", test.text);
    WriteEmbeddings(args.out + "/motion_embeddings.npy", test.reference_motion);
    std::string pairs = "# text row, motion row, clip id, caption index\n";
    for (size_t i = 0; i < test.pair_clip.size(); ++i) {
      pairs += std::to_string(i) + " " + std::to_string(test.pair_motion[i]) + " " + test.clip_ids[static_cast<size_t>(test.pair_clip[i])] +
               " " + std::to_string(test.pair_caption[i]) + "\n";
    }
    WriteFileAtomically(args.out + "/pairs.txt", pairs);
    WriteFileAtomically(args.out + "/ground_truth.json", tables::GenerationTableJsonText(table));
    WriteFileAtomically(args.out + "/ground_truth.md", tables::GenerationTableMarkdown(table));
  }
  if (args.json) {
    std::printf("%s", tables::GenerationTableJsonText(table).c_str());
    return;
  }
  std::printf("Ground-Truth (%s split, %zu clips):\n%s\n", args.split.c_str(), test.clip_ids.size(), tables::RowText(row).c_str());
  if (!note.empty()) std::printf("Note: %s\n", note.c_str());
}

struct CheckArgs {
  std::string evaluator, dataset, split = "test", word_vectors;
  int replications = metrics::kDefaultReplications;
  int threads = 1;
  std::uint64_t seed = 0;
  bool allow_overlap = false;
};

void RunCheck(const CheckArgs& args) {
  evaluator::Evaluator::SetThreads(args.threads);
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  motion::LoadOptions load;
  load.joints = false;
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  const evaluator::Evaluator model = evaluator::Evaluator::Load(args.evaluator, vectors, dataset.mean, dataset.std);
  std::fprintf(stderr, "evaluator: %s\n", model.Describe().c_str());
  const std::string note = evaluator::GuardTrainingOverlap(model, dataset, args.split, args.allow_overlap);
  if (!note.empty()) std::printf("Note: %s\n", note.c_str());
  const tables::EvaluatorChecks checks = tables::RunEvaluatorChecks(model, dataset, args.split, args.seed, args.replications);
  std::printf("%s", checks.report.c_str());
  if (!checks.passed) SetExitCode(1);
}

void AddEvaluatorCommands(CLI::App& app) {
  auto* group = app.add_subcommand("evaluator", LearnedCommandDescription("evaluator"));
  group->require_subcommand(1);

  auto train_args = std::make_shared<TrainArgs>();
  auto* train = group->add_subcommand("train", "train the evaluator on a dataset's train split");
  train->add_option("--dataset", train_args->datasets,
                    "HumanML3D-layout dataset directory (repeat to train on several train splits together)")
      ->required();
  train->add_option("--out", train_args->out, "checkpoint to write (its running state: <out>.state)")->required();
  train->add_option("--epochs", train_args->options.epochs, "epochs")->capture_default_str();
  train->add_option("--seed", train_args->options.seed, "seed (same seed and threads 1 -> identical weights)")->capture_default_str();
  train->add_option("--batch", train_args->options.batch_size, "batch size")->capture_default_str();
  train->add_option("--lr", train_args->options.learning_rate, "Adam learning rate")->capture_default_str();
  train->add_option("--lr-drop-epochs", train_args->options.lr_drop_epochs,
                    "epoch counts after which the rate is multiplied by --lr-drop (e.g. 12,16)")
      ->delimiter(',');
  train->add_option("--lr-drop", train_args->options.lr_drop_factor, "factor of each rate drop")->capture_default_str();
  train->add_option("--margin", train_args->options.margin, "contrastive margin")->capture_default_str();
  train->add_option("--word-dropout", train_args->options.word_dropout, "probability of dropping a word vector")->capture_default_str();
  train->add_option("--word-noise", train_args->options.word_noise, "noise std on word vectors, relative to their RMS")->capture_default_str();
  train->add_option("--feature-offset", train_args->options.feature_offset,
                    "std of a constant per-crop offset added to the normalised motion features (domain randomisation)")
      ->capture_default_str();
  train->add_option("--feature-noise", train_args->options.feature_noise, "std of per-frame noise on the normalised motion features")
      ->capture_default_str();
  train->add_option("--threads", train_args->options.threads, "torch threads (1 = bit-identical)")->capture_default_str();
  train->add_option("--word-vectors", train_args->word_vectors, std::string("word vectors (default ") + evaluator::kDefaultWordVectors + ")");
  train->add_option("--conv-hidden", train_args->config.conv_hidden, "channels of the first convolution")->capture_default_str();
  train->add_option("--movement-dim", train_args->config.movement_dim, "channels of the second convolution")->capture_default_str();
  train->add_option("--motion-hidden", train_args->config.motion_hidden, "motion GRU size")->capture_default_str();
  train->add_option("--text-hidden", train_args->config.text_hidden, "text GRU size")->capture_default_str();
  train->add_flag("--paper-sizes", train_args->paper_sizes, "T2M's sizes: 512, 512, 1024, 512");
  train->add_flag("--no-resume", train_args->no_resume, "ignore an existing <out>.state");
  train->callback([train_args] { RunTrain(*train_args); });

  auto score_args = std::make_shared<ScoreArgs>();
  auto* score = group->add_subcommand("score", "embeddings of a split and its Ground-Truth row");
  score->add_option("--evaluator", score_args->evaluator, "checkpoint or TorchScript module")->required();
  score->add_option("--dataset", score_args->dataset, "HumanML3D-layout dataset directory")->required();
  score->add_option("--split", score_args->split, "split to score")->capture_default_str();
  score->add_option("--out", score_args->out, "directory for the embeddings (.npy), pairs.txt and ground_truth.json");
  score->add_option("--replications", score_args->replications, "replications for the 95% CI")->capture_default_str();
  score->add_option("--seed", score_args->seed, "seed of the replications")->capture_default_str();
  score->add_option("--word-vectors", score_args->word_vectors, "word vectors (default: the project's)");
  score->add_option("--threads", score_args->threads, "torch threads (embeddings are identical for a fixed count)")->capture_default_str();
  score->add_flag("--json", score_args->json, "print the row as JSON");
  score->add_flag("--allow-overlap", score_args->allow_overlap,
                  "score even when the split shares clips with the evaluator's training clips (the table says so)");
  score->callback([score_args] { RunScore(*score_args); });

  auto check_args = std::make_shared<CheckArgs>();
  auto* check = group->add_subcommand("check", "sanity figures: Ground-Truth, shuffled, noise, paraphrases");
  check->add_option("--evaluator", check_args->evaluator, "checkpoint or TorchScript module")->required();
  check->add_option("--dataset", check_args->dataset, "HumanML3D-layout dataset directory")->required();
  check->add_option("--split", check_args->split, "split to check")->capture_default_str();
  check->add_option("--replications", check_args->replications, "replications for the 95% CI")->capture_default_str();
  check->add_option("--seed", check_args->seed, "seed of the replications")->capture_default_str();
  check->add_option("--word-vectors", check_args->word_vectors, "word vectors (default: the project's)");
  check->add_option("--threads", check_args->threads, "torch threads")->capture_default_str();
  check->add_flag("--allow-overlap", check_args->allow_overlap,
                  "check even when the split shares clips with the evaluator's training clips");
  check->callback([check_args] { RunCheck(*check_args); });
}

}  // namespace

const CommandRegistrar kRegisterEvaluator("evaluator", &AddEvaluatorCommands);

}  // namespace rfb::cli
