// The embedded synthetic corpus: determinism, physical cleanliness (planted feet, no
// penetration, ballistic flights), coverage of families and words, flags, captions, and the CLI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <nlohmann/json.hpp>
#include <set>

#include "bench/metrics/physics_artifacts.h"
#include "methods/motion/corpus.h"
#include "methods/motion/corpus_captions.h"
#include "methods/motion/dataset.h"
#include "methods/motion/features.h"
#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

namespace fs = std::filesystem;
using corpus::Family;

// 800 clips of seed 11 at a realism level (1, the default; 2: stance posture, arm carriage,
// gaits cut mid-stride; 3: acted styles named in the captions, rig posture per bone group), made
// once per level.
const std::vector<CorpusClip>& SampleAt(int realism) {
  static std::map<int, std::vector<CorpusClip>> made;
  auto it = made.find(realism);
  if (it == made.end()) {
    CorpusOptions options;
    options.clips = 800;
    options.seed = 11;
    options.threads = 2;
    options.realism = realism;
    it = made.emplace(realism, GenerateCorpus(options)).first;
  }
  return it->second;
}
const std::vector<CorpusClip>& Sample() { return SampleAt(1); }
const std::vector<CorpusClip>& RealismTwoSample() { return SampleAt(2); }
const std::vector<CorpusClip>& RealismThreeSample() { return SampleAt(3); }

constexpr int kFeet[4] = {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot};

TEST(Corpus, SameSeedGivesTheSameClipsAndThreadsDoNotMatter) {
  const CorpusClip a = GenerateCorpusClip(5, 17), b = GenerateCorpusClip(5, 17), c = GenerateCorpusClip(6, 17);
  EXPECT_EQ(a.joints, b.joints);
  ASSERT_EQ(a.captions.size(), b.captions.size());
  for (size_t i = 0; i < a.captions.size(); ++i) EXPECT_EQ(HumanML3DCaptionLine(a.captions[i]), HumanML3DCaptionLine(b.captions[i]));
  EXPECT_FALSE(a.joints.rows() == c.joints.rows() && a.joints == c.joints);

  CorpusOptions one;
  one.clips = 30;
  one.seed = 4;
  CorpusOptions three = one;
  three.threads = 3;
  const auto x = GenerateCorpus(one), y = GenerateCorpus(three);
  ASSERT_EQ(x.size(), y.size());
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(x[i].joints, y[i].joints) << i;
    EXPECT_EQ(x[i].category, y[i].category) << i;
  }
}

void ExpectKinematicallyClean(const std::vector<CorpusClip>& clips) {
  std::vector<metrics::ClipArtifacts> pooled;
  for (const CorpusClip& clip : clips) {
    const JointPositions& j = clip.joints;
    ASSERT_GE(j.rows(), 40) << clip.id;
    ASSERT_LE(j.rows(), 200) << clip.id;
    EXPECT_EQ(clip.diagnostics.leg_targets_out_of_reach, 0) << clip.id;
    // Rigid bones.
    for (int joint = 1; joint < kNumJoints; ++joint) {
      const double rest = (JointAt(j, 0, joint) - JointAt(j, 0, kParents[joint])).norm();
      for (int t = 1; t < j.rows(); ++t) {
        ASSERT_NEAR((JointAt(j, t, joint) - JointAt(j, t, kParents[joint])).norm(), rest, 1e-9) << clip.id;
      }
    }
    // No foot joint below the floor, ever; Penetrate (bench/metrics) exactly 0.
    for (int t = 0; t < j.rows(); ++t)
      for (int f : kFeet) ASSERT_GE(JointAt(j, t, f).y(), -1e-12) << clip.id << " frame " << t;
    const metrics::PhysicsArtifacts artifacts = metrics::ComputePhysicsArtifacts(j);
    EXPECT_EQ(artifacts.penetrate_mm, 0.0) << clip.id;
    pooled.push_back({artifacts, static_cast<int>(j.rows())});
    // Planted feet do not move at all: a foot joint at its standing height (ankle, ball of the
    // foot) in two consecutive frames has the same position in both.
    const corpus::BodyShape& body = clip.body;
    for (int t = 1; t < j.rows(); ++t) {
      for (int f : kFeet) {
        const double rest = (f == kLeftAnkle || f == kRightAnkle) ? body.ankle_height : body.ToeHeight();
        const Eigen::Vector3d a = JointAt(j, t - 1, f), b = JointAt(j, t, f);
        if (std::abs(a.y() - rest) < 1e-12 && std::abs(b.y() - rest) < 1e-12) {
          ASSERT_LT((b - a).norm(), 1e-9) << clip.id << " frame " << t << " joint " << f;
        }
      }
    }
  }
  const metrics::PhysicsArtifacts all = metrics::PoolArtifacts(pooled);
  std::printf("synthetic corpus (%zu clips): Penetrate %.3f mm, Float %.2f mm, Skate %.3f mm/frame\n", clips.size(),
              all.penetrate_mm, all.float_mm, all.skate_mm);
  EXPECT_EQ(all.penetrate_mm, 0.0);
  EXPECT_LT(all.skate_mm, 0.5);
}

