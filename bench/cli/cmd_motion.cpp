// rfb motion import-bvh DIR --out DIR [--rig auto|bandai|cmu|lafan1|mixamo] [--unit auto|m|cm|mm|inch|cmu]
//     [--up auto|y|z|-y|-z|x|-x] [--fps 20] [--seed S] [--styled-captions N] [--overwrite]
//   every .bvh under DIR -> a HumanML3D-layout dataset (methods/motion/bvh_import.h)
// rfb motion check DIR [--skeleton auto|humanml3d|kit] [--max-errors N]
//   validates a HumanML3D-layout dataset file by file (see RunMotionCheck); exit 0 clean,
//   1 problems found, 2 DIR is not a readable dataset directory
// rfb corpus make [--clips N] [--seed S] [--realism R (0-4)] [--threads T] --out DIR [--overwrite]
//   the embedded default synthetic text-motion corpus (methods/motion/corpus.h)
// rfb motion policy-split DATASET --out DIR [--seed S] [--test-fraction F] [--every-take]
//   the tracker's clip split (methods/motion/dataset.h MakePolicySplit: index-0 clips, no mirrors,
//   flat ground, no object captions, 8:2 per category) -> DIR/policy_train.txt, policy_test.txt
//   (one id per line) and policy_excluded.txt ("<id> <reason>")
// rfb motion import-g1-csv FILE|DIR --fps F --out DIR [--model FILE] [--overwrite]
//   Unitree LAFAN1-retargeting CSVs of the G1 (x y z qx qy qz qw q_1..q_29 per row) -> motion .npz
//   reference clips at 50 fps (methods/retarget/reference_library.h), DIR/motions/<name>.npz
// Progress goes to stderr (stage, i/N, rate, ETA), the summary to stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "bench/cli/commands.h"
#include "methods/motion/bvh_import.h"
#include "methods/motion/bvh_rigs.h"
#include "methods/motion/corpus.h"
#include "methods/motion/dataset.h"
#include "methods/motion/features.h"
#include "methods/motion/npy.h"
#include "methods/retarget/reference_library.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/project_file.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {

namespace fs = std::filesystem;

// Progress lines on stderr: "<what>: <stage> i/N (p%, r items/s, ETA s)", at most one per
// second and per 10% step, plus the first and the last of each stage. Rate and ETA are per stage.
class ProgressPrinter {
 public:
  ProgressPrinter(std::string what, std::string unit)
      : what_(std::move(what)), unit_(std::move(unit)), stage_start_(std::chrono::steady_clock::now()),
        last_call_(stage_start_) {}

  void operator()(const std::string& stage, int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    const auto previous_call = last_call_;
    last_call_ = now;
    if (stage != stage_) {
      // Stages run one after the other: this one began when the previous one last reported
      // (the first one when the printer was made).
      stage_ = stage;
      stage_start_ = previous_call;
      last_print_ = now - std::chrono::hours(1);
      last_done_ = -1;
      last_decile_ = -1;
    }
    if (done == last_done_) return;
    const int decile = total > 0 ? 10 * done / total : 10;
    const double since_print = std::chrono::duration<double>(now - last_print_).count();
    if (done != 0 && done != total && decile == last_decile_ && since_print < 1.0) return;
    last_done_ = done;
    last_decile_ = decile;
    last_print_ = now;
    const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
    const int percent = total > 0 ? static_cast<int>(100LL * done / total) : 100;
    std::string rate = "-", eta = "-";
    if (done > 0 && elapsed > 0.0) {
      const double per_s = done / elapsed;
      rate = Format("%.0f", per_s);
      eta = Format("%.1f s", (total - done) / per_s);
    }
    std::fprintf(stderr, "%s: %s %d/%d (%d%%, %s %s/s, %.1f s elapsed, ETA %s)\n", what_.c_str(), stage.c_str(), done,
                 total, percent, rate.c_str(), unit_.c_str(), elapsed, eta.c_str());
  }

