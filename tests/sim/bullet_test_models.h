// Small RobotModels built in code for the Bullet backend's tests, and physics helpers.
#pragma once

#include <cmath>
#include <string>

#include "sim/env/simulator.h"
#include "sim/model/robot_model.h"

namespace rfb::sim::test_models {

inline int AddBody(RobotModel& m, const std::string& name, int parent, const Vec3& pos, double mass,
                   const Vec3& com = Vec3::Zero(), const Mat3& inertia = Mat3::Identity() * 1e-3,
                   const Quat& quat = Quat::Identity()) {
  if (m.bodies.empty()) {
    m.bodies.emplace_back();
    m.bodies[0].name = "world";
  }
  Body b;
  b.name = name;
  b.parent = parent;
  b.pos = pos;
  b.quat = quat;
  b.inertial.mass = mass;
  b.inertial.com = com;
  b.inertial.inertia = inertia;
  m.bodies.push_back(b);
  return static_cast<int>(m.bodies.size()) - 1;
}

inline int AddJoint(RobotModel& m, int body, JointType type, const Vec3& axis = Vec3::UnitZ(),
                    const Vec3& pos = Vec3::Zero()) {
  Joint j;
  j.name = "j" + std::to_string(m.joints.size());
  j.type = type;
  j.body = body;
  j.axis = axis;
  j.pos = pos;
  m.joints.push_back(j);
  m.bodies[body].joints.push_back(static_cast<int>(m.joints.size()) - 1);
  return static_cast<int>(m.joints.size()) - 1;
}

inline int AddGeom(RobotModel& m, int body, GeomType type, const Vec3& size, const Vec3& pos = Vec3::Zero(),
                   const Quat& quat = Quat::Identity(), double friction = 1.0) {
  Geom g;
  g.name = "g" + std::to_string(m.geoms.size());
  g.type = type;
  g.body = body;
  g.size = size;
  g.pos = pos;
  g.quat = quat;
  g.friction[0] = friction;
  m.geoms.push_back(g);
  m.bodies[body].geoms.push_back(static_cast<int>(m.geoms.size()) - 1);
  return static_cast<int>(m.geoms.size()) - 1;
}

// Inertia of a solid box (half-sizes) about its centre.
inline Mat3 BoxInertia(double mass, const Vec3& half) {
  const Vec3 s = 2.0 * half;
  return (mass / 12.0 * Vec3(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(), s.x() * s.x() + s.y() * s.y()))
      .asDiagonal();
}

// A free box of half-sizes `half` whose body frame is at its centre.
inline RobotModel FreeBox(const Vec3& half, double mass, double z, double friction = 1.0) {
  RobotModel m;
  m.name = "box";
  const int b = AddBody(m, "box", 0, Vec3(0, 0, z), mass, Vec3::Zero(), BoxInertia(mass, half));
  AddJoint(m, b, JointType::kFree);
  AddGeom(m, b, GeomType::kBox, half, Vec3::Zero(), Quat::Identity(), friction);
  m.Finalize();
  return m;
}

// Total spatial momentum of the model from the simulator's body states and the model's
// inertials: linear (world) and angular about the world origin.
inline void Momentum(const Simulator& sim, Vec3* linear, Vec3* angular) {
  const RobotModel& m = sim.model();
  *linear = Vec3::Zero();
  *angular = Vec3::Zero();
  for (size_t b = 1; b < m.bodies.size(); ++b) {
    const Inertial& in = m.bodies[b].inertial;
    const BodyState s = sim.body_state(static_cast<int>(b));
    const Mat3 r = s.quat.toRotationMatrix();
    const Vec3 c = s.pos + r * in.com;
    const Vec3 v = s.lin_vel + s.ang_vel.cross(r * in.com);
    *linear += in.mass * v;
    *angular += r * in.inertia * r.transpose() * s.ang_vel + in.mass * c.cross(v);
  }
}

}  // namespace rfb::sim::test_models
