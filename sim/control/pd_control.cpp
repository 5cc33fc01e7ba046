#include "sim/control/pd_control.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/util/error.h"

namespace rfb::sim {
namespace {

[[noreturn]] void Fail(const SourceLocation& where, const std::string& message) {
  ThrowInputError(where.file, where.line, message);
}

const Actuator* ActuatorOf(const RobotModel& model, int joint) {
  for (const Actuator& a : model.actuators)
    if (a.joint == joint) return &a;
  return nullptr;
}

}  // namespace

void ModelEffortRange(const RobotModel& model, int joint, double* effort_min, double* effort_max) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  *effort_min = -kInf;
  *effort_max = kInf;
  const Joint& j = model.joints.at(joint);
  const Actuator* a = ActuatorOf(model, joint);
  const double gear = a ? std::abs(a->gear) : 1.0;
  if (a && a->force_limited) {
    *effort_min = gear * a->force_range[0];
    *effort_max = gear * a->force_range[1];
  } else if (a && a->type == ActuatorType::kMotor && a->ctrl_limited) {
    *effort_min = gear * a->ctrl_range[0];
    *effort_max = gear * a->ctrl_range[1];
  }
  if (j.actuator_force_limited) {  // MuJoCo 3 clamps the actuators' sum at the joint as well
    *effort_min = std::max(*effort_min, j.actuator_force_range[0]);
    *effort_max = std::min(*effort_max, j.actuator_force_range[1]);
  }
}

std::vector<int> ActuatedJoints(const RobotModel& model) {
  std::vector<int> joints;
  if (model.actuators.empty()) {
    for (size_t j = 0; j < model.joints.size(); ++j)
      if (model.joints[j].type == JointType::kHinge || model.joints[j].type == JointType::kSlide)
        joints.push_back(static_cast<int>(j));
    return joints;
  }
  for (const Actuator& a : model.actuators) {
    const Joint& j = model.joints.at(a.joint);
    if (j.type != JointType::kHinge && j.type != JointType::kSlide)
      Fail(a.source, "actuator '" + a.name + "': PD actuation drives hinge and slide joints only");
    if (std::find(joints.begin(), joints.end(), a.joint) != joints.end())
      Fail(a.source, "actuator '" + a.name + "': joint '" + j.name + "' is driven by two actuators");
    joints.push_back(a.joint);
  }
  return joints;
}

PdGains PdGainsFromPositionActuators(const RobotModel& model) {
  if (model.actuators.empty()) throw InputError(model.source_file + ": the model has no actuators to take PD gains from");
  PdGains gains;
  gains.source = "position actuators (kp, kv, forcerange)";
  const std::vector<int> joints = ActuatedJoints(model);
  for (size_t i = 0; i < joints.size(); ++i) {
    const Actuator& a = model.actuators[i];
    if (a.type != ActuatorType::kPosition)
      Fail(a.source, "actuator '" + a.name + "' is a " + ToString(a.type) + " actuator, not a position actuator with kp/kv");
    PdJointGains g;
    g.joint = joints[i];
    g.kp = a.kp * a.gear * a.gear;
    g.kd = a.kv * a.gear * a.gear;
    ModelEffortRange(model, g.joint, &g.effort_min, &g.effort_max);
    gains.joints.push_back(g);
  }
  return gains;
}

PdGains PdGainsFromArmature(const RobotModel& model, double natural_frequency_hz, double damping_ratio) {
  if (!(natural_frequency_hz > 0.0) || !(damping_ratio >= 0.0))
    throw InputError("PD recipe: natural frequency must be > 0 and damping ratio >= 0");
  const double omega = 2.0 * std::numbers::pi * natural_frequency_hz;
  PdGains gains;
  char source[128];
  std::snprintf(source, sizeof(source), "armature recipe kp = a w^2, kd = 2 zeta a w (w = 2 pi %g Hz, zeta = %g)",
                natural_frequency_hz, damping_ratio);
  gains.source = source;
  for (int joint : ActuatedJoints(model)) {
    const Joint& j = model.joints[joint];
    if (!(j.armature > 0.0)) Fail(j.source, "joint '" + j.name + "' has no armature: the PD recipe needs it");
    PdJointGains g;
    g.joint = joint;
    g.kp = j.armature * omega * omega;
    g.kd = 2.0 * damping_ratio * j.armature * omega;
    ModelEffortRange(model, joint, &g.effort_min, &g.effort_max);
    gains.joints.push_back(g);
  }
  return gains;
}

PdGains DefaultPdGains(const RobotModel& model) {
  bool all_position = !model.actuators.empty();
  for (const Actuator& a : model.actuators) all_position = all_position && a.type == ActuatorType::kPosition;
  return all_position ? PdGainsFromPositionActuators(model) : PdGainsFromArmature(model);
}

