// BVH parsing, forward kinematics, resampling, unit / up-axis / rig detection, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <filesystem>

#include "methods/motion/bvh.h"
#include "methods/motion/bvh_import.h"
#include "methods/motion/bvh_rigs.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

#define ExpectBvhError(text, fragment)                                                           \
  do {                                                                                           \
    try {                                                                                        \
      ParseBvh(text, "bad.bvh");                                                                 \
      ADD_FAILURE() << "no error; expected one containing '" << (fragment) << "'";               \
    } catch (const InputError& e) {                                                              \
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();            \
    }                                                                                            \
  } while (0)

// A two-bone chain: a root with position channels in an unusual order, a joint with a position
// channel of its own, and an End Site.
const char* kChain = R"(HIERARCHY
ROOT Base
{
  OFFSET 0 0 0
  CHANNELS 6 Zposition Xposition Yposition Yrotation Xrotation Zrotation
  JOINT Arm
  {
    OFFSET 0 10 0
    CHANNELS 4 Xposition Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
3 1 2 90 0 0 0 0 0 0
0 0 0 0 0 0 7 90 0 0
)";

TEST(BvhParser, ReadsHierarchyChannelsAndFrames) {
  const BvhClip clip = ParseBvh(kChain, "chain.bvh");
  ASSERT_EQ(clip.joints.size(), 3u);
  EXPECT_EQ(clip.joints[0].name, "Base");
  EXPECT_EQ(clip.joints[1].parent, 0);
  EXPECT_TRUE(clip.joints[2].end_site);
  EXPECT_EQ(clip.joints[2].name, "Arm_End");
  EXPECT_EQ(clip.num_channels(), 10);
  EXPECT_EQ(clip.joints[1].first_channel, 6);
  EXPECT_EQ(clip.joints[0].channels[0], BvhChannel::kZposition);
  EXPECT_EQ(clip.num_frames(), 2);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, 0.5);
  EXPECT_DOUBLE_EQ(clip.values(1, 6), 7.0);
}

