// Reference .npz files: the joint and body names are numpy str arrays ('<U'), and files of the
// older form (uint8 UTF-8 text, one name per line) still read.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "methods/motion/npy.h"
#include "methods/retarget/reference_file.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::retarget {
namespace {

// A two-frame reference with two bodies; the values only need the right shapes.
ReferenceMotion SmallReference() {
  ReferenceMotion ref;
  ref.fps = 50.0;
  ref.joint_names = {"left_hip_pitch_joint", "left_knee_joint", "waist_yaw_joint", "h\xC3\xBC" "fte_joint"};
  ref.body_names = {"pelvis", "torso_link"};
  const int T = 2, J = 4, B = 2;
  ref.joint_pos = RowMatrix::Constant(T, J, 0.25);
  ref.joint_vel = RowMatrix::Zero(T, J);
  ref.body_pos_w = RowMatrix::Constant(T, 3 * B, 0.5);
  ref.body_quat_w = RowMatrix::Zero(T, 4 * B);
  ref.body_quat_w.col(0).setOnes();
  ref.body_quat_w.col(4).setOnes();
  ref.body_lin_vel_w = RowMatrix::Zero(T, 3 * B);
  ref.body_ang_vel_w = RowMatrix::Zero(T, 3 * B);
  ref.qpos = RowMatrix::Zero(T, 7 + J);
  ref.foot_contact = metrics::ContactLabels::Constant(T, 2, true);
  ref.frames.resize(T);
  return ref;
}

// The uint8 form written before the names became '<U' arrays: UTF-8 text, one name per line.
motion::NpyArray OldStyleNames(const std::string& text) {
  motion::NpyArray array;
  array.dtype = motion::NpyDType::kUInt8;
  array.shape = {static_cast<std::int64_t>(text.size())};
  for (unsigned char c : text) array.ints.push_back(c);
  return array;
}

TEST(ReferenceFile, NamesAreUnicodeStringArraysAndComeBack) {
  const std::string path = rfb::test::TempDir() + "/ref.npz";
  const ReferenceMotion ref = SmallReference();
  WriteReferenceNpz(path, ref);
  const auto npz = motion::ReadNpz(path);
  const motion::NpyArray& joints = npz.at("joint_names");
  const motion::NpyArray& bodies = npz.at("body_names");
  EXPECT_EQ(joints.dtype, motion::NpyDType::kUnicode);
  EXPECT_EQ(bodies.dtype, motion::NpyDType::kUnicode);
  EXPECT_EQ(joints.shape, std::vector<std::int64_t>{4});
  EXPECT_EQ(bodies.shape, std::vector<std::int64_t>{2});
  EXPECT_EQ(NamesFromNpy(joints, path + ":joint_names"), ref.joint_names);
  EXPECT_EQ(NamesFromNpy(bodies, path + ":body_names"), ref.body_names);
  // The member is '<U20': the longest name, left_hip_pitch_joint, has 20 characters.
  EXPECT_NE(motion::SerializeNpy(joints).find("'descr': '<U20'"), std::string::npos);
}

TEST(ReferenceFile, OldStyleUint8NamesStillRead) {
  // An archive as the earlier writer made it, names as newline-joined UTF-8 bytes.
  const std::string path = rfb::test::TempDir() + "/old.npz";
  std::map<std::string, motion::NpyArray> arrays;
  arrays["joint_names"] = OldStyleNames("left_hip_pitch_joint\nh\xC3\xBC" "fte_joint\nwaist_yaw_joint");
  arrays["body_names"] = OldStyleNames("pelvis");
  motion::WriteNpz(path, arrays);
  const auto npz = motion::ReadNpz(path);
  EXPECT_EQ(NamesFromNpy(npz.at("joint_names"), "old:joint_names"),
            (std::vector<std::string>{"left_hip_pitch_joint", "h\xC3\xBC" "fte_joint", "waist_yaw_joint"}));
  EXPECT_EQ(NamesFromNpy(npz.at("body_names"), "old:body_names"), std::vector<std::string>{"pelvis"});
  EXPECT_TRUE(NamesFromNpy(OldStyleNames(""), "old:empty").empty());
}

TEST(ReferenceFile, OtherNameArraysAreInputErrors) {
  motion::NpyArray floats;
  floats.dtype = motion::NpyDType::kFloat32;
  floats.shape = {2};
  floats.floats = {1, 2};
  motion::NpyArray grid;  // 2-d strings
  grid.dtype = motion::NpyDType::kUnicode;
  grid.shape = {1, 2};
  grid.strings = {"a", "b"};
  for (const motion::NpyArray& bad : {floats, grid}) {
    try {
      NamesFromNpy(bad, "ref.npz:joint_names");
      FAIL() << "no error";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("ref.npz:joint_names: expected the names as a 1-d '<U' string array"), std::string::npos) << message;
    }
  }
}

}  // namespace
}  // namespace rfb::retarget
