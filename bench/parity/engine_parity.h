// Engine parity: the same scripted episodes in Bullet and MuJoCo, their differences, and
// pass/fail against fixed criteria. A comparison harness over sim/ (DESIGN.md: harnesses live in
// bench/); `rfb sim parity` and the tests run exactly this code. (The other parity check, of a
// model file against MuJoCo's own compiler, is sim/mujoco/parity.h: ModelParityOptions.)
//
// Every scenario drives the robot with sim/control's explicit PD (the same torques reach both
// engines through SetJointTorques) or with no torque at all. The scenarios:
//   tracking     fixed base, no contact: per-joint sinusoids tracked by the default (tracking)
//                gains; joint-angle RMSE between the engines < 0.02 rad.
//   drop         floating, dropped from 0.2 m above the standing pose, the pose held by the
//                standing gains: settled pelvis heights equal within 1 cm, no explosion.
//   stand        the standing pose held by the standing gains: pelvis z above 0.6 m throughout
//                in both engines; the drift of each is reported.
//   spin         no gravity, contact, damping, friction or joint limits; an initial spin, no
//                torque. Two integrators per engine and dt: RK4 (the Bullet backend's RK4 for the
//                smooth dynamics, MuJoCo's RK4), angular momentum conserved to 1e-3 (relative);
//                and the path every other scenario and the policies use (the model's integrator,
//                semi-implicit Euler in Bullet, Euler or implicit in MuJoCo; Euler for an RK4
//                model), whose first-order drift must stay below euler_momentum_drift_max and
//                euler_energy_drift_max times dt in ms. Joint limits are off in both: the check is of the
//                smooth dynamics and its integration, not of the limit constraints.
//   limits       saturating PD: every torque the engine reports as applied
//                (Simulator::applied_joint_forces, read back from Bullet's multibody and MuJoCo's
//                mjData) within the model's effort limits, saturation did occur, nothing on an
//                unactuated dof; a NaN state and an unstable PD end the episode with a non-ok
//                StepStatus.
//   determinism  the drop twice from fresh simulators, and a save/restore replay: bit-identical.
// With one engine (a build without one), tracking and drop compare nothing: their results say so
// in `cross_engine_evaluated` and `rfb sim parity` fails; the tests skip.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sim/env/pd_episode.h"
#include "sim/env/simulator.h"
#include "sim/model/robot_model.h"

namespace rfb::parity {

struct EngineParityOptions {
  std::vector<sim::Engine> engines = {sim::Engine::kBullet, sim::Engine::kMuJoCo};  // cross checks need two
  double dt = 0.005;                   // s, simulation step (the training setting, §4)
  int decimation = 4;                  // sim steps per target update (50 Hz at 5 ms)
  double ground_friction = 1.0;
  double tracking_seconds = 5.0;
  double drop_height = 0.2;            // m above the standing pose
  double drop_seconds = 3.0;
  double settle_window_seconds = 0.5;  // the settled height is the mean over the last window
  double stand_seconds = 10.0;
  double stand_min_height = 0.6;       // m, the pelvis must stay above it
  double spin_seconds = 10.0;
  std::vector<double> spin_dts = {0.001, 0.005};
  double limits_seconds = 2.0;         // the saturating-PD part of `limits`
  double determinism_seconds = 2.0;
  double standing_frequency_hz = 25.0; // standing gains: armature recipe at this frequency
  double standing_damping_ratio = 1.0;
  // Joint angles (rad, by joint name) of the standing pose for models without a keyframe, e.g.
  // the project G1's "stand" keyframe for the Unitree and mjlab files (see StandingQpos).
  std::map<std::string, double> standing_pose_fallback;
  // Thresholds.
  double tracking_rmse_max = 0.02;     // rad
  double drop_height_difference_max = 0.01;  // m
  double explosion_speed = 50.0;       // |qvel| entry (m/s or rad/s) that counts as an explosion
  double momentum_drift_max = 1e-3;    // relative, RK4
  // Relative, the first-order (Euler) path, per ms of dt: a first-order integrator's drift grows
  // like dt, so the bound is euler_*_max * dt[ms]. Meant for horizons up to the default 10 s (the
  // drift grows with time, sublinearly). Measured on the project G1 over 10 s (Bullet / MuJoCo):
  // momentum 0.0067 / 0.0042 at 1 ms, 0.031 / 0.021 at 5 ms; energy 0.016 / 0.015 and
  // 0.086 / 0.067 (Bullet gains energy, MuJoCo's implicit loses it).
  double euler_momentum_drift_max = 0.015;
  double euler_energy_drift_max = 0.03;
};

struct ParityMetric {
  std::string name;                    // "mujoco.settled_pelvis_z"
  double value = 0.0;
  std::string unit;                    // "m", "rad", "" for ratios and counts
};

struct ScenarioResult {
  std::string id;                      // "tracking", "drop", ...
  std::string criterion;               // what passing means, in words
  bool passed = false;
  // False when the scenario compares engines and fewer than two ran: `passed` then says only
  // that each engine ran, nothing about parity.
  bool cross_engine_evaluated = true;
  std::vector<ParityMetric> metrics;
  std::vector<std::string> notes;      // statuses, gains used, the reason for a failure
  double wall_seconds = 0.0;

  const ParityMetric* Find(const std::string& name) const;
};

struct EngineParityReport {
  std::string model;                   // name or file of the model
  EngineParityOptions options;
  std::vector<ScenarioResult> scenarios;
  bool passed() const;
};

// All scenarios, in the order listed above. Throws InputError for a model the scenarios cannot
// run (no free joint, no actuated joints, no armature for the standing gains).
EngineParityReport RunEngineParity(const sim::RobotModel& model, const EngineParityOptions& options);
// One scenario by id; InputError for an unknown id.
ScenarioResult RunEngineParityScenario(const std::string& id, const sim::RobotModel& model, const EngineParityOptions& options);
const std::vector<std::string>& EngineParityScenarioIds();

}  // namespace rfb::parity
