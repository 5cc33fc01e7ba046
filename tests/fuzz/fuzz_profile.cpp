// libFuzzer target: parsing run profiles (bench/tables/run_profile.h, TOML). Any input must
// either load or raise rfb::InputError; a loaded profile's stages must be consistent.
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>

#include "bench/tables/run_profile.h"
#include "sim/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  rfb::tables::Profile profile;
  try {
    profile = rfb::tables::ParseProfile(text, "fuzz.toml");
  } catch (const rfb::InputError&) {
    return 0;
  }
  if (profile.name.empty() || profile.stages.empty()) std::abort();
  std::set<std::string> earlier;
  for (const rfb::tables::ProfileStage& stage : profile.stages) {
    if (stage.command.empty() || !earlier.insert(stage.name).second) std::abort();
    for (const std::string& needed : stage.needs) {
      if (needed == stage.name || !earlier.count(needed)) std::abort();  // only earlier stages
    }
  }
  return 0;
}
