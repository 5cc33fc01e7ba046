// Explicit PD actuation above the Simulator interface, shared by both engines.
//
// Per actuated joint i (hinge or slide), every simulation step, from the current state:
//     tau_i = clamp(kp_i * (target_i - q_i) - kd_i * qdot_i, effort_min_i, effort_max_i)
// The target is held for `decimation` simulation steps (policy rate = sim rate / decimation);
// the torques are recomputed at every one of them. Nothing else acts on the robot: no torque on
// the free joint, no implicit drive inside an engine, so a Bullet-MuJoCo gap is a physics gap.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "sim/env/simulator.h"
#include "sim/model/robot_model.h"

namespace rfb::sim {

struct PdJointGains {
  int joint = -1;                      // RobotModel joint index (hinge or slide)
  double kp = 0.0;                     // N m/rad (or N/m)
  double kd = 0.0;                     // N m s/rad (or N s/m)
  double effort_min = -std::numeric_limits<double>::infinity();  // N m (or N)
  double effort_max = std::numeric_limits<double>::infinity();
};

// The actuated joints in target order (a policy's action order) with their gains.
struct PdGains {
  std::vector<PdJointGains> joints;
  std::string source;                  // how the gains were made, for reports
};

// The effort range of a joint from the model: the force range of a force-limited actuator that
// drives it (times |gear|), else a motor's control range (times |gear|), else the joint's
// actuatorfrcrange, else unlimited.
void ModelEffortRange(const RobotModel& model, int joint, double* effort_min, double* effort_max);

// The joints the model's actuators drive (in actuator order), or every hinge/slide joint when the
// model has no actuators. Throws InputError for an actuator on a free or ball joint.
std::vector<int> ActuatedJoints(const RobotModel& model);

// Gains of the model's position actuators (kp, kv; gear g maps to kp g^2, kv g^2 at the joint).
// Throws InputError naming the actuator when one is not a position actuator.
PdGains PdGainsFromPositionActuators(const RobotModel& model);

// REFERENCES.md §4: kp = a w^2, kd = 2 zeta a w with a the joint armature, w = 2 pi f.
// Throws InputError naming the joint when an actuated joint has no armature.
PdGains PdGainsFromArmature(const RobotModel& model, double natural_frequency_hz = 10.0, double damping_ratio = 2.0);

// The G1 default: the model's position actuators when it has them, else the armature recipe.
PdGains DefaultPdGains(const RobotModel& model);

// Statistics over every torque computed since construction or ResetStatistics().
struct PdStatistics {
  long long steps = 0;                 // torque computations
  long long saturated_steps = 0;       // steps where at least one joint hit its limit
  double max_requested_ratio = 0.0;    // max over steps and joints of |unclamped tau| / limit
  double max_applied_ratio = 0.0;      // the same for the clamped torque (<= 1 by construction)
};

class PdController {
 public:
  // Throws InputError for a gain entry on a joint that is not a hinge or slide, negative gains,
  // or an empty effort range.
  PdController(const RobotModel& model, PdGains gains);

  int size() const { return static_cast<int>(gains_.joints.size()); }
  const PdGains& gains() const { return gains_; }
  int nv() const { return nv_; }

  // Joint angles of the actuated joints in `qpos` (e.g. a keyframe as a target).
  VecX TargetFromQpos(const VecX& qpos) const;

  // Generalised forces (size nv, zero outside the actuated dofs) for the state and target
  // (size size()). Updates the statistics.
  const VecX& ComputeTorques(const VecX& qpos, const VecX& qvel, const VecX& target);

  const PdStatistics& statistics() const { return stats_; }
  void ResetStatistics() { stats_ = PdStatistics(); }

 private:
  struct Entry {
    int qpos_address, dof_address;
    PdJointGains gains;
  };
  std::vector<Entry> entries_;
  PdGains gains_;
  int nq_ = 0, nv_ = 0;
  VecX tau_;
  PdStatistics stats_;
};

// The generalized forces an engine reports as applied (Simulator::applied_joint_forces), checked
// step by step against the model's effort limits (ModelEffortRange) of the actuated joints. It
// sees what reached the dynamics, not the PD clamp's output, so it fails when an engine applies
// more than the limit whatever the controller computed.
struct AppliedEffortStatistics {
  long long steps = 0;                 // Record() calls
  long long violations = 0;            // joint-steps above the limit by more than 1e-9 (relative)
  long long unactuated_nonzero = 0;    // steps with a nonzero force on a dof no actuator drives
  double max_over_limit = 0.0;         // max over steps and joints of applied / limit on its side
  double max_abs = 0.0;                // N m (or N), largest |applied| on an actuated joint
  int worst_joint = -1;                // RobotModel joint of max_over_limit
};

class AppliedEffortMonitor {
 public:
  // `joints`: the actuated joints (e.g. ActuatedJoints(model) or a PdGains' joints).
  AppliedEffortMonitor(const RobotModel& model, const std::vector<int>& joints);
  void Record(const VecX& applied);    // size nv
  const AppliedEffortStatistics& statistics() const { return stats_; }

 private:
  struct Limit {
    int joint, dof;
    double lo, hi;
  };
  std::vector<Limit> limits_;
  std::vector<char> actuated_dof_;
  AppliedEffortStatistics stats_;
};

// Holds `target` for `decimation` simulation steps, recomputing and applying the PD torques
// before each one. Stops at the first step that does not return kOk and returns that status.
// `applied`, when given, records what the engine applied after every step that succeeded.
StepStatus StepWithPd(Simulator& sim, PdController& pd, const VecX& target, int decimation = 1,
                      AppliedEffortMonitor* applied = nullptr);

}  // namespace rfb::sim
