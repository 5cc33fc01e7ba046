// The MuJoCo-format (MJCF) importer: an MJCF file (MuJoCo 2.x or 3.x attributes) -> RobotModel.
//
// Understands compiler settings, include, nested default classes, class/childclass, every body
// orientation form, inertials and inertia from geoms (meshes too), and all attributes used by the
// Unitree G1 files and MuJoCo's humanoid.xml. Unknown elements or attributes that do not change
// the physics become RobotModel::warnings with file:line; anything that changes the physics and
// is not understood is an InputError, never a silent drop.
//
// The result is what libmujoco 2.2.2's compiler makes of the same file (checked field by field in
// tests/sim/mjcf_mujoco_parity_test.cpp), with these decisions where the versions differ or
// MuJoCo 2.2.2 would refuse the file:
//   - autolimits defaults to true, as in MuJoCo >= 3.0: a range without "limited" limits the
//     joint (actuator ctrl/force and actuatorfrc ranges alike). 2.2.2 rejects such files unless
//     autolimits="true", so no file 2.2.2 accepts changes meaning. <compiler autolimits="false">
//     restores 2.2.2's rule (a range without limited is an error).
//   - MuJoCo 3 attributes are understood: joint actuatorfrcrange/actuatorfrclimited, position
//     kv, dampratio (kv = 2 dampratio sqrt(kp M / gear^2), M the joint-space inertia at the
//     reference pose with armature, as MuJoCo 3 computes it), inheritrange (ctrlrange = joint
//     range mid +- inheritrange * half width), integrator="implicitfast", <frame>, mesh
//     inertia="legacy|exact".
//   - mesh mass properties follow 2.2.2: the "legacy" equivalent-inertia-box method unless
//     exactmeshinertia="true" (see sim/mesh/mesh.h). MuJoCo 3 defaults to the convex hull's
//     inertia instead; files that rely on that need inertia="exact" or explicit inertials.
//   - inertiagrouprange (default 0..5) selects the geoms whose mass counts, as in MuJoCo.
//   - fusestatic follows 2.2.2: static bodies fuse into their parent (the world included), and
//     the whole step is skipped (with a warning) when the model has cameras, lights, sensors,
//     contact excludes or actuators, as 2.2.2 does.
//   - a body without mass gets its own frame as inertial frame (2.2.2's quirk), mass 0.
//   - inertias are kept as full tensors; where MuJoCo stores principal moments and a quaternion
//     from its iterative eigensolver, the two agree to ~1e-7 relative.
// Not supported (InputError): tendons, equality constraints, contact pairs, height fields,
// plugins, composites, actuators other than motor/position/velocity/affine general on hinge or
// slide joints, coordinate="global", fluid forces.
#pragma once

#include <string>

#include "sim/model/robot_model.h"

namespace rfb::sim {

// Loads `path` (includes and mesh files resolved relative to it). Throws InputError with
// "file:line: what was expected" on bad input.
RobotModel LoadMjcf(const std::string& path);

// Parses MJCF text held in memory. `virtual_path` names it in messages and is the base for
// relative includes and meshdir. Used by the fuzz target and tests.
RobotModel ParseMjcfString(const std::string& xml, const std::string& virtual_path);

}  // namespace rfb::sim