 private:
  static std::string Format(const char* format, double value) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, format, value);
    return buffer;
  }

  std::string what_, unit_, stage_;
  std::chrono::steady_clock::time_point stage_start_, last_call_, last_print_;
  int last_done_ = -1, last_decile_ = -1;
};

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
  int styled_captions = 3;
  bool overwrite = false;
};

void RunImportBvh(const ImportArgs& args) {
  motion::BvhDatasetOptions options;
  options.import.rig = args.rig;
  options.import.metres_per_unit = UnitMetres(args.unit);
  options.import.up_axis = args.up;
  options.import.fps = args.fps;
  options.seed = args.seed;
  if (args.styled_captions < 0 || args.styled_captions > 3) ThrowInputError("--styled-captions", 0, "expected 0 to 3");
  options.styled_captions = args.styled_captions;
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
  double realism = 1.0;
  int threads = 1;
  bool overwrite = false;
};

void RunCorpusMake(const CorpusArgs& args) {
  if (args.clips < 1) ThrowInputError("--clips", 0, "expected at least 1 clip");
  motion::CorpusOptions options;
  options.clips = args.clips;
  options.seed = args.seed;
  options.threads = args.threads;
  if (!(args.realism >= 0.0 && args.realism <= 4.0)) ThrowInputError("--realism", 0, "expected a value from 0 to 4");
  options.realism = args.realism;
  ProgressPrinter progress("corpus", "clips");
  const motion::CorpusSummary summary =
      motion::WriteCorpus(args.output, options, args.overwrite,
                          [&](const char* stage, int done, int total) { progress(stage, done, total); });
  std::printf("corpus: %d clips (%d flagged non-grounded/object, %d composite), %lld frames (%.1f min of motion)\n",
              summary.clips, summary.flagged, summary.composites, static_cast<long long>(summary.frames),
              summary.frames / 20.0 / 60.0);
  std::printf("corpus: generated in %.2f s (%.0f clips/s), written in %.2f s -> %s\n", summary.generation_s,
              summary.clips / std::max(1e-9, summary.generation_s), summary.writing_s, args.output.c_str());
}

// --- rfb motion check ----------------------------------------------------------------------

struct CheckArgs {
  std::string dir;
  std::string skeleton = "auto";
  double joint_tolerance_m = 1e-4;
  int max_errors = 50;
};

// Problems found, each "file[:line]: what".
struct Findings {
  std::vector<std::string> errors, warnings;
  void Error(const std::string& where, const std::string& what) { errors.push_back(FormatLocation(where, 0, what)); }
  void Warning(const std::string& where, const std::string& what) { warnings.push_back(FormatLocation(where, 0, what)); }
};

std::set<std::string> FileStems(const fs::path& folder, const std::string& extension) {
  std::set<std::string> stems;
  if (!fs::is_directory(folder)) return stems;
  try {
    for (const auto& entry : fs::directory_iterator(folder))
      if (entry.is_regular_file() && entry.path().extension() == extension) stems.insert(entry.path().stem().string());
  } catch (const fs::filesystem_error& e) {
    ThrowInputError(folder.string(), 0, std::string("cannot list the directory: ") + e.what());
  }
  return stems;
}

// "a, b, c, ..." of the first few of `ids`.
std::string FirstFew(const std::vector<std::string>& ids, std::size_t few = 5) {
  std::string out;
  for (std::size_t i = 0; i < std::min(few, ids.size()); ++i) out += (i ? ", " : "") + ids[i];
  if (ids.size() > few) out += ", ...";
  return out;
}

