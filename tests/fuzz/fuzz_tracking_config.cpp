// libFuzzer target: parsing the tracking environment's config (sim/env/tracking_config.h, TOML).
// Any input must either load or raise rfb::InputError; a loaded config must be consistent.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "sim/env/tracking_config.h"
#include "sim/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  rfb::sim::TrackingEnvConfig c;
  try {
    c = rfb::sim::ParseTrackingEnvConfig(text, "fuzz.toml", {"ppo", "references"});
  } catch (const rfb::InputError&) {
    return 0;
  }
  if (c.model_file.empty() || c.tracked_bodies.empty() || c.rewards.empty() || c.decimation < 1 || !(c.sim_dt > 0.0)) std::abort();
  if (c.policy_observation.terms.empty() || c.critic_observation.terms.empty()) std::abort();
  if (c.policy_observation.noise.size() != c.policy_observation.terms.size()) std::abort();
  for (const rfb::sim::EventTermConfig& e : c.events)
    if (e.mode == rfb::sim::EventMode::kInterval && !(e.interval_min_s > 0.0 && e.interval_max_s >= e.interval_min_s)) std::abort();
  return 0;
}