TEST(BvhParser, ForwardKinematicsFollowsChannelOrder) {
  const BvhClip clip = ParseBvh(kChain, "chain.bvh");
  const BvhMatrix p = BvhJointPositions(clip);
  // Frame 0: root at (x=1, y=2, z=3), turned 90 degrees about Y: the arm (0, 10, 0) stays
  // vertical, the end site too.
  EXPECT_NEAR(p(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(p(0, 1), 2.0, 1e-12);
  EXPECT_NEAR(p(0, 2), 3.0, 1e-12);
  EXPECT_NEAR(p(0, 4), 12.0, 1e-12);
  EXPECT_NEAR(p(0, 7), 17.0, 1e-12);
  // Frame 1: the arm's Xposition channel replaces its OFFSET x (7), and its 90 degree Z rotation
  // swings the end site from +Y to -X.
  EXPECT_NEAR(p(1, 3), 7.0, 1e-12);
  EXPECT_NEAR(p(1, 4), 10.0, 1e-12);
  EXPECT_NEAR(p(1, 6), 7.0 - 5.0, 1e-12);
  EXPECT_NEAR(p(1, 7), 10.0, 1e-12);
}

TEST(BvhParser, EulerOrderMatters) {
  // Rz(90) * Rx(90) vs Rx(90) * Rz(90) on the child offset (0, 1, 0) give different points.
  auto end_of = [](const std::string& channels) {
    const std::string text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 " + channels +
                             "\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n90 90\n";
    const BvhMatrix p = BvhJointPositions(ParseBvh(text, "order.bvh"));
    return Eigen::Vector3d(p(0, 3), p(0, 4), p(0, 5));
  };
  // Rz Rx (0,1,0): Rx -> (0,0,1), Rz leaves it: (0,0,1).
  EXPECT_TRUE(end_of("Zrotation Xrotation").isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  // Rx Rz (0,1,0): Rz -> (-1,0,0), Rx leaves it: (-1,0,0).
  EXPECT_TRUE(end_of("Xrotation Zrotation").isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));
}

TEST(BvhParser, ResamplingKeepsBoneLengthsAndTiming) {
  // 30 fps, 31 frames (1 s) of a rotating arm -> 21 frames at 20 fps.
  std::string text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n"
                     "MOTION\nFrames: 31\nFrame Time: 0.0333333333333\n";
  for (int f = 0; f < 31; ++f) text += std::to_string(f * 0.1) + " 0 " + std::to_string(f * 6.0) + "\n";
  const BvhClip clip = ParseBvh(text, "spin.bvh");
  const BvhMatrix p = BvhJointPositionsResampled(clip, 20.0);
  ASSERT_EQ(p.rows(), 21);
  for (int k = 0; k < p.rows(); ++k) {
    const double t = k / 20.0;
    EXPECT_NEAR(p(k, 0), 3.0 * t, 1e-9);  // 0.1 per source frame = 3 units/s, linear
    EXPECT_NEAR(std::hypot(p(k, 3) - p(k, 0), p(k, 4) - p(k, 1)), 1.0, 1e-12);
    const double angle = 180.0 * t * M_PI / 180.0;  // 6 degrees per source frame = 180 deg/s
    EXPECT_NEAR(p(k, 3) - p(k, 0), -std::sin(angle), 1e-9);
  }
}

TEST(BvhParser, BadInputIsAnInputErrorWithTheLine) {
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0\n",
                 "bad.bvh:5: unknown channel 'Wrotation'");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n", "expected a MOTION section");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nFRAMES\n", "bad.bvh:7: expected ROOT or a MOTION");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2\n3\n",
                 "bad.bvh:11: frame 2 has 1 values, expected 2");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1\n2\n",
                 "expected 3 frames");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\nnan\n",
                 "bad.bvh:10: expected a finite number");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 nan 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "bad.bvh:4:");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0\n1\n",
                 "bad.bvh:9: expected a frame time");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n", "has no OFFSET");
  ExpectBvhError("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nEnd Site\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n}\n}\n",
                 "bad.bvh:8: an End Site has no CHANNELS");
  ExpectBvhError("MOTION\n", "bad.bvh:1: expected 'HIERARCHY'");
  ExpectBvhError("", "expected HIERARCHY");
}

// A minimal LAFAN1-named skeleton (Y-up, centimetres, standing), written by the test.
std::string LafanSkeleton(double scale, bool z_up, int frames, double walk_cm_per_frame) {
  struct Node {
    const char* name;
    const char* parent;
    double x, y, z;
  };
  const Node nodes[] = {{"Hips", nullptr, 0, 95, 0},          {"LeftUpLeg", "Hips", 9, -5, 0},
                        {"LeftLeg", "LeftUpLeg", 0, -42, 0},   {"LeftFoot", "LeftLeg", 0, -42, 0},
                        {"LeftToe", "LeftFoot", 0, -6, 13},    {"RightUpLeg", "Hips", -9, -5, 0},
                        {"RightLeg", "RightUpLeg", 0, -42, 0}, {"RightFoot", "RightLeg", 0, -42, 0},
                        {"RightToe", "RightFoot", 0, -6, 13},  {"Spine", "Hips", 0, 12, 0},
                        {"Spine1", "Spine", 0, 13, 0},         {"Spine2", "Spine1", 0, 13, 0},
                        {"Neck", "Spine2", 0, 20, 0},          {"Head", "Neck", 0, 10, 0},
                        {"LeftShoulder", "Spine2", 6, 15, 0},  {"LeftArm", "LeftShoulder", 12, 0, 0},
                        {"LeftForeArm", "LeftArm", 0, -27, 0}, {"LeftHand", "LeftForeArm", 0, -26, 0},
                        {"RightShoulder", "Spine2", -6, 15, 0}, {"RightArm", "RightShoulder", -12, 0, 0},
                        {"RightForeArm", "RightArm", 0, -27, 0}, {"RightHand", "RightForeArm", 0, -26, 0}};
  auto offset = [&](const Node& n) {
    double x = n.x * scale, y = n.y * scale, z = n.z * scale;
    if (z_up) return std::to_string(x) + " " + std::to_string(-z) + " " + std::to_string(y);  // Y-up -> Z-up
    return std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z);
  };
  std::string text = "HIERARCHY\n";
  // Depth-first writer.
  std::function<void(const Node&, int)> write = [&](const Node& node, int depth) {
    const std::string pad(2 * depth, ' ');
    text += pad + (node.parent ? "JOINT " : "ROOT ") + node.name + "\n" + pad + "{\n";
    text += pad + "  OFFSET " + offset(node) + "\n";
    text += pad + (node.parent ? "  CHANNELS 3 Zrotation Xrotation Yrotation\n"
                               : "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
    bool child = false;
    for (const Node& other : nodes) {
      if (other.parent && std::string(other.parent) == node.name) {
        write(other, depth + 1);
        child = true;
      }
    }
    if (!child) text += pad + "  End Site\n" + pad + "  {\n" + pad + "    OFFSET 0 0 0\n" + pad + "  }\n";
    text += pad + "}\n";
  };
  write(nodes[0], 0);
  text += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.0333333\n";
  for (int f = 0; f < frames; ++f) {
    const double forward = f * walk_cm_per_frame * scale;
    const std::string root = z_up ? "0 " + std::to_string(-forward) + " " + std::to_string(95 * scale)
                                  : "0 " + std::to_string(95 * scale) + " " + std::to_string(forward);
    text += root + " 0 0 0";
    for (size_t j = 1; j < sizeof(nodes) / sizeof(nodes[0]); ++j) text += " 0 0 0";
    text += "\n";
  }
  return text;
}

