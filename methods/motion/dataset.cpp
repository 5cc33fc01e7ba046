#include "methods/motion/dataset.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/random.h"

namespace rfb::motion {

namespace fs = std::filesystem;

namespace {

const char* const kSplitNames[] = {"train", "val", "test", "train_val", "all"};
constexpr const char* kCategoriesFile = "categories.txt";

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

std::vector<std::string_view> SplitOn(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = s.find(sep, start);
    if (at == std::string_view::npos) {
      parts.push_back(s.substr(start));
      return parts;
    }
    parts.push_back(s.substr(start, at - start));
    start = at + 1;
  }
}

// A time in seconds: a decimal number, or "nan" (read as 0, as HumanML3D's loader does).
double ParseSeconds(std::string_view field, const std::string& name, int line) {
  field = Trim(field);
  std::string lower(field);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == "nan") return 0.0;
  double value = 0.0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (field.empty() || error != std::errc() || end != field.data() + field.size() || !std::isfinite(value) || value < 0)
    ThrowInputError(name, line, "expected a time in seconds >= 0, got '" + std::string(field) + "'");
  return value;
}

std::string FormatSeconds(double seconds) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), seconds);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";  // HumanML3D writes 0.0
  return text;
}

bool ValidId(const std::string& id) {
  if (id.empty() || id == "." || id == "..") return false;
  return std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-' || c == '.'; });
}

std::vector<std::string> ReadIdList(const std::string& path) {
  std::vector<std::string> ids;
  const std::string text = ReadFileToString(path);
  int line_number = 0;
  for (std::string_view line : SplitLines(text)) {
    ++line_number;
    line = Trim(line);
    if (line.empty()) continue;
    if (!ValidId(std::string(line))) ThrowInputError(path, line_number, "expected a clip id, got '" + std::string(line) + "'");
    ids.emplace_back(line);
  }
  return ids;
}

std::map<std::string, std::string> ReadCategories(const std::string& path) {
  std::map<std::string, std::string> categories;
  const std::string text = ReadFileToString(path);
  int line_number = 0;
  for (std::string_view line : SplitLines(text)) {
    ++line_number;
    line = Trim(line);
    if (line.empty()) continue;
    const std::size_t space = line.find_first_of(" \t");
    if (space == std::string_view::npos) ThrowInputError(path, line_number, "expected '<id> <category>'");
    const std::string id(line.substr(0, space));
    const std::string category(Trim(line.substr(space + 1)));
    if (!ValidId(id) || category.empty() || category.find_first_of(" \t") != std::string::npos)
      ThrowInputError(path, line_number, "expected '<id> <category>' with no spaces in either");
    categories[id] = category;
  }
  return categories;
}

Features LoadFeatures(const std::string& path, const SkeletonSpec& skeleton) {
  const NpyArray array = ReadNpy(path);
  if (array.shape.size() != 2)
    ThrowInputError(path, 0, "expected a 2-d feature array (frames x " + std::to_string(skeleton.FeatureDim()) + "), got " +
                                 std::to_string(array.shape.size()) + " dimensions");
  if (array.shape[1] != skeleton.FeatureDim())
    ThrowInputError(path, 0, "feature width " + std::to_string(array.shape[1]) + ", expected " + std::to_string(skeleton.FeatureDim()) +
                                 " (" + skeleton.name + ")");
  Features features = MatrixFromNpy(array, path);
  if (!features.allFinite()) ThrowInputError(path, 0, "non-finite feature value");
  return features;
}

JointPositions LoadJoints(const std::string& path, const SkeletonSpec& skeleton) {
  const NpyArray array = ReadNpy(path);
  const int J = skeleton.num_joints;
  const bool three_d = array.shape.size() == 3 && array.shape[1] == J && array.shape[2] == 3;
  const bool two_d = array.shape.size() == 2 && array.shape[1] == 3 * J;
  if (!three_d && !two_d)
    ThrowInputError(path, 0, "expected joints of shape (frames, " + std::to_string(J) + ", 3)");
  JointPositions joints = MatrixFromNpy(array, path);
  if (!joints.allFinite()) ThrowInputError(path, 0, "non-finite joint position");
  return joints;
}

