// Foot points, sole heights and foot-contact labels on kinematic motion (pure functions).
//
// Motion comes as point trajectories: frames x 3P, point p at columns 3p..3p+2, metres, in
// either human motion space (Y-up, HumanML3D) or the robot world (Z-up): the FootModel says
// which axis is up, where the floor is and which points are feet.
//
// Joints are not soles. A FootPoint's sole offset is the height of the joint above the sole
// point under it when the foot stands flat, so sole height = joint height - floor - offset.
// HumanML3D's processing puts the lowest joint of a clip on the floor (y = 0), and that joint
// is a toe joint in standing motion: in that convention the toe joints (10, 11) are the sole
// (offset 0) and the ankle joints (7, 8) stand 0.045 m above it when the foot is flat (our
// value, just under the lowest stance ankle height of the real sample, 0.047 m; its stance
// ankles sit at 0.047-0.08 m). HumanML3DFeet() uses those offsets.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rfb::metrics {

// Frames x 3P positions (row-major, like rfb::motion::JointPositions), metres.
using PointTrajectories = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// Frames x points boolean labels.
using ContactLabels = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>;

enum class UpAxis { kY = 1, kZ = 2 };

struct FootPoint {
  int point = 0;             // index of the point (joint) in the trajectories
  double sole_offset_m = 0;  // height of the point above its sole when the foot is flat
};

struct FootModel {
  std::vector<FootPoint> points;
  UpAxis up = UpAxis::kY;
  double floor_height_m = 0.0;  // height of the floor along the up axis
};

// HumanML3D joints (Y-up, floor y = 0): left ankle 7, right ankle 8 (0.045 m above the sole),
// left toe 10, right toe 11 (on the sole).
FootModel HumanML3DFeet();
// Points that are already sole points (e.g. the robot's foot contact spheres' lowest points):
// offsets 0, Z-up, floor z = 0.
FootModel SolePointsZUp(const std::vector<int>& points);

// Frames x feet: height of each foot's sole point above the floor (negative below it), m.
Eigen::MatrixXd SoleHeights(const PointTrajectories& positions, const FootModel& feet);

// Horizontal displacement of each foot point from frame t to t + 1: (frames - 1) x feet, m.
Eigen::MatrixXd HorizontalSteps(const PointTrajectories& positions, const FootModel& feet);

// Contact when the sole is at most `max_height_m` above the floor (penetration counts as contact).
ContactLabels ContactByHeight(const PointTrajectories& positions, const FootModel& feet, double max_height_m);

// HumanML3D's contact rule (its process_file's foot detection), defined once here: point p is in
// contact at frame t when its squared 3-d displacement from frame t to t + 1 is below
// `max_squared_step` (0.002 m^2 for HumanML3D's 20 fps joints). (frames - 1) x points, one
// label per step. The contact flags of the HumanML3D features (methods/motion/features.cpp) and
// ContactByVelocity below both use it.
ContactLabels ContactBySquaredStep(const PointTrajectories& positions, const std::vector<int>& points, double max_squared_step);

// Per frame: contact when the foot point moves below `max_speed_m_s` (ContactBySquaredStep with
// (max_speed / fps)^2; the last frame takes the label of the step before it, a single frame is
// in contact). HumanML3D's flags are this with sqrt(0.002) m/frame = 0.894 m/s at 20 fps.
ContactLabels ContactByVelocity(const PointTrajectories& positions, const FootModel& feet, double fps, double max_speed_m_s);

// Both: low and slow.
ContactLabels ContactByHeightAndVelocity(const PointTrajectories& positions, const FootModel& feet, double max_height_m, double fps,
                                         double max_speed_m_s);

}  // namespace rfb::metrics
