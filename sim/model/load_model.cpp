#include "sim/model/load_model.h"

#include <cctype>
#include <filesystem>

#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"

namespace rfb::sim {

namespace {
std::string LowerExtension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension;
}
}  // namespace

bool IsUrdfPath(const std::string& path) { return LowerExtension(path) == ".urdf"; }

RobotModel LoadRobotModel(const std::string& path, const LoadOptions& options) {
  const std::string extension = LowerExtension(path);
  if (extension == ".xml" || extension == ".mjcf") return LoadMjcf(path);
  if (extension == ".urdf") return LoadUrdf(path, options.urdf);
  throw InputError(path + ": unknown model format '" + extension + "' (expected .xml for MJCF or .urdf)");
}

}  // namespace rfb::sim
