// The synthetic corpus's kinematic body: a 22-joint SMPL-layout skeleton with fixed bone lengths,
// a per-frame pose description, and the conversion pose -> joint positions (with analytic
// two-bone inverse kinematics for legs and arms).
//
// Frames (human motion convention, skeleton.h): Y-up, metres. A body facing heading psi looks
// along (sin psi, 0, cos psi); its left is up x forward = (cos psi, 0, -sin psi). psi = 0 faces +Z
// with the left side at +X, as HumanML3D. Positive pitch bends forward, positive yaw turns left.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "methods/motion/skeleton.h"

namespace rfb::motion::corpus {

using Eigen::Vector3d;

enum Side : int { kLeft = 0, kRight = 1 };

// How one body (or one capture rig's joint placement) differs from HumanML3D's proportions in
// the directions that the features keep (they normalise bone lengths, not bone directions).
// Real captures differ exactly there: e.g. Bandai's rig puts the hip joints further apart (hip
// width 0.21 m in the features vs 0.14) and the ball of the foot lower under the ankle.
struct BodyProportions {
  double hip_drop = 0.888;         // rad, pelvis -> hip offset below the horizontal (its length kept)
  double foot_pitch = 0.387;       // rad, ankle -> ball of the foot below the horizontal (flat foot)
  double arm_hang_abduction = 0.10;  // rad, arms hanging at rest away from the sides
  // How the arms are carried, at rest and in a gait's swing: hands further forward (rad of
  // flexion), elbows more bent (less shoulder-wrist reach, fraction of the arm length), and in a
  // gait held further out (rad of abduction). 0: the defaults, nearly straight hanging arms.
  double arm_carry_flexion = 0.0;
  double arm_carry_bend = 0.0;
  double arm_carry_abduction = 0.0;
  // 0: the S-curved spine and forward head of HumanML3D's (SMPL's) skeleton, shoulders level with
  // the collars; 1: a capture rig's straight, upright spine chain, the head nearly upright and the
  // shoulder joints set back from the collars. Bone directions are blended, lengths kept.
  double rig_posture = 0.0;
  // The same blend for the neck and head, and for the shoulders, on their own (negative: rig_posture).
  double neck_posture = -1.0;
  double shoulder_posture = -1.0;
  // rad, spine1, spine2 and spine3 bones tilted sideways (about the forward axis): the small
  // left-right asymmetry of a real spine, or of a rig's spine joints placed off the midline.
  double spine_roll[3] = {0.0, 0.0, 0.0};
};

// Bone lengths and rest offsets, from HumanML3D's skeleton proportions (about 1.70 m tall at
// scale 1) times `scale`. Left-side offsets; the right side mirrors x.
struct BodyShape {
  double scale = 1.0;
  Vector3d hip_offset;        // pelvis -> left hip, pelvis frame
  double thigh = 0.0;         // hip -> knee
  double shin = 0.0;          // knee -> ankle
  double ankle_height = 0.0;  // ankle above the floor with the foot flat
  Vector3d foot_vector;       // ankle -> ball of the foot ("foot" joint), flat foot frame
  Vector3d spine1, spine2, spine3, neck, head;  // each from its parent, in the parent's frame
  Vector3d collar;            // spine3 -> left collar
  Vector3d shoulder;          // left collar -> left shoulder
  double upper_arm = 0.0;     // shoulder -> elbow
  double forearm = 0.0;       // elbow -> wrist
  double arm_hang_abduction = 0.10;  // rad, the hanging arms' rest pose (HangingArm)
  double arm_carry_flexion = 0.0;    // rad, BodyProportions
  double arm_carry_bend = 0.0;       // fraction of the arm length, BodyProportions
  double arm_carry_abduction = 0.0;  // rad, BodyProportions