const motion::SkeletonSpec& ChooseSkeleton(const std::string& choice, const fs::path& root,
                                           const std::set<std::string>& feature_ids,
                                           const std::set<std::string>& joint_ids) {
  if (choice == "humanml3d") return motion::HumanML3DSkeleton();
  if (choice == "kit") return motion::KitSkeleton();
  if (choice != "auto") ThrowInputError("--skeleton", 0, "expected auto, humanml3d or kit, found '" + choice + "'");
  // The first readable file decides: 263 or 251 feature columns, 22 or 21 joints.
  for (const std::string& id : feature_ids) {
    try {
      const motion::NpyArray a = motion::ReadNpy((root / "new_joint_vecs" / (id + ".npy")).string());
      if (a.shape.size() == 2 && a.shape[1] == motion::kKitFeatureDim) return motion::KitSkeleton();
      if (a.shape.size() == 2 && a.shape[1] == motion::kHumanML3DFeatureDim) return motion::HumanML3DSkeleton();
    } catch (const InputError&) {
    }
  }
  for (const std::string& id : joint_ids) {
    try {
      const motion::NpyArray a = motion::ReadNpy((root / "new_joints" / (id + ".npy")).string());
      if (a.shape.size() == 3 && a.shape[1] == motion::KitSkeleton().num_joints) return motion::KitSkeleton();
      if (a.shape.size() == 3 && a.shape[1] == motion::HumanML3DSkeleton().num_joints) return motion::HumanML3DSkeleton();
    } catch (const InputError&) {
    }
  }
  return motion::HumanML3DSkeleton();
}

bool IsUpperCaseTag(const std::string& pos) {
  return !pos.empty() && std::all_of(pos.begin(), pos.end(), [](unsigned char c) { return std::isupper(c) != 0; });
}

struct ClipCounts {
  int clips = 0, complete = 0, captions = 0, outside_length = 0;
  long long feature_rows = 0;
};

