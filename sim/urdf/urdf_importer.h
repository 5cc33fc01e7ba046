// The URDF importer: a URDF file (read with urdfdom) -> RobotModel, with the semantics of
// MuJoCo's own URDF compiler (checked against libmujoco 2.2.2, tests/sim/urdf_importer_test.cpp),
// so that the parity checks apply to URDF files as they do to MJCF:
//   - each link is a body whose frame is its parent joint's frame; revolute and continuous joints
//     become hinges, prismatic slides, floating free joints, planar three joints (_TX, _TY
//     slides and an _RZ hinge); a joint is limited iff <limit> gives lower < upper;
//     <dynamics damping> -> damping, friction -> frictionloss;
//   - a root link (no parent joint) is welded to the world: the model has a fixed base. A link
//     named "world" is MuJoCo's world body itself;
//   - fusestatic (MuJoCo's default for URDF): a body without joints is merged into its parent
//     (mass, COM and inertia combined; geoms moved over; its children take its place in the
//     tree). A body merged into the world loses its mass, as in MuJoCo. This is why Unitree's
//     g1_29dof_rev_1_0.urdf has 30 bodies (world included), nq 29 and 29.527 kg in MuJoCo
//     rather than 33.341 kg: the pelvis (3.813 kg) and pelvis_contour_link (0.001 kg) are welded to the world, and the
//     fixed head, logo, rubber hands and sensor links are merged into their parents;
//   - discardvisual (default true): <visual> elements are dropped; kept ones become geoms with
//     contype = conaffinity = 0, group 1, density 0; <collision> elements become geoms with
//     contype = conaffinity = 1, group 0, density 1000;
//   - a link without <inertial> gets its mass from its geoms (inertiafromgeom="auto");
//   - mesh file names lose their directories (strippath, default true for URDF) and are looked
//     up in meshdir, relative to the URDF file;
//   - the <mujoco> extension element is read: <compiler meshdir discardvisual fusestatic
//     strippath exactmeshinertia> and <option timestep gravity integrator iterations>.
// Beyond MuJoCo: <limit effort> becomes Joint::actuator_force_range (MuJoCo 2.2.2 ignores it;
// like MuJoCo, no actuators are created) and UrdfOptions::floating_base below.
#pragma once

#include <string>

#include "sim/model/robot_model.h"

namespace rfb::sim {

struct UrdfOptions {
  // false (MuJoCo's behaviour): the root link is welded to the world.
  // true: the root link gets a free joint named `floating_joint_name`, so the model has a
  // floating base (for G1 rev_1_0: nq 36, nv 35, 31 bodies with the world, 33.341 kg). This
  // equals what MuJoCo compiles from the same URDF with a "world" link and a floating joint to
  // the root link added (`rfb model check FILE.urdf --floating-base` checks exactly that).
  bool floating_base = false;
  std::string floating_joint_name = "floating_base_joint";
  // false: mesh files are not read (no vertices; mesh geoms keep the pose the file gives, without
  // the mesh frame; mass from a mesh geom is then an error). For quick structural inspection.
  bool load_meshes = true;
};

// Throws InputError with "file:line: what was expected" on bad input.
RobotModel LoadUrdf(const std::string& path, const UrdfOptions& options = {});

// URDF text held in memory; `virtual_path` names it in messages and is the base for meshdir.
RobotModel ParseUrdfString(const std::string& xml, const std::string& virtual_path,
                           const UrdfOptions& options = {});

}  // namespace rfb::sim