std::vector<std::string> ListIds(const fs::path& folder) {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".npy") continue;
    ids.push_back(entry.path().stem().string());
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

// Lowercase whole words of a caption.
std::set<std::string> CaptionWords(const Caption& caption) {
  std::set<std::string> words;
  std::string word;
  for (char c : caption.text + " ") {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      word += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!word.empty()) {
      words.insert(word);
      word.clear();
    }
  }
  for (const auto& token : caption.tokens) {
    std::string lower = token.word;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    words.insert(lower);
  }
  return words;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = fraction * (values.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(position));
  const std::size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (position - low) * (values[high] - values[low]);
}


// "<name>_<digits>" -> (name, index); anything else -> (id, 0).
std::pair<std::string, long> MotionNameAndIndex(const std::string& id) {
  const std::size_t underscore = id.rfind('_');
  if (underscore == std::string::npos || underscore == 0 || underscore + 1 == id.size()) return {id, 0};
  const std::string suffix = id.substr(underscore + 1);
  if (!std::all_of(suffix.begin(), suffix.end(), [](unsigned char c) { return std::isdigit(c); }) || suffix.size() > 9)
    return {id, 0};
  return {id.substr(0, underscore), std::stol(suffix)};
}

}  // namespace

// --- Captions ------------------------------------------------------------------------------

std::vector<Caption> ParseCaptions(std::string_view text, const std::string& name) {
  std::vector<Caption> captions;
  int line_number = 0;
  for (std::string_view line : SplitLines(text)) {
    ++line_number;
    line = Trim(line);
    if (line.empty()) continue;
    const std::vector<std::string_view> fields = SplitOn(line, '#');
    if (fields.size() != 4)
      ThrowInputError(name, line_number, "expected 'caption#word/POS word/POS ...#start#end' (4 fields separated by '#'), got " +
                                             std::to_string(fields.size()) + " field" + (fields.size() == 1 ? "" : "s"));
    Caption caption;
    caption.text = std::string(Trim(fields[0]));
    if (caption.text.empty()) ThrowInputError(name, line_number, "empty caption");
    std::istringstream tokens{std::string(fields[1])};
    std::string token;
    while (tokens >> token) {
      const std::size_t slash = token.rfind('/');
      if (slash == std::string::npos || slash == 0 || slash + 1 == token.size())
        ThrowInputError(name, line_number, "expected a word/POS token, got '" + token + "'");
      caption.tokens.push_back({token.substr(0, slash), token.substr(slash + 1)});
    }
    caption.start_s = ParseSeconds(fields[2], name, line_number);
    caption.end_s = ParseSeconds(fields[3], name, line_number);
    if (!caption.WholeClip() && caption.end_s <= caption.start_s)
      ThrowInputError(name, line_number, "crop end " + std::string(Trim(fields[3])) + " s is not after its start " +
                                             std::string(Trim(fields[2])) + " s");
    captions.push_back(std::move(caption));
  }
  return captions;
}

std::string FormatCaptionLine(const Caption& caption) {
  if (caption.text.empty() || caption.text.find_first_of("#\n\r") != std::string::npos)
    throw std::invalid_argument("caption text must be non-empty without '#' or newlines: '" + caption.text + "'");
  std::string line = caption.text + "#";
  for (std::size_t i = 0; i < caption.tokens.size(); ++i) {
    const CaptionToken& t = caption.tokens[i];
    if (t.word.empty() || t.pos.empty() || (t.word + t.pos).find_first_of("# \t\n\r") != std::string::npos ||
        t.pos.find('/') != std::string::npos)
      throw std::invalid_argument("bad caption token '" + t.word + "/" + t.pos + "'");
    line += (i ? " " : "") + t.word + "/" + t.pos;
  }
  if (!(caption.start_s >= 0) || !(caption.end_s >= 0) || (!caption.WholeClip() && caption.end_s <= caption.start_s))
    throw std::invalid_argument("bad caption crop " + std::to_string(caption.start_s) + " .. " + std::to_string(caption.end_s));
  return line + "#" + FormatSeconds(caption.start_s) + "#" + FormatSeconds(caption.end_s);
}

