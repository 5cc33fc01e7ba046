// rfb eval gen --dataset DIR --motions DIR [--name NAME] [--motions DIR2 [--name NAME2] ...]
//     [--evaluator CKPT|FILE.pt] --out DIR [--replications 20] [--seed S] [--word-vectors FILE]
//     [--split test] [--mm-texts 100] [--mm-samples 30] [--mm-pairs 10] [--allow-overlap]
//   the generation metrics of sets of generated motions against DIR's test split, with the
//   physics artifact metrics beside them: the paper's Table 1 columns (R-Precision top-1/2/3,
//   FID, Diversity | Penetrate, Float, Skate), plus MM-Dist and MultiModality, as a Ground-Truth
//   row and one row per --motions (in order, named by the --name of the same position), all on
//   the same reference and seed, written to OUT/table1.json and OUT/table1.md.
//
// --motions: HumanML3D layout, new_joint_vecs/<id>.npy (263-d features) for ids of the test
// split; new_joints/<id>.npy is used for the physics metrics when present (else the joints are
// recovered from the features); texts/<id>.txt, when present, names the caption the motion was
// generated from (its first line), else the dataset's first caption of that id is used.
// --motions/draws/<r>/ (r = 1, 2, ...; the same layout and ids): more draws of the generations
// (rfb generate --dataset ... --replications R writes them); replication r scores draw r mod R,
// and the table records R (fewer draws than replications is marked as short of the protocol).
// --evaluator defaults to the committed data/evaluator/evaluator_quick.ckpt. The real motions of
// the split must be clips the evaluator never trained on (methods/evaluator/training_record.h):
// an overlap, or an evaluator that does not record its training clips, is refused (exit 2)
// unless --allow-overlap, and then the table's note says so. Likewise the generator: when
// --motions/manifest.json names the checkpoint the motions were sampled from, a scored split
// sharing clips with that checkpoint's training clips (or a checkpoint that is not there).
//
// MultiModality (REFERENCES.md §7: 100 captions x 30 generations, mean L2 over 10 random pairs
// per caption) reads repeated generations from
//   --motions/multimodal/<id>/<k>.npy   k = 0..S-1, 263-d features, each one more generation for
//                                       the caption of new_joint_vecs/<id>.npy
// where <id> must be one of the generated motions. Every <id> directory must hold at least
// --mm-samples S files 0.npy..(S-1).npy (only those are read), and there must be at least
// --mm-texts T such directories (T of them are drawn per replication when there are more);
// fewer is an InputError naming the directory and the counts. Without multimodal/ the column is
// left out ("--"). --mm-pairs P (P < S) pairs per caption.
// The protocol (bench/tables/torch/generation_harness.h): FID of both rows against the split's
// motions cropped once; each replication re-crops the real motions (Ground-Truth) and scores, for
// a method, its draw r mod R with a fresh crop of each motion. The table records what ran
// (pairs, draws, Diversity pairs, MultiModality sizes) and marks where it falls short of the
// reference protocol.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/cli/commands.h"
#include "bench/metrics/physics_artifacts.h"
#include "bench/tables/generation_table.h"
#include "bench/tables/torch/generation_harness.h"
#include "methods/evaluator/evaluator.h"
#include "methods/evaluator/training_record.h"
#include "methods/generator/latent_diffusion.h"
#include "methods/motion/features.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/project_file.h"

