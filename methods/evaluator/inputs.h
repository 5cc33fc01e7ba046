// What the evaluator's encoders read, as plain data (no torch), following T2M (Guo et al. 2022):
//
// Motion: HumanML3D features without the 4 foot-contact columns (259 of 263; KIT-ML 247 of 251),
//   normalised column by column with the evaluator's Mean/Std ((x - mean) / std), cut to a
//   multiple of 4 frames (the two stride-2 convolutions) and at most 196 frames (the first ones).
// Text: the caption's lemma tokens (HumanML3D's "word/POS" list), at most 20; per token the word
//   vector of the lemma and a 15-class one-hot of T2M's POS scheme: VERB NOUN DET ADP NUM AUX
//   PRON ADJ ADV, then five "very important" word lists that override the tag (location words
//   such as left/right/forward, body parts, objects, action verbs, manner adverbs), else OTHER.
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "methods/evaluator/word_vectors.h"
#include "methods/motion/dataset.h"

namespace rfb::evaluator {

constexpr int kPosClasses = 15;
constexpr int kMaxMotionFrames = 196;
constexpr int kMaxTextTokens = 20;
constexpr int kFramesPerStep = 4;  // two stride-2 convolutions

// T2M's POS class (0..14) of a token: VIP list of the lemma first, then the tag, else OTHER (14).
int PosClass(const std::string& lemma, const std::string& pos);
const std::vector<std::string>& PosClassNames();  // 15 names, "VERB" .. "OTHER"

using MatrixRXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct TextInput {
  MatrixRXf word_vectors;  // tokens x dim (zero rows for unknown words)
  MatrixRXf pos_one_hot;   // tokens x 15
  int unknown_words = 0;
  int tokens() const { return static_cast<int>(word_vectors.rows()); }
};

// At least one token: an empty caption becomes one OTHER token with a zero vector.
TextInput MakeTextInput(const std::vector<motion::CaptionToken>& tokens, const WordVectors& vectors,
                        int max_tokens = kMaxTextTokens);

// Columns the encoder reads: the feature width without the contact block (263 -> 259).
int MotionInputDim(int feature_dim);

// frames x MotionInputDim, normalised; frames = a multiple of 4 in [4, max_frames]. Throws
// InputError (naming `name`) for fewer than 4 rows or a width that does not match mean/std.
MatrixRXf MakeMotionInput(const motion::Features& features, const Eigen::VectorXd& mean, const Eigen::VectorXd& std,
                          const std::string& name, int max_frames = kMaxMotionFrames, int first_frame = 0);

// T2M's random crop of the frame range [begin, end) (its training and evaluation loaders): a
// multiple of 4 frames, one step shorter a third of the time (when more than 8 remain), at most
// 196, at a uniform offset. Returns [crop_begin, crop_end). Draws with UniformBelow (sim/util/random.h).
std::pair<int, int> RandomCrop(int begin, int end, std::mt19937_64& rng);

}  // namespace rfb::evaluator
