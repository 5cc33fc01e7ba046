// Body frames from joint positions (bone directions), for human joints and robot sites alike.
// All vectors are in the robot world (Z-up). Every frame is built from vectors only (no angles),
// so it turns with the motion: a clip turned about the vertical gives frames turned likewise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rfb::retarget {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Trunk frame: y from right to left (hips, or collars), z along the spine (`up`, made
// orthogonal to y), x = y cross z (forward).
Mat3 TrunkFrame(const Vec3& right, const Vec3& left, const Vec3& up);

// Frame of the distal segment of a hinge chain proximal -> middle -> distal (hip, knee, ankle
// or shoulder, elbow, wrist). y is the hinge axis: `hinge_sign` * normalize((middle - proximal)
// x (distal - middle)), blended with `fallback_y` when the chain is nearly straight and the
// cross product says little. `long_axis` (0 = x, 2 = z) gets the segment direction: z points from
// distal to middle (a shin: up the leg), x from middle to distal (a forearm: towards the hand).
Mat3 HingeSegmentFrame(const Vec3& proximal, const Vec3& middle, const Vec3& distal, const Vec3& fallback_y,
                       double hinge_sign, int long_axis);

// Foot frame from the ankle and toe points: x along ankle -> toe turned up by `flat_pitch_rad`
// (the pitch of ankle -> toe when the foot stands flat), y horizontal (no roll; `fallback_y` when
// the foot points straight up or down), z = x cross y.
Mat3 FootFrame(const Vec3& ankle, const Vec3& toe, double flat_pitch_rad, const Vec3& fallback_y);

// Downward pitch of ankle -> toe, radians (positive when the toe is lower).
double FootPitch(const Vec3& ankle, const Vec3& toe);

}  // namespace rfb::retarget