TEST(Corpus, ClipsAreKinematicallyClean) { ExpectKinematicallyClean(Sample()); }
TEST(Corpus, RealismTwoClipsAreKinematicallyClean) { ExpectKinematicallyClean(RealismTwoSample()); }
TEST(Corpus, RealismThreeClipsAreKinematicallyClean) { ExpectKinematicallyClean(RealismThreeSample()); }
TEST(Corpus, RealismFourClipsAreKinematicallyClean) {
  CorpusOptions options;
  options.clips = 300;
  options.seed = 11;
  options.realism = 4.0;
  ExpectKinematicallyClean(GenerateCorpus(options));
}

void ExpectBallisticFlights(const std::vector<CorpusClip>& clips) {
  int flights = 0, run_flights = 0, jump_flights = 0;
  for (const CorpusClip& clip : clips) {
    for (const corpus::Flight& flight : clip.flights) {
      ASSERT_GE(flight.landing - flight.takeoff, 2) << clip.id;
      ++flights;
      for (const auto& action : clip.actions) {
        if (action.family == Family::kRun || action.family == Family::kJog) ++run_flights;
        if (action.family == Family::kJumpInPlace || action.family == Family::kJumpForward) ++jump_flights;
      }
      // Pelvis acceleration over every frame strictly inside the flight: -g vertically, zero
      // horizontally (finite differences of the 20 fps samples; exact for a parabola).
      for (int t = flight.takeoff + 1; t < flight.landing; ++t) {
        const Eigen::Vector3d acceleration =
            (JointAt(clip.joints, t + 1, kPelvis) - 2.0 * JointAt(clip.joints, t, kPelvis) + JointAt(clip.joints, t - 1, kPelvis)) *
            400.0;
        ASSERT_NEAR(acceleration.y(), -9.81, 1e-6) << clip.id << " frame " << t;
        ASSERT_NEAR(acceleration.x(), 0.0, 1e-6) << clip.id << " frame " << t;
        ASSERT_NEAR(acceleration.z(), 0.0, 1e-6) << clip.id << " frame " << t;
        // Nothing touches the floor in flight.
        for (int f : kFeet) ASSERT_GT(JointAt(clip.joints, t, f).y(), 0.0) << clip.id;
      }
    }
  }
  EXPECT_GT(flights, 100);
  EXPECT_GT(run_flights, 10);
  EXPECT_GT(jump_flights, 10);
}

TEST(Corpus, FlightPhasesAreBallistic) { ExpectBallisticFlights(Sample()); }
TEST(Corpus, RealismTwoFlightPhasesAreBallistic) { ExpectBallisticFlights(RealismTwoSample()); }
TEST(Corpus, RealismThreeFlightPhasesAreBallistic) { ExpectBallisticFlights(RealismThreeSample()); }

TEST(Corpus, LevelsOneAndTwoKeepTheirClips) {
  // The clips the committed evaluators were trained on (seed 0; evaluator_bandai2.ckpt: realism 1,
  // the earlier evaluator_quick.ckpt: realism 2) must not change when a level is added above them.
  // Frames and the sum of |coordinate| of four clips per level, as the generator made them when
  // level 3 was added (checked then against those checkpoints' training records: all 3,200 train
  // clips of each are the recorded ones).
  const double expected[2][4][2] = {{{54, 1708.045760}, {54, 1285.720512}, {51, 1175.201880}, {188, 4298.840806}},
                                     {{153, 3516.004661}, {120, 2701.705941}, {65, 5667.988976}, {58, 1436.281148}}};
  for (int level = 1; level <= 2; ++level) {
    CorpusOptions options;
    options.realism = level;
    for (int i = 0; i < 4; ++i) {
      const JointPositions joints = GenerateCorpusClip(0, i * 7, options).joints;
      const double sum = joints.cwiseAbs().sum();
      EXPECT_EQ(joints.rows(), static_cast<int>(expected[level - 1][i][0])) << "realism " << level << " clip " << i * 7;
      EXPECT_NEAR(sum, expected[level - 1][i][1], 1e-5) << "realism " << level << " clip " << i * 7;
    }
  }
}