// One clip: its three files present and readable, shapes, finite values, features and joints of
// the same length, the stored joints those recovered from the features, captions well formed.
void CheckClip(const std::string& id, const fs::path& root, const motion::SkeletonSpec& skeleton, bool have_texts_dir,
               const std::set<std::string>& feature_ids, const std::set<std::string>& joint_ids,
               const std::set<std::string>& text_ids, double joint_tolerance, Findings& findings, ClipCounts& counts) {
  const std::string features_path = (root / "new_joint_vecs" / (id + ".npy")).string();
  const std::string joints_path = (root / "new_joints" / (id + ".npy")).string();
  const std::string text_path = (root / "texts" / (id + ".txt")).string();
  const bool has_features = feature_ids.count(id) > 0, has_joints = joint_ids.count(id) > 0;
  const bool has_text = text_ids.count(id) > 0;
  const std::string has = std::string(has_features ? "new_joint_vecs/" : has_joints ? "new_joints/" : "texts/") + id;
  ++counts.clips;

  motion::Features features;
  motion::JointPositions joints;
  bool features_ok = false, joints_ok = false;
  if (!has_features) {
    findings.Error(features_path, "missing (the clip has " + has + ")");
  } else {
    try {
      features = motion::LoadFeatureFile(features_path, skeleton);
      features_ok = features.rows() > 0;
      if (!features_ok) findings.Error(features_path, "no frames");
    } catch (const InputError& e) {
      findings.errors.push_back(e.what());
    }
  }
  if (!has_joints) {
    findings.Error(joints_path, "missing (the clip has " + has + ")");
  } else {
    try {
      joints = motion::LoadJointFile(joints_path, skeleton);
      joints_ok = joints.rows() > 0;
      if (!joints_ok) findings.Error(joints_path, "no frames");
    } catch (const InputError& e) {
      findings.errors.push_back(e.what());
    }
  }
  if (features_ok) {
    counts.feature_rows += features.rows();
    // The reference loaders keep motions of 40 (KIT-ML: 24) to 199 frames; features have one row
    // fewer than the motion has frames.
    const long long frames = features.rows() + 1;
    if (frames < (skeleton.name == "kit" ? 24 : 40) || frames >= 200) ++counts.outside_length;
  }
  if (features_ok && joints_ok) {
    if (features.rows() != joints.rows()) {
      findings.Error(joints_path, std::to_string(joints.rows()) + " frames, but " + features_path + " has " +
                                      std::to_string(features.rows()) + " feature rows");
    } else {
      const motion::JointPositions recovered = motion::JointsFromFeatures(features, features_path);
      Eigen::Index frame = 0;
      const double worst = (recovered - joints).cwiseAbs().rowwise().maxCoeff().maxCoeff(&frame);
      if (!(worst <= joint_tolerance))
        findings.Error(joints_path, "differs from the joints recovered from " + features_path + " by up to " +
                                        std::to_string(worst) + " " + skeleton.length_unit + " (frame " +
                                        std::to_string(frame) + "; tolerance " + std::to_string(joint_tolerance) + ")");
    }
  }

  bool captions_ok = false;
  if (!have_texts_dir) {
    captions_ok = false;  // reported once for the directory
  } else if (!has_text) {
    findings.Error(text_path, "missing (the clip has " + has + ")");
  } else {
    try {
      const std::vector<motion::Caption> captions =
          motion::ParseCaptions(ReadFileToString(text_path), text_path);
      counts.captions += static_cast<int>(captions.size());
      captions_ok = !captions.empty();
      if (captions.empty()) findings.Error(text_path, "no captions");
      for (std::size_t c = 0; c < captions.size(); ++c) {
        const motion::Caption& caption = captions[c];
        const std::string which = "caption " + std::to_string(c + 1);
        if (caption.tokens.empty()) {
          findings.Error(text_path, which + " has no word/POS tokens");
          captions_ok = false;
        }
        for (const motion::CaptionToken& token : caption.tokens) {
          if (!IsUpperCaseTag(token.pos)) {
            findings.Error(text_path, which + ": token '" + token.word + "/" + token.pos +
                                          "' has no upper-case part-of-speech tag (NOUN, VERB, ...)");
            captions_ok = false;
            break;
          }
        }
        if (features_ok && !caption.WholeClip()) {
          const auto [begin, end] = motion::CaptionFrameRange(caption, static_cast<int>(features.rows()), skeleton.fps);
          if (begin >= end) {
            findings.Error(text_path, which + ": crop " + std::to_string(caption.start_s) + "-" +
                                          std::to_string(caption.end_s) + " s lies outside the " +
                                          std::to_string(features.rows() / skeleton.fps) + " s clip");
            captions_ok = false;
          }
        }
      }
    } catch (const InputError& e) {
      findings.errors.push_back(e.what());
    }
  }
  if (features_ok && joints_ok && captions_ok) ++counts.complete;
}

