// Text-motion datasets in the HumanML3D directory layout (and KIT-ML, which uses the same one):
//
//   <dir>/new_joint_vecs/<id>.npy   features, (T-1) x 263 (KIT-ML: 251), float32
//   <dir>/new_joints/<id>.npy       joints recovered from those features, (T-1) x 22 x 3
//   <dir>/texts/<id>.txt            one caption per line: caption#word/POS word/POS ...#start#end
//                                   (seconds; 0#0 = the whole clip)
//   <dir>/train.txt val.txt test.txt train_val.txt all.txt   one id per line
//   <dir>/Mean.npy Std.npy          per-column normalisation of the features
//   <dir>/categories.txt            ours, optional: "<id> <category>" per line
//
// Loading reads whatever is there (the real sample has no texts/); writing produces all of it,
// computing features from joints, atomically (the directory appears complete or not at all).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "methods/motion/features.h"
#include "methods/motion/npy.h"
#include "methods/motion/skeleton.h"

namespace rfb::motion {

struct CaptionToken {
  std::string word;  // e.g. "walk"
  std::string pos;   // part of speech as HumanML3D writes it (spaCy's coarse tags: NOUN, VERB, ...)
};

struct Caption {
  std::string text;                  // "a person walks forward."
  std::vector<CaptionToken> tokens;  // "a/DET person/NOUN walk/VERB forward/ADV"
  double start_s = 0.0;              // crop start, seconds; 0 and 0 = the whole clip
  double end_s = 0.0;

  bool WholeClip() const { return start_s == 0.0 && end_s == 0.0; }
};

// Parses a texts/<id>.txt file; errors name "<name>:<line>". Blank lines are skipped; "nan"
// times read as 0 (as HumanML3D's loader does). A line without '#', with a field missing, a
// token that is not word/POS, or a bad time is an InputError.
std::vector<Caption> ParseCaptions(std::string_view text, const std::string& name);
// One line in the same format (no newline). Throws std::invalid_argument on text that cannot
// be written back ('#' or a newline in the caption, a token with spaces, '#' or no word).
std::string FormatCaptionLine(const Caption& caption);

// Frame range [begin, end) of a caption's crop in a clip of `frames` rows at `fps`:
// [int(start * fps), int(end * fps)) clamped to the clip; the whole clip for 0#0.
std::pair<int, int> CaptionFrameRange(const Caption& caption, int frames, double fps);

struct MotionClip {
  std::string id;
  Features features;              // (T-1) x dim; empty if not loaded
  JointPositions joints;          // new_joints: one frame per feature row; empty if not loaded
  std::vector<Caption> captions;  // empty when texts/<id>.txt is absent
  std::string category;           // empty when the dataset has none
};

// The rows of a clip that a caption describes (features and joints cropped alike).
MotionClip CropToCaption(const MotionClip& clip, const Caption& caption, double fps);

struct Dataset {
  std::string root;
  const SkeletonSpec* skeleton = nullptr;
  std::vector<MotionClip> clips;                           // sorted by id
  std::map<std::string, std::vector<std::string>> splits;  // "train", "val", "test", "train_val", "all"
  Eigen::VectorXd mean, std;                               // empty when Mean.npy / Std.npy are absent

