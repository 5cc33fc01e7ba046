// Shared pieces of the retargeting tests.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "methods/motion/corpus.h"
#include "methods/retarget/quality.h"
#include "methods/retarget/retarget.h"
#include "tests/test_support.h"

namespace rfb::retarget::test {

inline RetargetOptions G1Options() {
  RetargetOptions options;
  options.model_path = rfb::test::SourcePath("data/robots/g1/g1_29dof.xml");
  return options;
}

// Clips [0, count) of the corpus with seed 0 whose flag is "grounded" (the flagged ones are
// swimming, ladders, violins and boxes, which the pipeline's quality control drops).
inline std::vector<motion::CorpusClip> GroundedCorpusClips(int count) {
  std::vector<motion::CorpusClip> clips;
  for (int i = 0; i < count; ++i) {
    motion::CorpusClip clip = motion::GenerateCorpusClip(0, i);
    if (clip.flag == "grounded") clips.push_back(std::move(clip));
  }
  return clips;
}

// Human joints (Y-up) turned about the vertical through the origin.
inline motion::JointPositions TurnedAboutUp(const motion::JointPositions& joints, double angle_rad) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  motion::JointPositions turned = joints;
  for (Eigen::Index t = 0; t < joints.rows(); ++t)
    for (Eigen::Index c = 0; c < joints.cols(); c += 3)
      turned.row(t).segment<3>(c) = (R * joints.row(t).segment<3>(c).transpose()).transpose();
  return turned;
}

}  // namespace rfb::retarget::test
