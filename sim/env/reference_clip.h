// A robot reference motion as plain data: the layout of mjlab/BeyondMimic motion files
// (REFERENCES.md §4a), so that the tracking environment reads references without knowing where
// they came from (`rfb retarget`, mjlab tools, Unitree's retargeting CSVs; the loaders live in
// methods/tracker). World frame Z-up, metres, quaternions wxyz.
#pragma once

#include <string>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct ReferenceClip {
  std::string name;                      // clip id (the human clip's id when made from one)
  std::string category;                  // motion category ("walk", "dance", ...); "" when unknown
  std::string source;                    // the file it was read from, for messages
  double fps = 50.0;                     // frames per second
  std::vector<std::string> joint_names;  // the hinge joints of joint_pos, model qpos order
  std::vector<std::string> body_names;   // the bodies of body_*, model order, world excluded
  RowMatrix joint_pos;                   // T x J, rad
  RowMatrix joint_vel;                   // T x J, rad/s
  RowMatrix body_pos_w;                  // T x 3B, m, world
  RowMatrix body_quat_w;                 // T x 4B, wxyz, world
  RowMatrix body_lin_vel_w;              // T x 3B, m/s, world
  RowMatrix body_ang_vel_w;              // T x 3B, rad/s, world
  // Where the frames come from in the human clip (the latent-driven student reads the human
  // clip's latents on the robot's clock): robot frame k shows human time human_start_s + k / fps.
  std::string human_clip;                // "" when the reference has no human source
  double human_fps = 0.0;                // 20 for HumanML3D
  double human_start_s = 0.0;

  int frames() const { return static_cast<int>(joint_pos.rows()); }
  double duration() const { return frames() > 1 ? (frames() - 1) / fps : 0.0; }  // s
  int FindBody(const std::string& body) const;   // -1 when absent
  int FindJoint(const std::string& joint) const;  // -1 when absent
};

// Checks sizes and values (finite, unit quaternions to 1e-3, at least 2 frames, fps > 0);
// throws InputError naming clip.source and the field.
void ValidateReferenceClip(const ReferenceClip& clip);

// A reference from a qpos trajectory of a floating-base model (T x nq at `fps`): joint angles of
// every hinge joint, body poses by forward kinematics, velocities by central differences
// (one-sided at the ends; angular velocity from the relative rotation, world frame); quaternion
// signs kept continuous in time.
ReferenceClip ReferenceClipFromQpos(const RobotModel& model, const RowMatrix& qpos, double fps, const std::string& name = "");

// The largest |joint velocity| of the clip (rad/s) and where: joint index and frame.
struct JointSpeedPeak {
  double speed = 0.0;
  int joint = -1, frame = -1;
};
JointSpeedPeak PeakJointSpeed(const ReferenceClip& clip);

// The reference at time t (s, clamped to [0, duration]) for a subset of its bodies: positions,
// joint values and velocities interpolated linearly between the two nearest frames,
// orientations by slerp.
struct ReferenceSample {
  VecX joint_pos, joint_vel;             // J
  std::vector<Vec3> body_pos, body_lin_vel, body_ang_vel;
  std::vector<Quat> body_quat;
};
void SampleReferenceClip(const ReferenceClip& clip, double t, const std::vector<int>& bodies, ReferenceSample* out);

}  // namespace rfb::sim