// Split files: present (train, val, test), valid ids, no duplicates, every id a clip, train / val
// / test disjoint, train_val = train + val when present.
std::map<std::string, std::vector<std::string>> CheckSplits(const fs::path& root, const std::set<std::string>& clips,
                                                            Findings& findings) {
  std::map<std::string, std::vector<std::string>> splits;
  for (const std::string& name : motion::SplitNames()) {
    const fs::path path = root / (name + ".txt");
    if (!fs::is_regular_file(path)) {
      if (name == "train" || name == "val" || name == "test") findings.Error(path.string(), "missing split file");
      continue;
    }
    std::vector<std::string> ids;
    try {
      ids = motion::ReadSplitFile(path.string());
    } catch (const InputError& e) {
      findings.errors.push_back(e.what());
      continue;
    }
    std::set<std::string> seen;
    std::vector<std::string> duplicates, unknown;
    for (const std::string& id : ids) {
      if (!seen.insert(id).second) duplicates.push_back(id);
      if (!clips.count(id)) unknown.push_back(id);
    }
    if (!duplicates.empty())
      findings.Error(path.string(), std::to_string(duplicates.size()) + " duplicate ids (" + FirstFew(duplicates) + ")");
    if (!unknown.empty())
      findings.Error(path.string(), std::to_string(unknown.size()) + " of " + std::to_string(ids.size()) +
                                        " ids have no clip in new_joint_vecs/ or new_joints/ (" + FirstFew(unknown) + ")");
    splits[name] = std::move(ids);
  }
  const std::vector<std::string> parts = {"train", "val", "test"};
  for (std::size_t a = 0; a < parts.size(); ++a)
    for (std::size_t b = a + 1; b < parts.size(); ++b) {
      if (!splits.count(parts[a]) || !splits.count(parts[b])) continue;
      const std::set<std::string> first(splits[parts[a]].begin(), splits[parts[a]].end());
      std::vector<std::string> both;
      for (const std::string& id : splits[parts[b]])
        if (first.count(id)) both.push_back(id);
      if (!both.empty())
        findings.Error((root / (parts[b] + ".txt")).string(), std::to_string(both.size()) + " ids are also in " +
                                                                  parts[a] + ".txt (" + FirstFew(both) + ")");
    }
  if (splits.count("train_val") && splits.count("train") && splits.count("val")) {
    std::set<std::string> expected(splits["train"].begin(), splits["train"].end());
    expected.insert(splits["val"].begin(), splits["val"].end());
    if (std::set<std::string>(splits["train_val"].begin(), splits["train_val"].end()) != expected)
      findings.Error((root / "train_val.txt").string(), "is not train.txt + val.txt");
  }
  std::vector<std::string> unassigned;
  if (splits.count("train") || splits.count("val") || splits.count("test")) {
    std::set<std::string> assigned;
    for (const std::string& part : parts)
      if (splits.count(part)) assigned.insert(splits[part].begin(), splits[part].end());
    for (const std::string& id : clips)
      if (!assigned.count(id)) unassigned.push_back(id);
  }
  if (!unassigned.empty())
    findings.Warning(root.string(), std::to_string(unassigned.size()) + " clips are in none of train/val/test (" +
                                        FirstFew(unassigned) + ")");
  return splits;
}

void CheckStatistics(const fs::path& root, const motion::SkeletonSpec& skeleton, Findings& findings) {
  for (const char* stat : {"Mean", "Std"}) {
    const fs::path path = root / (std::string(stat) + ".npy");
    if (!fs::is_regular_file(path)) {
      findings.Warning(path.string(), "missing (features cannot be normalised)");
      continue;
    }
    try {
      const motion::NpyArray array = motion::ReadNpy(path.string());
      if (array.shape != std::vector<std::int64_t>{skeleton.FeatureDim()}) {
        findings.Error(path.string(), "expected shape (" + std::to_string(skeleton.FeatureDim()) + ",)");
        continue;
      }
      const Eigen::VectorXd values = motion::MatrixFromNpy(array, path.string()).row(0).transpose();
      if (!values.allFinite()) findings.Error(path.string(), "non-finite value");
      else if (std::string(stat) == "Std" && (values.array() <= 0.0).any())
        findings.Error(path.string(), std::to_string((values.array() <= 0.0).count()) + " columns are <= 0");
    } catch (const InputError& e) {
      findings.errors.push_back(e.what());
    }
  }
}

void PrintFindings(const char* kind, const std::vector<std::string>& lines, int max_lines) {
  if (lines.empty()) return;
  std::printf("%s (%zu):\n", kind, lines.size());
  for (std::size_t i = 0; i < lines.size() && static_cast<int>(i) < max_lines; ++i) std::printf("  %s\n", lines[i].c_str());
  if (static_cast<int>(lines.size()) > max_lines) std::printf("  ... and %zu more\n", lines.size() - max_lines);
}