TEST(Corpus, RealismThreeActsNamedStyles) {
  // Level 3 keeps each clip's actions (it draws from its own stream); about 60% of the clips act a
  // style that every one of their captions names, and the others name none.
  std::map<std::string, int> styles;
  std::map<std::string, std::vector<double>> stance;  // feet apart in the first frame, single standing actions
  for (size_t i = 0; i < RealismThreeSample().size(); ++i) {
    const CorpusClip& three = RealismThreeSample()[i];
    const CorpusClip& two = RealismTwoSample()[i];
    // (A clip too long for 10 s drops its last actions, and level 3 changes tempos and waves.)
    for (size_t k = 0; k < std::min(three.actions.size(), two.actions.size()); ++k) {
      EXPECT_EQ(three.actions[k].family, two.actions[k].family) << three.id;
    }
    ++styles[three.style];
    for (const TaggedCaption& caption : three.captions) {
      const std::string text = CaptionText(caption);
      if (three.style.empty()) {
        for (const char* word : {"feminine", "masculine", "youthful", "young"}) {
          EXPECT_EQ(text.find(word), std::string::npos) << three.id << ": " << text;
        }
      }
      if (!three.style.empty()) {
        const std::string word = three.style == "youthful" ? "young" : three.style;  // "like a young person"
        EXPECT_TRUE(text.find(three.style) != std::string::npos || text.find(word) != std::string::npos)
            << three.id << ": " << text;
      }
    }
    if (three.actions.size() == 1 && (three.category == "wave" || three.category == "raise_arms" ||
                                      three.category == "clap" || three.category == "look_around")) {
      const JointPositions& j = three.joints;
      stance[three.style].push_back((JointAt(j, 0, kLeftAnkle) - JointAt(j, 0, kRightAnkle)).norm());
    }
  }
  for (const char* style : {"", "feminine", "masculine", "youthful"}) {
    EXPECT_GT(styles[style], 100) << style;
    EXPECT_GE(stance[style].size(), 3u) << style;
  }
  EXPECT_NEAR(1.0 - styles[""] / 800.0, 0.6, 0.06);
  auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / std::max<size_t>(1, v.size()); };
  // Bandai-2's styles stand as its train split does: feminine narrow, masculine and youthful wide.
  EXPECT_LT(mean(stance["feminine"]), mean(stance[""]) - 0.04);
  EXPECT_GT(mean(stance["masculine"]), mean(stance[""]) + 0.04);
  EXPECT_GT(mean(stance["youthful"]), mean(stance[""]) + 0.03);
  // Same seed, same clip.
  CorpusOptions options;
  options.realism = 3.0;
  const CorpusClip a = GenerateCorpusClip(11, 5, options);
  EXPECT_EQ(a.joints, RealismThreeSample()[5].joints);
  EXPECT_EQ(a.style, RealismThreeSample()[5].style);
}

TEST(Corpus, RealismTwoKeepsLowerLevelsAndVariesTheStance) {
  // Level 2 draws its variation only above 1: a realism-1 clip is the default's, clip for clip.
  CorpusOptions one;
  one.realism = 1.0;
  EXPECT_EQ(GenerateCorpusClip(11, 3, one).joints, Sample()[3].joints);
  // Standing, the pelvis is ahead of the ankles by the posture's offset (in the facing direction).
  corpus::StancePosture posture;
  posture.pelvis_forward = 0.08;
  const corpus::BodyShape body = corpus::BodyShape::FromScale(1.0);
  for (double forward : {0.0, 0.08}) {
    posture.pelvis_forward = forward;
    corpus::ClipBuilder builder(body, 0.2, 1, posture);
    builder.Idle(40);
    const JointPositions j = builder.Finish().joints;
    const double ahead =
        JointAt(j, 20, kPelvis).z() - 0.5 * (JointAt(j, 20, kLeftAnkle).z() + JointAt(j, 20, kRightAnkle).z());
    EXPECT_NEAR(ahead, forward, 1e-9);
  }
  // Some straight gaits are cut mid-stride: they start moving (no "stops" in their captions), as
  // no realism-1 gait does.
  auto starts_moving = [](const CorpusClip& clip) {
    return (JointAt(clip.joints, 1, kPelvis) - JointAt(clip.joints, 0, kPelvis)).norm() > 0.02;
  };
  int cut = 0;
  for (const CorpusClip& clip : RealismTwoSample()) {
    if (!starts_moving(clip) || clip.actions.size() != 1) continue;
    if (clip.actions.front().family == Family::kSwim) continue;
    ++cut;
    for (const TaggedCaption& caption : clip.captions) EXPECT_EQ(CaptionText(caption).find("stop"), std::string::npos);
  }
  EXPECT_GT(cut, 5);
  for (const CorpusClip& clip : Sample()) {
    if (clip.actions.front().family == Family::kSwim) continue;
    EXPECT_FALSE(starts_moving(clip)) << clip.id;
  }
}

