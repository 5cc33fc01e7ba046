// BVH import on the real Bandai Namco sample (../shared/data/bvh_bandai_sample, via
// RFB_EXTERNAL_DATA): sizes, floor, speeds, sides, the round trip through the 263-d features, and
// the dataset the CLI writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "bench/metrics/physics_artifacts.h"
#include "methods/motion/bvh.h"
#include "methods/motion/bvh_import.h"
#include "methods/motion/corpus.h"
#include "methods/motion/dataset.h"
#include "methods/motion/features.h"
#include "methods/motion/npy.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

namespace fs = std::filesystem;
constexpr const char* kSample = "data/bvh_bandai_sample";

ImportedBvh ImportClip(const std::string& dir, const std::string& name) {
  return ImportBvhFile(dir + "/dataset-1_" + name + "_normal_001.bvh");
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

Eigen::Vector3d Flat(Eigen::Vector3d v) {
  v.y() = 0.0;
  return v;
}

TEST(BvhBandai, DetectsRigUnitsAxisAndRate) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  int clips = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".bvh") continue;
    const BvhClip clip = ReadBvhFile(entry.path().string());
    const ImportedBvh imported = ConvertBvh(clip);
    EXPECT_EQ(imported.info.rig, "bandai") << entry.path();
    EXPECT_EQ(imported.info.unit, "cm") << entry.path();
    EXPECT_EQ(imported.info.up_axis, "y") << entry.path();
    EXPECT_NEAR(imported.info.source_fps, 30.0, 0.01) << entry.path();
    const int expected = static_cast<int>(std::floor((clip.num_frames() - 1) * clip.frame_time_s * 20.0 + 1e-3)) + 1;
    EXPECT_EQ(imported.joints.rows(), expected) << entry.path();
    ++clips;
  }
  EXPECT_EQ(clips, 16);
}

TEST(BvhBandai, BodyHeightAndFeetOnTheFloor) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  const ImportedBvh walk = ImportClip(dir, "walk");
  const JointPositions& j = walk.joints;
  std::vector<double> head, lowest;
  for (int t = 0; t < j.rows(); ++t) {
    head.push_back(JointAt(j, t, kHead).y());
    double low = 1e9;
    for (int f : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot}) low = std::min(low, JointAt(j, t, f).y());
    lowest.push_back(low);
  }
  // Stature from two anthropometric proportions (Drillis & Contini): the hip joint is at 0.53 of
  // the body height, SMPL's head joint (middle of the head) at about 0.90.
  // Hip height of a straight leg: thigh + shin + the ankle's height in stance (its lowest tenth).
  std::vector<double> ankle;
  for (int t = 0; t < j.rows(); ++t) ankle.push_back(JointAt(j, t, kLeftAnkle).y());
  std::sort(ankle.begin(), ankle.end());
  const double leg = (JointAt(j, 0, kLeftHip) - JointAt(j, 0, kLeftKnee)).norm() +
                     (JointAt(j, 0, kLeftKnee) - JointAt(j, 0, kLeftAnkle)).norm() + ankle[ankle.size() / 10];
  const double stature_from_legs = leg / 0.53;
  const double stature_from_head = Median(head) / 0.90;
  EXPECT_GT(stature_from_legs, 1.5);
  EXPECT_LT(stature_from_legs, 1.9);
  EXPECT_GT(stature_from_head, 1.5);
  EXPECT_LT(stature_from_head, 1.9);
  // Floor: the lowest foot point of the clip is at 0, and the feet are down (within 3 cm) in
  // nearly every frame of a walk: no floating clip, no single low outlier frame setting the floor.
  EXPECT_NEAR(*std::min_element(lowest.begin(), lowest.end()), 0.0, 1e-12);
  const double near_floor = std::count_if(lowest.begin(), lowest.end(), [](double y) { return y < 0.03; });
  EXPECT_GT(near_floor / lowest.size(), 0.9);
}

TEST(BvhBandai, WalkingSpeedAndSides) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  for (const char* name : {"walk", "walk-left", "walk-right", "walk-back"}) {
    const ImportedBvh clip = ImportClip(dir, name);
    const JointPositions& j = clip.joints;
    const int last = static_cast<int>(j.rows()) - 1;
    const Eigen::Vector3d travel = Flat(JointAt(j, last, kPelvis) - JointAt(j, 0, kPelvis));
    const double speed = travel.norm() / (last / 20.0);
    EXPECT_GT(speed, 0.8) << name;
    EXPECT_LT(speed, 2.0) << name;
    // The left hip is on the walker's left: left of the direction of travel when walking
    // forwards, right of it when walking backwards.
    const Eigen::Vector3d left_of_travel = Eigen::Vector3d::UnitY().cross(travel.normalized());
    double side = 0.0;
    for (int t = 0; t <= last; ++t) side += (JointAt(j, t, kLeftHip) - JointAt(j, t, kRightHip)).dot(left_of_travel);
    side /= (last + 1);
    if (std::string(name) == "walk-back") {
      EXPECT_LT(side, -0.1) << name;
    } else {
      EXPECT_GT(side, 0.1) << name;
    }
  }
}

