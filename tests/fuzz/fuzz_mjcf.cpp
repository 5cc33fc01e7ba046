// libFuzzer target for the MJCF importer: any input must either load or raise rfb::InputError.
// Any other exception, a crash or a sanitizer report is a bug. Seeds: tests/fuzz/seeds/mjcf/.
// The virtual path lies in a directory that does not exist, so relative includes and mesh files
// resolve to nothing; inline meshes (vertex/face) still exercise the mesh compiler.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    rfb::sim::RobotModel model = rfb::sim::ParseMjcfString(xml, "/nonexistent-rfb-fuzz-dir/model.xml");
    (void)model;
  } catch (const rfb::InputError&) {
    // Bad input, reported as such: fine.
  }
  return 0;
}