TEST(Corpus, FamiliesWordsAndFlags) {
  std::set<Family> families;
  std::set<std::string> words;
  int flagged = 0, composites = 0;
  for (const CorpusClip& clip : Sample()) {
    for (const auto& action : clip.actions) families.insert(action.family);
    for (const TaggedCaption& caption : clip.captions)
      for (const CaptionWord& word : caption)
        if (word.pos != "PUNCT") words.insert(word.text);
    if (clip.actions.size() > 1) {
      ++composites;
      EXPECT_EQ(clip.category, "composite");
      EXPECT_LE(clip.actions.size(), 3u);
      EXPECT_EQ(clip.flag, "grounded");
    }
    if (clip.flag != "grounded") {
      ++flagged;
      ASSERT_EQ(clip.actions.size(), 1u);
      EXPECT_TRUE(corpus::IsFlaggedFamily(clip.actions[0].family));
      EXPECT_EQ(clip.category, corpus::FamilyName(clip.actions[0].family));
      // Every caption names the activity with a word the paper's caption filter drops
      // (dataset.h's PolicySplitOptions list: violin, swim, ladder, box, carry, ...).
      static const std::vector<std::string> excluded = PolicySplitOptions().excluded_caption_words;
      for (const TaggedCaption& caption : clip.captions) {
        bool named = false;
        for (const CaptionWord& word : caption) {
          named = named || std::find(excluded.begin(), excluded.end(), word.text) != excluded.end();
        }
        EXPECT_TRUE(named) << CaptionText(caption);
      }
    } else {
      EXPECT_FALSE(clip.actions.size() == 1 && corpus::IsFlaggedFamily(clip.actions[0].family));
    }
  }
  EXPECT_GE(families.size(), 25u);
  EXPECT_EQ(families.size(), static_cast<size_t>(Family::kCount));
  EXPECT_GE(words.size(), 300u);
  const double flagged_fraction = static_cast<double>(flagged) / Sample().size();
  EXPECT_GT(flagged_fraction, 0.06);
  EXPECT_LT(flagged_fraction, 0.14);
  EXPECT_GT(composites, 150);
  std::printf("synthetic corpus sample: %zu families, %zu distinct words, %.1f%% flagged, %d composites of %zu\n",
              families.size(), words.size(), 100.0 * flagged_fraction, composites, Sample().size());
}

TEST(Corpus, CaptionsAreDistinctTaggedAndParse) {
  const auto& tags = CaptionPosTags();
  for (size_t i = 0; i < 200; ++i) {
    const CorpusClip& clip = Sample()[i];
    ASSERT_EQ(clip.captions.size(), 3u) << clip.id;
    std::set<std::string> texts;
    std::string file;
    for (const TaggedCaption& caption : clip.captions) {
      texts.insert(CaptionText(caption));
      for (const CaptionWord& word : caption) {
        EXPECT_NE(std::find(tags.begin(), tags.end(), word.pos), tags.end()) << word.text << "/" << word.pos;
      }
      file += HumanML3DCaptionLine(caption) + "\n";
    }
    EXPECT_EQ(texts.size(), 3u) << clip.id;
    const std::vector<Caption> parsed = ParseCaptions(file, "texts/" + clip.id + ".txt");
    ASSERT_EQ(parsed.size(), 3u);
    for (size_t c = 0; c < 3; ++c) {
      EXPECT_EQ(parsed[c].text, CaptionText(clip.captions[c]));
      EXPECT_TRUE(parsed[c].WholeClip());
      EXPECT_EQ(FormatCaptionLine(parsed[c]), HumanML3DCaptionLine(clip.captions[c]));
    }
  }
  // Every template of every family expands with lexicon words only.
  for (int f = 0; f < static_cast<int>(Family::kCount); ++f) {
    corpus::ActionSpec action;
    action.family = static_cast<Family>(f);
    for (int variant = 0; variant < 3; ++variant) {
      action.variant = variant;
      EXPECT_FALSE(corpus::GrammarVocabulary({action}).empty());
    }
  }
}

