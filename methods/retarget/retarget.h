// GMR-style retargeting of human motion (HumanML3D's 22 SMPL joints, Y-up) to a Unitree G1
// reference motion (29 DoF, Z-up), on the project's own kinematics (sim/kin). REFERENCES.md §10.
//
// Per clip:
//   1. checks: 66 columns (22 joints x 3), at least 2 frames, finite values, no zero-length bone;
//   2. the joints go to the robot world (methods/motion ToRobotWorld, the one frame conversion)
//      and are resampled to the output rate (50 Hz) by linear interpolation in time;
//   3. scaling (GMR): every keypoint is placed relative to the pelvis with
//      height_ratio * table[body] (0.9 trunk and legs, 0.8 arms), the pelvis itself with its
//      own entry. GMR assumes a 1.8 m human; here the height ratio is measured per clip so that
//      the leg entry maps the human's straight-leg pelvis height (hip offset, thigh, shin, flat
//      foot) onto the G1's times `leg_reach_fraction`: the feet stay reachable and the floor
//      (y = 0) stays at z = 0;
//   4. body frames from bone directions: pelvis (hips, spine), torso (collars, neck), shins
//      (knee hinge plane), forearms (elbow hinge plane), feet (ankle -> toe, levelled by the clip's
//      own flat-foot pitch, no roll). Each is mapped onto its G1 link by a constant offset
//      measured on the G1's own keypoints in its "stand" pose (same construction on both sides);
//   5. two-stage damped least-squares IK per frame, warm-started from the previous frame:
//      stage 1 pelvis and toe positions (weight 100) and all orientations (10); stage 2 adds the
//      hip, knee, shoulder, elbow and wrist positions (10) with orientations at 5. Each stage
//      iterates while the task error falls by more than `convergence_tolerance`, at most
//      `max_iterations` times; joint limits (and optionally a joint-speed limit) are box
//      constraints handled by an active set; the floor is a one-sided task on the sole sites, and
//      a planted human foot pins its robot foot (targets held from the stance's first frame,
//      weight x10). A frame whose stage stopped at the iteration cap while still improving is
//      flagged as not converged;
//   6. ground alignment from the robot's feet: the clip is moved vertically so that its lowest
//      sole point (heel and toe sites of both feet, over all frames) is on z = 0;
//   7. the reference: joint positions, finite-difference velocities, every body's world pose
//      and velocity, foot-contact labels.
// Heading: nothing depends on the world yaw (no Euler angles, no yaw unwrapping), so a clip
// turned about the vertical gives the same joint trajectory and the same motion turned.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/metrics/foot_contact.h"
#include "methods/motion/skeleton.h"
#include "sim/kin/kinematics.h"
#include "sim/model/robot_model.h"