namespace rfb::cli {
namespace {

struct EvalGenArgs {
  std::string dataset, evaluator, out, word_vectors, split = "test";
  std::vector<std::string> motions, names;  // one row per --motions, named by the --name of the same position
  int replications = metrics::kDefaultReplications;
  int threads = 1;
  std::uint64_t seed = 0;
  metrics::MultiModalityOptions multimodality;  // --mm-texts, --mm-samples, --mm-pairs
  bool allow_overlap = false;
};

metrics::PhysicsArtifacts PooledArtifacts(const std::vector<const motion::MotionClip*>& clips) {
  std::vector<metrics::ClipArtifacts> per_clip;
  for (const motion::MotionClip* clip : clips) {
    const motion::JointPositions joints = clip->joints.rows() > 0 ? clip->joints : motion::JointsFromFeatures(clip->features, clip->id);
    per_clip.push_back({metrics::ComputePhysicsArtifacts(joints), static_cast<int>(joints.rows())});
  }
  return metrics::PoolArtifacts(per_clip);
}

// The repeated generations of --motions/multimodal/ (layout above), checked against the
// options' sizes; nullopt when the directory is absent.
struct RepeatedGenerations {
  std::vector<std::string> ids;                        // sorted
  std::vector<std::vector<motion::Features>> samples;  // per id: --mm-samples feature matrices
};

std::optional<RepeatedGenerations> LoadRepeatedGenerations(const std::string& motions_dir, const motion::Dataset& generated,
                                                           const metrics::MultiModalityOptions& options) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(motions_dir) / "multimodal";
  if (!fs::exists(root)) return std::nullopt;
  if (!fs::is_directory(root)) ThrowInputError(root.string(), 0, "expected a directory of <id>/<k>.npy repeated generations");
  std::vector<std::string> ids;
  for (const fs::directory_entry& entry : fs::directory_iterator(root)) {
    if (!entry.is_directory()) ThrowInputError(entry.path().string(), 0, "expected only <id>/ directories in multimodal/");
    ids.push_back(entry.path().filename().string());
  }
  std::sort(ids.begin(), ids.end());
  if (static_cast<int>(ids.size()) < options.texts) {
    ThrowInputError(root.string(), 0, "MultiModality needs " + std::to_string(options.texts) + " captions (--mm-texts) with " +
                                          std::to_string(options.samples_per_text) + " generations each, found " +
                                          std::to_string(ids.size()) + " <id>/ directories");
  }
  RepeatedGenerations out;
  for (const std::string& id : ids) {
    const fs::path dir = root / id;
    if (!generated.Find(id)) ThrowInputError(dir.string(), 0, "no new_joint_vecs/" + id + ".npy beside it (its caption is that motion's)");
    int present = 0;
    while (fs::exists(dir / (std::to_string(present) + ".npy"))) ++present;
    if (present < options.samples_per_text) {
      ThrowInputError(dir.string(), 0, "MultiModality needs " + std::to_string(options.samples_per_text) +
                                           " generations (--mm-samples) as 0.npy..." + std::to_string(options.samples_per_text - 1) +
                                           ".npy, found " + std::to_string(present));
    }
    std::vector<motion::Features> samples;
    for (int k = 0; k < options.samples_per_text; ++k) {
      samples.push_back(motion::LoadFeatureFile((dir / (std::to_string(k) + ".npy")).string(), *generated.skeleton));
    }
    out.ids.push_back(id);
    out.samples.push_back(std::move(samples));
  }
  return out;
}

// One draw of a --motions directory (the directory itself, or draws/<r>/): its motions and the
// captions they were generated for, matched by row.
struct LoadedDraw {
  motion::Dataset generated;
  std::vector<const std::vector<motion::CaptionToken>*> captions;
  std::vector<const motion::Features*> features;
  std::vector<const motion::MotionClip*> clips;
};

LoadedDraw LoadDraw(const std::string& dir, const motion::Dataset& dataset, const std::set<std::string>& split_ids, const std::string& split) {
  motion::LoadOptions load;
  LoadedDraw d;
  d.generated = motion::LoadHumanML3D(dir, load);
  if (d.generated.clips.empty()) ThrowInputError(dir, 0, "expected generated motions in new_joint_vecs/");
  for (const motion::MotionClip& clip : d.generated.clips) {
    if (!split_ids.count(clip.id)) ThrowInputError(dir + "/new_joint_vecs/" + clip.id + ".npy", 0, "id is not in the dataset's " + split + " split");
    const std::vector<motion::Caption>& source = clip.captions.empty() ? dataset.Find(clip.id)->captions : clip.captions;
    if (source.empty()) ThrowInputError(dir + "/texts/" + clip.id + ".txt", 0, "no caption for this motion");
    d.captions.push_back(&source.front().tokens);
    d.features.push_back(&clip.features);
    d.clips.push_back(&clip);
  }
  return d;
}

// The guard against a generator scored on clips it trained on: when --motions/manifest.json
// names the generator checkpoint it was sampled from (rfb generate writes it), the scored split
// must share no clip with the checkpoint's record of its training clips; refused (InputError)
// unless --allow-overlap, and then the returned note says so. A missing checkpoint is refused
// alike (nothing shows the split is clean); a directory without a manifest naming one (e.g.
// reconstructions) returns "".
std::string GuardGeneratorOverlap(const EvalGenArgs& args, const std::string& motions, const evaluator::WordVectors& vectors,
                                  const motion::Dataset& dataset) {
  const std::string manifest_path = motions + "/manifest.json";
  if (!std::filesystem::exists(manifest_path)) return "";
  const nlohmann::json manifest = nlohmann::json::parse(ReadFileToString(manifest_path), nullptr, false);
  if (manifest.is_discarded()) ThrowInputError(manifest_path, 0, "not JSON");
  if (!manifest.contains("checkpoint") || !manifest["checkpoint"].is_string()) return "";
  const std::string checkpoint = manifest["checkpoint"].get<std::string>();
  std::string problem;
  if (!std::filesystem::exists(checkpoint)) {
    problem = "the generator checkpoint " + checkpoint + " named in " + manifest_path +
              " is not there, so the scored set cannot be shown to be disjoint from its training clips";
  } else {
    const generator::MotionGenerator mg = generator::MotionGenerator::Load(checkpoint, vectors);
    const evaluator::TrainingOverlap overlap = evaluator::FindOverlapWith(mg.trained_clips(), dataset, args.split);
    if (overlap.overlapping > 0) {
      problem = std::to_string(overlap.overlapping) + " of the " + std::to_string(overlap.scored) + " scored clips (e.g. " +
                overlap.example_id + ") are clips the generator " + checkpoint + " was trained on";
    }
  }
  if (problem.empty()) return "";
  if (!args.allow_overlap) {
    ThrowInputError(args.dataset + "/" + args.split + ".txt", 0, problem + "; score a split it never trained on, or pass --allow-overlap");
  }
  return "--allow-overlap: " + problem + "; these numbers are not a held-out evaluation.";
}

// A method's row from a --motions directory: draw 0 (the directory) and draws/1, draws/2, ...
// (each the same ids), the MultiModality repeats of multimodal/ when there are.
tables::GenerationTableRow MethodRow(const EvalGenArgs& args, const std::string& motions, const std::string& name,
                                     const evaluator::Evaluator& model, const motion::Dataset& dataset, const std::set<std::string>& split_ids,
                                     const tables::EncodedSplit& real) {
  namespace fs = std::filesystem;
  std::vector<LoadedDraw> draws;
  draws.push_back(LoadDraw(motions, dataset, split_ids, args.split));
  for (int r = 1; fs::exists(fs::path(motions) / "draws" / std::to_string(r)); ++r) {
    const std::string dir = (fs::path(motions) / "draws" / std::to_string(r)).string();
    draws.push_back(LoadDraw(dir, dataset, split_ids, args.split));
    if (draws.back().generated.clips.size() != draws.front().generated.clips.size() ||
        !std::equal(draws.back().clips.begin(), draws.back().clips.end(), draws.front().clips.begin(),
                    [](const motion::MotionClip* a, const motion::MotionClip* b) { return a->id == b->id; })) {
      ThrowInputError(dir, 0, "expected the ids of " + motions + "/new_joint_vecs/ (" + std::to_string(draws.front().clips.size()) +
                                  " motions), found " + std::to_string(draws.back().clips.size()));
    }
  }
  std::fprintf(stderr, "eval gen: %s: encoding %zu draw(s) of %zu captions (draw r mod %zu in replication r, re-cropped)\n", name.c_str(),
               draws.size(), draws.front().clips.size(), draws.size());
  std::vector<tables::MethodDraw> encoded;
  std::vector<const motion::MotionClip*> all_clips;
  for (const LoadedDraw& d : draws) {
    encoded.push_back({model.EncodeTexts(d.captions), d.features});
    all_clips.insert(all_clips.end(), d.clips.begin(), d.clips.end());
  }
  std::vector<Eigen::MatrixXd> multimodality_groups;
  const std::optional<RepeatedGenerations> repeated = LoadRepeatedGenerations(motions, draws.front().generated, args.multimodality);
  if (repeated) {
    std::vector<const motion::Features*> samples;
    for (const std::vector<motion::Features>& group : repeated->samples) {
      for (const motion::Features& sample : group) samples.push_back(&sample);
    }
    std::fprintf(stderr, "eval gen: %s: encoding %zu repeated generations (%zu captions x %d)\n", name.c_str(), samples.size(),
                 repeated->ids.size(), args.multimodality.samples_per_text);
    const Eigen::MatrixXd all = model.EncodeMotions(samples);
    const Eigen::Index per_group = args.multimodality.samples_per_text;
    for (size_t g = 0; g < repeated->ids.size(); ++g) {
      multimodality_groups.push_back(all.middleRows(static_cast<Eigen::Index>(g) * per_group, per_group));
    }
  } else {
    std::fprintf(stderr, "eval gen: no %s/multimodal/: MultiModality left out\n", motions.c_str());
  }
  return {name, tables::MethodMetrics(model, real, encoded, args.seed, args.replications, multimodality_groups, args.multimodality),
          PooledArtifacts(all_clips)};
}

void RunEvalGen(const EvalGenArgs& args) {
  if (args.multimodality.texts < 1 || args.multimodality.pairs_per_text < 1 ||
      args.multimodality.samples_per_text <= args.multimodality.pairs_per_text) {
    ThrowInputError("--mm-texts/--mm-samples/--mm-pairs", 0,
                    "expected texts >= 1, pairs >= 1 and samples > pairs, got " + std::to_string(args.multimodality.texts) + ", " +
                        std::to_string(args.multimodality.samples_per_text) + ", " + std::to_string(args.multimodality.pairs_per_text));
  }
  if (!args.names.empty() && args.names.size() != args.motions.size()) {
    ThrowInputError("--name", 0, "expected one --name per --motions (" + std::to_string(args.motions.size()) + "), got " +
                                     std::to_string(args.names.size()));
  }
  evaluator::Evaluator::SetThreads(args.threads);
  const evaluator::WordVectors vectors = evaluator::WordVectors::Load(evaluator::FindWordVectors(args.word_vectors));
  const std::string evaluator_path = args.evaluator.empty() ? FindProjectFile(evaluator::kDefaultEvaluator) : args.evaluator;
  motion::LoadOptions load;
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  const evaluator::Evaluator model = evaluator::Evaluator::Load(evaluator_path, vectors, dataset.mean, dataset.std);
  std::fprintf(stderr, "eval gen: evaluator %s\n", model.Describe().c_str());

  auto split = dataset.splits.find(args.split);
  if (split == dataset.splits.end()) ThrowInputError(args.dataset + "/" + args.split + ".txt", 0, "no such split");
  const std::string note = evaluator::GuardTrainingOverlap(model, dataset, args.split, args.allow_overlap);
  if (!note.empty()) std::fprintf(stderr, "eval gen: %s\n", note.c_str());
  const std::set<std::string> split_ids(split->second.begin(), split->second.end());
  std::fprintf(stderr, "eval gen: encoding the %s split\n", args.split.c_str());
  const tables::EncodedSplit real = tables::EncodeSplit(model, dataset, args.split);

  tables::GenerationTable table;
  std::vector<const motion::MotionClip*> real_clips;
  for (const std::string& id : real.clip_ids) real_clips.push_back(dataset.Find(id));
  table.rows.push_back({"Ground-Truth", tables::GroundTruthMetrics(model, real, args.seed, args.replications), PooledArtifacts(real_clips)});
  std::vector<std::string> notes;
  if (!note.empty()) notes.push_back(note);
  for (size_t m = 0; m < args.motions.size(); ++m) {
    const std::string name = args.names.empty() ? std::filesystem::path(args.motions[m]).filename().string() : args.names[m];
    const std::string generator_note = GuardGeneratorOverlap(args, args.motions[m], vectors, dataset);
    if (!generator_note.empty()) {
      std::fprintf(stderr, "eval gen: %s: %s\n", name.c_str(), generator_note.c_str());
      notes.push_back(name + ": " + generator_note);
    }
    table.rows.push_back(MethodRow(args, args.motions[m], name, model, dataset, split_ids, real));
  }
  table.title = "Generation metrics vs the " + args.split + " split of " + args.dataset + " (" + std::to_string(real.clip_ids.size()) +
                " clips; evaluator " + model.Describe() + "; FID of every row against the " + args.split + " split's motions cropped once)";
  table.notes = notes;
  std::filesystem::create_directories(args.out);
  WriteFileAtomically(args.out + "/table1.json", tables::GenerationTableJsonText(table));
  WriteFileAtomically(args.out + "/table1.md", tables::GenerationTableMarkdown(table));
  for (const tables::GenerationTableRow& row : table.rows) {
    std::printf("%s: %s | Penetrate %.3f mm | Float %.3f mm | Skate %.3f mm/frame\n", row.method.c_str(), tables::RowText(row.metrics).c_str(),
                row.physics->penetrate_mm, row.physics->float_mm, row.physics->skate_mm);
  }
  for (const std::string& n : table.notes) std::printf("Note: %s\n", n.c_str());
  std::printf("written %s/table1.json and %s/table1.md\n", args.out.c_str(), args.out.c_str());
}

void AddEvalCommands(CLI::App& app) {
  auto* group = app.add_subcommand("eval", LearnedCommandDescription("eval"));
  group->require_subcommand(1);
  auto args = std::make_shared<EvalGenArgs>();
  auto* gen = group->add_subcommand("gen", "generation metrics and physics artifacts of generated motions (Table 1)");
  gen->add_option("--dataset", args->dataset, "the real dataset (HumanML3D layout) with the test split")->required();
  gen->add_option("--motions", args->motions, "generated motions in HumanML3D layout, ids of the test split (repeat for more rows)")
      ->required();
  gen->add_option("--evaluator", args->evaluator, std::string("checkpoint or TorchScript module (default ") + evaluator::kDefaultEvaluator + ")");
  gen->add_option("--name", args->names, "each --motions row's name, in order (default: the motions directory's name)");
  gen->add_option("--out", args->out, "output directory for table1.json and table1.md")->required();
  gen->add_option("--split", args->split, "the split the motions were generated for")->capture_default_str();
  gen->add_option("--replications", args->replications, "replications for the 95% CI")->capture_default_str();
  gen->add_option("--seed", args->seed, "seed of the replications")->capture_default_str();
  gen->add_option("--word-vectors", args->word_vectors, "word vectors (default: the project's)");
  gen->add_option("--mm-texts", args->multimodality.texts, "MultiModality: captions with repeated generations (multimodal/<id>/)")
      ->capture_default_str();
  gen->add_option("--mm-samples", args->multimodality.samples_per_text, "MultiModality: generations per caption (<k>.npy, k < this)")
      ->capture_default_str();
  gen->add_option("--mm-pairs", args->multimodality.pairs_per_text, "MultiModality: random pairs per caption")->capture_default_str();
  gen->add_option("--threads", args->threads, "torch threads (embeddings are identical for a fixed count)")->capture_default_str();
  gen->add_flag("--allow-overlap", args->allow_overlap,
                "score even when the split's real motions share clips with the evaluator's training clips (the table says so)");
  gen->callback([args] { RunEvalGen(*args); });
}

}  // namespace

const CommandRegistrar kRegisterEval("eval", &AddEvalCommands);

}  // namespace rfb::cli
