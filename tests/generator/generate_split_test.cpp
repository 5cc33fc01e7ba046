// Generations for every clip of a split (`rfb generate --dataset`): the folder `rfb eval gen`
// scores, with R draws per clip, each a caption of the clip at its range's length; the same seed
// writes the same files, a stopped run resumes to them, a draw's files do not depend on how many
// draws there are, and bad settings are refused before anything is written. The committed
// generator with 5 DDIM steps on a small corpus, so that a run takes about a second.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "methods/evaluator/word_vectors.h"
#include "methods/generator/generate_motion.h"
#include "methods/motion/corpus.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::generator {
namespace {

namespace fs = std::filesystem;

const evaluator::WordVectors& Vectors() {
  static const evaluator::WordVectors vectors = evaluator::WordVectors::Load(test::SourcePath(evaluator::kDefaultWordVectors));
  return vectors;
}

const MotionGenerator& Generator() {
  static const MotionGenerator mg = MotionGenerator::Load(test::SourcePath(kDefaultGenerator), Vectors());
  return mg;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every file under `dir` (relative path -> bytes), the manifest left out.
std::map<std::string, std::string> Files(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file() || entry.path().filename() == "manifest.json") continue;
    out[fs::relative(entry.path(), dir).string()] = ReadText(entry.path().string());
  }
  return out;
}

class GenerateSplit : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir();
    motion::CorpusOptions corpus;
    corpus.clips = 60;  // 9 test clips
    corpus.seed = 5;
    motion::WriteCorpus(dir_ + "/corpus", corpus);
    motion::LoadOptions load;
    load.joints = false;
    dataset_ = motion::LoadHumanML3D(dir_ + "/corpus", load);
    options_.draws = 2;
    options_.mm_texts = 2;
    options_.mm_samples = 3;
    options_.seed = 4;
    options_.sampling.steps = 5;
    options_.sampling.max_batch = 4;  // several chunks per draw
  }
  SplitGenerateSummary Run(const SplitGenerateOptions& options, const std::string& out) {
    return GenerateForSplit(Generator(), dataset_, options, out);
  }
  std::string dir_;
  motion::Dataset dataset_;
  SplitGenerateOptions options_;
};

TEST_F(GenerateSplit, EachClipGetsACaptionOfItsOwnAtItsRangesLengthPerDraw) {
  const SplitGenerateSummary summary = Run(options_, dir_ + "/gen");
  const std::vector<std::string>& ids = dataset_.splits.at("test");
  EXPECT_EQ(summary.clips, static_cast<int>(ids.size()));
  EXPECT_EQ(summary.samples, 2 * summary.clips + 2 * 3);
  EXPECT_FALSE(fs::exists(dir_ + "/gen.partial"));
  motion::LoadOptions load;
  int other_caption = 0;
  const motion::Dataset draw0 = motion::LoadHumanML3D(dir_ + "/gen", load);
  const motion::Dataset draw1 = motion::LoadHumanML3D(dir_ + "/gen/draws/1", load);
  ASSERT_EQ(draw0.clips.size(), ids.size());
  ASSERT_EQ(draw1.clips.size(), ids.size());
  for (const motion::Dataset* draw : {&draw0, &draw1}) {
    for (const motion::MotionClip& clip : draw->clips) {
      const motion::MotionClip* real = dataset_.Find(clip.id);
      ASSERT_NE(real, nullptr);
      ASSERT_EQ(clip.captions.size(), 1u);
      EXPECT_TRUE(clip.captions[0].WholeClip());
      // The caption is one of the clip's, and the motion has its range's length (4-frame rows).
      bool found = false;
      for (const motion::Caption& c : real->captions) {
        if (c.text != clip.captions[0].text) continue;
        const auto [begin, end] = motion::CaptionFrameRange(c, static_cast<int>(real->features.rows()), 20.0);
        found = found || clip.features.rows() == std::min(end - begin, 196) / 4 * 4;
      }
      EXPECT_TRUE(found) << clip.id << ": " << clip.captions[0].text;
      EXPECT_EQ(clip.joints.rows(), clip.features.rows());
      EXPECT_TRUE(fs::exists(draw->root + "/latents/" + clip.id + ".npy"));
    }
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    other_caption += draw0.clips[i].captions[0].text != draw1.clips[i].captions[0].text;
    EXPECT_NE(draw0.clips[i].features, draw1.clips[i].features) << "each draw has its own noise";
  }
  std::printf("%d of %zu clips have another caption in draw 1\n", other_caption, ids.size());
  EXPECT_GT(other_caption, 0) << "captions are drawn per draw (the corpus gives every clip 3)";
  int groups = 0;
  for (const auto& entry : fs::directory_iterator(dir_ + "/gen/multimodal")) {
    ++groups;
    EXPECT_NE(dataset_.Find(entry.path().filename().string()), nullptr);
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(fs::exists(entry.path() / (std::to_string(k) + ".npy")));
  }
  EXPECT_EQ(groups, 2);
}

