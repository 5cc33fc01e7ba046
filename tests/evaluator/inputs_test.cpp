// The evaluator's plain inputs: the committed word vectors, unknown words, T2M's POS classes, the
// motion input (contacts dropped, normalised, multiples of 4), and the held-out paraphrases.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bench/tables/torch/evaluator_checks.h"
#include "methods/evaluator/inputs.h"
#include "methods/evaluator/word_vectors.h"
#include "methods/motion/corpus_grammar.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

using tables::HeldOutParaphrase;
using tables::ParaphraseSubstitutes;

const WordVectors& Vectors() {
  static const WordVectors vectors = WordVectors::Load(test::SourcePath(kDefaultWordVectors));
  return vectors;
}

double Cosine(const Eigen::VectorXf& a, const Eigen::VectorXf& b) { return a.dot(b) / (a.norm() * b.norm()); }

TEST(WordVectors, CommittedFileHasTheCorpusVocabularyAndMeaningfulNeighbours) {
  const WordVectors& v = Vectors();
  EXPECT_EQ(v.dim(), 100);
  EXPECT_GT(v.size(), 50000);
  std::ifstream vocabulary(test::SourcePath("data/wordvec/corpus_vocabulary.txt"));
  std::string word;
  int missing = 0, total = 0;
  while (vocabulary >> word) {
    ++total;
    if (!v.Contains(word)) ++missing;
  }
  EXPECT_GT(total, 500);
  EXPECT_LE(missing, 1);  // "a" is not in the package
  // Synonyms the grammar never uses sit near the words it does.
  EXPECT_GT(Cosine(v.Vector("quickly"), v.Vector("swiftly")), 0.6);
  EXPECT_GT(Cosine(v.Vector("walk"), v.Vector("stroll")), Cosine(v.Vector("walk"), v.Vector("violin")) + 0.3);
  EXPECT_TRUE(v.Contains("Walk"));  // looked up lower-cased
}

TEST(WordVectors, UnknownWordsAreZeroAndCounted) {
  const WordVectors& v = Vectors();
  Eigen::VectorXf out = Eigen::VectorXf::Ones(v.dim());
  EXPECT_FALSE(v.Lookup("qwzxv", out.data()));
  EXPECT_EQ(out.norm(), 0.0f);
  const TextInput input = MakeTextInput({{"qwzxv", "VERB"}, {"walk", "VERB"}}, v);
  EXPECT_EQ(input.unknown_words, 1);
  EXPECT_EQ(input.word_vectors.row(0).norm(), 0.0f);
  EXPECT_EQ(input.pos_one_hot(0, 0), 1.0f);   // the tag survives: VERB
  EXPECT_EQ(input.pos_one_hot(1, 12), 1.0f);  // "walk" is one of T2M's action words
}

TEST(WordVectors, BadFilesAreInputErrors) {
  const std::string dir = test::TempDir();
  WriteFileAtomically(dir + "/bad.bin", std::string("NOTWVEC1\0\0\0\0\0\0\0\0", 16));
  EXPECT_THROW(WordVectors::Load(dir + "/bad.bin"), InputError);
  const std::string good = ReadFileToString(test::SourcePath(kDefaultWordVectors));
  WriteFileAtomically(dir + "/truncated.bin", good.substr(0, 5000));
  try {
    WordVectors::Load(dir + "/truncated.bin");
    FAIL() << "a truncated file loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.bin"), std::string::npos) << e.what();
  }
  EXPECT_THROW(WordVectors::Load(dir + "/missing.bin"), InputError);
}

TEST(PosClasses, FollowT2MsScheme) {
  EXPECT_EQ(PosClassNames().size(), 15u);
  EXPECT_EQ(PosClass("left", "ADJ"), 9);      // location list beats the tag
  EXPECT_EQ(PosClass("knee", "NOUN"), 10);    // body part
  EXPECT_EQ(PosClass("chair", "NOUN"), 11);   // object
  EXPECT_EQ(PosClass("jump", "VERB"), 12);    // action
  EXPECT_EQ(PosClass("slowly", "ADV"), 13);   // manner
  EXPECT_EQ(PosClass("person", "NOUN"), 1);
  EXPECT_EQ(PosClass("then", "ADV"), 8);
  EXPECT_EQ(PosClass("and", "CCONJ"), 14);    // not one of the nine tags: OTHER
  // Every tag the corpus writes maps somewhere.
  for (const std::string& tag : motion::CaptionPosTags()) EXPECT_GE(PosClass("zzz", tag), 0);
}

TEST(MotionInput, DropsContactsNormalisesAndCutsToMultiplesOfFour) {
  motion::Features f(203, 263);
  for (int t = 0; t < f.rows(); ++t) {
    for (int c = 0; c < f.cols(); ++c) f(t, c) = t + 0.001 * c;
  }
  const Eigen::VectorXd mean = Eigen::VectorXd::Constant(263, 1.0), std = Eigen::VectorXd::Constant(263, 2.0);
  const MatrixRXf input = MakeMotionInput(f, mean, std, "clip");
  EXPECT_EQ(input.rows(), 196);  // at most 196 frames
  EXPECT_EQ(input.cols(), 259);
  EXPECT_FLOAT_EQ(input(10, 5), static_cast<float>((10 + 0.005 - 1.0) / 2.0));
  EXPECT_EQ(MakeMotionInput(f.topRows(43), mean, std, "clip").rows(), 40);
  EXPECT_THROW(MakeMotionInput(f.topRows(3), mean, std, "clip"), InputError);
  EXPECT_THROW(MakeMotionInput(f.leftCols(251), mean, std, "clip"), InputError);
}

TEST(Paraphrases, SwapTokensAndTextButKeepTags) {
  motion::Caption caption;
  caption.text = "a person walks forward and then jumps twice.";
  caption.tokens = {{"a", "DET"}, {"person", "NOUN"}, {"walk", "VERB"}, {"forward", "ADV"}, {"and", "CCONJ"},
                    {"then", "ADV"}, {"jump", "VERB"}, {"twice", "ADV"}};
  const auto p = HeldOutParaphrase(caption);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->text, "a fellow strolls onward and then leaps twice.");
  EXPECT_EQ(p->tokens[2].word, "stroll");
  EXPECT_EQ(p->tokens[2].pos, "VERB");
  EXPECT_EQ(p->tokens[3].word, "onward");
  motion::Caption none;
  none.text = "someone bows.";
  none.tokens = {{"someone", "PRON"}, {"bow", "VERB"}};
  EXPECT_FALSE(HeldOutParaphrase(none).has_value());
  // Every substitute has a pretrained vector (else the paraphrase test would test unknown words).
  for (const std::string& word : ParaphraseSubstitutes()) EXPECT_TRUE(Vectors().Contains(word)) << word;
}

}  // namespace
}  // namespace rfb::evaluator