PdController::PdController(const RobotModel& model, PdGains gains)
    : gains_(std::move(gains)), nq_(model.nq()), nv_(model.nv()), tau_(VecX::Zero(model.nv())) {
  for (const PdJointGains& g : gains_.joints) {
    if (g.joint < 0 || g.joint >= static_cast<int>(model.joints.size())) throw InputError("PD gains: joint index out of range");
    const Joint& j = model.joints[g.joint];
    if (j.type != JointType::kHinge && j.type != JointType::kSlide) Fail(j.source, "PD gains: joint '" + j.name + "' is not a hinge or slide");
    if (!(g.kp >= 0.0) || !(g.kd >= 0.0)) Fail(j.source, "PD gains: joint '" + j.name + "' needs kp >= 0 and kd >= 0");
    if (!(g.effort_min <= 0.0 && g.effort_max >= 0.0)) Fail(j.source, "PD gains: joint '" + j.name + "' needs an effort range that contains 0");
    entries_.push_back({j.qpos_address, j.dof_address, g});
  }
}

VecX PdController::TargetFromQpos(const VecX& qpos) const {
  if (qpos.size() != nq_) throw std::invalid_argument("TargetFromQpos: qpos has the wrong size");
  VecX target(size());
  for (int i = 0; i < size(); ++i) target[i] = qpos[entries_[i].qpos_address];
  return target;
}

const VecX& PdController::ComputeTorques(const VecX& qpos, const VecX& qvel, const VecX& target) {
  if (qpos.size() != nq_ || qvel.size() != nv_ || target.size() != size())
    throw std::invalid_argument("PdController::ComputeTorques: state or target has the wrong size");
  bool saturated = false;
  for (const Entry& e : entries_) {
    const PdJointGains& g = e.gains;
    const double requested = g.kp * (target[&e - entries_.data()] - qpos[e.qpos_address]) - g.kd * qvel[e.dof_address];
    const double applied = std::clamp(requested, g.effort_min, g.effort_max);
    saturated = saturated || applied != requested;
    tau_[e.dof_address] = applied;
    const double limit_req = requested >= 0.0 ? g.effort_max : -g.effort_min;
    const double limit_app = applied >= 0.0 ? g.effort_max : -g.effort_min;
    if (std::isfinite(limit_req) && limit_req > 0.0)
      stats_.max_requested_ratio = std::max(stats_.max_requested_ratio, std::abs(requested) / limit_req);
    if (std::isfinite(limit_app) && limit_app > 0.0)
      stats_.max_applied_ratio = std::max(stats_.max_applied_ratio, std::abs(applied) / limit_app);
  }
  ++stats_.steps;
  if (saturated) ++stats_.saturated_steps;
  return tau_;
}

StepStatus StepWithPd(Simulator& sim, PdController& pd, const VecX& target, int decimation, AppliedEffortMonitor* applied) {
  if (decimation < 1) throw std::invalid_argument("StepWithPd: decimation must be >= 1");
  for (int k = 0; k < decimation; ++k) {
    sim.SetJointTorques(pd.ComputeTorques(sim.qpos(), sim.qvel(), target));
    const StepStatus status = sim.Step(1);
    if (status != StepStatus::kOk) return status;
    if (applied) applied->Record(sim.applied_joint_forces());
  }
  return StepStatus::kOk;
}

AppliedEffortMonitor::AppliedEffortMonitor(const RobotModel& model, const std::vector<int>& joints)
    : actuated_dof_(model.nv(), 0) {
  for (int j : joints) {
    const Joint& joint = model.joints.at(j);
    Limit l{j, joint.dof_address, 0.0, 0.0};
    ModelEffortRange(model, j, &l.lo, &l.hi);
    limits_.push_back(l);
    actuated_dof_[joint.dof_address] = 1;
  }
}

void AppliedEffortMonitor::Record(const VecX& applied) {
  if (applied.size() != static_cast<Eigen::Index>(actuated_dof_.size()))
    throw std::invalid_argument("AppliedEffortMonitor: " + std::to_string(applied.size()) + " forces, the model has nv = " +
                                std::to_string(actuated_dof_.size()));
  constexpr double kSlack = 1e-9;  // relative: Bullet's read-back passes through a sum with the passive terms
  ++stats_.steps;
  for (const Limit& l : limits_) {
    const double t = applied[l.dof];
    double ratio = 0.0;
    if (t > 0.0 && std::isfinite(l.hi)) ratio = l.hi > 0.0 ? t / l.hi : std::numeric_limits<double>::infinity();
    if (t < 0.0 && std::isfinite(l.lo)) ratio = l.lo < 0.0 ? t / l.lo : std::numeric_limits<double>::infinity();
    if (!std::isfinite(t) || ratio > 1.0 + kSlack) ++stats_.violations;
    if (ratio > stats_.max_over_limit || !std::isfinite(t)) {
      stats_.max_over_limit = std::isfinite(t) ? ratio : std::numeric_limits<double>::infinity();
      stats_.worst_joint = l.joint;
    }
    stats_.max_abs = std::max(stats_.max_abs, std::abs(t));
  }
  for (Eigen::Index d = 0; d < applied.size(); ++d)
    if (!actuated_dof_[d] && applied[d] != 0.0) {
      ++stats_.unactuated_nonzero;
      break;
    }
}

}  // namespace rfb::sim
