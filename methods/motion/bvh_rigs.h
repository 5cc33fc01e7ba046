// Joint-mapping tables from common BVH rigs to the 22 SMPL joints of HumanML3D.
//
// Each SMPL joint is a point on the rig: a rig joint, or a point on the segment between two rig
// joints (position = a + t (b - a); t > 1 extends past b). The tables (bvh_rigs.cpp):
//
//   SMPL joint   Bandai Namco (dataset-1)     CMU (cgspeed BVH)           LAFAN1 / Mixamo
//   pelvis       Hips                         Hips                        Hips
//   hips         UpperLeg_L/R                 LeftUpLeg / RightUpLeg      LeftUpLeg / RightUpLeg
//   knees        LowerLeg_L/R                 LeftLeg / RightLeg          LeftLeg / RightLeg
//   ankles       Foot_L/R                     LeftFoot / RightFoot        LeftFoot / RightFoot
//   feet (ball)  Toes_L/R                     LeftToeBase / RightToeBase  LeftToe(Base) / RightToe(Base)
//   spine1       Spine                        Spine                       Spine
//   spine2       Chest                        Spine1                      Spine1
//   spine3       Chest->Neck 0.25             Spine1->Neck 0.5            Spine2
//   neck         Neck->Head 0.5               Neck->Neck1 0.5             Neck
//   head         Neck->Head 1.8               Neck1->Head 1.5             Head
//   collars      Shoulder_L/R                 LeftShoulder->LeftArm 0.35  LeftShoulder / RightShoulder
//   shoulders    UpperArm_L/R                 LeftArm / RightArm          LeftArm / RightArm
//   elbows       LowerArm_L/R                 LeftForeArm / RightForeArm  LeftForeArm / RightForeArm
//   wrists       Hand_L/R                     LeftHand / RightHand        LeftHand / RightHand
//
// Where a rig has fewer spine joints than SMPL the missing ones are interpolated along the spine;
// the head of a rig whose Head joint sits at the top of the neck (Bandai, CMU) is extended along
// the neck so that it lands near SMPL's head joint (the middle of the head). Joint names are
// matched after dropping any "namespace:" prefix (Mixamo's "mixamorig:Hips").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "methods/motion/bvh.h"
#include "methods/motion/skeleton.h"

namespace rfb::motion {

struct RigPoint {
  std::string a;      // rig joint name
  std::string b;      // optional second joint ("" = the point is `a`)
  double t = 0.0;     // position = a + t (b - a)
};

struct RigMapping {
  std::string name;                          // "bandai", "cmu", "lafan1", "mixamo"
  std::array<RigPoint, kNumJoints> points;   // in HumanML3D joint order
  std::vector<std::string> signature;        // names that must exist besides those in `points`
};

const std::vector<RigMapping>& KnownRigs();

// The rig by name; nullptr when unknown.
const RigMapping* FindRig(const std::string& name);

// The first known rig whose names all occur in the clip. Throws InputError naming the file and
// the closest rig's missing joints when none matches.
const RigMapping& DetectRig(const BvhClip& clip);

// Throws InputError when `rig` names a joint the clip lacks.
void CheckRig(const BvhClip& clip, const RigMapping& rig);

// "mixamorig:LeftArm" -> "LeftArm".
std::string StripNamespace(const std::string& name);

// SMPL joint positions (frames x 66) from rig joint positions (frames x 3 * clip.joints.size()).
BvhMatrix ApplyRig(const BvhClip& clip, const RigMapping& rig, const BvhMatrix& rig_positions);

}  // namespace rfb::motion
