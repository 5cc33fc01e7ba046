// The real-weights path: a TorchScript module with encode_motion / encode_text (evaluator.h) is
// loaded and called with the documented inputs. The module is made here with
// torch::jit::Module::define: a masked mean over the valid frames/tokens times a fixed matrix,
// so the expected embeddings can be computed by hand.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <random>

#include "methods/evaluator/evaluator.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::evaluator {
namespace {

constexpr int kMotionDim = 259;
constexpr int kOut = 24;  // any width: the caller takes what the module returns

const WordVectors& Vectors() {
  static const WordVectors vectors = WordVectors::Load(test::SourcePath(kDefaultWordVectors));
  return vectors;
}

constexpr const char* kSource = R"JIT(
def masked_mean(self, x, lengths):
    mask = (torch.arange(x.size(1)).unsqueeze(0) < lengths.unsqueeze(1)).to(x.dtype).unsqueeze(2)
    return (x * mask).sum(1) / lengths.unsqueeze(1).to(x.dtype)

def encode_motion(self, motion, lengths):
    return torch.matmul(self.masked_mean(motion, lengths), self.motion_weight)

def encode_text(self, word_vectors, pos_one_hot, lengths):
    x = torch.cat([word_vectors, pos_one_hot], 2)
    return torch.matmul(self.masked_mean(x, lengths), self.text_weight)
)JIT";

torch::Tensor ToTorch(const Eigen::MatrixXd& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat);
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) t[i][j] = static_cast<float>(m(i, j));
  return t;
}

struct Fixture {
  Eigen::MatrixXd motion_weight = Eigen::MatrixXd::Random(kMotionDim, kOut);
  Eigen::MatrixXd text_weight = Eigen::MatrixXd::Random(100 + kPosClasses, kOut);
  Eigen::VectorXd mean = Eigen::VectorXd::Random(kMotionDim);
  Eigen::VectorXd std = Eigen::VectorXd::Random(kMotionDim).cwiseAbs().array() + 0.5;

  std::string Save(const std::string& dir, bool with_normalisation, bool with_text = true) const {
    torch::jit::Module module("ProbeEvaluator");
    module.register_parameter("motion_weight", ToTorch(motion_weight), false);
    module.register_parameter("text_weight", ToTorch(text_weight), false);
    if (with_normalisation) {
      module.register_buffer("mean", ToTorch(mean).view({-1}));
      module.register_buffer("std", ToTorch(std).view({-1}));
    }
    std::string source = kSource;
    if (!with_text) source = source.substr(0, source.find("def encode_text"));
    module.define(source);
    const std::string path = dir + (with_normalisation ? "/probe.pt" : with_text ? "/plain.pt" : "/no_text.pt");
    module.save(path);
    return path;
  }
};

motion::Features RandomFeatures(int rows, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  motion::Features f(rows, 263);
  for (int i = 0; i < f.rows(); ++i)
    for (int j = 0; j < f.cols(); ++j) f(i, j) = normal(rng);
  return f;
}

TEST(TorchScriptEvaluator, LoadsAndGetsTheDocumentedInputs) {
  const std::string dir = test::TempDir();
  const Fixture fx;
  const Evaluator evaluator = Evaluator::Load(fx.Save(dir, true), Vectors());
  EXPECT_NE(evaluator.Describe().find("TorchScript"), std::string::npos);
  EXPECT_EQ(evaluator.feature_dim(), 263);  // the module's 259-d mean/std, contacts padded back

  std::mt19937 rng(1);
  std::vector<motion::Features> clips = {RandomFeatures(45, rng), RandomFeatures(120, rng), RandomFeatures(230, rng)};
  std::vector<const motion::Features*> pointers;
  for (const auto& c : clips) pointers.push_back(&c);
  const Eigen::MatrixXd got = evaluator.EncodeMotions(pointers);
  ASSERT_EQ(got.rows(), 3);
  ASSERT_EQ(got.cols(), kOut);
  for (size_t i = 0; i < clips.size(); ++i) {
    // Expected: the first min(196, rows) frames cut to a multiple of 4, contacts dropped,
    // normalised with the module's mean/std, averaged, times the weight.
    const int frames = std::min<int>(196, static_cast<int>(clips[i].rows())) / 4 * 4;
    Eigen::RowVectorXd average = Eigen::RowVectorXd::Zero(kMotionDim);
    for (int t = 0; t < frames; ++t) {
      average += ((clips[i].row(t).head(kMotionDim).transpose() - fx.mean).cwiseQuotient(fx.std)).transpose();
    }
    average /= frames;
    const Eigen::RowVectorXd expected = average * fx.motion_weight;
    EXPECT_LT((got.row(static_cast<Eigen::Index>(i)) - expected).cwiseAbs().maxCoeff(), 1e-3 * (1 + expected.cwiseAbs().maxCoeff()))
        << "clip " << i;
  }

  const std::vector<motion::CaptionToken> caption = {{"a", "DET"}, {"person", "NOUN"}, {"walk", "VERB"}, {"forward", "ADV"}};
  const std::vector<motion::CaptionToken> short_caption = {{"someone", "PRON"}, {"jump", "VERB"}};
  const Eigen::MatrixXd text = evaluator.EncodeTexts({&caption, &short_caption});
  const TextInput input = MakeTextInput(short_caption, Vectors());
  Eigen::RowVectorXd average = Eigen::RowVectorXd::Zero(100 + kPosClasses);
  for (int t = 0; t < input.tokens(); ++t) {
    average.head(100) += input.word_vectors.row(t).cast<double>();
    average.tail(kPosClasses) += input.pos_one_hot.row(t).cast<double>();
  }
  average /= input.tokens();
  const Eigen::RowVectorXd expected = average * fx.text_weight;
  EXPECT_LT((text.row(1) - expected).cwiseAbs().maxCoeff(), 1e-3 * (1 + expected.cwiseAbs().maxCoeff()));
}

TEST(TorchScriptEvaluator, UsesTheGivenNormalisationWhenTheModuleHasNone) {
  const std::string dir = test::TempDir();
  const Fixture fx;
  const std::string path = fx.Save(dir, false);
  EXPECT_THROW(Evaluator::Load(path, Vectors()), InputError);  // no mean/std anywhere
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(263), std = Eigen::VectorXd::Ones(263);
  const Evaluator evaluator = Evaluator::Load(path, Vectors(), mean, std);
  std::mt19937 rng(2);
  const motion::Features clip = RandomFeatures(40, rng);
  const Eigen::MatrixXd got = evaluator.EncodeMotions({&clip});
  const Eigen::RowVectorXd expected = clip.leftCols(kMotionDim).colwise().mean() * fx.motion_weight;
  EXPECT_LT((got.row(0) - expected).cwiseAbs().maxCoeff(), 1e-3 * (1 + expected.cwiseAbs().maxCoeff()));
}

TEST(TorchScriptEvaluator, AModuleWithoutTheMethodsIsAnInputError) {
  const std::string dir = test::TempDir();
  const Fixture fx;
  try {
    Evaluator::Load(fx.Save(dir, true, /*with_text=*/false), Vectors());
    FAIL() << "loaded a module without encode_text";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("encode_text"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfb::evaluator
