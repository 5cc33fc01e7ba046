// Parity of the project's model of a file with MuJoCo 2.2.2's own compiler of the same file.
//
// The reference is libmujoco 2.2.2 compiling the 2.2.2-compatible equivalent of the source file
// (sim/mujoco/mujoco222_compat.h; URDF files as they are). Compared, each as one row of a
// CheckReport: sizes (nq, nv, nu, nbody, njnt, ngeom, nsite, nkey), body/joint/actuator names
// in order; per body mass, COM and full inertia (relative 1e-6) and the body frame (1e-9);
// per joint type, anchor, axis, limits, ref, armature, damping, frictionloss, stiffness; per
// actuator kind, joint, gear, gains, control and force ranges (actuatorfrcrange folded into the
// actuator's force range, as the compatible file does); timestep, gravity, integrator; keyframe
// qpos; and at N seeded random configurations the world positions and orientations of all bodies
// and sites, the centre of mass, the body Jacobians and the mass matrix from sim/kin against
// MuJoCo's mj_kinematics / mj_jac / mj_fullM.
#pragma once

#include <cstdint>
#include <string>

#include "sim/kin/model_check.h"
#include "sim/model/robot_model.h"

namespace rfb::sim {

struct ModelParityOptions {
  int configurations = 100;
  uint64_t seed = 1;
  bool urdf_floating_base = false;  // the model was loaded with UrdfOptions::floating_base
  // Tolerances (the issue's: 1e-6 relative for mass properties, 1e-9 m for kinematics).
  double mass_tolerance = 1e-6;           // relative
  double kinematics_tolerance_m = 1e-9;   // FK positions, frames, anchors
  double parameter_tolerance = 1e-9;      // relative, joint and actuator parameters
  // Mass matrix, relative to its largest entry. As loose as the mass properties: MuJoCo keeps a
  // body's inertia as principal moments in a frame found by its own 3x3 eigen-solver, which is
  // accurate to ~1e-10 kg m^2 (4.8e-7 relative on a G1 URDF link), and M inherits that. With
  // MuJoCo's own inertias, sim/kin's M agrees to ~1e-14 (tests/sim/kin_kinematics_test.cpp).
  double dynamics_tolerance = 1e-6;
};

// `ours` is the project's import of `source_path` (LoadRobotModel). Never throws for a failed
// comparison: a reference that cannot be built is a failed row with MuJoCo's message in notes.
CheckReport CheckParityWithMujoco(const RobotModel& ours, const std::string& source_path,
                                  const ModelParityOptions& options = {});

}  // namespace rfb::sim
