#include "methods/motion/bvh_import.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "methods/motion/bvh_rigs.h"
#include "methods/motion/corpus.h"
#include "methods/motion/corpus_captions.h"
#include "methods/motion/corpus_grammar.h"
#include "methods/motion/corpus_motion.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace fs = std::filesystem;

namespace rfb::motion {
namespace {

// Rotation that takes the file's up axis to +Y (a proper rotation).
Eigen::Matrix3d UpRotation(const std::string& axis) {
  Eigen::Matrix3d r;
  if (axis == "y") r.setIdentity();
  else if (axis == "-y") r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  else if (axis == "z") r << 1, 0, 0, 0, 0, 1, 0, -1, 0;   // (x, y, z) -> (x, z, -y)
  else if (axis == "-z") r << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // (x, y, z) -> (x, -z, y)
  else if (axis == "x") r << 0, -1, 0, 1, 0, 0, 0, 0, 1;   // (x, y, z) -> (-y, x, z)
  else r << 0, 1, 0, -1, 0, 0, 0, 0, 1;                   // "-x": (x, y, z) -> (y, -x, z)
  return r;
}

std::string DetectUpAxis(const BvhMatrix& smpl) {
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < smpl.rows(); ++f) {
    const Eigen::Vector3d head = smpl.row(f).segment<3>(3 * kHead).transpose();
    const Eigen::Vector3d ankles =
        0.5 * (smpl.row(f).segment<3>(3 * kLeftAnkle) + smpl.row(f).segment<3>(3 * kRightAnkle)).transpose();
    up += head - ankles;
  }
  Eigen::Index axis;
  up.cwiseAbs().maxCoeff(&axis);
  const char* names[] = {"x", "y", "z"};
  return std::string(up[axis] < 0 ? "-" : "") + names[axis];
}

// Leg plus trunk length at frame 0, in file units.
double ChainLength(const BvhMatrix& smpl) {
  auto p = [&](int j) { return Eigen::Vector3d(smpl.row(0).segment<3>(3 * j).transpose()); };
  const double leg = 0.5 * ((p(kLeftHip) - p(kLeftKnee)).norm() + (p(kLeftKnee) - p(kLeftAnkle)).norm() +
                            (p(kRightHip) - p(kRightKnee)).norm() + (p(kRightKnee) - p(kRightAnkle)).norm());
  const double trunk = (p(kPelvis) - p(kSpine1)).norm() + (p(kSpine1) - p(kSpine2)).norm() +
                       (p(kSpine2) - p(kSpine3)).norm() + (p(kSpine3) - p(kNeck)).norm() + (p(kNeck) - p(kHead)).norm();
  return leg + trunk;
}

void DetectUnit(double chain_units, double* metres_per_unit, std::string* name) {
  struct Unit {
    const char* name;
    double metres;
  };
  const Unit metric[] = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}};
  const Unit imperial[] = {{"inch", 0.0254}, {"cmu", 0.0254 / 0.45}};
  auto human = [&](const Unit& u) {
    const double metres = chain_units * u.metres;
    return metres >= 0.9 && metres <= 2.3;
  };
  for (const Unit& u : metric)
    if (human(u)) return void(*metres_per_unit = u.metres), void(*name = u.name);
  for (const Unit& u : imperial)
    if (human(u)) return void(*metres_per_unit = u.metres), void(*name = u.name);
  double best = 1e300;
  for (const auto* units : {&metric[0], &imperial[0]}) {
    const int count = units == &metric[0] ? 3 : 2;
    for (int i = 0; i < count; ++i) {
      const double error = std::abs(std::log(std::max(1e-12, chain_units * units[i].metres) / 1.47));
      if (error < best) {
        best = error;
        *metres_per_unit = units[i].metres;
        *name = units[i].name;
      }
    }
  }
}

// --- Labels -----------------------------------------------------------------------------------

struct LabelPhrases {
  std::vector<std::string> phrases;  // verb-phrase templates (corpus_grammar.h syntax)
};

