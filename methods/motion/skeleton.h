// The 22-joint SMPL skeleton used by HumanML3D (REFERENCES.md §8), and the motion clip type.
//
// Human motion space convention (the only one in methods/motion): Y-up, metres, 20 fps,
// floor at y = 0. Conversion to the robot's Z-up world happens in exactly one place
// (ToRobotWorld in this header's .cpp), never ad hoc.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace rfb::motion {

constexpr int kNumJoints = 22;
constexpr double kHumanML3DFps = 20.0;

enum Joint : int {
  kPelvis = 0, kLeftHip, kRightHip, kSpine1, kLeftKnee, kRightKnee, kSpine2, kLeftAnkle,
  kRightAnkle, kSpine3, kLeftFoot, kRightFoot, kNeck, kLeftCollar, kRightCollar, kHead,
  kLeftShoulder, kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist
};

// Parent of each joint (-1 for the root).
constexpr std::array<int, kNumJoints> kParents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7,
                                                  8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

const std::array<std::string, kNumJoints>& JointNames();

// Joint positions of one clip: frames x 22 joints x 3, stored row-major as frames x 66.
// Row t holds joint j at columns 3j..3j+2.
using JointPositions = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline Eigen::Vector3d JointAt(const JointPositions& joints, int frame, int joint) {
  return joints.row(frame).segment<3>(3 * joint).transpose();
}

// Human (Y-up) to robot world (Z-up): (x, y, z)_human -> (z, x, y)_robot, i.e. the human's
// facing direction +Z maps to the robot's +X, up maps to up. The one place where frames change.
Eigen::Vector3d ToRobotWorld(const Eigen::Vector3d& human);
Eigen::Vector3d FromRobotWorld(const Eigen::Vector3d& robot);

}  // namespace rfb::motion
