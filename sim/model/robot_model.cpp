#include "sim/model/robot_model.h"

#include <cmath>
#include <Eigen/Eigenvalues>

#include "sim/util/error.h"

namespace rfb::sim {

const char* ToString(JointType type) {
  switch (type) {
    case JointType::kFree: return "free";
    case JointType::kBall: return "ball";
    case JointType::kSlide: return "slide";
    case JointType::kHinge: return "hinge";
  }
  return "?";
}

const char* ToString(GeomType type) {
  switch (type) {
    case GeomType::kPlane: return "plane";
    case GeomType::kSphere: return "sphere";
    case GeomType::kCapsule: return "capsule";
    case GeomType::kCylinder: return "cylinder";
    case GeomType::kBox: return "box";
    case GeomType::kEllipsoid: return "ellipsoid";
    case GeomType::kMesh: return "mesh";
  }
  return "?";
}

const char* ToString(Integrator integrator) {
  switch (integrator) {
    case Integrator::kEuler: return "Euler";
    case Integrator::kRK4: return "RK4";
    case Integrator::kImplicit: return "implicit";
    case Integrator::kImplicitFast: return "implicitfast";
  }
  return "?";
}

const char* ToString(ActuatorType type) {
  switch (type) {
    case ActuatorType::kMotor: return "motor";
    case ActuatorType::kPosition: return "position";
    case ActuatorType::kVelocity: return "velocity";
  }
  return "?";
}

std::string SourceLocation::ToString() const {
  if (file.empty()) return "";
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

int Joint::qpos_size() const {
  switch (type) {
    case JointType::kFree: return 7;
    case JointType::kBall: return 4;
    default: return 1;
  }
}

int Joint::dof_size() const {
  switch (type) {
    case JointType::kFree: return 6;
    case JointType::kBall: return 3;
    default: return 1;
  }
}

int RobotModel::nq() const {
  int n = 0;
  for (const Joint& j : joints) n += j.qpos_size();
  return n;
}

int RobotModel::nv() const {
  int n = 0;
  for (const Joint& j : joints) n += j.dof_size();
  return n;
}

double RobotModel::TotalMass() const {
  double m = 0.0;
  for (const Body& b : bodies) m += b.inertial.mass;
  return m;
}

namespace {
template <typename T>
int FindByName(const std::vector<T>& items, const std::string& name) {
  for (size_t i = 0; i < items.size(); ++i)
    if (items[i].name == name) return static_cast<int>(i);
  return -1;
}

[[noreturn]] void Fail(const SourceLocation& where, const std::string& message) {
  ThrowInputError(where.file, where.line, message);
}
}  // namespace

int RobotModel::FindBody(const std::string& name) const { return FindByName(bodies, name); }
int RobotModel::FindJoint(const std::string& name) const { return FindByName(joints, name); }
int RobotModel::FindSite(const std::string& name) const { return FindByName(sites, name); }
int RobotModel::FindActuator(const std::string& name) const { return FindByName(actuators, name); }
int RobotModel::FindGeom(const std::string& name) const { return FindByName(geoms, name); }

VecX RobotModel::ReferenceQpos() const {
  VecX q = VecX::Zero(nq());
  for (const Joint& j : joints) {
    const int a = j.qpos_address;
    switch (j.type) {
      case JointType::kFree: {
        // MuJoCo's qpos0 for a free joint is the body's own pose in the world at compile time;
        // for a child of the world that is (pos, quat) of the body.
        const Body& b = bodies[j.body];
        q.segment<3>(a) = b.pos;
        q.segment<4>(a + 3) << b.quat.w(), b.quat.x(), b.quat.y(), b.quat.z();
        break;
      }
      case JointType::kBall: q.segment<4>(a) << 1, 0, 0, 0; break;
      default: q[a] = j.ref;
    }
  }
  return q;
}

void RobotModel::Finalize() {
  if (bodies.empty()) throw InputError(source_file + ": model has no world body");
  // Addresses follow body order, then declaration order within a body (MuJoCo's order).
  int qadr = 0, dadr = 0;
  std::vector<int> visited(joints.size(), 0);
  for (const Body& b : bodies) {
    for (int ji : b.joints) {
      if (ji < 0 || ji >= static_cast<int>(joints.size())) Fail(b.source, "body '" + b.name + "' refers to a missing joint");
      Joint& j = joints[ji];
      j.qpos_address = qadr;
      j.dof_address = dadr;
      qadr += j.qpos_size();
      dadr += j.dof_size();
      ++visited[ji];
    }
  }
  for (size_t i = 0; i < joints.size(); ++i)
    if (visited[i] != 1) Fail(joints[i].source, "joint '" + joints[i].name + "' is not attached to exactly one body");

  for (size_t i = 1; i < bodies.size(); ++i) {
    const Body& b = bodies[i];
    if (b.parent < 0 || b.parent >= static_cast<int>(i)) Fail(b.source, "body '" + b.name + "' has an invalid parent");
    if (!b.pos.allFinite() || !b.quat.coeffs().allFinite()) Fail(b.source, "body '" + b.name + "' has a non-finite pose");
    if (std::abs(b.quat.norm() - 1.0) > 1e-9) Fail(b.source, "body '" + b.name + "' has a non-unit quaternion");
    const Inertial& in = b.inertial;
    if (!(in.mass >= 0.0) || !in.com.allFinite() || !in.inertia.allFinite())
      Fail(b.source, "body '" + b.name + "' has invalid mass properties");
    if (in.mass > 0.0) {
      Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (in.inertia + in.inertia.transpose()));
      if (eig.eigenvalues().minCoeff() < -1e-12)
        Fail(b.source, "body '" + b.name + "' has an inertia tensor that is not positive semi-definite");
    }
  }
  for (const Joint& j : joints) {
    if (j.body <= 0 || j.body >= static_cast<int>(bodies.size())) Fail(j.source, "joint '" + j.name + "' is attached to an invalid body");
    if ((j.type == JointType::kHinge || j.type == JointType::kSlide) && !(j.axis.norm() > 1e-12))
      Fail(j.source, "joint '" + j.name + "' has a zero-length axis");
    if (!j.axis.allFinite() || !j.pos.allFinite()) Fail(j.source, "joint '" + j.name + "' has a non-finite axis or position");
    if (j.limited && !(j.range[0] <= j.range[1])) Fail(j.source, "joint '" + j.name + "' has range lower > upper");
  }
  // A body moved by a joint must carry mass somewhere in its subtree, or the dynamics are singular.
  std::vector<double> subtree_mass(bodies.size(), 0.0);
  for (size_t i = bodies.size(); i-- > 1;) {
    subtree_mass[i] += bodies[i].inertial.mass;
    subtree_mass[bodies[i].parent] += subtree_mass[i];
  }
  for (size_t i = 1; i < bodies.size(); ++i)
    if (!bodies[i].joints.empty() && !(subtree_mass[i] > 0.0))
      Fail(bodies[i].source, "movable body '" + bodies[i].name + "' has no mass (no inertial and no massive geoms)");
  for (const Geom& g : geoms)
    if (g.body < 0 || g.body >= static_cast<int>(bodies.size())) Fail(g.source, "geom '" + g.name + "' is attached to an invalid body");
  for (const Site& s : sites)
    if (s.body < 0 || s.body >= static_cast<int>(bodies.size())) Fail(s.source, "site '" + s.name + "' is attached to an invalid body");
  for (const Actuator& a : actuators)
    if (a.joint < 0 || a.joint >= static_cast<int>(joints.size())) Fail(a.source, "actuator '" + a.name + "' has no valid joint");
}

}  // namespace rfb::sim
