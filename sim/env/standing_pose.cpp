#include "sim/env/standing_pose.h"

#include <cctype>
#include <cmath>
#include <limits>

#include "sim/kin/kinematics.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

int RootQposAddress(const RobotModel& model) {
  for (const Joint& j : model.joints)
    if (j.type == JointType::kFree) return j.qpos_address;
  return -1;
}

}  // namespace

double LowestCollisionPoint(const RobotModel& model, const VecX& qpos) {
  Kinematics kin(model);
  kin.ComputeForward(qpos);
  double lowest = std::numeric_limits<double>::infinity();
  for (const Geom& g : model.geoms) {
    if (!g.collides() || g.type == GeomType::kPlane) continue;
    const Mat3 body_rot = kin.body_rotation(g.body);
    const Vec3 center = kin.body_position(g.body) + body_rot * g.pos;
    const Mat3 rot = body_rot * g.quat.toRotationMatrix();
    const Eigen::RowVector3d up = rot.row(2);  // world z of the geom's axes
    double low = center.z();
    switch (g.type) {
      case GeomType::kSphere: low -= g.size[0]; break;
      case GeomType::kCapsule: low -= std::abs(up[2]) * g.size[1] + g.size[0]; break;
      case GeomType::kCylinder:
        low -= std::abs(up[2]) * g.size[1] + g.size[0] * std::sqrt(std::max(0.0, 1.0 - up[2] * up[2]));
        break;
      case GeomType::kBox: low -= up.cwiseAbs().dot(g.size.transpose()); break;
      case GeomType::kEllipsoid: low -= up.cwiseProduct(g.size.transpose()).norm(); break;
      case GeomType::kMesh: {
        if (g.mesh < 0 || g.mesh >= static_cast<int>(model.meshes.size())) break;
        double m = std::numeric_limits<double>::infinity();
        for (const Eigen::Vector3f& v : model.meshes[g.mesh].vertices) m = std::min(m, up.dot(v.cast<double>()));
        if (std::isfinite(m)) low += m;
        break;
      }
      case GeomType::kPlane: break;
    }
    lowest = std::min(lowest, low);
  }
  return lowest;
}

VecX StandingQpos(const RobotModel& model, const std::map<std::string, double>& fallback) {
  auto find = [&](const std::string& word) -> const Keyframe* {
    for (const Keyframe& k : model.keyframes) {
      std::string name = k.name;
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (name.find(word) != std::string::npos) return &k;
    }
    return nullptr;
  };
  const Keyframe* key = find("stand");
  if (!key) key = find("home");
  if (!key && !model.keyframes.empty()) key = &model.keyframes.front();
  if (key) {
    if (key->qpos.size() != model.nq()) throw InputError(model.source_file + ": keyframe '" + key->name + "' has the wrong qpos size");
    return key->qpos;
  }
  VecX q = model.ReferenceQpos();
  for (const Joint& j : model.joints) {
    const auto it = fallback.find(j.name);
    if (it != fallback.end() && (j.type == JointType::kHinge || j.type == JointType::kSlide)) q[j.qpos_address] = it->second;
  }
  const int root = RootQposAddress(model);
  if (root >= 0) {
    const double low = LowestCollisionPoint(model, q);
    if (std::isfinite(low)) q[root + 2] -= low;
  }
  return q;
}

std::map<std::string, double> StandingJointAngles(const RobotModel& model) {
  const VecX q = StandingQpos(model);
  std::map<std::string, double> angles;
  for (const Joint& j : model.joints)
    if (!j.name.empty() && (j.type == JointType::kHinge || j.type == JointType::kSlide)) angles[j.name] = q[j.qpos_address];
  return angles;
}

PdGains StandingPdGains(const RobotModel& model, double natural_frequency_hz, double damping_ratio) {
  PdGains gains = PdGainsFromArmature(model, natural_frequency_hz, damping_ratio);
  gains.source = "stiff standing gains: " + gains.source;
  return gains;
}

}  // namespace rfb::sim