const std::map<std::string, std::vector<std::string>>& ContentPhrases() {
  static const std::map<std::string, std::vector<std::string>> table = {
      {"walk", {"^walk forward", "^walk ahead", "^walk straight forward", "^walk at a normal pace"}},
      {"run", {"^run forward", "^run ahead", "^jog forward", "^run straight ahead"}},
      {"dash", {"^dash forward", "^sprint forward", "^run forward fast", "^dash ahead"}},
      {"walk-back", {"^walk backward", "^walk backwards", "^move backward", "^walk back"}},
      {"walk-left", {"^walk to the left|NOUN", "^walk toward the left|NOUN", "^move to the left|NOUN"}},
      {"walk-right", {"^walk to the right|NOUN", "^walk toward the right|NOUN", "^move to the right|NOUN"}},
      {"bow", {"^bow", "^take a bow", "^bow down", "^bend forward in a bow"}},
      {"bye", {"^wave goodbye", "^wave goodbye with one hand", "^wave a hand", "^wave to someone"}},
      {"byebye", {"^wave goodbye with both hands", "^wave both hands", "^wave both arms", "^wave with both hands"}},
      {"guide", {"^show someone the way", "^point the way with {pos} hand", "^gesture to ^guide someone",
                 "^guide someone with a gesture"}},
      {"respond", {"^respond with a gesture", "^answer with a gesture", "^make a gesture in response",
                   "^respond to someone"}},
      {"call", {"^call someone over", "^wave someone over", "^beckon someone", "^call out to someone"}},
      {"punch", {"^punch", "^throw a punch", "^punch forward", "^throw punches"}},
      {"kick", {"^kick", "^kick forward", "^do a kick", "^kick with one leg"}},
      {"slash", {"^slash the air", "^swing {pos} arm in a slashing motion", "^slash downward with {pos} arm",
                 "^make a slashing motion"}},
      {"dance", {"^dance", "^perform a dance", "^dance energetically", "^do a dance"}},
      {"dance-long", {"^dance", "^perform a long dance", "^dance for a while", "^do a dance routine"}},
      {"dance-short", {"^dance", "^perform a short dance", "^do a short dance", "^dance briefly"}},
      {"jump", {"^jump", "^jump up", "^jump in place"}},
      {"sprint", {"^sprint forward", "^run fast", "^dash forward"}},
      {"aiming", {"^aim", "^aim at something", "^point at a target"}},
      {"fight", {"^fight", "^punch and ^kick", "^fight an opponent"}},
      {"push", {"^push", "^push forward", "^push something"}},
      {"fall", {"^fall", "^fall down", "^fall to the ground"}},
      {"ground", {"^move on the ground", "^get up from the ground", "^lie on the ground"}},
      {"obstacles", {"^walk around obstacles", "^step over obstacles", "^move past obstacles"}},
      {"multiple", {"^move around", "^do several movements", "^walk around"}},
  };
  return table;
}

const std::map<std::string, std::vector<std::string>>& StylePhrases() {
  // Each style as words placed after the verb phrase.
  static const std::map<std::string, std::vector<std::string>> table = {
      {"happy", {"happily", "in a happy mood", "in a happy way"}},
      {"sad", {"sadly", "in a sad mood", "in a sad way"}},
      {"angry", {"angrily", "in an angry mood", "in an angry way"}},
      {"proud", {"proudly", "in a proud way", "with a proud manner"}},
      {"not-confident", {"nervously", "without confidence", "in a nervous way"}},
      {"masculinity", {"in a masculine way", "in a masculine manner", "with a masculine style"}},
      {"masculine", {"in a masculine way", "in a masculine manner", "with a masculine style"}},
      {"feminine", {"in a feminine way", "in a feminine manner", "with a feminine style"}},
      {"childish", {"like a child", "in a childish way", "in a childish manner"}},
      {"old", {"like an old person", "in the manner of an old person", "like an elderly person"}},
      {"tired", {"tiredly", "in a tired way", "as if tired"}},
      {"active", {"energetically", "in an active way", "with a lot of energy"}},
      {"musical", {"rhythmically", "in a musical way", "like a musical performer"}},
      {"giant", {"like a giant", "in the manner of a giant", "with heavy giant steps"}},
      {"chimpira", {"like a thug", "in a tough manner", "like a street thug"}},
      {"youthful", {"in a youthful way", "like a young person", "in a lively, youthful manner"}},
      {"elderly", {"like an elderly person", "like an old person", "in the manner of an old person"}},
      {"exhausted", {"as if exhausted", "in an exhausted way", "wearily"}},
  };
  return table;
}