namespace rfb::retarget {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One keypoint of the G1 <- SMPL body map (GMR's table): a site of the robot model and the
// human joint it follows, with GMR's scale entry and the IK position weights of both stages.
struct Keypoint {
  std::string name;        // "pelvis", "left_toe", ...
  std::string robot_site;  // site of the G1 model
  int human_joint = 0;     // motion::Joint
  double scale = 1.0;      // GMR table entry (times the height ratio)
  double weight_stage1 = 0.0;
  double weight_stage2 = 0.0;
};

// The keypoints in report order: pelvis, left/right hip, knee, toe, shoulder, elbow, wrist.
const std::vector<Keypoint>& DefaultKeypoints();

struct RetargetOptions {
  std::string model_path = "data/robots/g1/g1_29dof.xml";  // relative paths: from the working directory
  double input_fps = motion::kHumanML3DFps;
  double output_fps = 50.0;
  // 0 = measured per clip (see step 3 above); a positive value is used as given.
  double height_ratio = 0.0;
  double leg_reach_fraction = 0.96;  // scaled straight-leg human pelvis height / the G1's
  // Toe heights below this keep the human's value (see the keypoint targets in retarget.cpp);
  // 0 = scale them like every other height.
  double foot_clearance_m = 0.05;
  double leg_scale = 0.9;            // GMR table: pelvis, spine, hips, knees, feet
  double arm_scale = 0.8;            // GMR table: shoulders, elbows, wrists
  double orientation_weight_stage1 = 10.0;
  double orientation_weight_stage2 = 5.0;
  // While a human foot is planted (toe within 2 cm of the floor, toe and ankle slower than
  // 5 cm/s) the robot foot's targets stay where the stance began and weigh this much more.
  double planted_foot_weight_factor = 10.0;
  // No-slip task: a sole site (heel, toe, sole centre) within no_slip_height_m of the floor in the
  // previous frame and in this one keeps its horizontal position, with this weight (0 = off).
  // 3 cm, above the 2 cm contact height of the Skate metric, so that a point counted as in contact
  // at the source frame times (between output frames) is already held.
  double no_slip_weight = 100.0;
  double no_slip_height_m = 0.03;
  int max_iterations = 10;              // per stage and frame (GMR: 10)
  int first_frame_iterations = 60;      // the first frame starts far from its solution
  double convergence_tolerance = 1e-3;  // stop when the task error falls by less (m / rad)
  double damping = 1e-2;                // Levenberg damping on the weighted normal equations
  bool velocity_limit = false;          // limit every joint's speed to max_joint_speed
  double max_joint_speed = 3.0 * 3.14159265358979323846;  // rad/s (GMR: 3 pi)
  // Per-joint speed limits (rad/s, by hinge name, every hinge of the model), e.g. the robot's
  // motor limits (data/robots/g1/joint_speed_limits.toml); with velocity_limit they replace
  // max_joint_speed. An InputError names a hinge without a limit or a name that is no hinge.
  std::map<std::string, double> joint_speed_limits;
  // Foot contact labels of the output: a foot touches when one of its sole points is at most
  // this high and moves at most this fast.
  double contact_height_m = 0.02;
  double contact_speed_m_s = 0.3;
};

// Per-frame diagnostics of the IK.
struct FrameDiagnostics {
  int iterations_stage1 = 0;
  int iterations_stage2 = 0;
  bool converged = true;         // both stages stopped because the error stopped falling
  bool speed_limited = false;    // a joint-speed bound was active in the final solution
};

// A G1 reference motion in the fields of mjlab/BeyondMimic motion files (world frame, Z-up,
// quaternions wxyz), plus what the retargeter knows about it.
struct ReferenceMotion {
  double fps = 50.0;
  std::vector<std::string> joint_names;  // the 29 hinge joints in qpos order
  std::vector<std::string> body_names;   // every body but the world, model order (pelvis first)
  RowMatrix joint_pos;                   // T x 29, rad
  RowMatrix joint_vel;                   // T x 29, rad/s (central differences)
  RowMatrix body_pos_w;                  // T x 3B, m
  RowMatrix body_quat_w;                 // T x 4B, wxyz
  RowMatrix body_lin_vel_w;              // T x 3B, m/s
  RowMatrix body_ang_vel_w;              // T x 3B, rad/s, world frame
  RowMatrix qpos;                        // T x 36: root xyz, root quat wxyz, joints
  metrics::ContactLabels foot_contact;   // T x 2: left, right

  // Retargeting results used by the quality report.
  RowMatrix keypoint_targets;            // T x 3K, the scaled human targets (after alignment)
  RowMatrix keypoint_positions;          // T x 3K, the robot's keypoint sites
  RowMatrix sole_points;                 // T x 18: SolePointSites() in order
  RowMatrix ankle_points;                // T x 6: left, right ankle-roll sites (0.035 m above the sole)
  std::vector<FrameDiagnostics> frames;
  double height_ratio = 0.0;
  double ground_shift_m = 0.0;           // vertical shift applied by the ground alignment

  int num_frames() const { return static_cast<int>(joint_pos.rows()); }
};

// Names of the sole points in ReferenceMotion::sole_points, in order.
const std::array<std::string, 6>& SolePointSites();

class Retargeter {
 public:
  explicit Retargeter(const RetargetOptions& options = {});
  ~Retargeter();
  Retargeter(const Retargeter&) = delete;
  Retargeter& operator=(const Retargeter&) = delete;

  // Human joints (Y-up, metres, T x 66 at options.input_fps) -> G1 reference at output_fps.
  // `source` names the clip in errors. Throws InputError for a wrong joint count, fewer than
  // 2 frames, non-finite values or a zero-length bone.
  ReferenceMotion Retarget(const motion::JointPositions& joints, const std::string& source = "") const;

  const RetargetOptions& options() const;
  const sim::RobotModel& model() const;

  struct Impl;  // the model, its keypoint sites and the frame calibration (retarget.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

// Checks a human clip as Retarget does (throws InputError naming `source`).
void ValidateHumanJoints(const motion::JointPositions& joints, const std::string& source);

// Linear resampling of frames x columns data from `from_fps` to `to_fps` over the same time
// span: floor((T - 1) * to / from) + 1 frames.
RowMatrix ResampleLinear(const RowMatrix& frames, double from_fps, double to_fps);

}  // namespace rfb::retarget
