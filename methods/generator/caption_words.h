// The words of a caption as the generator's text encoder reads them (plain data, no torch): the
// caption is lower-cased and cut into words (runs of letters, digits and inner apostrophes;
// everything else separates words and is dropped), and each word gets its frozen pretrained
// vector from the project's word vectors (methods/evaluator/word_vectors.h: only the loading code
// is shared with the evaluator, no weights). A word the vectors do not know gets their fallback,
// the zero vector, and is listed in `unknown` so that a caller can say so.
//
// The same function reads the training captions and the user's text, so that both are cut alike.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "methods/evaluator/word_vectors.h"
#include "methods/motion/dataset.h"

namespace rfb::generator {

using MatrixRXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct CaptionWords {
  std::vector<std::string> words;    // lower case, in order
  std::vector<std::string> unknown;  // distinct words without a vector, in order of first use
  MatrixRXf vectors;                 // words x dim; zero rows for the unknown words
};

// "A person walks, then jumps!" -> {"a", "person", "walks", "then", "jumps"}.
std::vector<std::string> SplitCaptionWords(std::string_view text);

// Throws InputError naming `name` for a text without any word (empty, blank or punctuation only).
CaptionWords EmbedCaption(std::string_view text, const evaluator::WordVectors& vectors,
                          const std::string& name = "text");

// HumanML3D-style word/POS tokens of a text (for texts/<id>.txt): lemma and tag from the caption
// grammar's lexicon (motion::LookUpWord) where it knows the word, else the word itself tagged X
// (spaCy's "other"; the project has no tagger for free text, and the lexicon holds no verbs).
std::vector<motion::CaptionToken> TagCaptionWords(const std::vector<std::string>& words);

}  // namespace rfb::generator
