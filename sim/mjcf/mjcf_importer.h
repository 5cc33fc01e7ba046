// The MuJoCo-format (MJCF) importer: an MJCF file (MuJoCo 2.x or 3.x attributes) -> RobotModel.
//
// Understands compiler settings, include, nested default classes, class/childclass, every body
// orientation form, inertials and inertia from geoms (meshes too), and all attributes used by the
// Unitree G1 files and MuJoCo's humanoid.xml. Unknown elements or attributes that do not change
// the physics become RobotModel::warnings with file:line; anything that changes the physics and
// is not understood is an InputError, never a silent drop.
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