TEST_F(GenerateSplit, SameSeedSameFilesAndAStoppedRunResumesToThem) {
  Run(options_, dir_ + "/a");
  const std::map<std::string, std::string> a = Files(dir_ + "/a");

  // Stopped after the first chunk: the partial directory holds it, the output is not there yet.
  std::atomic<bool> stop{false};
  SplitGenerateOptions stopping = options_;
  stopping.stop = &stop;
  stopping.progress = [&](int, int, double) { stop = true; };
  const SplitGenerateSummary stopped = Run(stopping, dir_ + "/b");
  EXPECT_TRUE(stopped.stopped);
  EXPECT_FALSE(fs::exists(dir_ + "/b"));
  EXPECT_TRUE(fs::exists(dir_ + "/b.partial"));
  const SplitGenerateSummary resumed = Run(options_, dir_ + "/b");
  EXPECT_FALSE(resumed.stopped);
  EXPECT_EQ(resumed.resumed_samples, 4);
  EXPECT_TRUE(Files(dir_ + "/b") == a);

  SplitGenerateOptions other = options_;
  other.seed = 5;
  Run(other, dir_ + "/c");
  EXPECT_FALSE(Files(dir_ + "/c") == a);
}

TEST_F(GenerateSplit, ADrawsFilesDoNotDependOnTheNumberOfDraws) {
  Run(options_, dir_ + "/two");
  SplitGenerateOptions one = options_;
  one.draws = 1;
  Run(one, dir_ + "/one");
  const std::map<std::string, std::string> two = Files(dir_ + "/two");
  const std::map<std::string, std::string> first = Files(dir_ + "/one");
  for (const auto& [path, bytes] : first) {
    ASSERT_TRUE(two.count(path)) << path;
    EXPECT_EQ(two.at(path), bytes) << path;
  }
  EXPECT_EQ(two.size(), first.size() + 4 * dataset_.splits.at("test").size());  // draws/1: 4 files per clip
}

TEST_F(GenerateSplit, BadSettingsAreRefusedBeforeAnythingIsWritten) {
  SplitGenerateOptions bad = options_;
  bad.split = "nosuch";
  EXPECT_THROW(Run(bad, dir_ + "/x"), InputError);
  bad = options_;
  bad.draws = 0;
  EXPECT_THROW(Run(bad, dir_ + "/x"), InputError);
  bad = options_;
  bad.mm_texts = 100;  // more than the split's clips
  EXPECT_THROW(Run(bad, dir_ + "/x"), InputError);
  EXPECT_FALSE(fs::exists(dir_ + "/x"));
  EXPECT_FALSE(fs::exists(dir_ + "/x.partial"));
  fs::create_directories(dir_ + "/exists");
  EXPECT_THROW(Run(options_, dir_ + "/exists"), InputError);

  // A partial run of other settings is refused by name.
  std::atomic<bool> stop{true};
  SplitGenerateOptions stopping = options_;
  stopping.stop = &stop;
  Run(stopping, dir_ + "/p");
  SplitGenerateOptions other = options_;
  other.sampling.guidance = 2.5;
  try {
    Run(other, dir_ + "/p");
    FAIL() << "a partial generation of other settings must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("p.partial"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfb::generator
