// Cross-engine parity scenarios: the same scripted episodes in Bullet and MuJoCo, their
// differences, and pass/fail against the criteria of issue 3. `rfb sim parity` and the tests run
// exactly this code.
//
// Every scenario drives the robot with sim/control's explicit PD (the same torques reach both
// engines through SetJointTorques) or with no torque at all. The scenarios:
//   tracking     fixed base, no contact: per-joint sinusoids tracked by the default (tracking)
//                gains; joint-angle RMSE between the engines < 0.02 rad.
//   drop         floating, dropped from 0.2 m above the standing pose, the pose held by the
//                standing gains: settled pelvis heights equal within 1 cm, no explosion.
//   stand        the standing pose held by the standing gains: pelvis z above 0.6 m throughout
//                in both engines; the drift of each is reported.
//   spin         no gravity, contact, damping, friction or limits; an initial spin, no torque:
//                angular momentum conserved to 1e-3 (relative) in both engines at each dt;
//                the energy drift is reported.
//   limits       saturating PD: every applied torque within the model's effort limits; a NaN
//                state and an unstable PD end the episode with a non-ok StepStatus.
//   determinism  the drop twice from fresh simulators, and a save/restore replay: bit-identical.
// The standing gains follow REFERENCES.md §4's armature recipe at a higher natural frequency
// (default 25 Hz, damping ratio 1): stiff enough for static balance (each ankle > m g h / 2
// ~ 115 N m/rad on the G1), stable under explicit PD at 5 ms.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sim/control/pd_control.h"
#include "sim/env/simulator.h"

namespace rfb::sim {

struct ParityOptions {
  std::vector<Engine> engines = {Engine::kBullet, Engine::kMuJoCo};  // cross checks need two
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
  double momentum_drift_max = 1e-3;    // relative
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
  std::vector<ParityMetric> metrics;
  std::vector<std::string> notes;      // statuses, gains used, the reason for a failure
  double wall_seconds = 0.0;

  const ParityMetric* Find(const std::string& name) const;
};

struct ParityReport {
  std::string model;                   // name or file of the model
  ParityOptions options;
  std::vector<ScenarioResult> scenarios;
  bool passed() const;
};

// All scenarios, in the order listed above. Throws InputError for a model the scenarios cannot
// run (no free joint, no actuated joints, no armature for the standing gains).
ParityReport RunParityScenarios(const RobotModel& model, const ParityOptions& options);
// One scenario by id; InputError for an unknown id.
ScenarioResult RunParityScenario(const std::string& id, const RobotModel& model, const ParityOptions& options);
const std::vector<std::string>& ParityScenarioIds();

// --- Building blocks (used by the scenarios, the benchmarks and the tests) -------------------

// The standing pose: the keyframe named like "stand", else "home", else the first keyframe;
// without keyframes the reference pose with the joints named in `fallback` set to its angles and
// the root lifted so that the lowest collision geom touches z = 0.
VecX StandingQpos(const RobotModel& model, const std::map<std::string, double>& fallback = {});

// The hinge and slide joint values of a model's standing pose, by joint name (a fallback for
// models of the same robot that have no keyframe).
std::map<std::string, double> StandingJointAngles(const RobotModel& model);

// Lowest point of all collision geoms at qpos (m, world z).
double LowestCollisionPoint(const RobotModel& model, const VecX& qpos);

// The stiff standing gains described above.
PdGains StandingPdGains(const RobotModel& model, double natural_frequency_hz = 25.0, double damping_ratio = 1.0);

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
