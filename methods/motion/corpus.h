// The embedded default text-motion corpus: procedural clips (corpus_motion.h) with captions from a
// paraphrase grammar (corpus_captions.h), written in the HumanML3D layout (dataset.h).
//
// `rfb corpus make --out DIR` writes, besides the HumanML3D files of dataset.h:
//   DIR/categories.txt  "<id> <category>": the action family ("walk", "jumping_jacks", ...) of a
//                       single-action clip, "composite" for a clip of two or three actions
//   DIR/corpus.json     the generator's settings and, per clip: id, category, families (in order),
//                       flag, body_scale, frames; and "flagged": the ids of every clip whose flag is
//                       not "grounded"
// flag: "grounded"; "non_grounded" (swimming, climbing a ladder: the feet leave the floor or the
// body floats) or "object_interaction" (playing the violin, carrying a box). About 10% of the
// clips are flagged; PP-Opt's quality control drops them. Their captions also name the activity
// (violin, swim, ladder, box), as the paper's caption-based filter expects.
//
// Clip i depends only on (seed, i): the output is the same for any thread count, and the same
// seed gives byte-identical files.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "methods/motion/corpus_grammar.h"
#include "methods/motion/corpus_motion.h"
#include "methods/motion/dataset.h"

namespace rfb::motion {

struct CorpusOptions {
  int clips = 4000;
  std::uint64_t seed = 0;
  int threads = 1;                 // clip generation only; the output does not depend on it
  double flagged_fraction = 0.10;  // non-grounded or object-interaction clips
  // How far bodies and motions stray from the clean defaults, as captured people do (0 = every
  // clip on HumanML3D's proportions, perfectly still between movements). Per clip, times this:
  // hips U(15, 51) degrees below the horizontal (51 = HumanML3D's), foot pitch U(22, 57) degrees, hanging arms U(5, 20)
  // degrees out, and rig posture (corpus_body.h) U(0, 1), ClipBuilder::Finish's upper-body sway at U(0.5, 1.5). From 1
  // to 2 those stay at their realism-1 ranges and, times (realism - 1), each clip also gets its own stance
  // (corpus_motion.h StancePosture: pelvis U(-1, 12) cm ahead of the feet, standing leg extension 0.975 + U(0.005,
  // 0.017), steps U(50, 90)% of the standing half width, stance 0-35% wider, trunk lean x U(1, 2.5), a U(20, 60)% share
  // of it at the hips, travel yaw U(-0.15, 0.15) rad), arm carriage and spine (corpus_body.h BodyProportions: hands
  // U(0, 0.25) rad forward, reach U(0, 12)% shorter, U(0, 0.15) rad out in gaits, spine bones
  // rolled U(-0.06, 0.06) rad), and 60% of the straight gaits are cut to their steady part. Up to
  // 1 a clip is the same as before level 2 existed. From 2 to 3, times (realism - 2), 60% of the
  // clips act one of Bandai-2's styles, named in all three captions ("in a feminine way"):
  // feminine, masculine or youthful, each with the traits that Bandai-2's train split shows for
  // it (ActedStyleTraits in corpus.cpp: stance width, how high and how straight the arms rise and
  // wave, tempo, arm swing, trunk lean); and every clip's rig posture is drawn per bone group
  // (spine, neck and head, shoulders) instead of one blend. Up to 2 a clip is as before. 4 (above
  // 3): level 3 with the hanging arms' forward carriage drawn from 0 (straight down, as levels 1
  // and 2 hang them) and the feminine clips' arms not forced straight down.
  double realism = 1.0;
  double composite_fraction = 0.35;
  // Splits (fractions of all clips; the rest is test).
  double train_fraction = 0.80;
  double val_fraction = 0.05;
};

struct CorpusClip {
  std::string id;                           // "000123"
  JointPositions joints;                    // Y-up metres, 20 fps, feet on y = 0
  std::vector<TaggedCaption> captions;      // three distinct captions
  std::vector<corpus::ActionSpec> actions;  // what was performed, in order
  std::string category;                     // family name or "composite"
  std::string flag;                         // "grounded", "non_grounded", "object_interaction"
  std::string style;                        // acted style (realism 3): "feminine", ...; "" when none
  double body_scale = 1.0;                  // 1 = about 1.70 m tall
  corpus::BodyShape body;                   // the clip's body: body_scale and its proportions
  std::vector<corpus::Flight> flights;      // ballistic phases (frames)
  corpus::PoseDiagnostics diagnostics;
  int stance_height_clamps = 0;
};

// One clip of the corpus (index i of the corpus with this seed).
CorpusClip GenerateCorpusClip(std::uint64_t seed, int index, const CorpusOptions& options = {});

// All clips, in index order. `progress(done, total)` is called from the calling thread.
std::vector<CorpusClip> GenerateCorpus(const CorpusOptions& options,
                                       const std::function<void(int, int)>& progress = nullptr);

// Seeded train/val/test split of the clip ids (sorted within each split).
DatasetSplits CorpusSplits(const std::vector<std::string>& ids, std::uint64_t seed, double train_fraction,
                           double val_fraction);

// A caption of the grammar as the dataset code stores it (text, lemma/POS tokens, whole clip).
Caption ToDatasetCaption(const TaggedCaption& caption);

struct CorpusSummary {
  int clips = 0;
  int flagged = 0;
  int composites = 0;
  std::int64_t frames = 0;
  double generation_s = 0.0;  // clip generation (wall clock)
  double writing_s = 0.0;     // features and files
};

// Generates the corpus and writes it to `dir` (which must not exist unless `overwrite`).
// `progress(stage, done, total)` reports "generate" then "write".
CorpusSummary WriteCorpus(const std::string& dir, const CorpusOptions& options, bool overwrite = false,
                          const std::function<void(const char*, int, int)>& progress = nullptr);

}  // namespace rfb::motion
