#include "methods/retarget/body_frames.h"

#include <algorithm>
#include <cmath>

namespace rfb::retarget {
namespace {

// `v` without its component along the unit vector `axis`, normalised; `fallback` (made
// orthogonal likewise) when that leaves almost nothing.
Vec3 OrthogonalUnit(const Vec3& v, const Vec3& axis, const Vec3& fallback) {
  Vec3 u = v - v.dot(axis) * axis;
  if (u.norm() < 1e-9) u = fallback - fallback.dot(axis) * axis;
  if (u.norm() < 1e-9) u = axis.unitOrthogonal();
  return u.normalized();
}

Vec3 SafeUnit(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 1e-12 ? Vec3(v / n) : fallback;
}

}  // namespace

Mat3 TrunkFrame(const Vec3& right, const Vec3& left, const Vec3& up) {
  const Vec3 y = SafeUnit(left - right, Vec3::UnitY());
  const Vec3 z = OrthogonalUnit(up, y, Vec3::UnitZ());
  Mat3 frame;
  frame.col(0) = y.cross(z);
  frame.col(1) = y;
  frame.col(2) = z;
  return frame;
}

Mat3 HingeSegmentFrame(const Vec3& proximal, const Vec3& middle, const Vec3& distal, const Vec3& fallback_y,
                       double hinge_sign, int long_axis) {
  const Vec3 upper = SafeUnit(middle - proximal, -Vec3::UnitZ());
  const Vec3 lower = SafeUnit(distal - middle, -Vec3::UnitZ());
  // |upper x lower| = sin(bend). Below ~17 degrees of bend the cross product is blended with the
  // fallback axis, so the frame turns smoothly through a straight limb.
  const Vec3 hinge = hinge_sign * upper.cross(lower);
  const double blend = std::max(0.0, 0.3 - hinge.norm());
  const Vec3 y_raw = hinge + blend * fallback_y;
  Mat3 frame;
  if (long_axis == 2) {
    const Vec3 z = -lower;
    const Vec3 y = OrthogonalUnit(y_raw, z, fallback_y);
    frame.col(0) = y.cross(z);
    frame.col(1) = y;
    frame.col(2) = z;
  } else {
    const Vec3 x = lower;
    const Vec3 y = OrthogonalUnit(y_raw, x, fallback_y);
    frame.col(0) = x;
    frame.col(1) = y;
    frame.col(2) = x.cross(y);
  }
  return frame;
}

Mat3 FootFrame(const Vec3& ankle, const Vec3& toe, double flat_pitch_rad, const Vec3& fallback_y) {
  const Vec3 along = SafeUnit(toe - ankle, Vec3::UnitX());
  const Vec3 level_y = Vec3::UnitZ().cross(along);  // |level_y| = cos(pitch)
  const double blend = std::max(0.0, 0.3 - level_y.norm());
  const Vec3 y = OrthogonalUnit(level_y + blend * fallback_y, along, fallback_y);
  // A positive angle about y turns x downwards; the flat pitch is undone by turning up.
  const Vec3 x = Eigen::AngleAxisd(-flat_pitch_rad, y) * along;
  Mat3 frame;
  frame.col(0) = x;
  frame.col(1) = y;
  frame.col(2) = x.cross(y);
  return frame;
}

double FootPitch(const Vec3& ankle, const Vec3& toe) {
  const Vec3 d = toe - ankle;
  const double n = d.norm();
  if (!(n > 0)) return 0.0;
  return std::asin(std::clamp(-d.z() / n, -1.0, 1.0));
}

}  // namespace rfb::retarget