TEST(BvhImport, DetectsRigUnitAndUpAxis) {
  const ImportedBvh cm = ConvertBvh(ParseBvh(LafanSkeleton(1.0, false, 10, 0.0), "lafan_cm.bvh"));
  EXPECT_EQ(cm.info.rig, "lafan1");
  EXPECT_EQ(cm.info.unit, "cm");
  EXPECT_EQ(cm.info.up_axis, "y");
  EXPECT_DOUBLE_EQ(cm.info.source_fps, 1.0 / 0.0333333);
  // 10 frames at 30 fps (0.3 s, with the frame time rounded to 0.0333333) -> 7 frames at 20 fps.
  EXPECT_EQ(cm.joints.rows(), 7);
  // Head joint 95 + 12 + 13 + 13 + 20 + 10 = 163 cm above the hips' origin, feet at 95 - 5 - 84 - 6.
  EXPECT_NEAR(JointAt(cm.joints, 0, kHead).y(), (163.0 - 0.0) / 100.0, 1e-9);
  EXPECT_NEAR(std::min(JointAt(cm.joints, 0, kLeftFoot).y(), JointAt(cm.joints, 0, kLeftAnkle).y()), 0.0, 1e-12);
  EXPECT_NEAR(JointAt(cm.joints, 0, kLeftHip).x(), 0.09, 1e-9);  // left stays at +X

  const ImportedBvh m = ConvertBvh(ParseBvh(LafanSkeleton(0.01, false, 10, 0.0), "lafan_m.bvh"));
  EXPECT_EQ(m.info.unit, "m");
  EXPECT_LT((m.joints - cm.joints).cwiseAbs().maxCoeff(), 1e-9);

  const ImportedBvh z = ConvertBvh(ParseBvh(LafanSkeleton(1.0, true, 10, 0.0), "lafan_z.bvh"));
  EXPECT_EQ(z.info.up_axis, "z");
  EXPECT_LT((z.joints - cm.joints).cwiseAbs().maxCoeff(), 1e-9);

  BvhImportOptions given;
  given.rig = "lafan1";
  given.metres_per_unit = 0.02;
  given.up_axis = "y";
  const ImportedBvh scaled = ConvertBvh(ParseBvh(LafanSkeleton(1.0, false, 10, 0.0), "lafan.bvh"), given);
  EXPECT_NEAR(JointAt(scaled.joints, 0, kHead).y(), 2.0 * JointAt(cm.joints, 0, kHead).y(), 1e-9);
}

