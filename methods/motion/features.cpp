#include "methods/motion/features.h"


#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "bench/metrics/foot_contact.h"
#include "sim/util/error.h"

namespace rfb::motion {

namespace {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;

// HumanML3D smooths the facing direction with scipy's gaussian_filter1d(sigma=20, mode='nearest'),
// whose kernel has radius int(4 * sigma + 0.5) = 80 frames.
constexpr double kHeadingSmoothingSigma = 20.0;
constexpr int kHeadingSmoothingRadius = 80;

Vec3 At(const JointPositions& joints, int frame, int joint) { return joints.row(frame).segment<3>(3 * joint).transpose(); }
void Set(JointPositions& joints, int frame, int joint, const Vec3& p) { joints.row(frame).segment<3>(3 * joint) = p.transpose(); }

// The shortest-arc rotation taking direction `from` to direction `to` (HumanML3D's qbetween).
// For opposite directions, where qbetween has no answer, a half turn about an axis normal to
// `from` is used.
Quat Between(const Vec3& from, const Vec3& to) {
  const Vec3 axis = from.cross(to);
  const double w = std::sqrt(from.squaredNorm() * to.squaredNorm()) + from.dot(to);
  Eigen::Vector4d q(w, axis.x(), axis.y(), axis.z());
  if (q.norm() < 1e-12 * std::max(1.0, from.squaredNorm() * to.squaredNorm())) {
    Vec3 normal = from.cross(Vec3::UnitX());
    if (normal.squaredNorm() < 1e-12) normal = from.cross(Vec3::UnitY());
    normal.normalize();
    return Quat(0.0, normal.x(), normal.y(), normal.z());
  }
  q.normalize();
  return Quat(q[0], q[1], q[2], q[3]);
}

// Horizontal facing direction from the hips and shoulders: up x across.
Vec3 ForwardFromAcross(const Vec3& across) {
  const Vec3 unit = across / across.norm();
  return Vec3::UnitY().cross(unit);
}

const SkeletonSpec& SkeletonOf(const FeatureOptions& options) {
  return options.skeleton ? *options.skeleton : HumanML3DSkeleton();
}

void ValidateJoints(const JointPositions& joints, const SkeletonSpec& skeleton) {
  const std::string what = "joint positions (" + skeleton.name + ")";
  if (joints.cols() != 3 * skeleton.num_joints)
    ThrowInputError(what, 0, "expected " + std::to_string(3 * skeleton.num_joints) + " columns (" +
                                 std::to_string(skeleton.num_joints) + " joints x 3), got " + std::to_string(joints.cols()));
  if (joints.rows() < 2) ThrowInputError(what, 0, "expected at least 2 frames, got " + std::to_string(joints.rows()));
  if (!joints.allFinite()) ThrowInputError(what, 0, "non-finite joint position");
  for (int t = 0; t < joints.rows(); ++t)
    for (int j = 1; j < skeleton.num_joints; ++j)
      if ((At(joints, t, j) - At(joints, t, skeleton.parents[j])).norm() < 1e-9)
        ThrowInputError(what, 0, "frame " + std::to_string(t) + ": zero-length bone " + skeleton.joint_names[skeleton.parents[j]] +
                                     " -> " + skeleton.joint_names[j]);
}

// Step 1: every bone keeps its direction and takes the target length; the root is scaled by the
// ratio of the lower-leg lengths (target / source, first frame).
JointPositions UniformSkeleton(const JointPositions& joints, const SkeletonSpec& skeleton, const std::vector<double>& target) {
  const std::vector<double> source = BoneLengthsAt(skeleton, joints, 0);
  const auto [leg_a, leg_b] = skeleton.leg_scale_joints;
  const double scale = (target[leg_a] + target[leg_b]) / (source[leg_a] + source[leg_b]);
  JointPositions out(joints.rows(), joints.cols());
  for (int t = 0; t < joints.rows(); ++t) {
    Set(out, t, 0, scale * At(joints, t, 0));
    for (int j = 1; j < skeleton.num_joints; ++j) {
      const int parent = skeleton.parents[j];
      const Vec3 direction = (At(joints, t, j) - At(joints, t, parent)).normalized();
      Set(out, t, j, At(out, t, parent) + target[j] * direction);
    }
  }
  return out;
}

// Steps 2 and 3: floor at y = 0, first-frame root xz at the origin, first frame facing +Z.
void PutOnFloorAtOriginFacingZ(JointPositions& joints, const SkeletonSpec& skeleton) {
  double floor = joints(0, 1);
  for (int t = 0; t < joints.rows(); ++t)
    for (int j = 0; j < skeleton.num_joints; ++j) floor = std::min(floor, joints(t, 3 * j + 1));
  const Vec3 root0 = At(joints, 0, 0);
  const Vec3 shift(root0.x(), floor, root0.z());
  for (int t = 0; t < joints.rows(); ++t)
    for (int j = 0; j < skeleton.num_joints; ++j) Set(joints, t, j, At(joints, t, j) - shift);

  // Facing from the first frame: (right hip - left hip) + (right shoulder - left shoulder).
  const auto [r_hip, l_hip, r_shoulder, l_shoulder] = skeleton.face_joints;
  const Vec3 across = (At(joints, 0, r_hip) - At(joints, 0, l_hip)) + (At(joints, 0, r_shoulder) - At(joints, 0, l_shoulder));
  const Vec3 forward = ForwardFromAcross(across).normalized();
  const Quat turn = Between(forward, Vec3::UnitZ());
  for (int t = 0; t < joints.rows(); ++t)
    for (int j = 0; j < skeleton.num_joints; ++j) Set(joints, t, j, turn * At(joints, t, j));
}

// Gaussian smoothing along time of a T x 3 signal, edge values repeated (scipy 'nearest').
std::vector<Vec3> SmoothOverTime(const std::vector<Vec3>& signal) {
  std::vector<double> weights(2 * kHeadingSmoothingRadius + 1);
  double sum = 0.0;
  for (int k = -kHeadingSmoothingRadius; k <= kHeadingSmoothingRadius; ++k) {
    weights[k + kHeadingSmoothingRadius] = std::exp(-0.5 * k * k / (kHeadingSmoothingSigma * kHeadingSmoothingSigma));
    sum += weights[k + kHeadingSmoothingRadius];
  }
  for (double& w : weights) w /= sum;
  const int n = static_cast<int>(signal.size());
  std::vector<Vec3> out(n, Vec3::Zero());
  for (int t = 0; t < n; ++t)
    for (int k = -kHeadingSmoothingRadius; k <= kHeadingSmoothingRadius; ++k)
      out[t] += weights[k + kHeadingSmoothingRadius] * signal[std::clamp(t + k, 0, n - 1)];
  return out;
}

// Step 5a: the root heading per frame (rotation taking the smoothed facing direction to +Z).
//
// HumanML3D's inverse kinematics unpacks the face joints as (l_hip, r_hip, sdr_r, sdr_l) while
// they are given as (right hip, left hip, right shoulder, left shoulder), so its "across" vector
// is (left hip - right hip) + (right shoulder - left shoulder): the shoulders (about 0.3 m
// apart) outweigh the hips (about 0.2 m) and the direction still points to the right. We keep
// that combination because the released features were computed with it; the first-frame
// facing step above uses the consistent form, as HumanML3D's process_file does. The heading of
// frame 0 is the identity (HumanML3D sets root_quat[0] to identity), which recovery assumes.
std::vector<Quat> RootHeadings(const JointPositions& joints, const SkeletonSpec& skeleton) {
  const auto [r_hip, l_hip, r_shoulder, l_shoulder] = skeleton.face_joints;
  std::vector<Vec3> forward(joints.rows());
  for (int t = 0; t < joints.rows(); ++t) {
    const Vec3 across = (At(joints, t, l_hip) - At(joints, t, r_hip)) + (At(joints, t, r_shoulder) - At(joints, t, l_shoulder));
    forward[t] = ForwardFromAcross(across);  // not normalised before smoothing, as in HumanML3D
  }
  forward = SmoothOverTime(forward);
  std::vector<Quat> heading(joints.rows());
  for (int t = 0; t < joints.rows(); ++t) heading[t] = Between(forward[t].normalized(), Vec3::UnitZ());
  heading[0] = Quat::Identity();
  return heading;
}

// Step 5b: per-bone rotations relative to the parent bone (or to the root heading at the start
// of a chain), written into the 6D block of `row`.
void WriteBoneRotations(const JointPositions& joints, int t, const Quat& heading, const SkeletonSpec& skeleton,
                        const FeatureLayout& layout, Eigen::Ref<Eigen::RowVectorXd> row) {
  for (const auto& chain : skeleton.kinematic_chains) {
    Quat parent_global = heading;
    for (std::size_t i = 1; i < chain.size(); ++i) {
      const int joint = chain[i];
      const Vec3 direction = (At(joints, t, joint) - At(joints, t, chain[i - 1])).normalized();
      const Quat global = Between(skeleton.raw_offsets[joint], direction);
      const Quat local = parent_global.conjugate() * global;
      const Eigen::Matrix3d m = local.toRotationMatrix();
      auto six = row.segment<6>(layout.rot_begin + 6 * (joint - 1));
      six << m(0, 0), m(1, 0), m(2, 0), m(0, 1), m(1, 1), m(2, 1);
      parent_global = parent_global * local;
    }
  }
}

}  // namespace

FeatureLayout LayoutFor(int num_joints) {
  FeatureLayout l;
  l.ric_begin = l.root_end;
  l.ric_end = l.ric_begin + 3 * (num_joints - 1);
  l.rot_begin = l.ric_end;
  l.rot_end = l.rot_begin + 6 * (num_joints - 1);
  l.vel_begin = l.rot_end;
  l.vel_end = l.vel_begin + 3 * num_joints;
  l.contact_begin = l.vel_end;
  l.contact_end = l.contact_begin + 4;
  l.dim = l.contact_end;
  return l;
}

std::vector<double> BoneLengthsAt(const SkeletonSpec& skeleton, const JointPositions& joints, int frame) {
  std::vector<double> lengths(skeleton.num_joints, 0.0);
  for (int j = 1; j < skeleton.num_joints; ++j)
    lengths[j] = (At(joints, frame, j) - At(joints, frame, skeleton.parents[j])).norm();
  return lengths;
}

ProcessedMotion ProcessJoints(const JointPositions& joints, const FeatureOptions& options) {
  const SkeletonSpec& skeleton = SkeletonOf(options);
  ValidateJoints(joints, skeleton);
  std::vector<double> target = options.target_bone_lengths;
  if (target.empty()) target = skeleton.target_bone_lengths;
  if (target.empty()) target = BoneLengthsAt(skeleton, joints, 0);
  if (static_cast<int>(target.size()) != skeleton.num_joints)
    throw std::invalid_argument("FeatureOptions: " + std::to_string(target.size()) + " target bone lengths for " +
                                std::to_string(skeleton.num_joints) + " joints");
  const double threshold = options.foot_velocity_threshold >= 0 ? options.foot_velocity_threshold : skeleton.foot_velocity_threshold;

  ProcessedMotion out;
  JointPositions& p = out.global_positions;
  p = UniformSkeleton(joints, skeleton, target);
  PutOnFloorAtOriginFacingZ(p, skeleton);
  const std::vector<Quat> heading = RootHeadings(p, skeleton);

  const int frames = static_cast<int>(p.rows());
  const int J = skeleton.num_joints;
  const FeatureLayout layout = LayoutFor(J);
  out.features.setZero(frames - 1, layout.dim);
  const metrics::ContactLabels contacts = metrics::ContactBySquaredStep(
      p, {skeleton.left_foot_joints[0], skeleton.left_foot_joints[1], skeleton.right_foot_joints[0], skeleton.right_foot_joints[1]},
      threshold);
  for (int t = 0; t + 1 < frames; ++t) {
    auto row = out.features.row(t);
    // Root: half the yaw change (w >= 0 so that arcsin gives the signed half angle), velocity.
    Quat delta = heading[t + 1] * heading[t].conjugate();
    if (delta.w() < 0) delta.coeffs() = -delta.coeffs();
    row[0] = std::asin(std::clamp(delta.y(), -1.0, 1.0));
    const Vec3 root_velocity = heading[t + 1] * (At(p, t + 1, 0) - At(p, t, 0));
    row[1] = root_velocity.x();
    row[2] = root_velocity.z();
    row[3] = p(t, 1);
    // ric: positions around the root's ground point, in the heading frame.
    const Vec3 ground(p(t, 0), 0.0, p(t, 2));
    for (int j = 1; j < J; ++j) row.segment<3>(layout.ric_begin + 3 * (j - 1)) = (heading[t] * (At(p, t, j) - ground)).transpose();
    WriteBoneRotations(p, t, heading[t], skeleton, layout, row);
    for (int j = 0; j < J; ++j)
      row.segment<3>(layout.vel_begin + 3 * j) = (heading[t] * (At(p, t + 1, j) - At(p, t, j))).transpose();
    for (int k = 0; k < 4; ++k) row[layout.contact_begin + k] = contacts(t, k) ? 1.0 : 0.0;
  }
  return out;
}

Features FeaturesFromJoints(const JointPositions& joints) { return ProcessJoints(joints).features; }
Features FeaturesFromJoints(const JointPositions& joints, const FeatureOptions& options) {
  return ProcessJoints(joints, options).features;
}

JointPositions JointsFromFeatures(const Features& features, const std::string& source) {
  const std::string where = source.empty() ? "features" : source;
  const SkeletonSpec* skeleton = SkeletonForFeatureDim(static_cast<int>(features.cols()));
  if (!skeleton)
    ThrowInputError(where, 0, "feature width " + std::to_string(features.cols()) + ", expected " +
                                  std::to_string(kHumanML3DFeatureDim) + " (HumanML3D) or " + std::to_string(kKitFeatureDim) +
                                  " (KIT-ML)");
  if (!features.allFinite()) ThrowInputError(where, 0, "non-finite feature value");
  const int J = skeleton->num_joints;
  const FeatureLayout layout = LayoutFor(J);
  const int frames = static_cast<int>(features.rows());
  JointPositions joints(frames, 3 * J);
  double half_yaw = 0.0;
  Vec3 root = Vec3::Zero();
  for (int t = 0; t < frames; ++t) {
    if (t > 0) {
      half_yaw += features(t - 1, 0);
      const Quat heading(std::cos(half_yaw), 0.0, std::sin(half_yaw), 0.0);
      root += heading.conjugate() * Vec3(features(t - 1, 1), 0.0, features(t - 1, 2));
    }
    const Quat heading(std::cos(half_yaw), 0.0, std::sin(half_yaw), 0.0);
    const Quat to_world = heading.conjugate();
    Set(joints, t, 0, Vec3(root.x(), features(t, 3), root.z()));
    for (int j = 1; j < J; ++j) {
      const Vec3 local = features.row(t).segment<3>(layout.ric_begin + 3 * (j - 1)).transpose();
      Set(joints, t, j, to_world * local + Vec3(root.x(), 0.0, root.z()));
    }
  }
  return joints;
}

}  // namespace rfb::motion
