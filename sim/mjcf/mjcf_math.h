// Frame arithmetic of MuJoCo's model compiler, reproduced for the MJCF importer: the
// orientation alternatives (axisangle, xyaxes, zaxis, euler), z-axis alignment for fromto, the
// composition of frames and the inertia of primitive geoms. Internal to sim/mjcf.
#pragma once

#include <cmath>
#include <string>

#include "sim/model/robot_model.h"

namespace rfb::sim::mjcf {

constexpr double kMinVal = 1e-15;  // MuJoCo mjMINVAL
constexpr double kEps = 1e-14;     // MuJoCo mjEPS
constexpr double kPi = 3.14159265358979323846;

// Normalises `v` in place and returns its former norm; leaves it unchanged when tiny.
template <typename V>
double NormalizeInPlace(V& v) {
  const double n = v.norm();
  if (n >= kEps) v /= n;
  return n;
}

// Rotation taking +z onto `direction` along the shortest arc (MuJoCo mjuu_z2quat); a direction
// opposite to +z gives a half turn about x. `direction` need not be unit length.
inline Quat QuatFromZAxis(const Vec3& direction) {
  Vec3 d = direction;
  NormalizeInPlace(d);
  Vec3 axis = Vec3::UnitZ().cross(d);
  const double s = axis.norm();
  if (s < 1e-10) {
    axis = Vec3::UnitX();
  } else {
    axis /= s;
  }
  const double angle = std::atan2(s, d.z());
  return Quat(std::cos(angle / 2), std::sin(angle / 2) * axis.x(), std::sin(angle / 2) * axis.y(),
              std::sin(angle / 2) * axis.z());
}

inline Quat QuatFromAxisAngle(const Vec3& unit_axis, double angle_rad) {
  const double s = std::sin(angle_rad / 2);
  return Quat(std::cos(angle_rad / 2), s * unit_axis.x(), s * unit_axis.y(), s * unit_axis.z());
}

// Euler angles (radians) composed in MuJoCo's way: lower-case letters rotate about the moving
// (intrinsic) axes, upper-case about the fixed (extrinsic) ones. `sequence` has 3 letters of xyzXYZ.
inline Quat QuatFromEuler(const double angles_rad[3], const char sequence[3]) {
  Quat q = Quat::Identity();
  for (int i = 0; i < 3; ++i) {
    const char c = sequence[i];
    const Vec3 axis = (c == 'x' || c == 'X') ? Vec3::UnitX() : (c == 'y' || c == 'Y') ? Vec3::UnitY() : Vec3::UnitZ();
    const Quat r = QuatFromAxisAngle(axis, angles_rad[i]);
    const bool moving = c == 'x' || c == 'y' || c == 'z';
    q = moving ? q * r : r * q;
  }
  return q.normalized();
}

// The frame with columns x, y, z (orthonormal, right-handed) as a quaternion.
inline Quat QuatFromFrame(const Vec3& x, const Vec3& y, const Vec3& z) {
  Mat3 r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Quat(r).normalized();
}

// Diagonal inertia of a primitive geom of the given mass about its centre, in its own frame
// (capsules and cylinders along z), as MuJoCo computes it. Planes and meshes are not handled here.
inline Vec3 PrimitiveInertia(GeomType type, const Vec3& size, double mass) {
  switch (type) {
    case GeomType::kSphere: {
      const double i = 2 * mass * size[0] * size[0] / 5;
      return Vec3(i, i, i);
    }
    case GeomType::kCapsule: {
      const double r = size[0], height = 2 * size[1];
      const double sphere_mass = mass * 4 * r / (4 * r + 3 * height);  // share of the two caps
      const double cylinder_mass = mass - sphere_mass;
      double ixy = cylinder_mass * (3 * r * r + height * height) / 12;
      double iz = cylinder_mass * r * r / 2;
      const double sphere_inertia = 2 * sphere_mass * r * r / 5;
      ixy += sphere_inertia + sphere_mass * height * (3 * r + 2 * height) / 8;
      iz += sphere_inertia;
      return Vec3(ixy, ixy, iz);
    }
    case GeomType::kCylinder: {
      const double r = size[0], height = 2 * size[1];
      const double ixy = mass * (3 * r * r + height * height) / 12;
      return Vec3(ixy, ixy, mass * r * r / 2);
    }
    case GeomType::kEllipsoid:
      return Vec3(mass * (size[1] * size[1] + size[2] * size[2]) / 5,
                  mass * (size[0] * size[0] + size[2] * size[2]) / 5,
                  mass * (size[0] * size[0] + size[1] * size[1]) / 5);
    case GeomType::kBox:
      return Vec3(mass * (size[1] * size[1] + size[2] * size[2]) / 3,
                  mass * (size[0] * size[0] + size[2] * size[2]) / 3,
                  mass * (size[0] * size[0] + size[1] * size[1]) / 3);
    default:
      return Vec3::Zero();
  }
}

// Volume of a primitive geom (m^3); 0 for planes.
inline double PrimitiveVolume(GeomType type, const Vec3& size) {
  switch (type) {
    case GeomType::kSphere: return 4 * kPi * size[0] * size[0] * size[0] / 3;
    case GeomType::kCapsule: return kPi * (size[0] * size[0] * 2 * size[1] + 4 * size[0] * size[0] * size[0] / 3);
    case GeomType::kCylinder: return kPi * size[0] * size[0] * 2 * size[1];
    case GeomType::kEllipsoid: return 4 * kPi * size[0] * size[1] * size[2] / 3;
    case GeomType::kBox: return 8 * size[0] * size[1] * size[2];
    default: return 0.0;
  }
}

// Inertia tensor of a point mass at `offset` about the origin (parallel-axis term).
inline Mat3 OffsetInertia(double mass, const Vec3& offset) {
  return mass * (offset.squaredNorm() * Mat3::Identity() - offset * offset.transpose());
}

}  // namespace rfb::sim::mjcf
