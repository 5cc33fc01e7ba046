// HumanML3D-layout datasets: caption files, the writer, the loaders (ours, the real sample,
// KIT-ML) and their errors.
#include <gtest/gtest.h>

#include <filesystem>

#include "methods/motion/dataset.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/motion/features_test_clips.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

namespace fs = std::filesystem;

#define ExpectInputError(call, fragment)                                                     \
  do {                                                                                       \
    try {                                                                                    \
      (call)();                                                                              \
      ADD_FAILURE() << "no error; expected one containing '" << (fragment) << "'";           \
    } catch (const InputError& e) {                                                          \
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();        \
    }                                                                                        \
  } while (0)

Caption MakeCaption(const std::string& text, double start = 0, double end = 0) {
  Caption c;
  c.text = text;
  std::string word;
  for (char ch : text + " ") {
    if (std::isalpha(static_cast<unsigned char>(ch))) {
      word += ch;
    } else if (!word.empty()) {
      c.tokens.push_back({word, word == "a" || word == "the" ? "DET" : "NOUN"});
      word.clear();
    }
  }
  c.start_s = start;
  c.end_s = end;
  return c;
}

TEST(Captions, ParsesHumanML3DLines) {
  const std::string text =
      "a man kicks something or someone with his left leg.#a/DET man/NOUN kick/VERB something/PRON or/CCONJ someone/PRON "
      "with/ADP his/DET left/ADJ leg/NOUN#0.0#0.0\r\n"
      "\n"
      "the person walks forward then turns.#the/DET person/NOUN walk/VERB forward/ADV then/ADV turn/VERB#1.5#4.25\n"
      "someone stands.#someone/PRON stand/VERB#nan#nan\n";
  const std::vector<Caption> captions = ParseCaptions(text, "texts/000001.txt");
  ASSERT_EQ(captions.size(), 3u);
  EXPECT_EQ(captions[0].text, "a man kicks something or someone with his left leg.");
  ASSERT_EQ(captions[0].tokens.size(), 10u);
  EXPECT_EQ(captions[0].tokens[2].word, "kick");
  EXPECT_EQ(captions[0].tokens[2].pos, "VERB");
  EXPECT_TRUE(captions[0].WholeClip());
  EXPECT_EQ(captions[1].start_s, 1.5);
  EXPECT_EQ(captions[1].end_s, 4.25);
  EXPECT_TRUE(captions[2].WholeClip());  // nan#nan reads as 0#0

  EXPECT_EQ(CaptionFrameRange(captions[0], 120, 20.0), std::make_pair(0, 120));
  EXPECT_EQ(CaptionFrameRange(captions[1], 120, 20.0), std::make_pair(30, 85));
  EXPECT_EQ(CaptionFrameRange(captions[1], 50, 20.0), std::make_pair(30, 50));  // clamped to the clip

  // Formatting and parsing again gives the same captions.
  for (const Caption& c : captions) {
    const std::vector<Caption> again = ParseCaptions(FormatCaptionLine(c), "again");
    ASSERT_EQ(again.size(), 1u);
    EXPECT_EQ(again[0].text, c.text);
    EXPECT_EQ(again[0].tokens.size(), c.tokens.size());
    EXPECT_EQ(again[0].start_s, c.start_s);
    EXPECT_EQ(again[0].end_s, c.end_s);
  }
  EXPECT_EQ(FormatCaptionLine(captions[2]), "someone stands.#someone/PRON stand/VERB#0.0#0.0");
}

TEST(Captions, BadLinesNameFileAndLine) {
  const std::string good = "a person waves.#a/DET person/NOUN wave/VERB#0.0#0.0\n";
  ExpectInputError([&] { ParseCaptions(good + "a person waves without any separator\n", "texts/7.txt"); }, "texts/7.txt:2: expected 'caption#");
  ExpectInputError([&] { ParseCaptions("a person waves.#a/DET person/NOUN#0.0\n", "t.txt"); }, "t.txt:1: expected 'caption#");
  ExpectInputError([&] { ParseCaptions("a person waves.#a/DET person wave/VERB#0.0#0.0\n", "t.txt"); }, "t.txt:1: expected a word/POS token, got 'person'");
  ExpectInputError([&] { ParseCaptions("waves.#wave/VERB#2.0#1.0\n", "t.txt"); }, "t.txt:1: crop end");
  ExpectInputError([&] { ParseCaptions("waves.#wave/VERB#x#1.0\n", "t.txt"); }, "t.txt:1: expected a time in seconds");
  ExpectInputError([&] { ParseCaptions("#wave/VERB#0#0\n", "t.txt"); }, "t.txt:1: empty caption");
}