std::string StripDatasetPrefix(std::string label) {
  // "dataset-1_kick" -> "kick"
  if (label.rfind("dataset", 0) == 0) {
    const size_t underscore = label.find('_');
    if (underscore != std::string::npos) label = label.substr(underscore + 1);
  }
  return label;
}

std::vector<std::string> ReadLabelList(const fs::path& path) {
  std::vector<std::string> labels;
  if (!fs::exists(path)) return labels;
  std::istringstream in(ReadFileToString(path.string()));
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    if (!line.empty()) labels.push_back(StripDatasetPrefix(line));
  }
  return labels;
}

// Words of an unknown label as nouns ("dance-long" -> "dance|NOUN long|NOUN").
std::string LabelAsNouns(const std::string& label) {
  std::string out, word;
  auto flush = [&] {
    if (!word.empty()) out += (out.empty() ? "" : " ") + word + "|NOUN";
    word.clear();
  };
  for (char c : label) {
    if (std::isalpha(static_cast<unsigned char>(c))) word += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else flush();
  }
  flush();
  return out;
}

TaggedCaption ExpandWithSubject(const std::string& pattern, const std::string& possessive) {
  std::string text = pattern;
  for (size_t at = text.find("{pos}"); at != std::string::npos; at = text.find("{pos}")) text.replace(at, 5, possessive);
  // Words that are not in the lexicon (style words of other datasets) are tagged by hand here.
  std::istringstream in(text);
  std::string item, fixed;
  while (in >> item) {
    if (item[0] != '^' && item[0] != '~' && item.find('|') == std::string::npos && item != "," &&
        !LookUpWord(item, nullptr, nullptr)) {
      item += "|NOUN";
    }
    fixed += (fixed.empty() ? "" : " ") + item;
  }
  return ExpandTemplate(fixed, VerbForm::kThirdPerson);
}

}  // namespace

ImportedBvh ConvertBvh(const BvhClip& clip, const BvhImportOptions& options) {
  if (clip.num_frames() < 2) ThrowInputError(clip.source, 0, "expected at least 2 frames of motion");
  const RigMapping* rig = nullptr;
  if (options.rig.empty() || options.rig == "auto") {
    rig = &DetectRig(clip);
  } else {
    rig = FindRig(options.rig);
    if (!rig) {
      std::string known;
      for (const RigMapping& r : KnownRigs()) known += (known.empty() ? "" : ", ") + r.name;
      ThrowInputError("--rig", 0, "unknown rig '" + options.rig + "', expected auto or one of " + known);
    }
    CheckRig(clip, *rig);
  }
  if (!(options.fps >= 1.0 && options.fps <= 1000.0)) ThrowInputError("--fps", 0, "expected a frame rate from 1 to 1000");
  ImportedBvh out;
  out.info.rig = rig->name;
  out.info.source_fps = clip.fps();
  out.info.source_frames = clip.num_frames();

  const BvhMatrix rig_positions = BvhJointPositionsResampled(clip, options.fps);
  BvhMatrix smpl = ApplyRig(clip, *rig, rig_positions);

  static const std::set<std::string> axes = {"x", "y", "z", "-x", "-y", "-z"};
  if (options.up_axis == "auto" || options.up_axis.empty()) {
    out.info.up_axis = DetectUpAxis(smpl);
  } else if (axes.count(options.up_axis)) {
    out.info.up_axis = options.up_axis;
  } else {
    ThrowInputError("--up", 0, "expected auto, x, y, z, -x, -y or -z, found '" + options.up_axis + "'");
  }
  if (options.metres_per_unit > 0.0) {
    out.info.metres_per_unit = options.metres_per_unit;
    out.info.unit = "given";
  } else {
    DetectUnit(ChainLength(smpl), &out.info.metres_per_unit, &out.info.unit);
  }
  const Eigen::Matrix3d rotation = out.info.metres_per_unit * UpRotation(out.info.up_axis);
  for (Eigen::Index f = 0; f < smpl.rows(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      smpl.row(f).segment<3>(3 * j) = (rotation * smpl.row(f).segment<3>(3 * j).transpose()).transpose();
    }
  }
  // Floor under the lowest foot point, first pelvis above the origin.
  double floor = std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < smpl.rows(); ++f) {
    for (int j : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot}) floor = std::min(floor, smpl(f, 3 * j + 1));
  }
  const Eigen::Vector3d shift(-smpl(0, 3 * kPelvis), -floor, -smpl(0, 3 * kPelvis + 2));
  for (Eigen::Index f = 0; f < smpl.rows(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) smpl.row(f).segment<3>(3 * j) += shift.transpose();
  }
  if (!smpl.allFinite()) ThrowInputError(clip.source, 0, "motion has non-finite joint positions");
  out.joints = std::move(smpl);
  return out;
}

