#include "methods/motion/bvh_rigs.h"

#include <algorithm>
#include <limits>

#include "sim/util/error.h"

namespace rfb::motion {
namespace {

RigPoint At(const std::string& a) { return {a, "", 0.0}; }
RigPoint Between(const std::string& a, const std::string& b, double t) { return {a, b, t}; }

// In HumanML3D order: pelvis, l_hip, r_hip, spine1, l_knee, r_knee, spine2, l_ankle, r_ankle,
// spine3, l_foot, r_foot, neck, l_collar, r_collar, head, l_shoulder, r_shoulder, l_elbow,
// r_elbow, l_wrist, r_wrist.
std::vector<RigMapping> MakeRigs() {
  std::vector<RigMapping> rigs;
  rigs.push_back({"bandai",
                  {At("Hips"), At("UpperLeg_L"), At("UpperLeg_R"), At("Spine"), At("LowerLeg_L"), At("LowerLeg_R"),
                   At("Chest"), At("Foot_L"), At("Foot_R"), Between("Chest", "Neck", 0.25), At("Toes_L"), At("Toes_R"),
                   Between("Neck", "Head", 0.5), At("Shoulder_L"), At("Shoulder_R"), Between("Neck", "Head", 1.8),
                   At("UpperArm_L"), At("UpperArm_R"), At("LowerArm_L"), At("LowerArm_R"), At("Hand_L"), At("Hand_R")},
                  {}});
  rigs.push_back({"lafan1",
                  {At("Hips"), At("LeftUpLeg"), At("RightUpLeg"), At("Spine"), At("LeftLeg"), At("RightLeg"),
                   At("Spine1"), At("LeftFoot"), At("RightFoot"), At("Spine2"), At("LeftToe"), At("RightToe"),
                   At("Neck"), At("LeftShoulder"), At("RightShoulder"), At("Head"), At("LeftArm"), At("RightArm"),
                   At("LeftForeArm"), At("RightForeArm"), At("LeftHand"), At("RightHand")},
                  {}});
  rigs.push_back({"mixamo",
                  {At("Hips"), At("LeftUpLeg"), At("RightUpLeg"), At("Spine"), At("LeftLeg"), At("RightLeg"),
                   At("Spine1"), At("LeftFoot"), At("RightFoot"), At("Spine2"), At("LeftToeBase"), At("RightToeBase"),
                   At("Neck"), At("LeftShoulder"), At("RightShoulder"), At("Head"), At("LeftArm"), At("RightArm"),
                   At("LeftForeArm"), At("RightForeArm"), At("LeftHand"), At("RightHand")},
                  {}});
  rigs.push_back({"cmu",
                  {At("Hips"), At("LeftUpLeg"), At("RightUpLeg"), At("Spine"), At("LeftLeg"), At("RightLeg"),
                   At("Spine1"), At("LeftFoot"), At("RightFoot"), Between("Spine1", "Neck", 0.5), At("LeftToeBase"),
                   At("RightToeBase"), Between("Neck", "Neck1", 0.5), Between("LeftShoulder", "LeftArm", 0.35),
                   Between("RightShoulder", "RightArm", 0.35), Between("Neck1", "Head", 1.5), At("LeftArm"),
                   At("RightArm"), At("LeftForeArm"), At("RightForeArm"), At("LeftHand"), At("RightHand")},
                  {"LHipJoint", "RHipJoint"}});
  return rigs;
}

std::vector<std::string> MissingNames(const BvhClip& clip, const RigMapping& rig) {
  std::vector<std::string> names;
  for (const RigPoint& point : rig.points) {
    names.push_back(point.a);
    if (!point.b.empty()) names.push_back(point.b);
  }
  names.insert(names.end(), rig.signature.begin(), rig.signature.end());
  std::vector<std::string> missing;
  for (const std::string& name : names) {
    bool found = false;
    for (const BvhJoint& joint : clip.joints) {
      if (!joint.end_site && StripNamespace(joint.name) == name) {
        found = true;
        break;
      }
    }
    if (!found && std::find(missing.begin(), missing.end(), name) == missing.end()) missing.push_back(name);
  }
  return missing;
}

int FindStripped(const BvhClip& clip, const std::string& name) {
  for (size_t i = 0; i < clip.joints.size(); ++i) {
    if (!clip.joints[i].end_site && StripNamespace(clip.joints[i].name) == name) return static_cast<int>(i);
  }
  return -1;
}

std::string JoinNames(const std::vector<std::string>& names, size_t limit = 8) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < limit; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > limit) out += ", ...";
  return out;
}

}  // namespace

std::string StripNamespace(const std::string& name) {
  const size_t colon = name.rfind(':');
  return colon == std::string::npos ? name : name.substr(colon + 1);
}

const std::vector<RigMapping>& KnownRigs() {
  static const std::vector<RigMapping> rigs = MakeRigs();
  return rigs;
}

const RigMapping* FindRig(const std::string& name) {
  for (const RigMapping& rig : KnownRigs())
    if (rig.name == name) return &rig;
  return nullptr;
}

void CheckRig(const BvhClip& clip, const RigMapping& rig) {
  const auto missing = MissingNames(clip, rig);
  if (!missing.empty()) {
    ThrowInputError(clip.source, 0, "rig '" + rig.name + "' needs joints this file lacks: " + JoinNames(missing));
  }
}

const RigMapping& DetectRig(const BvhClip& clip) {
  const RigMapping* closest = nullptr;
  size_t fewest = std::numeric_limits<size_t>::max();
  std::vector<std::string> closest_missing;
  for (const RigMapping& rig : KnownRigs()) {
    const auto missing = MissingNames(clip, rig);
    if (missing.empty()) return rig;
    if (missing.size() < fewest) {
      fewest = missing.size();
      closest = &rig;
      closest_missing = missing;
    }
  }
  std::string known;
  for (const RigMapping& rig : KnownRigs()) known += (known.empty() ? "" : ", ") + rig.name;
  ThrowInputError(clip.source, 0,
                  "unknown rig: no joint-mapping table (" + known + ") matches its joint names; closest is '" +
                      closest->name + "', which lacks " + JoinNames(closest_missing));
}

BvhMatrix ApplyRig(const BvhClip& clip, const RigMapping& rig, const BvhMatrix& rig_positions) {
  CheckRig(clip, rig);
  BvhMatrix smpl(rig_positions.rows(), 3 * kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    const RigPoint& point = rig.points[static_cast<size_t>(j)];
    const int a = FindStripped(clip, point.a);
    const int b = point.b.empty() ? -1 : FindStripped(clip, point.b);
    for (Eigen::Index f = 0; f < rig_positions.rows(); ++f) {
      Eigen::Vector3d p = rig_positions.row(f).segment<3>(3 * a).transpose();
      if (b >= 0) p += point.t * (rig_positions.row(f).segment<3>(3 * b).transpose() - p);
      smpl.row(f).segment<3>(3 * j) = p.transpose();
    }
  }
  return smpl;
}

}  // namespace rfb::motion