// Four clips on the default skeleton, with categories, written and read back.
std::vector<ClipToWrite> FourClips() {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  std::vector<ClipToWrite> clips;
  const char* categories[] = {"walk", "walk", "turn", "wave"};
  for (int i = 0; i < 4; ++i) {
    ClipToWrite clip;
    clip.id = "c" + std::to_string(i);
    clip.joints = test_clips::SyntheticClip(skeleton, skeleton.target_bone_lengths, 40 + 10 * i, 0.5 * i, 0.02 + 0.01 * i, 0.3);
    clip.captions = {MakeCaption("a person moves number " + std::string(1, 'a' + i)), MakeCaption("the person does it", 0.5, 1.5)};
    clip.category = categories[i];
    clips.push_back(clip);
  }
  return clips;
}

TEST(DatasetWriter, WritesTheLayoutAndLoadsItBack) {
  const std::string dir = test::TempDir() + "/corpus";
  const std::vector<ClipToWrite> clips = FourClips();
  DatasetSplits splits;
  splits.train = {"c0", "c2"};
  splits.val = {"c3"};
  splits.test = {"c1"};
  const WriteSummary summary = WriteHumanML3DDataset(dir, clips, splits);
  EXPECT_EQ(summary.clips, 4);
  EXPECT_EQ(summary.feature_rows, 39 + 49 + 59 + 69);
  for (const char* f : {"Mean.npy", "Std.npy", "train.txt", "val.txt", "test.txt", "train_val.txt", "all.txt", "categories.txt",
                        "new_joint_vecs/c0.npy", "new_joints/c3.npy", "texts/c2.txt"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  EXPECT_EQ(ReadFileToString(dir + "/train_val.txt"), "c0\nc2\nc3\n");
  // The stored shapes are HumanML3D's: (T-1, 263) features and (T-1, 22, 3) joints, float32.
  EXPECT_EQ(ReadNpy(dir + "/new_joints/c1.npy").shape, (std::vector<std::int64_t>{49, 22, 3}));
  EXPECT_EQ(ReadNpy(dir + "/new_joint_vecs/c1.npy").dtype, NpyDType::kFloat32);

  const Dataset dataset = LoadHumanML3D(dir);
  ASSERT_EQ(dataset.clips.size(), 4u);
  EXPECT_EQ(dataset.splits.at("train"), (std::vector<std::string>{"c0", "c2"}));
  EXPECT_EQ(dataset.splits.at("all").size(), 4u);
  const MotionClip* c2 = dataset.Find("c2");
  ASSERT_NE(c2, nullptr);
  EXPECT_EQ(c2->category, "turn");
  EXPECT_EQ(c2->features.rows(), 59);
  EXPECT_EQ(c2->features.cols(), 263);
  EXPECT_EQ(c2->joints.rows(), 59);
  ASSERT_EQ(c2->captions.size(), 2u);
  EXPECT_EQ(c2->captions[0].text, "a person moves number c");
  EXPECT_EQ(c2->captions[1].tokens[1].word, "person");
  EXPECT_EQ(c2->captions[1].start_s, 0.5);

  // Joints -> features (float32 on disk) -> joints: well within 1e-4 m of the processed input.
  for (const ClipToWrite& clip : clips) {
    const ProcessedMotion processed = ProcessJoints(clip.joints);
    const MotionClip* loaded = dataset.Find(clip.id);
    const JointPositions recovered = JointsFromFeatures(loaded->features);
    const double error = (recovered - processed.global_positions.topRows(recovered.rows())).cwiseAbs().maxCoeff();
    EXPECT_LT(error, 1e-4) << clip.id;
    EXPECT_LT((loaded->joints - recovered).cwiseAbs().maxCoeff(), 1e-5) << clip.id;  // new_joints as stored
  }

  // Mean/Std: over the train split's rows, Std constant within each of HumanML3D's 7 blocks.
  ASSERT_EQ(dataset.mean.size(), 263);
  const Features& f0 = dataset.Find("c0")->features;
  const Features& f2 = dataset.Find("c2")->features;
  const double expected_height_mean = (f0.col(3).sum() + f2.col(3).sum()) / (f0.rows() + f2.rows());
  EXPECT_NEAR(dataset.mean[3], expected_height_mean, 1e-6);
  // Root height is a one-column block: its Std is the plain population std of the train rows.
  double squares = 0.0;
  for (const Features* f : {&f0, &f2}) squares += (f->col(3).array() - expected_height_mean).square().sum();
  EXPECT_NEAR(dataset.std[3], std::sqrt(squares / (f0.rows() + f2.rows())), 1e-6);
  // FeatureMeanStd merges clip by clip; the result equals the pooled computation.
  const auto [pooled_mean, pooled_std] = FeatureMeanStd({&f0, &f2}, kNumJoints);
  EXPECT_NEAR(pooled_mean[3], expected_height_mean, 1e-12);
  EXPECT_NEAR(pooled_std[3], std::sqrt(squares / (f0.rows() + f2.rows())), 1e-12);
  const FeatureLayout l = LayoutFor(kNumJoints);
  for (int c = l.ric_begin; c < l.ric_end; ++c) EXPECT_EQ(dataset.std[c], dataset.std[l.ric_begin]);
  for (int c = l.vel_begin; c < l.vel_end; ++c) EXPECT_EQ(dataset.std[c], dataset.std[l.vel_begin]);
  EXPECT_EQ(dataset.std[1], dataset.std[2]);
  EXPECT_GT(dataset.std.minCoeff(), 0.0);

  // A caption crop selects rows [10, 30) at 20 fps.
  const MotionClip crop = CropToCaption(*c2, c2->captions[1], 20.0);
  EXPECT_EQ(crop.features.rows(), 20);
  EXPECT_EQ(crop.features.row(0), c2->features.row(10));
}

TEST(DatasetWriter, IsAtomicAndRefusesToOverwriteUnlessAsked) {
  const std::string parent = test::TempDir();
  const std::string dir = parent + "/corpus";
  std::vector<ClipToWrite> clips = FourClips();
  DatasetSplits splits;
  splits.train = {"c0", "c1", "c2", "c3"};
  WriteHumanML3DDataset(dir, clips, splits);
  ExpectInputError([&] { WriteHumanML3DDataset(dir, clips, splits); }, "already exists");
  // A clip that cannot be processed: nothing is written, the old directory stays intact.
  WriteOptions overwrite;
  overwrite.overwrite = true;
  std::vector<ClipToWrite> broken = clips;
  broken[2].joints = broken[2].joints.topRows(1);
  ExpectInputError([&] { WriteHumanML3DDataset(dir, broken, splits, overwrite); }, "clip c2");
  EXPECT_EQ(LoadHumanML3D(dir).clips.size(), 4u);
  // Replacing with fewer clips.
  clips.resize(2);
  splits.train = {"c0"};
  splits.test = {"c1"};
  WriteHumanML3DDataset(dir + "/", clips, splits, overwrite);
  EXPECT_EQ(LoadHumanML3D(dir).clips.size(), 2u);
  for (const auto& entry : fs::directory_iterator(parent))
    EXPECT_EQ(entry.path().filename().string(), "corpus") << "left behind: " << entry.path();
  // Bad requests.
  ExpectInputError([&] { WriteHumanML3DDataset(parent + "/x", clips, DatasetSplits{}); }, "train split is empty");
  DatasetSplits unknown;
  unknown.train = {"nope"};
  ExpectInputError([&] { WriteHumanML3DDataset(parent + "/x", clips, unknown); }, "id nope is not a clip");
  std::vector<ClipToWrite> bad_caption = clips;
  bad_caption[0].captions[0].text = "has # inside";
  ExpectInputError([&] { WriteHumanML3DDataset(parent + "/x", bad_caption, splits); }, "clip c0");
  EXPECT_FALSE(fs::exists(parent + "/x"));
}

TEST(DatasetLoader, BadFilesAreInputErrorsNamingTheFile) {
  const std::string dir = test::TempDir() + "/corpus";
  DatasetSplits splits;
  splits.train = {"c0", "c1", "c2", "c3"};
  WriteHumanML3DDataset(dir, FourClips(), splits);
  // Wrong feature width.
  WriteNpy(dir + "/new_joint_vecs/c1.npy", NpyFromMatrix(Features::Zero(10, 262), NpyDType::kFloat32));
  ExpectInputError([&] { LoadHumanML3D(dir); }, "new_joint_vecs/c1.npy: feature width 262, expected 263");
  WriteNpy(dir + "/new_joint_vecs/c1.npy", NpyFromMatrix(Features::Zero(10, 263), NpyDType::kFloat32));
  ExpectInputError([&] { LoadHumanML3D(dir); }, "new_joints/c1.npy: 49 frames, but");
  // A truncated .npy.
  const std::string bytes = ReadFileToString(dir + "/new_joint_vecs/c2.npy");
  WriteFileAtomically(dir + "/new_joint_vecs/c2.npy", bytes.substr(0, bytes.size() / 2));
  LoadOptions only_c2;
  only_c2.ids = {"c2"};
  ExpectInputError([&] { LoadHumanML3D(dir, only_c2); }, "c2.npy: truncated");
  // A caption line without '#'.
  WriteFileAtomically(dir + "/texts/c3.txt", "a person walks.#a/DET person/NOUN walk/VERB#0.0#0.0\nno separators here\n");
  LoadOptions only_c3;
  only_c3.ids = {"c3"};
  ExpectInputError([&] { LoadHumanML3D(dir, only_c3); }, "texts/c3.txt:2: expected 'caption#");
  // KIT-ML loader on HumanML3D data.
  LoadOptions only_c0;
  only_c0.ids = {"c0"};
  ExpectInputError([&] { LoadKitML(dir, only_c0); }, "Mean.npy: expected shape (251,)");
  fs::remove(dir + "/Mean.npy");
  fs::remove(dir + "/Std.npy");
  ExpectInputError([&] { LoadKitML(dir, only_c0); }, "new_joint_vecs/c0.npy: feature width 263, expected 251 (kit)");
  ExpectInputError([&] { LoadHumanML3D(dir + "/missing"); }, "expected a dataset directory");
}

TEST(DatasetLoader, KitMLLayout) {
  const std::string dir = test::TempDir() + "/kit";
  const SkeletonSpec& kit = KitSkeleton();
  std::vector<double> lengths(kit.num_joints, 0.0);
  for (int j = 1; j < kit.num_joints; ++j) lengths[j] = 90.0 + 12.0 * j;  // millimetres
  ClipToWrite clip;
  clip.id = "03950";
  clip.joints = test_clips::SyntheticClip(kit, lengths, 30, 0.3, 15.0, 0.3);
  clip.captions = {MakeCaption("a person walks slowly")};
  WriteOptions options;
  options.features.skeleton = &kit;
  DatasetSplits splits;
  splits.train = {"03950"};
  WriteHumanML3DDataset(dir, {clip}, splits, options);
  const Dataset dataset = LoadKitML(dir);
  ASSERT_EQ(dataset.clips.size(), 1u);
  EXPECT_EQ(dataset.clips[0].features.cols(), 251);
  EXPECT_EQ(dataset.clips[0].joints.cols(), 63);
  EXPECT_EQ(dataset.mean.size(), 251);
  EXPECT_LT((JointsFromFeatures(dataset.clips[0].features) - dataset.clips[0].joints).cwiseAbs().maxCoeff(), 1e-2);  // mm
}

TEST(DatasetLoader, RealHumanML3DSample) {
  RFB_REQUIRE_EXTERNAL(dir, "data/humanml3d_sample");
  const Dataset dataset = LoadHumanML3D(dir);
  ASSERT_EQ(dataset.clips.size(), 1u);
  const MotionClip& clip = dataset.clips[0];
  EXPECT_EQ(clip.id, "012314");
  EXPECT_EQ(clip.features.rows(), 170);
  EXPECT_EQ(clip.joints.rows(), 170);
  EXPECT_TRUE(clip.captions.empty());  // the sample has no texts/
  EXPECT_GT(dataset.splits.at("train").size(), 1000u);
  EXPECT_GT(dataset.splits.at("test").size(), 1000u);
  ASSERT_EQ(dataset.std.size(), 263);
  // HumanML3D's Std.npy is block-averaged like ours.
  const FeatureLayout l = LayoutFor(kNumJoints);
  for (int c = l.rot_begin; c < l.rot_end; ++c) EXPECT_EQ(dataset.std[c], dataset.std[l.rot_begin]);
  for (int c = l.contact_begin; c < l.contact_end; ++c) EXPECT_EQ(dataset.std[c], dataset.std[l.contact_begin]);
  EXPECT_EQ(dataset.std[1], dataset.std[2]);
}

}  // namespace
}  // namespace rfb::motion