std::pair<int, int> CaptionFrameRange(const Caption& caption, int frames, double fps) {
  if (caption.WholeClip()) return {0, frames};
  const int begin = std::clamp(static_cast<int>(caption.start_s * fps), 0, frames);
  const int end = std::clamp(static_cast<int>(caption.end_s * fps), begin, frames);
  return {begin, end};
}

MotionClip CropToCaption(const MotionClip& clip, const Caption& caption, double fps) {
  const int frames = static_cast<int>(clip.features.rows() > 0 ? clip.features.rows() : clip.joints.rows());
  const auto [begin, end] = CaptionFrameRange(caption, frames, fps);
  MotionClip out;
  out.id = clip.id;
  out.category = clip.category;
  out.captions = {caption};
  if (clip.features.rows() > 0) out.features = clip.features.middleRows(begin, end - begin);
  if (clip.joints.rows() > 0) out.joints = clip.joints.middleRows(begin, std::min<int>(end, clip.joints.rows()) - begin);
  return out;
}

// --- Loading -------------------------------------------------------------------------------

const MotionClip* Dataset::Find(const std::string& id) const {
  const auto it = std::lower_bound(clips.begin(), clips.end(), id, [](const MotionClip& c, const std::string& k) { return c.id < k; });
  return it != clips.end() && it->id == id ? &*it : nullptr;
}

Dataset LoadDataset(const std::string& dir, const SkeletonSpec& skeleton, const LoadOptions& options) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) ThrowInputError(dir, 0, "expected a dataset directory");
  const fs::path features_dir = root / "new_joint_vecs", joints_dir = root / "new_joints", texts_dir = root / "texts";
  const bool have_features = fs::is_directory(features_dir), have_joints = fs::is_directory(joints_dir);
  if (!have_features && !have_joints) ThrowInputError(dir, 0, "expected new_joint_vecs/ or new_joints/ in a HumanML3D-layout directory");

  Dataset dataset;
  dataset.root = dir;
  dataset.skeleton = &skeleton;
  for (const char* split : kSplitNames) {
    const fs::path path = root / (std::string(split) + ".txt");
    if (fs::is_regular_file(path)) dataset.splits[split] = ReadIdList(path.string());
  }
  std::map<std::string, std::string> categories;
  if (fs::is_regular_file(root / kCategoriesFile)) categories = ReadCategories((root / kCategoriesFile).string());
  for (const char* stat : {"Mean", "Std"}) {
    const fs::path path = root / (std::string(stat) + ".npy");
    if (!fs::is_regular_file(path)) continue;
    const NpyArray array = ReadNpy(path.string());
    if (array.shape != std::vector<std::int64_t>{skeleton.FeatureDim()})
      ThrowInputError(path.string(), 0, "expected shape (" + std::to_string(skeleton.FeatureDim()) + ",)");
    Eigen::VectorXd values = MatrixFromNpy(array, path.string()).row(0).transpose();
    (std::string(stat) == "Mean" ? dataset.mean : dataset.std) = values;
  }

  std::vector<std::string> ids = options.ids;
  if (ids.empty()) ids = ListIds(have_features ? features_dir : joints_dir);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  for (const std::string& id : ids) {
    MotionClip clip;
    clip.id = id;
    const fs::path features_path = features_dir / (id + ".npy"), joints_path = joints_dir / (id + ".npy");
    if (options.features && have_features) clip.features = LoadFeatures(features_path.string(), skeleton);
    if (options.joints && have_joints && fs::exists(joints_path)) clip.joints = LoadJoints(joints_path.string(), skeleton);
    if (clip.features.rows() > 0 && clip.joints.rows() > 0 && clip.features.rows() != clip.joints.rows())
      ThrowInputError(joints_path.string(), 0, std::to_string(clip.joints.rows()) + " frames, but " + features_path.string() + " has " +
                                                   std::to_string(clip.features.rows()) + " feature rows");
    const fs::path text_path = texts_dir / (id + ".txt");
    if (options.captions && fs::is_regular_file(text_path))
      clip.captions = ParseCaptions(ReadFileToString(text_path.string()), text_path.string());
    if (const auto it = categories.find(id); it != categories.end()) clip.category = it->second;
    dataset.clips.push_back(std::move(clip));
  }
  return dataset;
}