TEST(BvhBandai, TheKickIsARightLegKick) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  // dataset-1_kick (content label 13, "kick"): the right foot (rig Foot_R, the walker's right side
  // by the test above) rises to hip height twice; the left foot stays down.
  const ImportedBvh kick = ImportClip(dir, "kick");
  double left_max = 0.0, right_max = 0.0;
  for (int t = 0; t < kick.joints.rows(); ++t) {
    left_max = std::max(left_max, JointAt(kick.joints, t, kLeftAnkle).y());
    right_max = std::max(right_max, JointAt(kick.joints, t, kRightAnkle).y());
  }
  EXPECT_GT(right_max, 0.7);
  EXPECT_LT(left_max, 0.3);
}

TEST(BvhBandai, RoundTripThroughFeatures) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  double worst = 0.0, worst_float32 = 0.0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".bvh") continue;
    const ImportedBvh imported = ImportBvhFile(entry.path().string());
    const ProcessedMotion processed = ProcessJoints(imported.joints);
    const JointPositions recovered = JointsFromFeatures(processed.features);
    const JointPositions expected = processed.global_positions.topRows(recovered.rows());
    worst = std::max(worst, (recovered - expected).cwiseAbs().maxCoeff());
    // As stored on disk (float32).
    const JointPositions from_file = JointsFromFeatures(MatrixFromNpy(NpyFromMatrix(processed.features, NpyDType::kFloat32)));
    worst_float32 = std::max(worst_float32, (from_file - expected).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(worst_float32, 1e-4);
  std::printf("Bandai round trip joints -> features -> joints: max error %.3g m (float64), %.3g m (float32 files)\n",
              worst, worst_float32);
}

TEST(BvhBandai, SyntheticCorpusSkatesLessThanTheRealClips) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  std::vector<metrics::ClipArtifacts> real, synthetic;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".bvh") continue;
    const JointPositions joints = ImportBvhFile(entry.path().string()).joints;
    const metrics::PhysicsArtifacts artifacts = metrics::ComputePhysicsArtifacts(joints);
    EXPECT_EQ(artifacts.penetrate_mm, 0.0) << entry.path();  // the floor is the lowest foot point
    real.push_back({artifacts, static_cast<int>(joints.rows())});
  }
  CorpusOptions options;
  options.clips = 300;
  options.seed = 2;
  for (const CorpusClip& clip : GenerateCorpus(options)) {
    synthetic.push_back({metrics::ComputePhysicsArtifacts(clip.joints), static_cast<int>(clip.joints.rows())});
  }
  const metrics::PhysicsArtifacts r = metrics::PoolArtifacts(real), s = metrics::PoolArtifacts(synthetic);
  std::printf("Skate: Bandai %.3f mm/frame, synthetic %.3f mm/frame; Float: Bandai %.2f mm, synthetic %.2f mm\n",
              r.skate_mm, s.skate_mm, r.float_mm, s.float_mm);
  EXPECT_LT(s.skate_mm, 0.5 * r.skate_mm);
  EXPECT_EQ(s.penetrate_mm, 0.0);
}

TEST(BvhBandai, CliWritesALoadableDatasetWithLabelCaptions) {
  RFB_REQUIRE_EXTERNAL(dir, kSample);
  const std::string out = test::TempDir() + "/bandai";
  const test::CliResult result = test::RunCli("motion import-bvh " + dir + " --out " + out + " --seed 3");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("import-bvh: 16/16"), std::string::npos) << result.output;
  const Dataset dataset = LoadHumanML3D(out);
  ASSERT_EQ(dataset.clips.size(), 16u);
  const MotionClip* kick = dataset.Find("dataset-1_kick_normal_001");
  ASSERT_NE(kick, nullptr);
  EXPECT_EQ(kick->category, "kick");
  ASSERT_EQ(kick->captions.size(), 3u);
  for (const Caption& caption : kick->captions) EXPECT_NE(caption.text.find("kick"), std::string::npos) << caption.text;
  const MotionClip* back = dataset.Find("dataset-1_walk-back_normal_001");
  ASSERT_NE(back, nullptr);
  EXPECT_EQ(back->category, "walk-back");
  size_t in_splits = 0;
  for (const char* split : {"train", "val", "test"}) in_splits += dataset.splits.at(split).size();
  EXPECT_EQ(in_splits, 16u);
  EXPECT_GE(dataset.splits.at("train").size(), 12u);
}

}  // namespace
}  // namespace rfb::motion
