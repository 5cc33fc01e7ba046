// rfb retarget on a small dataset: the .npz fields, the report, resuming.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "methods/motion/dataset.h"
#include "methods/motion/npy.h"
#include "methods/retarget/reference_file.h"
#include "sim/util/atomic_file.h"
#include "tests/retarget/retarget_test_support.h"

namespace rfb::retarget {
namespace {

namespace fs = std::filesystem;

std::string SmallDataset(const std::string& dir) {
  std::vector<motion::ClipToWrite> clips;
  for (int i : {9, 10, 12}) {
    motion::CorpusClip c = motion::GenerateCorpusClip(0, i);
    motion::ClipToWrite w;
    w.id = c.id;
    w.joints = c.joints;
    w.captions = {motion::ToDatasetCaption(c.captions.at(0))};
    clips.push_back(std::move(w));
  }
  motion::DatasetSplits splits;
  splits.train = {clips[0].id, clips[1].id};
  splits.test = {clips[2].id};
  motion::WriteHumanML3DDataset(dir, clips, splits);
  return dir;
}

TEST(RetargetCli, WritesReferencesAndReportAndResumes) {
  const std::string tmp = rfb::test::TempDir();
  const std::string in = SmallDataset(tmp + "/in"), out = tmp + "/out";
  const std::string model = " --model " + rfb::test::SourcePath("data/robots/g1/g1_29dof.xml");
  rfb::test::CliResult run = rfb::test::RunCli("retarget " + in + " --out " + out + model + " --report");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("retarget: 3/3"), std::string::npos) << run.output;  // progress
  EXPECT_NE(run.output.find("ETA"), std::string::npos);

  // The mjlab/BeyondMimic fields.
  const auto npz = motion::ReadNpz(out + "/motions/000009.npz");
  for (const char* key : {"fps", "joint_pos", "joint_vel", "body_pos_w", "body_quat_w", "body_lin_vel_w", "body_ang_vel_w",
                          "joint_names", "body_names", "foot_contact", "ik_converged", "qpos"})
    EXPECT_TRUE(npz.count(key)) << key;
  const std::int64_t T = npz.at("joint_pos").shape.at(0);
  EXPECT_EQ(npz.at("fps").ints, std::vector<std::int64_t>{50});
  EXPECT_EQ(npz.at("joint_pos").shape, (std::vector<std::int64_t>{T, 29}));
  EXPECT_EQ(npz.at("body_pos_w").shape, (std::vector<std::int64_t>{T, 30, 3}));
  EXPECT_EQ(npz.at("body_quat_w").shape, (std::vector<std::int64_t>{T, 30, 4}));
  EXPECT_EQ(npz.at("body_ang_vel_w").shape, (std::vector<std::int64_t>{T, 30, 3}));
  EXPECT_EQ(npz.at("foot_contact").shape, (std::vector<std::int64_t>{T, 2}));
  EXPECT_EQ(npz.at("joint_names").dtype, motion::NpyDType::kUnicode);  // numpy str arrays
  EXPECT_EQ(npz.at("body_names").dtype, motion::NpyDType::kUnicode);
  const std::vector<std::string> names = NamesFromNpy(npz.at("joint_names"), "joint_names");
  ASSERT_EQ(names.size(), 29u);
  EXPECT_EQ(names[3], "left_knee_joint");
  const std::vector<std::string> bodies = NamesFromNpy(npz.at("body_names"), "body_names");
  ASSERT_EQ(bodies.size(), 30u);
  EXPECT_EQ(bodies[0], "pelvis");
  // Quaternions are unit, wxyz.
  const auto& quat = npz.at("body_quat_w").floats;
  EXPECT_NEAR(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3], 1.0, 1e-6);

  // The report: JSON and Markdown, pooled and per clip.
  const nlohmann::json report = nlohmann::json::parse(ReadFileToString(out + "/report.json"));
  EXPECT_EQ(report["summary"]["clips"], 3);
  // By construction 0 (IK bounds, ground alignment): reported under by_construction only.
  EXPECT_EQ(report["summary"]["by_construction"]["joint_limit_violations"], 0);
  EXPECT_EQ(report["summary"]["by_construction"]["robot_sole_sites_penetrate_mm"], 0.0);
  EXPECT_FALSE(report["summary"].contains("joint_limit_violations"));
  EXPECT_FALSE(report["summary"]["robot_feet"].contains("penetrate_mm"));
  EXPECT_TRUE(report["summary"]["human_feet"].contains("penetrate_mm"));
  // The quantities that can move, for regression baselines.
  EXPECT_GT(report["summary"]["planted_foot_frames"].get<long long>(), 0);
  const double fraction = report["summary"]["planted_float_fraction"].get<double>();
  EXPECT_GE(fraction, 0.0);
  EXPECT_LE(fraction, 1.0);
  EXPECT_TRUE(report["summary"].contains("planted_sole_height_mean_m"));
  EXPECT_TRUE(report["summary"].contains("joint_limit_active_fraction"));
  EXPECT_LT(report["summary"]["feet_mean_error_m"].get<double>(), 0.05);
  EXPECT_EQ(report["clips"].size(), 3u);
  EXPECT_TRUE(report["clips"][0].contains("non_converged_frames"));
  EXPECT_TRUE(report["clips"][0]["human_feet"].contains("skate_mm_per_frame"));
  const std::string md = ReadFileToString(out + "/report.md");
  EXPECT_NE(md.find("| 000010 |"), std::string::npos);

  // Resume: done clips are skipped; a missing one is redone.
  fs::remove(out + "/quality/000010.json");
  run = rfb::test::RunCli("retarget " + in + " --out " + out + model);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("1 clips retargeted"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("2 already done"), std::string::npos) << run.output;

  // Other settings in the same directory are refused (bad input).
  run = rfb::test::RunCli("retarget " + in + " --out " + out + model + " --velocity-limit");
  EXPECT_EQ(run.exit_code, 2) << run.output;
}

}  // namespace
}  // namespace rfb::retarget
