// Bad input: a clear rfb::InputError (exit code 2 from the CLI), nothing half-written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/retarget/retarget_test_support.h"

namespace rfb::retarget {
namespace {

template <typename F>
void ExpectInputError(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "expected InputError containing '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

class RetargetInput : public ::testing::Test {
 protected:
  Retargeter retargeter_{test::G1Options()};
  motion::JointPositions clip_ = motion::GenerateCorpusClip(0, 9).joints;
};

TEST_F(RetargetInput, NaNNamesFrameAndJoint) {
  motion::JointPositions bad = clip_;
  bad(7, 3 * motion::kLeftKnee + 1) = std::numeric_limits<double>::quiet_NaN();
  ExpectInputError([&] { retargeter_.Retarget(bad, "clip.npy"); }, "clip.npy: non-finite value at frame 7, joint left_knee");
}

TEST_F(RetargetInput, InfinityIsRejectedToo) {
  motion::JointPositions bad = clip_;
  bad(0, 0) = std::numeric_limits<double>::infinity();
  ExpectInputError([&] { retargeter_.Retarget(bad, "clip.npy"); }, "non-finite value at frame 0, joint pelvis");
}

TEST_F(RetargetInput, ZeroLengthBoneIsNamed) {
  motion::JointPositions bad = clip_;
  bad.row(3).segment<3>(3 * motion::kLeftElbow) = bad.row(3).segment<3>(3 * motion::kLeftShoulder);
  ExpectInputError([&] { retargeter_.Retarget(bad, "clip.npy"); }, "zero-length bone left_shoulder -> left_elbow at frame 3");
}

TEST_F(RetargetInput, WrongJointCount) {
  const motion::JointPositions kit = clip_.leftCols(63);  // 21 joints, as KIT-ML has
  ExpectInputError([&] { retargeter_.Retarget(kit, "kit.npy"); }, "expected 22 joints (66 columns), found 63 columns");
}

TEST_F(RetargetInput, TooFewFrames) {
  ExpectInputError([&] { retargeter_.Retarget(clip_.topRows(1), "one.npy"); }, "expected at least 2 frames, found 1");
}

TEST(RetargetInputModel, ModelWithoutTheKeypointSites) {
  const std::string path = rfb::test::TempDir() + "/no_sites.xml";
  WriteFileAtomically(path, R"(<mujoco><worldbody><body name="pelvis"><freejoint/>
    <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
    <body name="link" pos="0 0 -0.2"><joint name="hinge" type="hinge" limited="true" range="-1 1"/>
    <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body></body></worldbody></mujoco>)");
  RetargetOptions options;
  options.model_path = path;
  ExpectInputError([&] { Retargeter retargeter(options); }, "the robot model has no site 'pelvis'");
}

TEST(RetargetInputCli, NaNInADatasetExitsWithCode2) {
  namespace fs = std::filesystem;
  const std::string dir = rfb::test::TempDir();
  fs::create_directories(dir + "/in/new_joints");
  motion::JointPositions joints = motion::GenerateCorpusClip(0, 9).joints;
  joints(5, 4) = std::numeric_limits<double>::quiet_NaN();
  motion::WriteNpy(dir + "/in/new_joints/bad.npy",
                   motion::NpyFromMatrix(joints, motion::NpyDType::kFloat32, {joints.rows(), 22, 3}));
  const rfb::test::CliResult result = rfb::test::RunCli("retarget " + dir + "/in --out " + dir + "/out");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("bad.npy"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/out/motions/bad.npz"));
  EXPECT_FALSE(fs::exists(dir + "/out/quality/bad.json"));
}

TEST(RetargetInputCli, MissingDatasetExitsWithCode2) {
  const rfb::test::CliResult result = rfb::test::RunCli("retarget /nonexistent/dataset --out " + rfb::test::TempDir() + "/out");
  EXPECT_EQ(result.exit_code, 2) << result.output;
}

}  // namespace
}  // namespace rfb::retarget
