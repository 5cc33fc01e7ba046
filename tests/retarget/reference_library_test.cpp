// G1 reference clips from files (methods/retarget/reference_library.h): Unitree CSV import
// (resampled 30 -> 50 fps), the motion .npz round trip, folders with ids and categories, and
// errors that name the file and line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "methods/retarget/reference_library.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::retarget {
namespace {

namespace fs = std::filesystem;

const sim::RobotModel& G1() {
  static const sim::RobotModel model = sim::LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  return model;
}

// 2 s at 30 fps: the pelvis walks along x at 0.3 m/s, the left knee bends linearly, yaw 0.4 rad.
std::string WriteCsv(const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  const double s = std::sin(0.2), c = std::cos(0.2);  // half of the 0.4 rad yaw
  for (int f = 0; f <= 60; ++f) {
    const double t = f / 30.0;
    out << 0.3 * t << ",0.0,0.75," << 0.0 << "," << 0.0 << "," << s << "," << c;  // x y z qx qy qz qw
    for (int j = 0; j < 29; ++j) out << "," << (j == 3 ? 0.2 + 0.1 * t : 0.0);
    out << "\n";
  }
  return path;
}

TEST(ReferenceLibrary, UnitreeCsvIsResampledTo50FpsWithBodiesByKinematics) {
  const std::string dir = test::TempDir();
  const sim::ReferenceClip clip = ImportG1Csv(WriteCsv(dir + "/walk.csv"), 30.0, G1());
  EXPECT_EQ(clip.name, "walk");
  EXPECT_DOUBLE_EQ(clip.fps, 50.0);
  ASSERT_EQ(clip.frames(), 101);  // 2 s at 50 fps
  const int pelvis = clip.FindBody("pelvis"), knee = clip.FindJoint("left_knee_joint");
  ASSERT_GE(pelvis, 0);
  ASSERT_GE(knee, 0);
  for (int k : {0, 7, 55, 100}) {
    EXPECT_NEAR(clip.body_pos_w(k, 3 * pelvis), 0.3 * k / 50.0, 1e-9) << k;
    EXPECT_NEAR(clip.joint_pos(k, knee), 0.2 + 0.1 * k / 50.0, 1e-9) << k;
  }
  EXPECT_NEAR(clip.joint_vel(50, knee), 0.1, 1e-9);
  EXPECT_NEAR(clip.body_lin_vel_w(50, 3 * pelvis), 0.3, 1e-9);
  // The root's yaw of 0.4 rad (the CSV's quaternion is xyzw; ours wxyz).
  EXPECT_NEAR(clip.body_quat_w(0, 4 * pelvis), std::cos(0.2), 1e-9);
  EXPECT_NEAR(clip.body_quat_w(0, 4 * pelvis + 3), std::sin(0.2), 1e-9);
}

TEST(ReferenceLibrary, NpzRoundTripAndFoldersWithIdsAndCategories) {
  const std::string dir = test::TempDir();
  fs::create_directories(dir + "/refs/motions");
  const sim::ReferenceClip clip = ImportG1Csv(WriteCsv(dir + "/walk.csv"), 30.0, G1());
  WriteReferenceClipNpz(dir + "/refs/motions/walk.npz", clip);
  WriteReferenceClipNpz(dir + "/refs/motions/other.npz", clip);
  std::ofstream(dir + "/categories.txt") << "walk locomotion\nother dance\n";
  const sim::ReferenceClip back = LoadReferenceNpz(dir + "/refs/motions/walk.npz", G1());
  ASSERT_EQ(back.frames(), clip.frames());
  EXPECT_EQ(back.joint_names, clip.joint_names);
  EXPECT_EQ(back.body_names, clip.body_names);
  EXPECT_LT((back.body_pos_w - clip.body_pos_w).cwiseAbs().maxCoeff(), 1e-6);  // float32 in the file
  EXPECT_LT((back.joint_vel - clip.joint_vel).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(back.human_clip, "walk");

  const auto all = LoadReferenceLibrary(dir + "/refs", G1(), {}, dir + "/categories.txt");  // finds refs/motions
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "other");  // sorted by id
  EXPECT_EQ(all[0].category, "dance");
  EXPECT_EQ(all[1].category, "locomotion");
  EXPECT_EQ(LoadReferenceLibrary(dir + "/refs", G1(), {"walk"}).size(), 1u);
  EXPECT_THROW(LoadReferenceLibrary(dir + "/refs", G1(), {"missing"}), InputError);

  // A training config with two sources ([[references]]), concatenated in order; a shared id is an error.
  fs::create_directories(dir + "/real");
  WriteReferenceClipNpz(dir + "/real/take_001.npz", clip);
  std::ofstream(dir + "/real_categories.txt") << "take_001 wave\n";
  std::ofstream(dir + "/two.toml") << "[[references]]\nmotions = \"refs\"\nids = [\"walk\"]\ncategories = \"categories.txt\"\n"
                                      "[[references]]\nmotions = \"real\"\ncategories = \"real_categories.txt\"\n";
  const auto two = LoadReferencesFromConfig(dir + "/two.toml", G1());
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].name, "walk");
  EXPECT_EQ(two[0].category, "locomotion");
  EXPECT_EQ(two[1].name, "take_001");
  EXPECT_EQ(two[1].category, "wave");
  std::ofstream(dir + "/twice.toml") << "[[references]]\nmotions = \"refs\"\n[[references]]\nmotions = \"refs\"\nids = [\"walk\"]\n";
  try {
    LoadReferencesFromConfig(dir + "/twice.toml", G1());
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("references[1]: clip 'walk' is also in an earlier source"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/typo.toml") << "[[references]]\nmotion = \"refs\"\n";
  EXPECT_THROW(LoadReferencesFromConfig(dir + "/typo.toml", G1()), InputError);
}

TEST(ReferenceLibrary, BadCsvRowsNameTheFileAndLine) {
  const std::string dir = test::TempDir();
  const std::string path = WriteCsv(dir + "/bad.csv");
  std::ofstream(path, std::ios::app) << "1,2,3\n";
  try {
    ImportG1Csv(path, 30.0, G1());
    ADD_FAILURE() << "accepted a short row";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:62: expected 36 columns"), std::string::npos) << e.what();
  }
  std::string row = "0,0,0.7,0,0,0,1";
  for (int j = 0; j < 29; ++j) row += j == 5 ? ",x" : ",0";
  std::ofstream(dir + "/text.csv") << row << "\n" << row << "\n";
  try {
    ImportG1Csv(dir + "/text.csv", 30.0, G1());
    ADD_FAILURE() << "accepted a non-number";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("text.csv:1: column 13: expected a number, found 'x'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfb::retarget
