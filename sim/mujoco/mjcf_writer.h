// RobotModel -> a MuJoCo 2.2.2-compatible MJCF document, for the MuJoCo simulation backend.
//
// The document describes exactly the physics the RobotModel holds and nothing the Bullet backend
// would not see: bodies with explicit inertials (never inertia from geometry), joints with limits,
// armature, damping, frictionloss and springs, collision geoms, meshes (as binary STL assets built
// from the RobotModel's vertices), sites, options. It has NO actuators: the simulator applies
// joint torques through qfrc_applied so that both engines run the same control law
// (sim/control). Only attributes libmujoco 2.2.2 accepts are written (REFERENCES.md §2): limits
// are explicit `limited="true"`, implicitfast becomes implicit, no actuatorfrcrange.
//
// Element order is fixed so that mjModel ids can be mapped back: bodies depth-first in the order
// of the RobotModel's children lists, joints/geoms/sites per body in RobotModel order.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim {

struct MjcfWriterOptions {
  double timestep = 0.0;               // s; <= 0 keeps the model's option
  bool gravity = true;                 // false: gravity="0 0 0"
  bool ground_plane = true;            // adds the plane z = 0 (the model's own world planes are dropped)
  double ground_friction = 1.0;        // sliding friction of that plane (MuJoCo combines by max,
                                       // or takes the higher-priority geom's friction)
  bool self_collision = true;          // false: robot geoms collide with the ground only
  bool fixed_base = false;             // leave out the root free joint: the root body is welded to
                                       // the world at its pose (the simulator moves it on reset)
  bool collision_geoms_only = true;    // leave out geoms with contype = conaffinity = 0 (visuals)
};

struct MjcfDocument {
  std::string xml;                     // the model file ("model.xml" in a VFS or a directory)
  // Asset files the xml refers to by bare name (binary STL meshes): (file name, bytes).
  std::vector<std::pair<std::string, std::string>> assets;
  // mjModel id -> RobotModel index, in the order MuJoCo assigns ids.
  std::vector<int> body_of_mj_body;    // [0] = 0 (world)
  std::vector<int> joint_of_mj_joint;  // the dropped fixed-base free joint has no entry
  std::vector<int> geom_of_mj_geom;    // -1 for the ground plane
  int ground_mj_geom = -1;             // mjModel geom id of the ground plane, -1 without one
};

// Throws InputError naming the element when the model cannot be expressed for MuJoCo 2.2.2.
MjcfDocument WriteMjcf(const RobotModel& model, const MjcfWriterOptions& options);

// Writes model.xml and its assets into `directory` (created if needed), each file atomically.
// For inspection and for loading with MuJoCo's own tools.
void WriteMjcfToDirectory(const MjcfDocument& document, const std::string& directory);

// The root body that carries the model's free joint, or -1 when there is none.
int FreeJointRootBody(const RobotModel& model);

}  // namespace rfb::sim