  const MotionClip* Find(const std::string& id) const;     // nullptr when absent
};

struct LoadOptions {
  bool features = true;
  bool joints = true;
  bool captions = true;
  // Load only these ids (empty = every clip found in new_joint_vecs/, else new_joints/).
  std::vector<std::string> ids;
};

// Throws InputError naming the file for a missing directory, a bad .npy, a wrong feature width
// or joint count, features and joints of different lengths, or a bad caption line.
Dataset LoadHumanML3D(const std::string& dir, const LoadOptions& options = {});
Dataset LoadKitML(const std::string& dir, const LoadOptions& options = {});
Dataset LoadDataset(const std::string& dir, const SkeletonSpec& skeleton, const LoadOptions& options = {});

// Single files, with the loader's checks (InputError naming the file): a features .npy
// (frames x FeatureDim, finite), a joints .npy (frames x J x 3, finite), a split file (one valid
// id per line, blank lines skipped). For tools that check a directory file by file.
Features LoadFeatureFile(const std::string& path, const SkeletonSpec& skeleton);
JointPositions LoadJointFile(const std::string& path, const SkeletonSpec& skeleton);
std::vector<std::string> ReadSplitFile(const std::string& path);
// The split files of the layout, in order: train, val, test, train_val, all.
const std::vector<std::string>& SplitNames();

// --- Writing ------------------------------------------------------------------------------

struct ClipToWrite {
  std::string id;                 // letters, digits, '_', '-', '.'; unique
  JointPositions joints;          // Y-up metres, 22 joints, any placement; T >= 2 frames
  std::vector<Caption> captions;  // at least one
  std::string category;           // optional (written to categories.txt), no spaces
};

struct DatasetSplits {
  std::vector<std::string> train, val, test;  // disjoint; every id must be a clip
};

struct WriteOptions {
  FeatureOptions features;                    // skeleton and target bone lengths
  NpyDType dtype = NpyDType::kFloat32;        // HumanML3D stores float32
  bool overwrite = false;                     // replace an existing directory
  // Called after each clip's files are written: (clips done, clips in all), calling thread.
  std::function<void(int, int)> progress;
};

struct WriteSummary {
  int clips = 0;
  std::int64_t feature_rows = 0;
};

// Writes the whole layout: features computed from each clip's joints (ProcessJoints), the
// joints recovered from them (as HumanML3D stores new_joints), captions, the split files
// (train_val = train + val, all = every clip), Mean/Std over the train split's feature rows
// (Std averaged per block as HumanML3D's cal_mean_variance does; a zero block is set to 1),
// and categories.txt when any clip has a category. Everything is written to a temporary
// sibling directory that is renamed into place at the end. Throws InputError for bad clips
// (naming the clip id), for an existing `dir` without `overwrite`, or an empty train split.
WriteSummary WriteHumanML3DDataset(const std::string& dir, const std::vector<ClipToWrite>& clips, const DatasetSplits& splits,
                                   const WriteOptions& options = {});

// Mean and block-averaged Std (HumanML3D's convention) of the given feature matrices' rows.
std::pair<Eigen::VectorXd, Eigen::VectorXd> FeatureMeanStd(const std::vector<const Features*>& features, int num_joints);

// --- The paper's policy-training split ---------------------------------------------------

// Which clips the tracking policy trains and tests on (paper, "Experiments"): the index-0 clip of
// each motion name ("00000_0" -> name "00000", index 0; an id without a "_<digits>" suffix is
// index 0 of itself; `index_zero_only = false` keeps every index, for datasets whose numbered
// suffix counts distinct takes, e.g. Bandai-2's "..._wave-left-hand_normal_003"), no mirrored clips ("M" + the id of another clip, or "M" + a digit as in
// HumanML3D's M000021), no clips outside the flat-ground, feet-only-contact setting, then 8:2
// train/test within each category (an empty category is its own stratum), seeded.
//
// "Outside the setting" is ours to define (the paper gives no numbers); a clip is excluded when
//   * a caption names an object or terrain interaction or a non-grounded activity (whole-word
//     match against `excluded_caption_words`, e.g. violin, swim, ladder, box, stairs), or
//   * the ground is not flat: in frames where a foot is in contact (the feature contact flags),
//     the 95th percentile of the lowest foot joint's height exceeds `max_contact_height_m`
//     (stairs, platforms), or
//   * the body is not grounded: the lowest joint is above `airborne_height_m` in more than
//     `max_airborne_fraction` of the frames (swimming, hanging, long flights), or
//   * the body is not upright: the 5th percentile of the root height is below
//     `min_root_height_m` (lying, crawling, sitting on the floor: contacts beyond the feet), or
//   * it is faster than a humanoid can follow: mean horizontal root speed above
//     `max_root_speed_m_s`.
struct PolicySplitOptions {
  std::uint64_t seed = 0;
  double test_fraction = 0.2;       // per category: round(test_fraction * n) clips go to test
  bool index_zero_only = true;
  std::vector<std::string> excluded_caption_words = {
      "violin", "guitar", "piano", "drum", "drums", "cello", "flute", "swim", "swims", "swimming", "swimmer",
      "ladder", "climb", "climbs", "climbing", "stairs", "staircase", "upstairs", "downstairs", "box", "boxes",
      "carry", "carries", "carrying", "chair", "stool", "bench", "table", "bed", "couch", "sofa", "ball",
      "rope", "railing", "handrail", "crawl", "crawls", "crawling"};
  // Lengths below are in metres; for a skeleton in millimetres (KIT-ML) they are scaled by 1000.
  double max_contact_height_m = 0.10;
  double airborne_height_m = 0.10;
  double max_airborne_fraction = 0.30;
  double min_root_height_m = 0.35;
  double max_root_speed_m_s = 4.0;
};

struct PolicySplit {
  std::vector<std::string> train, test;                        // sorted by id
  std::vector<std::pair<std::string, std::string>> excluded;   // (id, reason), sorted by id
};

PolicySplit MakePolicySplit(const Dataset& dataset, const PolicySplitOptions& options = {});

// The reason a clip is outside the policy setting ("" when it is inside), from the tests above.
std::string PolicyExclusionReason(const MotionClip& clip, const SkeletonSpec& skeleton, const PolicySplitOptions& options);

}  // namespace rfb::motion
