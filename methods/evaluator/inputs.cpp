#include "methods/evaluator/inputs.h"

#include <algorithm>
#include <set>

#include "sim/util/error.h"
#include "sim/util/random.h"

namespace rfb::evaluator {
namespace {

// T2M's word lists (its word_vectorizer): a lemma in one of them gets that class whatever its tag.
const std::vector<std::pair<int, std::set<std::string>>>& VipLists() {
  static const std::vector<std::pair<int, std::set<std::string>>> lists = {
      {9, {"left", "right", "clockwise", "counterclockwise", "anticlockwise", "forward", "back", "backward", "up", "down",
           "straight", "curve"}},
      {10, {"arm", "chin", "foot", "feet", "face", "hand", "mouth", "leg", "waist", "eye", "knee", "shoulder", "thigh"}},
      {11, {"stair", "dumbbell", "chair", "window", "floor", "car", "ball", "handrail", "baseball", "basketball"}},
      {12, {"walk", "run", "swing", "pick", "bring", "kick", "put", "squat", "throw", "hop", "dance", "jump", "turn",
            "stumble", "stop", "sit", "lift", "lower", "raise", "wash", "stand", "kneel", "stroll", "rub", "bend",
            "balance", "flap", "jog", "shuffle", "lean", "rotate", "spin", "spread", "climb"}},
      {13, {"slowly", "carefully", "fast", "careful", "slow", "quickly", "happy", "angry", "sad", "happily", "angrily",
            "sadly"}}};
  return lists;
}

}  // namespace

const std::vector<std::string>& PosClassNames() {
  static const std::vector<std::string> names = {"VERB", "NOUN", "DET", "ADP", "NUM", "AUX", "PRON", "ADJ",
                                                 "ADV", "Loc_VIP", "Body_VIP", "Obj_VIP", "Act_VIP", "Desc_VIP", "OTHER"};
  return names;
}

int PosClass(const std::string& lemma, const std::string& pos) {
  for (const auto& [index, words] : VipLists()) {
    if (words.count(lemma)) return index;
  }
  const auto& names = PosClassNames();
  for (int i = 0; i < 9; ++i) {
    if (names[static_cast<size_t>(i)] == pos) return i;
  }
  return 14;
}

TextInput MakeTextInput(const std::vector<motion::CaptionToken>& tokens, const WordVectors& vectors, int max_tokens) {
  const int n = std::max(1, std::min(static_cast<int>(tokens.size()), max_tokens));
  TextInput input;
  input.word_vectors = MatrixRXf::Zero(n, vectors.dim());
  input.pos_one_hot = MatrixRXf::Zero(n, kPosClasses);
  if (tokens.empty()) {
    input.pos_one_hot(0, 14) = 1.0f;
    input.unknown_words = 1;
    return input;
  }
  for (int i = 0; i < n; ++i) {
    const motion::CaptionToken& token = tokens[static_cast<size_t>(i)];
    if (!vectors.Lookup(token.word, input.word_vectors.row(i).data())) ++input.unknown_words;
    input.pos_one_hot(i, PosClass(token.word, token.pos)) = 1.0f;
  }
  return input;
}

int MotionInputDim(int feature_dim) { return feature_dim - 4; }

MatrixRXf MakeMotionInput(const motion::Features& features, const Eigen::VectorXd& mean, const Eigen::VectorXd& std,
                          const std::string& name, int max_frames, int first_frame) {
  const int dim = MotionInputDim(static_cast<int>(features.cols()));
  if (features.cols() != mean.size() || features.cols() != std.size()) {
    ThrowInputError(name, 0, "expected " + std::to_string(mean.size()) + " feature columns (the evaluator's Mean/Std), found " +
                                 std::to_string(features.cols()));
  }
  const int available = static_cast<int>(features.rows()) - first_frame;
  const int frames = std::min(max_frames, available) / kFramesPerStep * kFramesPerStep;
  if (frames < kFramesPerStep) {
    ThrowInputError(name, 0, "expected at least " + std::to_string(kFramesPerStep) + " feature rows, found " + std::to_string(available));
  }
  MatrixRXf out(frames, dim);
  for (int c = 0; c < dim; ++c) {
    const double s = std(c) > 1e-12 ? std(c) : 1.0;
    for (int t = 0; t < frames; ++t) out(t, c) = static_cast<float>((features(first_frame + t, c) - mean(c)) / s);
  }
  return out;
}

std::pair<int, int> RandomCrop(int begin, int end, std::mt19937_64& rng) {
  const int length = end - begin;
  int frames = length / kFramesPerStep * kFramesPerStep;
  if (UniformBelow(rng, 3) == 0 && frames > 2 * kFramesPerStep) frames -= kFramesPerStep;
  frames = std::min(frames, kMaxMotionFrames);
  const int offset = begin + static_cast<int>(UniformBelow(rng, static_cast<std::uint64_t>(length - frames + 1)));
  return {offset, offset + frames};
}

}  // namespace rfb::evaluator
