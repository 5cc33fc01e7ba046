// Scripted PD episodes and the mechanical totals measured on them: the building blocks of the
// engine-parity scenarios (bench/parity), the benchmarks and the tests.
#pragma once

#include <functional>
#include <vector>

#include "sim/control/pd_control.h"
#include "sim/env/simulator.h"

namespace rfb::sim {

// Centre of mass (world) and angular momentum about it (world, kg m^2/s) from the simulator's
// body states and the model's inertials.
Vec3 CenterOfMass(const Simulator& sim);
Vec3 AngularMomentumAboutCom(const Simulator& sim);

// A PD episode: the target at control time t is target(t); recorded once per control step.
struct PdEpisode {
  std::vector<double> time;            // s, after each control step
  std::vector<VecX> qpos, qvel;
  StepStatus status = StepStatus::kOk;
  int sim_steps = 0;
  PdStatistics pd;
};
using TargetFunction = std::function<void(double time, VecX* target)>;
PdEpisode RunPdEpisode(Simulator& sim, PdController& pd, const TargetFunction& target, double seconds, int decimation);

}  // namespace rfb::sim