Features LoadFeatureFile(const std::string& path, const SkeletonSpec& skeleton) { return LoadFeatures(path, skeleton); }
JointPositions LoadJointFile(const std::string& path, const SkeletonSpec& skeleton) { return LoadJoints(path, skeleton); }
std::vector<std::string> ReadSplitFile(const std::string& path) { return ReadIdList(path); }
const std::vector<std::string>& SplitNames() {
  static const std::vector<std::string> names(std::begin(kSplitNames), std::end(kSplitNames));
  return names;
}

Dataset LoadHumanML3D(const std::string& dir, const LoadOptions& options) { return LoadDataset(dir, HumanML3DSkeleton(), options); }
Dataset LoadKitML(const std::string& dir, const LoadOptions& options) { return LoadDataset(dir, KitSkeleton(), options); }

// --- Writing -------------------------------------------------------------------------------

namespace {

// Per-column mean and sum of squared deviations over feature rows, merged clip by clip (Chan et
// al.'s pairwise update), so that a dataset's statistics need one clip in memory at a time.
class FeatureStats {
 public:
  explicit FeatureStats(int dim) : mean_(Eigen::VectorXd::Zero(dim)), m2_(Eigen::VectorXd::Zero(dim)) {}

  void Add(const Features& f) {
    if (f.cols() != mean_.size()) throw std::invalid_argument("FeatureMeanStd: feature width mismatch");
    if (f.rows() == 0) return;
    const double n_b = static_cast<double>(f.rows());
    const Eigen::VectorXd mean_b = f.colwise().mean().transpose();
    const Eigen::VectorXd m2_b = (f.rowwise() - mean_b.transpose()).array().square().colwise().sum().matrix().transpose();
    const double n = rows_ + n_b;
    const Eigen::VectorXd delta = mean_b - mean_;
    mean_ += delta * (n_b / n);
    m2_ += m2_b + delta.cwiseProduct(delta) * (rows_ * n_b / n);
    rows_ = n;
  }

  // Mean and population std (numpy's default), the std averaged per block as HumanML3D does.
  std::pair<Eigen::VectorXd, Eigen::VectorXd> Finish(int num_joints) const {
    if (rows_ == 0) throw std::invalid_argument("FeatureMeanStd: no feature rows");
    const FeatureLayout layout = LayoutFor(num_joints);
    Eigen::VectorXd deviation = (m2_ / rows_).cwiseSqrt();
    const std::pair<int, int> blocks[] = {{0, 1}, {1, 3}, {3, 4}, {layout.ric_begin, layout.ric_end}, {layout.rot_begin, layout.rot_end},
                                          {layout.vel_begin, layout.vel_end}, {layout.contact_begin, layout.contact_end}};
    for (const auto& [begin, end] : blocks) {
      double average = deviation.segment(begin, end - begin).mean();
      if (average == 0.0) average = 1.0;  // a constant block: avoid dividing by zero downstream
      deviation.segment(begin, end - begin).setConstant(average);
    }
    return {mean_, deviation};
  }