TEST(Corpus, RoundTripThroughFeatures) {
  double worst = 0.0, worst_float32 = 0.0;
  for (size_t i = 0; i < 120; ++i) {
    const ProcessedMotion processed = ProcessJoints(Sample()[i].joints);
    const JointPositions expected = processed.global_positions.topRows(processed.features.rows());
    worst = std::max(worst, (JointsFromFeatures(processed.features) - expected).cwiseAbs().maxCoeff());
    const Features stored = MatrixFromNpy(NpyFromMatrix(processed.features, NpyDType::kFloat32));
    worst_float32 = std::max(worst_float32, (JointsFromFeatures(stored) - expected).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(worst_float32, 1e-4);
  std::printf("synthetic round trip joints -> features -> joints: max %.3g m (float64), %.3g m (float32)\n", worst,
              worst_float32);
}

TEST(Corpus, SplitsAreSeededAndDisjoint) {
  std::vector<std::string> ids;
  for (int i = 0; i < 1000; ++i) ids.push_back(std::to_string(100000 + i));
  const DatasetSplits a = CorpusSplits(ids, 3, 0.8, 0.05), b = CorpusSplits(ids, 3, 0.8, 0.05), c = CorpusSplits(ids, 4, 0.8, 0.05);
  EXPECT_EQ(a.train, b.train);
  EXPECT_NE(a.train, c.train);
  EXPECT_EQ(a.train.size(), 800u);
  EXPECT_EQ(a.val.size(), 50u);
  EXPECT_EQ(a.test.size(), 150u);
  std::set<std::string> all(a.train.begin(), a.train.end());
  all.insert(a.val.begin(), a.val.end());
  all.insert(a.test.begin(), a.test.end());
  EXPECT_EQ(all.size(), 1000u);
}

TEST(CorpusCli, MakeIsByteIdenticalAndLoadable) {
  const std::string dir = test::TempDir();
  const test::CliResult first = test::RunCli("corpus make --clips 24 --seed 9 --out " + dir + "/a");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("corpus: generate"), std::string::npos) << first.output;
  const test::CliResult second = test::RunCli("corpus make --clips 24 --seed 9 --threads 2 --out " + dir + "/b");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir + "/a")) {
    if (!entry.is_regular_file()) continue;
    const fs::path relative = fs::relative(entry.path(), dir + "/a");
    ASSERT_TRUE(fs::exists(fs::path(dir + "/b") / relative)) << relative;
    EXPECT_EQ(ReadFileToString(entry.path().string()), ReadFileToString((fs::path(dir + "/b") / relative).string())) << relative;
    ++files;
  }
  EXPECT_EQ(files, 3 * 24 + 9);  // 3 per clip; Mean, Std, 5 splits, categories, corpus.json

  const Dataset dataset = LoadHumanML3D(dir + "/a");
  ASSERT_EQ(dataset.clips.size(), 24u);
  for (const MotionClip& clip : dataset.clips) {
    EXPECT_EQ(clip.captions.size(), 3u);
    EXPECT_FALSE(clip.category.empty());
    EXPECT_EQ(clip.features.cols(), kHumanML3DFeatureDim);
  }
  const auto meta = nlohmann::json::parse(ReadFileToString(dir + "/a/corpus.json"));
  ASSERT_EQ(meta["clips_meta"].size(), 24u);
  std::set<std::string> flagged;
  for (const auto& id : meta["flagged"]) flagged.insert(id.get<std::string>());
  for (const auto& clip : meta["clips_meta"]) {
    EXPECT_EQ(flagged.count(clip["id"].get<std::string>()) == 1, clip["flag"].get<std::string>() != "grounded");
    EXPECT_EQ(dataset.Find(clip["id"].get<std::string>())->category, clip["category"].get<std::string>());
  }

  EXPECT_EQ(test::RunCli("corpus make --clips 5 --out " + dir + "/a").exit_code, 2);  // exists
  EXPECT_EQ(test::RunCli("corpus make --clips 0 --out " + dir + "/c").exit_code, 2);
  EXPECT_EQ(test::RunCli("corpus make --clips 5").exit_code, 2);  // no --out
}

}  // namespace
}  // namespace rfb::motion