ImportedBvh ImportBvhFile(const std::string& path, const BvhImportOptions& options) {
  return ConvertBvh(ReadBvhFile(path), options);
}

BvhLabels ReadBvhLabels(const std::string& bvh_path) {
  BvhLabels labels;
  const fs::path path(bvh_path);
  const fs::path json_path = fs::path(path).replace_extension(".json");
  if (fs::exists(json_path)) {
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(ReadFileToString(json_path.string()));
    } catch (const nlohmann::json::exception& e) {
      ThrowInputError(json_path.string(), 0, std::string("expected a JSON label object: ") + e.what());
    }
    const std::vector<std::string> contents = ReadLabelList(path.parent_path() / "content_label.txt");
    const std::vector<std::string> styles = ReadLabelList(path.parent_path() / "style_label.txt");
    auto pick = [&](const char* key, const std::vector<std::string>& list, const char* list_name) -> std::string {
      if (!json.is_object() || !json.contains(key)) return "";
      const auto& value = json[key];
      if (value.is_string()) return StripDatasetPrefix(value.get<std::string>());
      if (!value.is_number_integer()) {
        ThrowInputError(json_path.string(), 0, std::string("field '") + key + "': expected an integer label index");
      }
      const long long index = value.get<long long>();
      if (index < 0 || index >= static_cast<long long>(list.size())) {
        ThrowInputError(json_path.string(), 0, std::string("field '") + key + "': index " + std::to_string(index) +
                                                   " is not a line of " + list_name + " (" +
                                                   std::to_string(list.size()) + " labels)");
      }
      return list[static_cast<size_t>(index)];
    };
    labels.content = pick("content", contents, "content_label.txt");
    labels.style = pick("style", styles, "style_label.txt");
    return labels;
  }
  // No label file: the first word of the file name, when it names a known action.
  std::string stem = path.stem().string();
  std::string word;
  for (char c : stem) {
    if (!std::isalpha(static_cast<unsigned char>(c))) break;
    word += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (ContentPhrases().count(word)) labels.content = word;
  return labels;
}