TEST(BvhImport, WalkingForwardKeepsLeftOnTheLeft) {
  // Root moving along +Z (2 cm per frame at 30 fps = 0.6 m/s); the left hip stays at +X.
  const ImportedBvh walk = ConvertBvh(ParseBvh(LafanSkeleton(1.0, true, 31, 2.0), "walk.bvh"));
  const int last = static_cast<int>(walk.joints.rows()) - 1;
  const Eigen::Vector3d travel = JointAt(walk.joints, last, kPelvis) - JointAt(walk.joints, 0, kPelvis);
  EXPECT_NEAR(travel.norm() / (last / 20.0), 0.6, 1e-6);
  const Eigen::Vector3d left = Eigen::Vector3d::UnitY().cross(travel.normalized());
  EXPECT_GT((JointAt(walk.joints, 0, kLeftHip) - JointAt(walk.joints, 0, kRightHip)).dot(left), 0.15);
}

TEST(BvhImport, UnknownRigAndBadOptionsAreInputErrors) {
  const char* text = "HIERARCHY\nROOT Pelvis\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n"
                     "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 0 0\n";
  try {
    ConvertBvh(ParseBvh(text, "odd.bvh"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("odd.bvh: unknown rig"), std::string::npos) << e.what();
  }
  BvhImportOptions options;
  options.rig = "bandai";
  try {
    ConvertBvh(ParseBvh(LafanSkeleton(1.0, false, 3, 0.0), "lafan.bvh"), options);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rig 'bandai' needs joints"), std::string::npos) << e.what();
  }
  options.rig = "nonsense";
  EXPECT_THROW(ConvertBvh(ParseBvh(LafanSkeleton(1.0, false, 3, 0.0), "lafan.bvh"), options), InputError);
}

TEST(BvhImport, MixamoNamesMatchAfterTheNamespace) {
  std::string text = LafanSkeleton(1.0, false, 4, 0.0);
  for (const char* toe : {"LeftToe", "RightToe"}) {
    const std::string from = std::string(toe) + "\n", to = std::string(toe) + "Base\n";
    text.replace(text.find(from), from.size(), to);
  }
  for (size_t at = text.find("JOINT "); at != std::string::npos; at = text.find("JOINT ", at + 1)) {
    text.insert(at + 6, "mixamorig:");
  }
  const ImportedBvh imported = ConvertBvh(ParseBvh(text, "mixamo.bvh"));
  EXPECT_EQ(imported.info.rig, "mixamo");
}

TEST(BvhCli, ImportBvhBadInputsExitTwo) {
  const std::string dir = test::TempDir();
  namespace fs = std::filesystem;
  fs::create_directories(dir + "/unknown_channel");
  WriteFileAtomically(dir + "/unknown_channel/a.bvh",
                      "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Qrotation\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0\n");
  test::CliResult result = test::RunCli("motion import-bvh " + dir + "/unknown_channel --out " + dir + "/out1");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("a.bvh:5: unknown channel 'Qrotation'"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/out1"));

  fs::create_directories(dir + "/no_motion");
  WriteFileAtomically(dir + "/no_motion/b.bvh", "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n");
  result = test::RunCli("motion import-bvh " + dir + "/no_motion --out " + dir + "/out2");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("b.bvh:6: expected a MOTION section"), std::string::npos) << result.output;

  result = test::RunCli("motion import-bvh " + dir + "/does_not_exist --out " + dir + "/out3");
  EXPECT_EQ(result.exit_code, 2) << result.output;

  fs::create_directories(dir + "/good");
  WriteFileAtomically(dir + "/good/walk1_subject1.bvh", LafanSkeleton(1.0, false, 12, 1.0));
  result = test::RunCli("motion import-bvh " + dir + "/good --out " + dir + "/out4 --unit zoll");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  result = test::RunCli("motion import-bvh " + dir + "/good --out " + dir + "/out4");
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(fs::exists(dir + "/out4/new_joint_vecs/walk1_subject1.npy"));
  // No label file: the file name's first word ("walk") is the label.
  EXPECT_NE(ReadFileToString(dir + "/out4/texts/walk1_subject1.txt").find("walk"), std::string::npos);
}

}  // namespace
}  // namespace rfb::motion
