// Loading a robot model file of either supported format into a RobotModel.
#pragma once

#include <string>

#include "sim/model/robot_model.h"
#include "sim/urdf/urdf_importer.h"

namespace rfb::sim {

struct LoadOptions {
  UrdfOptions urdf;  // used for .urdf files only
};

// Dispatches on the file extension (case-insensitive): .xml -> LoadMjcf (MJCF), .urdf ->
// LoadUrdf. Throws InputError for other extensions and for bad input.
RobotModel LoadRobotModel(const std::string& path, const LoadOptions& options = {});

// True for paths LoadRobotModel reads as URDF.
bool IsUrdfPath(const std::string& path);

}  // namespace rfb::sim