// Unreadable input (no directory, no new_joint_vecs/ or new_joints/, an unlistable folder) is an
// InputError (exit 2); every problem inside the dataset is reported and gives exit 1.
void RunMotionCheck(const CheckArgs& args) {
  if (args.max_errors < 0) ThrowInputError("--max-errors", 0, "expected a count >= 0");
  const fs::path root(args.dir);
  if (!fs::is_directory(root)) ThrowInputError(args.dir, 0, "expected a dataset directory");
  const bool have_features = fs::is_directory(root / "new_joint_vecs"), have_joints = fs::is_directory(root / "new_joints");
  if (!have_features && !have_joints)
    ThrowInputError(args.dir, 0, "expected new_joint_vecs/ or new_joints/ in a HumanML3D-layout directory");
  const bool have_texts = fs::is_directory(root / "texts");
  const std::set<std::string> feature_ids = FileStems(root / "new_joint_vecs", ".npy");
  const std::set<std::string> joint_ids = FileStems(root / "new_joints", ".npy");
  const std::set<std::string> text_ids = FileStems(root / "texts", ".txt");
  const motion::SkeletonSpec& skeleton = ChooseSkeleton(args.skeleton, root, feature_ids, joint_ids);
  const double joint_tolerance = args.joint_tolerance_m * (skeleton.length_unit == "mm" ? 1000.0 : 1.0);

  Findings findings;
  if (!have_features) findings.Error((root / "new_joint_vecs").string(), "missing directory");
  if (!have_joints) findings.Error((root / "new_joints").string(), "missing directory");
  if (!have_texts) findings.Error((root / "texts").string(), "missing directory (no captions)");

  std::set<std::string> clip_ids = feature_ids;  // a clip: an id with motion (features or joints)
  clip_ids.insert(joint_ids.begin(), joint_ids.end());
  std::set<std::string> all_ids = clip_ids;
  all_ids.insert(text_ids.begin(), text_ids.end());

  ClipCounts counts;
  ProgressPrinter progress("check", "clips");
  int done = 0;
  const int total = static_cast<int>(all_ids.size());
  progress("clips", 0, total);
  for (const std::string& id : all_ids) {
    CheckClip(id, root, skeleton, have_texts, feature_ids, joint_ids, text_ids, joint_tolerance, findings, counts);
    progress("clips", ++done, total);
  }
  const auto splits = CheckSplits(root, clip_ids, findings);
  CheckStatistics(root, skeleton, findings);
  if (counts.outside_length > 0)
    findings.Warning(root.string(), std::to_string(counts.outside_length) +
                                        " clips are shorter than " + (skeleton.name == "kit" ? "24" : "40") +
                                        " or longer than 199 frames (the reference loaders drop them)");

  std::printf("%s: %s skeleton (%d-d features, %d joints, %.4g fps)\n", args.dir.c_str(), skeleton.name.c_str(),
              skeleton.FeatureDim(), skeleton.num_joints, skeleton.fps);
  std::printf("clips: %d (%d complete: features, joints and captions), %lld feature rows (%.1f min), %d captions\n",
              counts.clips, counts.complete, counts.feature_rows, counts.feature_rows / skeleton.fps / 60.0,
              counts.captions);
  std::string split_line;
  for (const std::string& name : motion::SplitNames())
    if (const auto it = splits.find(name); it != splits.end())
      split_line += (split_line.empty() ? "" : ", ") + name + " " + std::to_string(it->second.size());
  std::printf("splits: %s\n", split_line.empty() ? "none" : split_line.c_str());
  PrintFindings("errors", findings.errors, args.max_errors);
  PrintFindings("warnings", findings.warnings, args.max_errors);
  std::printf("check: %zu error%s, %zu warning%s -> %s\n", findings.errors.size(), findings.errors.size() == 1 ? "" : "s",
              findings.warnings.size(), findings.warnings.size() == 1 ? "" : "s", findings.errors.empty() ? "OK" : "FAIL");
  if (!findings.errors.empty()) SetExitCode(1);
}

struct PolicySplitArgs {
  std::string dataset, output;
  std::uint64_t seed = 0;
  double test_fraction = 0.2;
  bool every_take = false;
};

