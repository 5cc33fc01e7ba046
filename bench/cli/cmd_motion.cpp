// rfb motion import-bvh DIR --out DIR [--rig auto|bandai|cmu|lafan1|mixamo] [--unit auto|m|cm|mm|inch|cmu]
//     [--up auto|y|z|-y|-z|x|-x] [--fps 20] [--seed S] [--overwrite]
//   every .bvh under DIR -> a HumanML3D-layout dataset (methods/motion/bvh_import.h)
// rfb corpus make [--clips N] [--seed S] [--threads T] --out DIR [--overwrite]
//   the embedded default synthetic text-motion corpus (methods/motion/corpus.h)
// Progress goes to stderr, the summary to stdout.
#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "bench/cli/commands.h"
#include "methods/motion/bvh_import.h"
#include "methods/motion/bvh_rigs.h"
#include "methods/motion/corpus.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {

double UnitMetres(const std::string& unit) {
  static const std::map<std::string, double> units = {{"auto", 0.0},   {"m", 1.0},        {"cm", 0.01},
                                                      {"mm", 0.001},   {"inch", 0.0254},  {"cmu", 0.0254 / 0.45}};
  auto it = units.find(unit);
  if (it == units.end()) ThrowInputError("--unit", 0, "expected auto, m, cm, mm, inch or cmu, found '" + unit + "'");
  return it->second;
}

struct ImportArgs {
  std::string input, output, rig = "auto", unit = "auto", up = "auto";
  double fps = 20.0;
  std::uint64_t seed = 0;
  bool overwrite = false;
};

void RunImportBvh(const ImportArgs& args) {
  motion::BvhDatasetOptions options;
  options.import.rig = args.rig;
  options.import.metres_per_unit = UnitMetres(args.unit);
  options.import.up_axis = args.up;
  options.import.fps = args.fps;
  options.seed = args.seed;
  options.overwrite = args.overwrite;
  const auto start = std::chrono::steady_clock::now();
  const motion::BvhDatasetSummary summary = motion::ImportBvhDirectory(
      args.input, args.output, options, [&](int done, int total, const std::string& id) {
        std::fprintf(stderr, "import-bvh: %d/%d %s\n", done, total, id.c_str());
      });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("imported %d clips (%lld frames at %.4g fps) into %s in %.2f s\n", summary.clips,
              static_cast<long long>(summary.frames), args.fps, args.output.c_str(), seconds);
}

struct CorpusArgs {
  std::string output;
  int clips = 4000;
  std::uint64_t seed = 0;
  int threads = 1;
  bool overwrite = false;
};

void RunCorpusMake(const CorpusArgs& args) {
  if (args.clips < 1) ThrowInputError("--clips", 0, "expected at least 1 clip");
  motion::CorpusOptions options;
  options.clips = args.clips;
  options.seed = args.seed;
  options.threads = args.threads;
  int last_percent = -1;
  const auto start = std::chrono::steady_clock::now();
  const motion::CorpusSummary summary =
      motion::WriteCorpus(args.output, options, args.overwrite, [&](const char* stage, int done, int total) {
        const int percent = total > 0 ? 100 * done / total : 100;
        if (percent / 10 == last_percent / 10 && done != total && done != 0) return;
        last_percent = percent;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::fprintf(stderr, "corpus: %s %d/%d (%d%%, %.1f s)\n", stage, done, total, percent, elapsed);
      });
  std::printf("corpus: %d clips (%d flagged non-grounded/object, %d composite), %lld frames (%.1f min of motion)\n",
              summary.clips, summary.flagged, summary.composites, static_cast<long long>(summary.frames),
              summary.frames / 20.0 / 60.0);
  std::printf("corpus: generated in %.2f s (%.0f clips/s), written in %.2f s -> %s\n", summary.generation_s,
              summary.clips / std::max(1e-9, summary.generation_s), summary.writing_s, args.output.c_str());
}

void AddMotionCommands(CLI::App& app) {
  auto* motion = app.add_subcommand("motion", "human motion data: import and conversion");
  motion->require_subcommand(1);
  auto import_args = std::make_shared<ImportArgs>();
  auto* import_bvh = motion->add_subcommand("import-bvh", "BVH files -> a HumanML3D-layout dataset");
  import_bvh->add_option("dir", import_args->input, "directory of .bvh files (searched recursively)")->required();
  import_bvh->add_option("--out", import_args->output, "output dataset directory (must not exist)")->required();
  std::string rigs = "auto";
  for (const auto& rig : motion::KnownRigs()) rigs += "|" + rig.name;
  import_bvh->add_option("--rig", import_args->rig, "joint-mapping table: " + rigs)->capture_default_str();
  import_bvh->add_option("--unit", import_args->unit, "file length unit: auto|m|cm|mm|inch|cmu")->capture_default_str();
  import_bvh->add_option("--up", import_args->up, "file up axis: auto|y|z|-y|-z|x|-x")->capture_default_str();
  import_bvh->add_option("--fps", import_args->fps, "output frame rate")->capture_default_str();
  import_bvh->add_option("--seed", import_args->seed, "seed for splits and caption choices")->capture_default_str();
  import_bvh->add_flag("--overwrite", import_args->overwrite, "replace an existing output directory");
  import_bvh->callback([import_args] { RunImportBvh(*import_args); });

  auto* corpus = app.add_subcommand("corpus", "the embedded synthetic text-motion corpus");
  corpus->require_subcommand(1);
  auto corpus_args = std::make_shared<CorpusArgs>();
  auto* make = corpus->add_subcommand("make", "generate the corpus in HumanML3D layout");
  make->add_option("--clips", corpus_args->clips, "number of clips")->capture_default_str();
  make->add_option("--seed", corpus_args->seed, "seed (same seed -> identical files)")->capture_default_str();
  make->add_option("--threads", corpus_args->threads, "generation threads (output does not depend on it)")
      ->capture_default_str();
  make->add_option("--out", corpus_args->output, "output dataset directory (must not exist)")->required();
  make->add_flag("--overwrite", corpus_args->overwrite, "replace an existing output directory");
  make->callback([corpus_args] { RunCorpusMake(*corpus_args); });
}

}  // namespace

const CommandRegistrar kRegisterMotion("motion", &AddMotionCommands);

}  // namespace rfb::cli
