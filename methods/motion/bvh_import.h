// BVH motion capture -> HumanML3D joint positions and datasets.
//
// ConvertBvh: a parsed BVH clip -> 22 SMPL joints, Y-up, metres, 20 fps, floor at y = 0:
//   1. rig: the joint-mapping table chosen by joint names (bvh_rigs.h) or by name;
//   2. resampling to 20 fps by interpolating each joint's local rotation (slerp) and
//      translation, then forward kinematics (bone lengths stay exact; see bvh.h);
//   3. the up axis (unless given): the axis (+-X, +-Y, +-Z) closest to the mean direction from the
//      ankles to the head; the clip is rotated so that it becomes +Y (a proper rotation: left and
//      right are kept);
//   4. the unit (unless given): the leg (hip-knee-ankle) plus trunk (pelvis-spine-neck-head)
//      length in file units, L. The first of metres, centimetres, millimetres that makes L a
//      human 0.9-2.3 m is taken; else inches or CMU's units (0.45 inch... i.e. 0.0254/0.45 m);
//      else the unit that brings L closest to 1.47 m (HumanML3D's skeleton);
//   5. floor: the lowest foot joint (ankles, balls of the feet) over the clip is put at y = 0;
//      the first frame's pelvis is put above the origin. Facing is left to the feature
//      extraction (HumanML3D turns the first frame to face +Z).
// ImportBvhDirectory: every .bvh under a directory -> a HumanML3D-layout dataset (dataset.h),
// with captions made from the clips' labels (see bvh_import.cpp: Bandai Namco's <clip>.json with
// content_label.txt / style_label.txt, else the first word of the file name when it is a known
// action), categories from the content label, and seeded train/val/test splits.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "methods/motion/bvh.h"
#include "methods/motion/corpus_grammar.h"
#include "methods/motion/corpus_motion.h"
#include "methods/motion/dataset.h"
#include "methods/motion/skeleton.h"

namespace rfb::motion {

struct BvhImportOptions {
  std::string rig = "auto";       // or a name from KnownRigs()
  double fps = kHumanML3DFps;
  double metres_per_unit = 0.0;   // 0 = detect
  std::string up_axis = "auto";   // "auto", "x", "y", "z", "-x", "-y", "-z"
};

struct BvhImportInfo {
  std::string rig;
  double metres_per_unit = 0.0;
  std::string unit;               // "m", "cm", "mm", "inch", "cmu" or "given"
  std::string up_axis;            // the file's up axis, e.g. "y", "z"
  double source_fps = 0.0;
  int source_frames = 0;
};

struct ImportedBvh {
  JointPositions joints;          // frames x 66
  BvhImportInfo info;
};

ImportedBvh ConvertBvh(const BvhClip& clip, const BvhImportOptions& options = {});
ImportedBvh ImportBvhFile(const std::string& path, const BvhImportOptions& options = {});

// Labels of a clip and the captions made from them.
struct BvhLabels {
  std::string content;            // "kick" ("" when unknown)
  std::string style;              // "happy" ("" or "normal" when none)
};
// The labels of `bvh_path`: <stem>.json {"content": i, "style": j} indexing the lines of
// content_label.txt / style_label.txt in the same directory (a "dataset-N_" prefix is dropped),
// else the file name's first word when it names a known action. Malformed label files are an
// InputError naming the file.
BvhLabels ReadBvhLabels(const std::string& bvh_path);
// The actions a content label names, worded by the corpus grammar (corpus_captions.h) as a
// HumanML3D annotator would describe the clip: "a person walks forward and then turns left.",
// not the label's words. What the label leaves open is read from the motion when `joints` are
// given: walking/running speed (jog below 2.5 m/s), steps (about one per 0.7 m walked), the turn's
// angle and side. Empty for a label without such a description.
std::vector<corpus::ActionSpec> ActionsForLabel(const std::string& content, const JointPositions& joints = {});
// Three distinct captions (fewer for an unlabeled clip) for the labels: from ActionsForLabel
// when the content has actions, else from a phrase table (other datasets' labels: bow, punch,
// dance...). A style other than "normal" is named in the last `styled_captions` of the three
// ("... in a feminine way"): an acted style is what an annotator sees first, so by default in
// all three (with 1 of 3, a caption-only scorer cannot tell a clip from others of its content:
// on Bandai-2's test split the best possible R-Precision top-3 is 0.78 then, 0.91 with 3 of 3).
std::vector<Caption> CaptionsForLabels(const BvhLabels& labels, std::uint64_t seed, const JointPositions& joints = {},
                                       int styled_captions = 3);
// The phrases that name an acted style in a caption ("in a feminine way", ...; empty for "normal"
// and unknown styles), and one of them spliced in before a caption's final punctuation. The
// synthetic corpus names its acted styles (corpus.h, realism 3) with the same words.
const std::vector<std::string>& StylePhrasesFor(const std::string& style);
void AddStylePhrase(TaggedCaption& caption, const std::string& phrase);

struct BvhDatasetOptions {
  BvhImportOptions import;
  std::uint64_t seed = 0;         // splits and caption choices
  int styled_captions = 3;        // how many of the 3 captions name a style (CaptionsForLabels)
  double train_fraction = 0.80;
  double val_fraction = 0.05;
  bool overwrite = false;
};

struct BvhDatasetSummary {
  int clips = 0;
  std::int64_t frames = 0;
  std::vector<std::string> ids;
};

// Imports every .bvh file under `input_dir` (recursively, in sorted order; the id of a clip is its
// path relative to input_dir without ".bvh", '/' -> '_') and writes the dataset to `output_dir`.
// `progress(done, total, id)` after each file.
BvhDatasetSummary ImportBvhDirectory(const std::string& input_dir, const std::string& output_dir,
                                     const BvhDatasetOptions& options,
                                     const std::function<void(int, int, const std::string&)>& progress = nullptr);

}  // namespace rfb::motion