void RunPolicySplit(const PolicySplitArgs& args) {
  if (!(args.test_fraction > 0.0 && args.test_fraction < 1.0)) ThrowInputError("--test-fraction", 0, "expected a fraction in (0, 1)");
  motion::LoadOptions load;
  load.features = false;
  const motion::Dataset dataset = motion::LoadHumanML3D(args.dataset, load);
  motion::PolicySplitOptions options;
  options.seed = args.seed;
  options.test_fraction = args.test_fraction;
  options.index_zero_only = !args.every_take;
  const motion::PolicySplit split = motion::MakePolicySplit(dataset, options);
  std::filesystem::create_directories(args.output);
  auto lines = [](const std::vector<std::string>& ids) {
    std::string text;
    for (const std::string& id : ids) text += id + "\n";
    return text;
  };
  std::string excluded;
  std::map<std::string, int> reasons;
  for (const auto& [id, reason] : split.excluded) {
    excluded += id + " " + reason + "\n";
    ++reasons[reason];
  }
  WriteFileAtomically(args.output + "/policy_train.txt", lines(split.train));
  WriteFileAtomically(args.output + "/policy_test.txt", lines(split.test));
  WriteFileAtomically(args.output + "/policy_excluded.txt", excluded);
  std::printf("policy-split: %zu train, %zu test, %zu excluded -> %s/policy_{train,test,excluded}.txt\n", split.train.size(),
              split.test.size(), split.excluded.size(), args.output.c_str());
  for (const auto& [reason, count] : reasons) std::printf("  excluded: %d %s\n", count, reason.c_str());
}

struct ImportCsvArgs {
  std::string input, output, model;
  double fps = 30.0;
  bool overwrite = false;
};

