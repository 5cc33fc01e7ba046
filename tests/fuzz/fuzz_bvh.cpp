// libFuzzer target: BVH parsing from memory (ParseBvh) and what follows on a parsed clip: forward
// kinematics, resampling, and the import to SMPL joints. Any input must either work or raise
// rfb::InputError; a parsed clip must have a consistent shape and finite positions.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "methods/motion/bvh.h"
#include "methods/motion/bvh_import.h"
#include "sim/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rfb::motion;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  BvhClip clip;
  try {
    clip = ParseBvh(text, "fuzz.bvh");
  } catch (const rfb::InputError&) {
    return 0;
  }
  int channels = 0;
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    const BvhJoint& joint = clip.joints[j];
    if (joint.parent >= static_cast<int>(j)) std::abort();  // parents come first
    if (joint.first_channel != channels && !joint.channels.empty()) std::abort();
    channels += static_cast<int>(joint.channels.size());
  }
  if (channels != clip.num_channels() || !clip.values.allFinite() || !(clip.frame_time_s > 0.0)) std::abort();
  // Keep the work per input bounded.
  if (static_cast<double>(clip.num_frames()) * clip.joints.size() > 2e5) return 0;
  const BvhMatrix positions = BvhJointPositions(clip);
  if (positions.rows() != clip.num_frames()) std::abort();
  if (clip.num_frames() * clip.frame_time_s * 20.0 > 2e4) return 0;
  try {
    const ImportedBvh imported = ConvertBvh(clip);
    if (imported.joints.cols() != 66) std::abort();
  } catch (const rfb::InputError&) {
  }
  return 0;
}