 private:
  Eigen::VectorXd mean_, m2_;
  double rows_ = 0.0;
};

}  // namespace

std::pair<Eigen::VectorXd, Eigen::VectorXd> FeatureMeanStd(const std::vector<const Features*>& features, int num_joints) {
  FeatureStats stats(LayoutFor(num_joints).dim);
  for (const Features* f : features) stats.Add(*f);
  return stats.Finish(num_joints);
}

namespace {

void CheckClips(const std::vector<ClipToWrite>& clips, const DatasetSplits& splits) {
  std::set<std::string> ids;
  for (const ClipToWrite& clip : clips) {
    if (!ValidId(clip.id)) ThrowInputError("clip '" + clip.id + "'", 0, "ids use letters, digits, '_', '-' and '.' only");
    if (!ids.insert(clip.id).second) ThrowInputError("clip " + clip.id, 0, "duplicate id");
    if (clip.captions.empty()) ThrowInputError("clip " + clip.id, 0, "expected at least one caption");
    if (!clip.category.empty() && clip.category.find_first_of(" \t\n\r") != std::string::npos)
      ThrowInputError("clip " + clip.id, 0, "category '" + clip.category + "' has whitespace");
    for (const Caption& caption : clip.captions) {
      try {
        FormatCaptionLine(caption);
      } catch (const std::invalid_argument& e) {
        ThrowInputError("clip " + clip.id, 0, e.what());
      }
    }
  }
  std::set<std::string> assigned;
  for (const auto* split : {&splits.train, &splits.val, &splits.test})
    for (const std::string& id : *split) {
      if (!ids.count(id)) ThrowInputError("splits", 0, "id " + id + " is not a clip");
      if (!assigned.insert(id).second) ThrowInputError("splits", 0, "id " + id + " is in more than one split");
    }
  if (splits.train.empty()) ThrowInputError("splits", 0, "the train split is empty (Mean/Std are computed from it)");
}

std::string IdLines(std::vector<std::string> ids) {
  std::string text;
  for (const std::string& id : ids) text += id + "\n";
  return text;
}

}  // namespace

