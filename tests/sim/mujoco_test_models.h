// Small RobotModels built in code for the simulator, control and parity tests.
#pragma once

#include <string>

#include "sim/model/robot_model.h"

namespace rfb::test {

// A world body only.
inline sim::RobotModel EmptyModel(const std::string& name) {
  sim::RobotModel model;
  model.name = name;
  sim::Body world;
  world.name = "world";
  model.bodies.push_back(world);
  return model;
}

// Adds a body with a solid-box inertial; returns its index.
inline int AddBody(sim::RobotModel& model, const std::string& name, int parent, const sim::Vec3& pos, double mass,
                   const sim::Vec3& box_half_sizes, const sim::Vec3& com = sim::Vec3::Zero()) {
  sim::Body body;
  body.name = name;
  body.parent = parent;
  body.pos = pos;
  body.inertial.mass = mass;
  body.inertial.com = com;
  const sim::Vec3 s = 2.0 * box_half_sizes;
  body.inertial.inertia = (mass / 12.0 * sim::Vec3(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
                                                    s.x() * s.x() + s.y() * s.y()))
                              .asDiagonal();
  model.bodies.push_back(body);
  return static_cast<int>(model.bodies.size()) - 1;
}

inline int AddJoint(sim::RobotModel& model, int body, sim::JointType type, const std::string& name,
                    const sim::Vec3& axis = sim::Vec3::UnitY()) {
  sim::Joint joint;
  joint.name = name;
  joint.type = type;
  joint.body = body;
  joint.axis = axis;
  model.joints.push_back(joint);
  model.bodies[body].joints.push_back(static_cast<int>(model.joints.size()) - 1);
  return static_cast<int>(model.joints.size()) - 1;
}

inline int AddGeom(sim::RobotModel& model, int body, sim::GeomType type, const sim::Vec3& size,
                   const sim::Vec3& pos = sim::Vec3::Zero(), const std::string& name = "") {
  sim::Geom geom;
  geom.name = name;
  geom.type = type;
  geom.body = body;
  geom.size = size;
  geom.pos = pos;
  model.geoms.push_back(geom);
  model.bodies[body].geoms.push_back(static_cast<int>(model.geoms.size()) - 1);
  return static_cast<int>(model.geoms.size()) - 1;
}

// A free box of the given mass and half sizes, its centre at height z.
inline sim::RobotModel FreeBox(double mass, const sim::Vec3& half, double z) {
  sim::RobotModel model = EmptyModel("free_box");
  const int box = AddBody(model, "box", 0, sim::Vec3(0, 0, z), mass, half);
  AddJoint(model, box, sim::JointType::kFree, "root");
  AddGeom(model, box, sim::GeomType::kBox, half, sim::Vec3::Zero(), "box_geom");
  model.options.timestep = 0.002;
  model.Finalize();
  return model;
}

// A pendulum hanging from the world: a hinge about y at the origin and a point-like bob (a small
// sphere of the given mass) at distance `length` below it.
inline sim::RobotModel Pendulum(double mass, double length) {
  sim::RobotModel model = EmptyModel("pendulum");
  const int bob = AddBody(model, "link", 0, sim::Vec3::Zero(), mass, sim::Vec3::Constant(0.01),
                          sim::Vec3(0, 0, -length));
  AddJoint(model, bob, sim::JointType::kHinge, "hinge", sim::Vec3::UnitY());
  AddGeom(model, bob, sim::GeomType::kSphere, sim::Vec3(0.02, 0, 0), sim::Vec3(0, 0, -length));
  model.options.timestep = 0.001;
  model.Finalize();
  return model;
}

// A small floating "walker": a torso with a free joint and two 3-hinge legs ending in capsule feet,
// a keyframe "stand" with the feet on the ground. Light enough for fast tests, rich enough for
// contacts, limits, armature and PD.
inline sim::RobotModel MiniWalker() {
  using sim::Vec3;
  sim::RobotModel model = EmptyModel("mini_walker");
  const double leg = 0.25;
  const int torso = AddBody(model, "torso", 0, Vec3(0, 0, 0.6), 8.0, Vec3(0.08, 0.12, 0.1));
  AddJoint(model, torso, sim::JointType::kFree, "root");
  AddGeom(model, torso, sim::GeomType::kBox, Vec3(0.08, 0.12, 0.1), Vec3::Zero(), "torso_geom");
  for (int side = 0; side < 2; ++side) {
    const std::string s = side == 0 ? "left" : "right";
    const double y = side == 0 ? 0.08 : -0.08;
    const int hip = AddBody(model, s + "_thigh", torso, Vec3(0, y, -0.1), 1.5, Vec3(0.03, 0.03, leg / 2),
                            Vec3(0, 0, -leg / 2));
    int j = AddJoint(model, hip, sim::JointType::kHinge, s + "_hip_pitch", Vec3::UnitY());
    model.joints[j].limited = true;
    model.joints[j].range[0] = -1.5;
    model.joints[j].range[1] = 1.5;
    model.joints[j].armature = 0.01;
    model.joints[j].damping = 0.05;
    model.joints[j].frictionloss = 0.1;
    AddGeom(model, hip, sim::GeomType::kCapsule, Vec3(0.03, leg / 2 - 0.03, 0), Vec3(0, 0, -leg / 2));
    const int shin = AddBody(model, s + "_shin", hip, Vec3(0, 0, -leg), 1.0, Vec3(0.025, 0.025, leg / 2),
                             Vec3(0, 0, -leg / 2));
    j = AddJoint(model, shin, sim::JointType::kHinge, s + "_knee", Vec3::UnitY());
    model.joints[j].limited = true;
    model.joints[j].range[0] = 0.0;
    model.joints[j].range[1] = 2.0;
    model.joints[j].armature = 0.01;
    model.joints[j].damping = 0.05;
    AddGeom(model, shin, sim::GeomType::kCapsule, Vec3(0.025, leg / 2 - 0.025, 0), Vec3(0, 0, -leg / 2));
    const int foot = AddBody(model, s + "_foot", shin, Vec3(0, 0, -leg), 0.4, Vec3(0.08, 0.03, 0.01),
                             Vec3(0.02, 0, -0.02));
    j = AddJoint(model, foot, sim::JointType::kHinge, s + "_ankle", Vec3::UnitY());
    model.joints[j].limited = true;
    model.joints[j].range[0] = -0.8;
    model.joints[j].range[1] = 0.8;
    model.joints[j].armature = 0.005;
    model.joints[j].damping = 0.05;
    for (double x : {-0.04, 0.08}) {
      sim::Geom g;
      g.type = sim::GeomType::kCapsule;
      g.body = foot;
      g.size = Vec3(0.015, 0.03, 0);
      g.pos = Vec3(x, 0, -0.04);
      g.quat = sim::Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
      g.friction = Vec3(0.8, 0.005, 0.0001);
      model.geoms.push_back(g);
      model.bodies[foot].geoms.push_back(static_cast<int>(model.geoms.size()) - 1);
    }
  }
  // Position actuators carrying the PD gains and effort limits, as the project's G1 does.
  for (size_t j = 1; j < model.joints.size(); ++j) {
    sim::Actuator a;
    a.name = model.joints[j].name;
    a.type = sim::ActuatorType::kPosition;
    a.joint = static_cast<int>(j);
    a.kp = 60.0;
    a.kv = 2.0;
    a.force_limited = true;
    a.force_range[0] = -40.0;
    a.force_range[1] = 40.0;
    model.actuators.push_back(a);
  }
  model.options.timestep = 0.002;
  model.Finalize();
  // Standing: feet (capsule bottoms at 0.04 + 0.015 below the ankle) on the ground.
  sim::Keyframe stand;
  stand.name = "stand";
  stand.qpos = model.ReferenceQpos();
  stand.qpos[2] = 0.1 + 2 * leg + 0.055;
  stand.qvel = sim::VecX::Zero(model.nv());
  model.keyframes.push_back(stand);
  return model;
}

}  // namespace rfb::test
