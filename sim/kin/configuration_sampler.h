// Random configurations of a RobotModel, for parity checks and tests.
//
// Deterministic on every platform: the generator is SplitMix64Stream (sim/util/random.h) and the
// mapping to doubles is our own (no std::uniform_real_distribution, whose output is
// implementation-defined).
#pragma once

#include <cstdint>

#include "sim/model/robot_model.h"
#include "sim/util/random.h"

namespace rfb::sim {

// Draws configurations "in range": a limited hinge or slide uniformly within its range; an
// unlimited hinge in [-pi, pi); an unlimited slide within 1 m of its reference; a free joint's
// position within 1 m (per axis) of its reference position and a uniformly random orientation;
// a ball joint uniformly random (within its cone when limited).
class ConfigurationSampler {
 public:
  // Keeps a reference to `model`, which must outlive the sampler.
  ConfigurationSampler(const RobotModel& model, uint64_t seed);
  VecX Sample();
  void Sample(VecX* qpos);  // no allocation when *qpos already has size nq

 private:
  const RobotModel& model_;
  VecX reference_;
  SplitMix64Stream rng_;
};

}  // namespace rfb::sim