void RunImportG1Csv(const ImportCsvArgs& args) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  if (fs::is_directory(args.input)) {
    for (const auto& e : fs::recursive_directory_iterator(args.input))
      if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
  } else if (fs::is_regular_file(args.input)) {
    files.push_back(args.input);
  }
  if (files.empty()) throw InputError(args.input + ": no .csv files");
  if (fs::exists(args.output) && !args.overwrite) throw InputError(args.output + ": exists (pass --overwrite to replace it)");
  const sim::RobotModel model = sim::LoadMjcf(args.model.empty() ? FindProjectFile("data/robots/g1/g1_29dof.xml") : args.model);
  // Everything is read before anything is written, then written into a staging folder renamed
  // into place: a bad file leaves no half-written output.
  std::vector<sim::ReferenceClip> clips;
  for (size_t i = 0; i < files.size(); ++i) {
    clips.push_back(retarget::ImportG1Csv(files[i], args.fps, model));
    std::fprintf(stderr, "import-g1-csv: %zu/%zu %s\n", i + 1, files.size(), files[i].c_str());
  }
  const std::string staging = args.output + ".staging";
  fs::remove_all(staging);
  fs::create_directories(staging + "/motions");
  double seconds = 0.0, peak = 0.0;
  for (const sim::ReferenceClip& clip : clips) {
    retarget::WriteReferenceClipNpz(staging + "/motions/" + clip.name + ".npz", clip);
    seconds += clip.duration();
    peak = std::max(peak, sim::PeakJointSpeed(clip).speed);
  }
  fs::remove_all(args.output);
  fs::rename(staging, args.output);
  std::printf("import-g1-csv: %zu clips, %.1f s at 50 fps, peak joint speed %.1f rad/s -> %s/motions\n", clips.size(), seconds, peak,
              args.output.c_str());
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
  import_bvh->add_option("--styled-captions", import_args->styled_captions,
                         "how many of a clip's 3 captions name its style (when the label has one other than normal)")
      ->capture_default_str();
  import_bvh->add_flag("--overwrite", import_args->overwrite, "replace an existing output directory");
  import_bvh->callback([import_args] { RunImportBvh(*import_args); });

  auto split_args = std::make_shared<PolicySplitArgs>();
  auto* policy_split = motion->add_subcommand("policy-split", "the tracker's train/test clip split of a dataset");
  policy_split->add_option("dataset", split_args->dataset, "HumanML3D-layout dataset directory")->required();
  policy_split->add_option("--out", split_args->output, "folder for policy_train.txt, policy_test.txt, policy_excluded.txt")->required();
  policy_split->add_option("--seed", split_args->seed, "seed of the per-category draw")->capture_default_str();
  policy_split->add_option("--test-fraction", split_args->test_fraction, "share of each category held out")->capture_default_str();
  policy_split->add_flag("--every-take", split_args->every_take,
                         "keep every numbered clip of a motion (the suffix counts takes, as in Bandai-2), not only index 0");
  policy_split->callback([split_args] { RunPolicySplit(*split_args); });

  auto csv_args = std::make_shared<ImportCsvArgs>();
  auto* import_csv = motion->add_subcommand("import-g1-csv", "Unitree G1 retargeting CSVs -> motion .npz reference clips (50 fps)");
  import_csv->add_option("input", csv_args->input, "a .csv file or a folder of them (searched recursively)")->required();
  import_csv->add_option("--fps", csv_args->fps, "the files' frame rate (Unitree's LAFAN1 retargets: 30)")->capture_default_str();
  import_csv->add_option("--out", csv_args->output, "output folder (clips in OUT/motions)")->required();
  import_csv->add_option("--model", csv_args->model, "robot MJCF (default: the project's G1)");
  import_csv->add_flag("--overwrite", csv_args->overwrite, "replace an existing output folder");
  import_csv->callback([csv_args] { RunImportG1Csv(*csv_args); });

  auto check_args = std::make_shared<CheckArgs>();
  auto* check = motion->add_subcommand("check", "validate a HumanML3D-layout dataset directory (exit 1 on problems)");
  check->add_option("dir", check_args->dir, "dataset directory")->required();
  check->add_option("--skeleton", check_args->skeleton, "auto|humanml3d|kit (auto: from the files' shapes)")
      ->capture_default_str();
  check->add_option("--joint-tolerance", check_args->joint_tolerance_m,
                    "largest difference between new_joints and the joints recovered from the features, m")
      ->capture_default_str();
  check->add_option("--max-errors", check_args->max_errors, "errors (and warnings) listed; the count is always shown")
      ->capture_default_str();
  check->callback([check_args] { RunMotionCheck(*check_args); });

  auto* corpus = app.add_subcommand("corpus", "the embedded synthetic text-motion corpus");
  corpus->require_subcommand(1);
  auto corpus_args = std::make_shared<CorpusArgs>();
  auto* make = corpus->add_subcommand("make", "generate the corpus in HumanML3D layout");
  make->add_option("--clips", corpus_args->clips, "number of clips")->capture_default_str();
  make->add_option("--seed", corpus_args->seed, "seed (same seed -> identical files)")->capture_default_str();
  make->add_option("--realism", corpus_args->realism,
                   "how far bodies and motions vary from the clean defaults (0 = HumanML3D proportions, still poses; "
                   "above 1 also the stance, arm carriage and gaits cut mid-stride; above 2 also acted styles named in the "
                   "captions; 4: level 3 with plain hanging arms kept)")
      ->capture_default_str();
  make->add_option("--threads", corpus_args->threads, "generation threads (output does not depend on it)")
      ->capture_default_str();
  make->add_option("--out", corpus_args->output, "output dataset directory (must not exist)")->required();
  make->add_flag("--overwrite", corpus_args->overwrite, "replace an existing output directory");
  make->callback([corpus_args] { RunCorpusMake(*corpus_args); });
}

}  // namespace

const CommandRegistrar kRegisterMotion("motion", &AddMotionCommands);

}  // namespace rfb::cli