WriteSummary WriteHumanML3DDataset(const std::string& dir, const std::vector<ClipToWrite>& clips, const DatasetSplits& splits,
                                   const WriteOptions& options) {
  CheckClips(clips, splits);
  fs::path target = fs::absolute(fs::path(dir)).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // "out/" -> "out"
  if (fs::exists(target) && !options.overwrite) ThrowInputError(dir, 0, "already exists (expected a new directory, or overwrite)");
  const fs::path staging = target.string() + ".tmp." + std::to_string(::getpid());
  const SkeletonSpec& skeleton = options.features.skeleton ? *options.features.skeleton : HumanML3DSkeleton();
  const int J = skeleton.num_joints;

  WriteSummary summary;
  try {
    fs::remove_all(staging);
    for (const char* sub : {"new_joint_vecs", "new_joints", "texts"}) fs::create_directories(staging / sub);
    const std::set<std::string> train(splits.train.begin(), splits.train.end());
    FeatureStats train_stats(skeleton.FeatureDim());
    for (const ClipToWrite& clip : clips) {
      Features features;
      try {
        features = FeaturesFromJoints(clip.joints, options.features);
      } catch (const InputError& e) {
        ThrowInputError("clip " + clip.id, 0, e.what());
      }
      // Store what a reader gets back (float32 rounding), and recover the joints from that.
      const NpyArray feature_array = NpyFromMatrix(features, options.dtype);
      const Features stored = MatrixFromNpy(feature_array);
      const JointPositions recovered = JointsFromFeatures(stored);
      WriteNpy((staging / "new_joint_vecs" / (clip.id + ".npy")).string(), feature_array);
      WriteNpy((staging / "new_joints" / (clip.id + ".npy")).string(), NpyFromMatrix(recovered, options.dtype, {recovered.rows(), J, 3}));
      std::string text;
      for (const Caption& caption : clip.captions) text += FormatCaptionLine(caption) + "\n";
      WriteFileAtomically((staging / "texts" / (clip.id + ".txt")).string(), text);
      summary.feature_rows += stored.rows();
      if (train.count(clip.id)) train_stats.Add(stored);
      if (options.progress) options.progress(static_cast<int>(&clip - clips.data()) + 1, static_cast<int>(clips.size()));
    }
    summary.clips = static_cast<int>(clips.size());

    std::vector<std::string> all;
    for (const ClipToWrite& clip : clips) all.push_back(clip.id);
    std::sort(all.begin(), all.end());
    std::vector<std::string> train_val = splits.train;
    train_val.insert(train_val.end(), splits.val.begin(), splits.val.end());
    WriteFileAtomically((staging / "train.txt").string(), IdLines(splits.train));
    WriteFileAtomically((staging / "val.txt").string(), IdLines(splits.val));
    WriteFileAtomically((staging / "test.txt").string(), IdLines(splits.test));
    WriteFileAtomically((staging / "train_val.txt").string(), IdLines(train_val));
    WriteFileAtomically((staging / "all.txt").string(), IdLines(all));

    const auto [train_mean, train_std] = train_stats.Finish(J);
    WriteNpy((staging / "Mean.npy").string(), NpyFromVector(train_mean, options.dtype));
    WriteNpy((staging / "Std.npy").string(), NpyFromVector(train_std, options.dtype));

    std::map<std::string, std::string> category_by_id;
    for (const ClipToWrite& clip : clips)
      if (!clip.category.empty()) category_by_id[clip.id] = clip.category;
    std::string categories;
    for (const auto& [id, category] : category_by_id) categories += id + " " + category + "\n";
    if (!category_by_id.empty()) WriteFileAtomically((staging / kCategoriesFile).string(), categories);

    // Into place: move an existing directory aside first, so that `dir` is never half-written.
    if (fs::exists(target)) {
      const fs::path old = target.string() + ".old." + std::to_string(::getpid());
      fs::rename(target, old);
      fs::rename(staging, target);
      fs::remove_all(old);
    } else {
      if (target.has_parent_path()) fs::create_directories(target.parent_path());
      fs::rename(staging, target);
    }
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
    throw;
  }
  return summary;
}

// --- Policy split --------------------------------------------------------------------------

