// BVH (Biovision Hierarchy) motion files: parsing and forward kinematics.
//
// Supported: any number of ROOT hierarchies, JOINT and End Site nodes, OFFSET, CHANNELS in any
// order and count on any joint (position channels included), MOTION with Frames and Frame Time.
// Conventions (those of the common BVH writers: MotionBuilder, Blender, the CMU and LAFAN1 exports):
//   - a joint's local transform is T(translation) * R, where translation is its OFFSET with each
//     component that has a position channel replaced by that channel's value (so a joint whose
//     position channels repeat its OFFSET, as in the Bandai Namco files, is not moved twice);
//   - R is the product of the rotation channels in the order listed, each an active rotation
//     about the parent-local axis by the channel's value in degrees: "Zrotation Xrotation
//     Yrotation" means R = Rz * Rx * Ry;
//   - positions are in the file's own unit; the file's own up axis (see bvh_import.h for metres
//     and Y-up).
// Malformed input throws InputError with "file:line: what was expected".
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

namespace rfb::motion {

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

const char* ToString(BvhChannel channel);

struct BvhJoint {
  std::string name;                       // End Sites are named "<parent>_End"
  int parent = -1;                        // index into BvhClip::joints; -1 for a ROOT
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent, file units
  std::vector<BvhChannel> channels;       // in file order (empty for End Sites)
  int first_channel = 0;                  // column of channels[0] in BvhClip::values
  bool end_site = false;
  int line = 0;                           // where the node starts in the file
};

// Row-major matrix type used for the per-frame channel values and for joint positions.
using BvhMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct BvhClip {
  std::string source;                     // file name used in error messages
  std::vector<BvhJoint> joints;           // depth-first file order: parents before children
  double frame_time_s = 0.0;
  BvhMatrix values;                       // frames x channels, degrees and file units as written

  int num_frames() const { return static_cast<int>(values.rows()); }
  int num_channels() const { return static_cast<int>(values.cols()); }
  double fps() const { return 1.0 / frame_time_s; }
  int FindJoint(const std::string& name) const;  // -1 when absent
};

// Parses BVH text. `source` names the input in error messages.
BvhClip ParseBvh(std::string_view text, const std::string& source);

// Reads and parses a .bvh file.
BvhClip ReadBvhFile(const std::string& path);

// One joint's local transform: translation (file units) and rotation.
struct BvhLocalTransform {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

// Local transforms of every joint at one frame (End Sites: their offset, identity rotation).
std::vector<BvhLocalTransform> BvhLocalTransforms(const BvhClip& clip, int frame);

// World positions of every joint (End Sites included), 3 numbers per joint, from local transforms.
Eigen::Matrix<double, 1, Eigen::Dynamic> BvhForwardKinematics(const BvhClip& clip,
                                                              const std::vector<BvhLocalTransform>& locals);

// World positions of every joint at every source frame: frames x (3 * joints), file units.
BvhMatrix BvhJointPositions(const BvhClip& clip);

// World positions resampled to `fps`: the local rotations are interpolated (shortest-path slerp)
// and the local translations linearly between the two nearest source frames, then forward
// kinematics is applied, so bone lengths stay exact. Output frame k is at time k / fps; the last
// frame is the last one at or before the clip's end ((frames - 1) * frame_time), with a tolerance
// of 1e-3 output frame for rounded frame times (0.0333333 s for 30 fps).
BvhMatrix BvhJointPositionsResampled(const BvhClip& clip, double fps);

}  // namespace rfb::motion