namespace {

// Horizontal pelvis path length (m) and the heading change (rad, positive = to the left) of a clip.
struct PathSummary {
  double distance = 0.0;
  double seconds = 0.0;
  double turn = 0.0;
};
PathSummary SummarisePath(const JointPositions& joints) {
  PathSummary out;
  const Eigen::Index frames = joints.rows();
  if (frames < 2) return out;
  for (Eigen::Index f = 1; f < frames; ++f) {
    out.distance += std::hypot(joints(f, 3 * kPelvis) - joints(f - 1, 3 * kPelvis), joints(f, 3 * kPelvis + 2) - joints(f - 1, 3 * kPelvis + 2));
  }
  out.seconds = static_cast<double>(frames - 1) / kHumanML3DFps;
  // Heading from the hip line (left hip - right hip = the body's left): psi = atan2(-left_z, left_x).
  auto heading = [&](Eigen::Index f) {
    return std::atan2(-(joints(f, 3 * kLeftHip + 2) - joints(f, 3 * kRightHip + 2)), joints(f, 3 * kLeftHip) - joints(f, 3 * kRightHip));
  };
  double previous = heading(0);
  for (Eigen::Index f = 1; f < frames; ++f) {  // unwrapped sum of the frame-to-frame changes
    const double now = heading(f);
    out.turn += std::remainder(now - previous, 2 * M_PI);
    previous = now;
  }
  return out;
}

}  // namespace

std::vector<corpus::ActionSpec> ActionsForLabel(const std::string& content, const JointPositions& joints) {
  using corpus::ActionSpec;
  using corpus::Direction;
  using corpus::Family;
  const PathSummary path = SummarisePath(joints);
  const bool measured = joints.rows() >= 2 && path.seconds > 0.0;
  auto locomotion = [&](Family family, double default_speed) {
    ActionSpec a;
    a.family = family;
    a.direction = Direction::kForward;
    a.speed = measured ? path.distance / path.seconds : default_speed;
    if (family == Family::kRun && a.speed < 2.5) a.family = Family::kJog;
    a.count = measured ? std::clamp(static_cast<int>(std::lround(path.distance / 0.7)), 2, 12) : 4;
    return a;
  };
  auto arms = [](Family family, corpus::Side side, bool both) {
    ActionSpec a;
    a.family = family;
    a.side = side;
    a.both = both;
    a.count = 1;
    a.variant = 2;  // raised arms: overhead
    return a;
  };
  if (content == "walk") return {locomotion(Family::kWalk, 1.2)};
  if (content == "run") return {locomotion(Family::kRun, 3.0)};
  if (content == "walk-turn-left" || content == "walk-turn-right") {
    ActionSpec turn;
    turn.family = Family::kTurn;
    const bool left = measured ? path.turn > 0.0 : content == "walk-turn-left";
    turn.direction = left ? Direction::kLeft : Direction::kRight;
    turn.angle_deg = measured ? std::abs(path.turn) * 180.0 / M_PI : 90.0;
    return {locomotion(Family::kWalk, 1.2), turn};
  }
  if (content == "wave-left-hand") return {arms(Family::kWave, corpus::kLeft, false)};
  if (content == "wave-right-hand") return {arms(Family::kWave, corpus::kRight, false)};
  if (content == "wave-both-hands") return {arms(Family::kWaveBoth, corpus::kLeft, true)};
  if (content == "raise-up-left-hand") return {arms(Family::kRaiseArms, corpus::kLeft, false)};
  if (content == "raise-up-right-hand") return {arms(Family::kRaiseArms, corpus::kRight, false)};
  if (content == "raise-up-both-hands") return {arms(Family::kRaiseArms, corpus::kLeft, true)};
  return {};
}

const std::vector<std::string>& StylePhrasesFor(const std::string& style) {
  static const std::vector<std::string> none;
  const auto found = StylePhrases().find(style);
  return found == StylePhrases().end() ? none : found->second;
}

void AddStylePhrase(TaggedCaption& caption, const std::string& phrase) {
  const TaggedCaption words = ExpandWithSubject(phrase, "their");
  auto end = caption.end();
  while (end != caption.begin() && std::prev(end)->pos == "PUNCT") --end;
  caption.insert(end, words.begin(), words.end());
}