std::string PolicyExclusionReason(const MotionClip& clip, const SkeletonSpec& skeleton, const PolicySplitOptions& options) {
  const std::set<std::string> excluded(options.excluded_caption_words.begin(), options.excluded_caption_words.end());
  for (const Caption& caption : clip.captions)
    for (const std::string& word : CaptionWords(caption))
      if (excluded.count(word)) return "caption mentions '" + word + "' (object, terrain or non-grounded activity)";

  const JointPositions joints = clip.joints.rows() > 0 ? clip.joints : JointsFromFeatures(clip.features, clip.id);
  if (joints.rows() == 0) return "no frames";
  const double unit = skeleton.length_unit == "mm" ? 1000.0 : 1.0;
  const FeatureLayout layout = LayoutFor(skeleton.num_joints);
  const int feet[4] = {skeleton.left_foot_joints[0], skeleton.left_foot_joints[1], skeleton.right_foot_joints[0],
                       skeleton.right_foot_joints[1]};
  std::vector<double> contact_heights, root_heights;
  int airborne = 0;
  double travelled = 0.0;
  for (int t = 0; t < joints.rows(); ++t) {
    double lowest = joints(t, 1), lowest_foot = joints(t, 3 * feet[0] + 1);
    for (int j = 0; j < skeleton.num_joints; ++j) lowest = std::min(lowest, joints(t, 3 * j + 1));
    for (int foot : feet) lowest_foot = std::min(lowest_foot, joints(t, 3 * foot + 1));
    if (lowest > options.airborne_height_m * unit) ++airborne;
    root_heights.push_back(joints(t, 1));
    bool in_contact = false;
    if (clip.features.rows() > t)
      for (int k = 0; k < 4; ++k) in_contact = in_contact || clip.features(t, layout.contact_begin + k) > 0.5;
    if (in_contact) contact_heights.push_back(lowest_foot);
    if (t > 0) travelled += std::hypot(joints(t, 0) - joints(t - 1, 0), joints(t, 2) - joints(t - 1, 2));
  }
  char buffer[160];
  const double contact_p95 = Percentile(contact_heights, 0.95);
  if (!contact_heights.empty() && contact_p95 > options.max_contact_height_m * unit) {
    std::snprintf(buffer, sizeof(buffer), "not flat ground: feet in contact up to %.3f m above the floor (95th percentile)",
                  contact_p95 / unit);
    return buffer;
  }
  const double airborne_fraction = static_cast<double>(airborne) / joints.rows();
  if (airborne_fraction > options.max_airborne_fraction) {
    std::snprintf(buffer, sizeof(buffer), "not grounded: off the floor in %.0f%% of the frames", 100.0 * airborne_fraction);
    return buffer;
  }
  const double root_p5 = Percentile(root_heights, 0.05);
  if (root_p5 < options.min_root_height_m * unit) {
    std::snprintf(buffer, sizeof(buffer), "not upright: root height %.3f m (5th percentile)", root_p5 / unit);
    return buffer;
  }
  const double speed = joints.rows() > 1 ? travelled / unit / ((joints.rows() - 1) / skeleton.fps) : 0.0;
  if (speed > options.max_root_speed_m_s) {
    std::snprintf(buffer, sizeof(buffer), "too fast: mean root speed %.2f m/s", speed);
    return buffer;
  }
  return "";
}

PolicySplit MakePolicySplit(const Dataset& dataset, const PolicySplitOptions& options) {
  const SkeletonSpec& skeleton = dataset.skeleton ? *dataset.skeleton : HumanML3DSkeleton();
  std::set<std::string> ids;
  for (const MotionClip& clip : dataset.clips) ids.insert(clip.id);

  PolicySplit split;
  std::map<std::string, std::vector<std::string>> strata;  // category -> ids
  for (const MotionClip& clip : dataset.clips) {
    const auto [name, index] = MotionNameAndIndex(clip.id);
    if (index != 0 && options.index_zero_only) {
      split.excluded.emplace_back(clip.id, "not the index-0 clip of motion " + name);
      continue;
    }
    const bool mirrored = clip.id.size() > 1 && clip.id[0] == 'M' &&
                          (ids.count(clip.id.substr(1)) || std::isdigit(static_cast<unsigned char>(clip.id[1])));
    if (mirrored) {
      split.excluded.emplace_back(clip.id, "mirrored clip");
      continue;
    }
    const std::string reason = PolicyExclusionReason(clip, skeleton, options);
    if (!reason.empty()) {
      split.excluded.emplace_back(clip.id, reason);
      continue;
    }
    strata[clip.category].push_back(clip.id);
  }

  SplitMix64Stream rng(options.seed);  // fully specified: the splits are identical everywhere
  for (auto& [category, members] : strata) {  // std::map: categories in a fixed order
    std::sort(members.begin(), members.end());
    for (std::size_t i = members.size(); i > 1; --i) std::swap(members[i - 1], members[rng.Below(i)]);
    const std::size_t n_test = static_cast<std::size_t>(std::floor(options.test_fraction * members.size() + 0.5));
    split.test.insert(split.test.end(), members.begin(), members.begin() + n_test);
    split.train.insert(split.train.end(), members.begin() + n_test, members.end());
  }
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.test.begin(), split.test.end());
  std::sort(split.excluded.begin(), split.excluded.end());
  return split;
}

}  // namespace rfb::motion
