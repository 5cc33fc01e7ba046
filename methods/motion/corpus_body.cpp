#include "methods/motion/corpus_body.h"

#include <algorithm>
#include <cmath>

namespace rfb::motion::corpus {
namespace {

Vector3d Mirror(const Vector3d& left, Side side) {
  return side == kLeft ? left : Vector3d(-left.x(), left.y(), left.z());
}

// Fractions of the spine bend carried by spine1, spine2 and spine3.
constexpr double kSpineShare[3] = {0.35, 0.35, 0.30};

}  // namespace

BodyShape BodyShape::FromScale(double s) {
  BodyShape b;
  b.scale = s;
  // Proportions of HumanML3D's skeleton (bone lengths of its processed clips), symmetrised.
  b.hip_offset = s * Vector3d(0.065, -0.080, 0.0);
  b.thigh = s * 0.390;
  b.shin = s * 0.430;
  // Flat foot: the ball of the foot ("foot" joint) on the floor, as in HumanML3D where the
  // lowest joint of a clip (a toe joint when standing) is put at y = 0; ankle 5.5 cm up.
  b.ankle_height = s * 0.055;
  b.foot_vector = s * Vector3d(0.0, -0.055, 0.135);
  b.spine1 = s * Vector3d(0.0, 0.125, -0.030);
  b.spine2 = s * Vector3d(0.0, 0.135, 0.025);
  b.spine3 = s * Vector3d(0.0, 0.056, 0.005);
  b.neck = s * Vector3d(0.0, 0.215, -0.025);
  b.head = s * Vector3d(0.0, 0.095, 0.040);
  b.collar = s * Vector3d(0.070, 0.115, -0.010);
  b.shoulder = s * Vector3d(0.125, -0.035, -0.010);
  b.upper_arm = s * 0.260;
  b.forearm = s * 0.265;
  return b;
}

BodyShape BodyShape::FromProportions(double s, const BodyProportions& p) {
  BodyShape b = FromScale(s);
  const double hip = b.hip_offset.norm();
  b.hip_offset = hip * Vector3d(std::cos(p.hip_drop), -std::sin(p.hip_drop), 0.0);
  const double foot = b.foot_vector.norm();
  b.foot_vector = foot * Vector3d(0.0, -std::sin(p.foot_pitch), std::cos(p.foot_pitch));
  b.ankle_height = -b.foot_vector.y();
  b.arm_hang_abduction = p.arm_hang_abduction;
  b.arm_carry_flexion = p.arm_carry_flexion;
  b.arm_carry_bend = p.arm_carry_bend;
  b.arm_carry_abduction = p.arm_carry_abduction;
  // Directions of the upright posture (unit vectors, blended with the defaults by rig_posture).
  auto blend = [&](Vector3d& bone, const Vector3d& upright, double w) {
    const double length = bone.norm();
    bone = (length * ((1.0 - w) * bone.normalized() + w * upright.normalized()).normalized()).eval();
  };
  const double neck_w = p.neck_posture < 0.0 ? p.rig_posture : p.neck_posture;
  const double shoulder_w = p.shoulder_posture < 0.0 ? p.rig_posture : p.shoulder_posture;
  blend(b.spine1, Vector3d(0.0, 1.0, -0.05), p.rig_posture);
  blend(b.spine2, Vector3d(0.0, 1.0, -0.05), p.rig_posture);
  blend(b.spine3, Vector3d(0.0, 1.0, -0.04), p.rig_posture);
  blend(b.neck, Vector3d(0.0, 1.0, -0.02), neck_w);
  blend(b.head, Vector3d(0.0, 1.0, 0.09), neck_w);
  blend(b.shoulder, Vector3d(0.94, -0.14, -0.31), shoulder_w);
  Vector3d* spine[3] = {&b.spine1, &b.spine2, &b.spine3};
  for (int k = 0; k < 3; ++k) *spine[k] = Eigen::AngleAxisd(p.spine_roll[k], Vector3d::UnitZ()) * *spine[k];
  return b;
}

double BodyShape::PelvisHeightForExtension(double extension) const {
  return ankle_height + extension * LegLength() - hip_offset.y();
}

// Written out (not via AngleAxis) so that the vertical axis is kept exactly: a flat foot's ball
// lands on the floor at exactly y = 0, not at +-1e-17.
Eigen::Matrix3d YawRotation(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d r;
  r << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return r;
}

Eigen::Matrix3d PitchRotation(double pitch) {
  const double c = std::cos(pitch), s = std::sin(pitch);
  Eigen::Matrix3d r;
  r << 1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c;
  return r;
}

Eigen::Matrix3d RotationFromVector(const Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Vector3d HeadingForward(double heading) { return {std::sin(heading), 0.0, std::cos(heading)}; }
Vector3d HeadingLeft(double heading) { return {std::cos(heading), 0.0, -std::sin(heading)}; }

Eigen::Matrix3d PelvisRotation(const PoseFrame& pose) {
  return YawRotation(pose.heading) * RotationFromVector(pose.pelvis_tilt);
}

Eigen::Matrix3d ChestRotation(const PoseFrame& pose) {
  return PelvisRotation(pose) * RotationFromVector(pose.spine_bend);
}

Vector3d HipPosition(const BodyShape& body, const PoseFrame& pose, Side side) {
  return pose.pelvis + PelvisRotation(pose) * Mirror(body.hip_offset, side);
}

Vector3d AnklePosition(const PoseFrame& pose, Side side) {
  const FootPose& foot = pose.foot[side];
  if (foot.relative_weight <= 0.0) return foot.world;
  const Vector3d relative = pose.pelvis + YawRotation(pose.heading) * foot.relative;
  return (1.0 - foot.relative_weight) * foot.world + foot.relative_weight * relative;
}

Vector3d ShoulderPosition(const BodyShape& body, const PoseFrame& pose, Side side) {
  const Eigen::Matrix3d pelvis_rotation = PelvisRotation(pose);
  const Eigen::Matrix3d bend = RotationFromVector(pose.spine_bend);
  const Eigen::Matrix3d r1 = pelvis_rotation * RotationFromVector(kSpineShare[0] * pose.spine_bend);
  const Eigen::Matrix3d r2 = r1 * RotationFromVector(kSpineShare[1] * pose.spine_bend);
  const Eigen::Matrix3d chest = pelvis_rotation * bend;
  const Vector3d spine3 = pose.pelvis + pelvis_rotation * body.spine1 + r1 * body.spine2 + r2 * body.spine3;
  const double shrug = side == kLeft ? pose.shrug[side] : -pose.shrug[side];
  const Eigen::Matrix3d lift = Eigen::AngleAxisd(shrug, Vector3d::UnitZ()).toRotationMatrix();
  return spine3 + chest * Mirror(body.collar, side) + chest * lift * Mirror(body.shoulder, side);
}

bool SolveTwoBone(const Vector3d& root, const Vector3d& target, double a, double b, const Vector3d& pole,
                  Vector3d* middle, Vector3d* end) {
  Vector3d to_target = target - root;
  double distance = to_target.norm();
  const double max_reach = a + b;
  const double min_reach = std::abs(a - b);
  bool reached = true;
  Vector3d direction = distance > 1e-12 ? Vector3d(to_target / distance) : Vector3d(0.0, -1.0, 0.0);
  if (distance > max_reach * (1.0 - 1e-9)) {
    distance = max_reach * (1.0 - 1e-9);
    reached = false;
  } else if (distance < min_reach + 1e-9) {
    distance = min_reach + 1e-9;
    reached = false;
  }
  // The bend plane contains the root-target line and the pole hint.
  Vector3d bend = pole - pole.dot(direction) * direction;
  if (bend.norm() < 1e-9) {
    bend = Vector3d::UnitZ() - direction.z() * direction;
    if (bend.norm() < 1e-9) bend = Vector3d::UnitX() - direction.x() * direction;
  }
  bend.normalize();
  const double along = (a * a - b * b + distance * distance) / (2.0 * distance);
  const double across = std::sqrt(std::max(0.0, a * a - along * along));
  *middle = root + along * direction + across * bend;
  *end = reached ? target : Vector3d(root + distance * direction);  // exactly on a reachable target
  return reached;
}

Eigen::Matrix<double, 1, 3 * kNumJoints> PoseToJoints(const BodyShape& body, const PoseFrame& pose,
                                                       PoseDiagnostics* diagnostics) {
  Eigen::Matrix<double, 1, 3 * kNumJoints> row;
  auto set = [&row](int joint, const Vector3d& p) { row.segment<3>(3 * joint) = p.transpose(); };

  const Eigen::Matrix3d heading_rotation = YawRotation(pose.heading);
  const Eigen::Matrix3d pelvis_rotation = PelvisRotation(pose);
  const Eigen::Matrix3d r1 = pelvis_rotation * RotationFromVector(kSpineShare[0] * pose.spine_bend);
  const Eigen::Matrix3d r2 = r1 * RotationFromVector(kSpineShare[1] * pose.spine_bend);
  const Eigen::Matrix3d chest = pelvis_rotation * RotationFromVector(pose.spine_bend);

  set(kPelvis, pose.pelvis);
  const Vector3d spine1 = pose.pelvis + pelvis_rotation * body.spine1;
  const Vector3d spine2 = spine1 + r1 * body.spine2;
  const Vector3d spine3 = spine2 + r2 * body.spine3;
  const Vector3d neck = spine3 + chest * body.neck;
  const Vector3d head = neck + chest * RotationFromVector(pose.head_turn) * body.head;
  set(kSpine1, spine1);
  set(kSpine2, spine2);
  set(kSpine3, spine3);
  set(kNeck, neck);
  set(kHead, head);

  for (Side side : {kLeft, kRight}) {
    // Leg.
    const Vector3d hip = pose.pelvis + pelvis_rotation * Mirror(body.hip_offset, side);
    const FootPose& foot = pose.foot[side];
    const Vector3d ankle_target = AnklePosition(pose, side);
    Vector3d knee_pole = foot.knee_pole.norm() > 1e-9 ? Vector3d(heading_rotation * foot.knee_pole)
                                                       : Vector3d(HeadingForward(foot.yaw) + HeadingForward(pose.heading));
    Vector3d knee, ankle;
    if (!SolveTwoBone(hip, ankle_target, body.thigh, body.shin, knee_pole, &knee, &ankle) && diagnostics) {
      ++diagnostics->leg_targets_out_of_reach;
    }
    const Eigen::Matrix3d foot_rotation = YawRotation(foot.yaw) * PitchRotation(foot.pitch);
    const Vector3d toe = ankle + foot_rotation * body.foot_vector;
    set(side == kLeft ? kLeftHip : kRightHip, hip);
    set(side == kLeft ? kLeftKnee : kRightKnee, knee);
    set(side == kLeft ? kLeftAnkle : kRightAnkle, ankle);
    set(side == kLeft ? kLeftFoot : kRightFoot, toe);

    // Arm.
    const double shrug = side == kLeft ? pose.shrug[side] : -pose.shrug[side];
    const Eigen::Matrix3d lift = Eigen::AngleAxisd(shrug, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d collar = spine3 + chest * Mirror(body.collar, side);
    const Vector3d shoulder = collar + chest * lift * Mirror(body.shoulder, side);
    const ArmPose& arm = pose.arm[side];
    Vector3d elbow, wrist;
    if (!SolveTwoBone(shoulder, shoulder + chest * arm.hand, body.upper_arm, body.forearm, chest * arm.pole, &elbow,
                      &wrist) &&
        diagnostics) {
      ++diagnostics->arm_targets_out_of_reach;
    }
    set(side == kLeft ? kLeftCollar : kRightCollar, collar);
    set(side == kLeft ? kLeftShoulder : kRightShoulder, shoulder);
    set(side == kLeft ? kLeftElbow : kRightElbow, elbow);
    set(side == kLeft ? kLeftWrist : kRightWrist, wrist);
  }
  return row;
}

Vector3d ArmDirection(Side side, double abduction, double flexion) {
  // Start hanging (-Y), raise sideways about the forward axis, then forwards about the lateral axis.
  const double sign = side == kLeft ? 1.0 : -1.0;
  const Eigen::Matrix3d sideways = Eigen::AngleAxisd(sign * abduction, Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d forwards = Eigen::AngleAxisd(-flexion, Vector3d::UnitX()).toRotationMatrix();
  return forwards * sideways * Vector3d(0.0, -1.0, 0.0);
}

ArmPose ArmFromAngles(const BodyShape& body, Side side, double abduction, double flexion, double reach) {
  ArmPose arm;
  const Vector3d direction = ArmDirection(side, abduction, flexion);
  arm.hand = std::clamp(reach, 0.05, 0.999) * body.ArmLength() * direction;
  // The elbow points backwards when the arm hangs, downwards when it is raised forwards or sideways.
  const double sign = side == kLeft ? 1.0 : -1.0;
  const double raised = std::clamp(std::max(std::abs(flexion), std::abs(abduction)) / (M_PI / 2.0), 0.0, 1.0);
  arm.pole = ((1.0 - raised) * Vector3d(0.3 * sign, 0.0, -1.0) + raised * Vector3d(0.3 * sign, -1.0, -0.3)).normalized();
  return arm;
}

ArmPose HangingArm(const BodyShape& body, Side side) {
  return ArmFromAngles(body, side, body.arm_hang_abduction, 0.04 + body.arm_carry_flexion, 0.97 - body.arm_carry_bend);
}

ArmPose BlendArm(const ArmPose& a, const ArmPose& b, double weight) {
  ArmPose out;
  out.hand = (1.0 - weight) * a.hand + weight * b.hand;
  out.pole = (1.0 - weight) * a.pole + weight * b.pole;
  if (out.pole.norm() < 1e-9) out.pole = b.pole;
  return out;
}

}  // namespace rfb::motion::corpus