std::vector<Caption> CaptionsForLabels(const BvhLabels& labels, std::uint64_t seed, const JointPositions& joints,
                                       int styled_captions) {
  corpus::Rng rng(seed);
  std::vector<std::string> styles;
  if (auto style = StylePhrases().find(labels.style); style != StylePhrases().end()) styles = style->second;
  const std::vector<corpus::ActionSpec> actions = ActionsForLabel(labels.content, joints);
  if (!actions.empty()) {
    std::vector<TaggedCaption> tagged = corpus::MakeCaptions(actions, rng, 3);
    if (!styles.empty()) {
      for (size_t i = tagged.size() - std::min(tagged.size(), static_cast<size_t>(std::max(0, styled_captions))); i < tagged.size(); ++i) {
        AddStylePhrase(tagged[i], rng.Pick(styles));
      }
    }
    std::vector<Caption> captions;
    for (const TaggedCaption& caption : tagged) captions.push_back(ToDatasetCaption(caption));
    return captions;
  }
  std::vector<std::string> phrases;
  auto found = ContentPhrases().find(labels.content);
  if (found != ContentPhrases().end()) {
    phrases = found->second;
  } else if (!labels.content.empty()) {
    const std::string nouns = LabelAsNouns(labels.content);
    phrases = {"^perform a " + nouns + " motion", "^do a " + nouns + " movement", "^make a " + nouns + " motion"};
  } else {
    phrases = {"^move", "^move around", "^perform a movement"};
  }
  static const std::vector<std::pair<std::string, std::string>> subjects = {
      {"a person", "his"}, {"the person", "their"}, {"a man", "his"}, {"someone", "their"},
      {"a human", "their"}, {"the man", "his"},     {"a figure", "its"}, {"an individual", "their"}};
  std::vector<Caption> captions;
  std::set<std::string> seen;
  for (int attempt = 0; attempt < 100 && captions.size() < 3; ++attempt) {
    const auto& [subject, possessive] = rng.Pick(subjects);
    std::string pattern = subject + " " + rng.Pick(phrases);
    if (!styles.empty()) pattern += " " + rng.Pick(styles);
    const Caption caption = ToDatasetCaption(ExpandWithSubject(pattern, possessive));
    if (seen.insert(caption.text).second) captions.push_back(caption);
  }
  return captions;
}

BvhDatasetSummary ImportBvhDirectory(const std::string& input_dir, const std::string& output_dir,
                                     const BvhDatasetOptions& options,
                                     const std::function<void(int, int, const std::string&)>& progress) {
  const fs::path root(input_dir);
  if (!fs::is_directory(root)) ThrowInputError(input_dir, 0, "expected a directory of .bvh files");
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file() && entry.path().extension() == ".bvh") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) ThrowInputError(input_dir, 0, "no .bvh files found");

  std::vector<ClipToWrite> clips;
  BvhDatasetSummary summary;
  for (size_t i = 0; i < files.size(); ++i) {
    std::string id = fs::relative(files[i], root).replace_extension("").generic_string();
    std::replace(id.begin(), id.end(), '/', '_');
    for (char& c : id) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
    }
    ImportedBvh imported = ImportBvhFile(files[i].string(), options.import);
    const BvhLabels labels = ReadBvhLabels(files[i].string());
    ClipToWrite clip;
    clip.id = id;
    clip.joints = std::move(imported.joints);
    clip.captions = CaptionsForLabels(labels, corpus::ClipSeed(options.seed, i), clip.joints, options.styled_captions);
    clip.category = labels.content.empty() ? "unlabeled" : labels.content;
    summary.frames += clip.joints.rows();
    summary.ids.push_back(id);
    clips.push_back(std::move(clip));
    if (progress) progress(static_cast<int>(i + 1), static_cast<int>(files.size()), id);
  }
  DatasetSplits splits = CorpusSplits(summary.ids, options.seed, options.train_fraction, options.val_fraction);
  if (splits.train.empty() && !splits.test.empty()) {  // a tiny import still needs a train split
    splits.train.push_back(splits.test.back());
    splits.test.pop_back();
  }
  WriteOptions write_options;
  write_options.overwrite = options.overwrite;
  WriteHumanML3DDataset(output_dir, clips, splits, write_options);
  summary.clips = static_cast<int>(clips.size());
  return summary;
}

}  // namespace rfb::motion