  static BodyShape FromScale(double scale);
  // FromScale with the proportions' directions (the foot keeps its length, the ball of the foot
  // on the floor when the foot is flat).
  static BodyShape FromProportions(double scale, const BodyProportions& proportions);
  double LegLength() const { return thigh + shin; }
  double ArmLength() const { return upper_arm + forearm; }
  // Height of the ball-of-foot joint above the floor with the foot flat.
  double ToeHeight() const { return ankle_height + foot_vector.y(); }
  // Pelvis height at which a leg standing straight under its hip has the given extension
  // (hip-ankle distance / leg length).
  double PelvisHeightForExtension(double extension) const;
};

// One foot: where its ankle is and how the foot is turned. The ankle position is a blend of a
// world point and a point given relative to the pelvis (in the heading frame, origin at the
// pelvis), so that a foot can leave a world plant and follow the body without a jump.
struct FootPose {
  Vector3d world = Vector3d::Zero();     // ankle, world
  Vector3d relative = Vector3d::Zero();  // ankle relative to the pelvis, heading frame
  double relative_weight = 0.0;          // 0: world, 1: relative
  double yaw = 0.0;                      // foot heading, rad
  double pitch = 0.0;                    // toe down positive, rad
  bool planted = true;                   // in stance: fixed on the ground (or a ladder rung)
  Vector3d knee_pole = Vector3d::Zero(); // knee direction hint, heading frame; zero = forward
  // While building a clip: how far (m) a swinging foot may be out of the leg's reach before it
  // holds the pelvis down; it falls to 0 towards touch-down so that the pelvis is low enough to
  // land on the next plant.
  double reach_slack = 0.0;
};

// One arm: the wrist target relative to the shoulder, and the elbow direction hint, both in the
// chest (spine3) frame.
struct ArmPose {
  Vector3d hand = Vector3d::Zero();
  Vector3d pole = Vector3d::Zero();
};

// Everything that sets the joints at one frame.
struct PoseFrame {
  Vector3d pelvis = Vector3d::Zero();   // world
  double heading = 0.0;                 // rad
  Vector3d pelvis_tilt = Vector3d::Zero();  // rotation vector in the heading frame (pitch, yaw, roll)
  Vector3d spine_bend = Vector3d::Zero();   // rotation vector over spine1..3 (pitch, twist, roll)
  Vector3d head_turn = Vector3d::Zero();    // rotation vector of the head on the neck
  FootPose foot[2];
  ArmPose arm[2];
  double shrug[2] = {0.0, 0.0};         // collar elevation, rad (arms overhead lift the collars)
  // Used while building a clip, not by the joint computation: the pelvis height the action asks
  // for (lowered where a leg could not reach its foot; overridden in flight phases).
  double desired_height = 0.0;
};

Eigen::Matrix3d YawRotation(double yaw);
Eigen::Matrix3d PitchRotation(double pitch);  // about the foot's lateral axis, toe down positive
Eigen::Matrix3d RotationFromVector(const Vector3d& rotation_vector);
Vector3d HeadingForward(double heading);
Vector3d HeadingLeft(double heading);

// The pelvis frame (heading, then tilt) and the chest frame (pelvis, then the spine bend).
Eigen::Matrix3d PelvisRotation(const PoseFrame& pose);
Eigen::Matrix3d ChestRotation(const PoseFrame& pose);

// World position of a hip and of an ankle (the relative/world blend resolved).
Vector3d HipPosition(const BodyShape& body, const PoseFrame& pose, Side side);
Vector3d AnklePosition(const PoseFrame& pose, Side side);
// World shoulder position.
Vector3d ShoulderPosition(const BodyShape& body, const PoseFrame& pose, Side side);

// Analytic two-bone IK: the middle joint for a chain root -> middle -> end with bone lengths
// (a, b) reaching `target`, bent towards `pole`. The end lands on `target` when it is within
// reach; otherwise on the closest reachable point (returned in *end). Returns false then.
bool SolveTwoBone(const Vector3d& root, const Vector3d& target, double a, double b, const Vector3d& pole,
                  Vector3d* middle, Vector3d* end);

// Statistics of a conversion: how many targets were out of reach (legs must never be).
struct PoseDiagnostics {
  int leg_targets_out_of_reach = 0;
  int arm_targets_out_of_reach = 0;
};

// Joint positions of one pose (a row of 66 numbers, HumanML3D joint order).
Eigen::Matrix<double, 1, 3 * kNumJoints> PoseToJoints(const BodyShape& body, const PoseFrame& pose,
                                                       PoseDiagnostics* diagnostics = nullptr);

// Arm helpers. Abduction raises the arm sideways, flexion forwards (rad; 0 = hanging), reach is
// the shoulder-wrist distance as a fraction of the arm length (1 = straight).
Vector3d ArmDirection(Side side, double abduction, double flexion);
ArmPose ArmFromAngles(const BodyShape& body, Side side, double abduction, double flexion, double reach);
ArmPose HangingArm(const BodyShape& body, Side side);
ArmPose BlendArm(const ArmPose& a, const ArmPose& b, double weight);

}  // namespace rfb::motion::corpus
