#include "sim/mujoco/parity.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "sim/kin/configuration_sampler.h"
#include "sim/kin/kinematics.h"
#include "sim/mujoco/mujoco_model.h"
#include "sim/util/error.h"

namespace rfb::sim {

namespace {

// |a - b| relative to the larger magnitude; 0 when equal (including both zero).
double Relative(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::max(std::abs(a), std::abs(b));
}

Vec3 V3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }
Quat Q4(const mjtNum* p) { return Quat(p[0], p[1], p[2], p[3]); }

// Rotation angle between two orientations, rad.
double AngleBetween(const Quat& a, const Quat& b) {
  const Quat d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

std::string MjName(const mjModel& m, mjtObj type, int id) {
  const char* name = mj_id2name(&m, type, id);
  return name ? name : "";
}

std::string Label(const std::string& kind, int index, const std::string& name) {
  return kind + " " + std::to_string(index) + (name.empty() ? "" : " '" + name + "'");
}

// What a compiled MuJoCo actuator is, in RobotModel terms.
struct MjActuator {
  bool known = false;  // a joint motor, position or velocity servo without dynamics
  ActuatorType type = ActuatorType::kMotor;
  double gain = 1.0;   // gainprm[0] of a motor
  double kp = 0.0, kv = 0.0;
};

MjActuator DescribeActuator(const mjModel& m, int a) {
  MjActuator out;
  const mjtNum* gain = m.actuator_gainprm + mjNGAIN * a;
  const mjtNum* bias = m.actuator_biasprm + mjNBIAS * a;
  if (m.actuator_dyntype[a] != mjDYN_NONE || m.actuator_gaintype[a] != mjGAIN_FIXED ||
      m.actuator_trntype[a] != mjTRN_JOINT)
    return out;
  if (m.actuator_biastype[a] == mjBIAS_NONE) {
    out.known = true;
    out.type = ActuatorType::kMotor;
    out.gain = gain[0];
  } else if (m.actuator_biastype[a] == mjBIAS_AFFINE && bias[0] == 0 && bias[1] != 0 && bias[1] == -gain[0]) {
    out.known = true;
    out.type = ActuatorType::kPosition;
    out.kp = gain[0];
    out.kv = -bias[2];
  } else if (m.actuator_biastype[a] == mjBIAS_AFFINE && bias[0] == 0 && bias[1] == 0 && bias[2] == -gain[0]) {
    out.known = true;
    out.type = ActuatorType::kVelocity;
    out.kv = gain[0];
  }
  return out;
}

// The force range an actuator of ours ends up with once the joint's actuatorfrcrange is folded
// in, as the 2.2.2-compatible file states it.
bool EffectiveForceRange(const RobotModel& r, const Actuator& a, double range[2]) {
  bool limited = a.force_limited;
  range[0] = a.force_range[0];
  range[1] = a.force_range[1];
  if (a.joint >= 0 && a.joint < static_cast<int>(r.joints.size())) {
    const Joint& j = r.joints[a.joint];
    if (j.actuator_force_limited && a.gear != 0) {
      double lo = j.actuator_force_range[0] / a.gear, hi = j.actuator_force_range[1] / a.gear;
      if (lo > hi) std::swap(lo, hi);
      if (limited) {
        lo = std::max(lo, range[0]);
        hi = std::min(hi, range[1]);
      }
      range[0] = lo;
      range[1] = hi;
      limited = true;
    }
  }
  return limited;
}

int MjIntegrator(Integrator integrator) {
  switch (integrator) {
    case Integrator::kEuler: return mjINT_EULER;
    case Integrator::kRK4: return mjINT_RK4;
    case Integrator::kImplicit:
    case Integrator::kImplicitFast: return mjINT_IMPLICIT;  // 2.2.2 has no implicitfast
  }
  return -1;
}

class ParityChecker {
 public:
  ParityChecker(const RobotModel& ours, const mjModel& m, const ModelParityOptions& options, CheckReport* report)
      : r_(ours), m_(m), o_(options), report_(*report) {}

  void Run() {
    Sizes();
    Bodies();
    Joints();
    Actuators();
    OptionsAndKeyframes();
    CompareKinematics();
  }

 private:
  void Count(const std::string& what, int ours, int theirs) {
    report_.Add(what, "count", std::abs(ours - theirs), 0, std::to_string(ours) + " vs " + std::to_string(theirs));
  }

  void NotComparable(const std::string& what, const std::string& unit, double tolerance, const std::string& why) {
    report_.Add(what, unit, NAN, tolerance, why);
  }

  void Sizes() {
    Count("nq", r_.nq(), m_.nq);
    Count("nv", r_.nv(), m_.nv);
    Count("nu", r_.nu(), m_.nu);
    Count("nbody", static_cast<int>(r_.bodies.size()), m_.nbody);
    Count("njnt", static_cast<int>(r_.joints.size()), m_.njnt);
    Count("ngeom", static_cast<int>(r_.geoms.size()), m_.ngeom);
    Count("nsite", static_cast<int>(r_.sites.size()), m_.nsite);
    Count("nkey", static_cast<int>(r_.keyframes.size()), m_.nkey);
    bodies_match_ = static_cast<int>(r_.bodies.size()) == m_.nbody;
    joints_match_ = static_cast<int>(r_.joints.size()) == m_.njnt && r_.nq() == m_.nq && r_.nv() == m_.nv;
    actuators_match_ = r_.nu() == m_.nu;
  }

  void Bodies() {
    const double tol = o_.mass_tolerance;
    if (!bodies_match_) {
      for (const char* what : {"body names and parents", "body mass", "body COM", "body inertia", "body frame position",
                               "body frame orientation"})
        NotComparable(what, "", tol, "nbody differs");
      return;
    }
    int mismatches = 0;
    std::string first;
    MaxTracker mass, com, inertia, frame_pos, frame_rot;
    for (int b = 1; b < m_.nbody; ++b) {
      const Body& body = r_.bodies[b];
      const std::string name = MjName(m_, mjOBJ_BODY, b);
      const std::string label = Label("body", b, name);
      if (body.name != name || body.parent != m_.body_parentid[b]) {
        if (mismatches++ == 0) first = label + " vs ours '" + body.name + "'";
      }
      mass.Update(Relative(body.inertial.mass, m_.body_mass[b]), label);
      if (body.inertial.mass > 0 || m_.body_mass[b] > 0) {
        const Vec3 mj_com = V3(m_.body_ipos + 3 * b);
        com.Update((body.inertial.com - mj_com).norm() / std::max(mj_com.norm(), 1e-3), label);
        const Mat3 mj_inertia = MujocoBodyInertia(m_, b);
        inertia.Update((body.inertial.inertia - mj_inertia).norm() / std::max(mj_inertia.norm(), 1e-300), label);
      }
      frame_pos.Update((body.pos - V3(m_.body_pos + 3 * b)).norm(), label);
      frame_rot.Update(AngleBetween(body.quat, Q4(m_.body_quat + 4 * b)), label);
    }
    report_.Add("body names and parents", "count", mismatches, 0, first);
    report_.Add("body mass", "relative", mass.value, tol, mass.where);
    report_.Add("body COM (relative to max(|COM|, 1 mm))", "relative", com.value, tol, com.where);
    report_.Add("body inertia (full tensor, Frobenius)", "relative", inertia.value, tol, inertia.where);
    report_.Add("body frame position", "m", frame_pos.value, o_.kinematics_tolerance_m, frame_pos.where);
    report_.Add("body frame orientation", "rad", frame_rot.value, o_.kinematics_tolerance_m, frame_rot.where);
  }

  void Joints() {
    const double tol = o_.parameter_tolerance;
    if (static_cast<int>(r_.joints.size()) != m_.njnt) {
      for (const char* what : {"joint names, types, bodies, addresses", "joint anchor", "joint axis", "joint limited flags",
                               "joint range", "joint ref and springref", "joint armature, damping, frictionloss, stiffness"})
        NotComparable(what, "", tol, "njnt differs");
      return;
    }
    int mismatches = 0, limited_mismatches = 0;
    std::string first, first_limited;
    MaxTracker anchor, axis, range, ref, params;
    for (int j = 0; j < m_.njnt; ++j) {
      const Joint& joint = r_.joints[j];
      const std::string name = MjName(m_, mjOBJ_JOINT, j);
      const std::string label = Label("joint", j, name);
      const int mj_type = m_.jnt_type[j];
      const int our_type = joint.type == JointType::kFree    ? mjJNT_FREE
                           : joint.type == JointType::kBall  ? mjJNT_BALL
                           : joint.type == JointType::kSlide ? mjJNT_SLIDE
                                                             : mjJNT_HINGE;
      if (joint.name != name || our_type != mj_type || joint.body != m_.jnt_bodyid[j] ||
          joint.qpos_address != m_.jnt_qposadr[j] || joint.dof_address != m_.jnt_dofadr[j]) {
        if (mismatches++ == 0) first = label + " vs ours '" + joint.name + "'";
        continue;
      }
      if (mj_type != mjJNT_FREE) anchor.Update((joint.pos - V3(m_.jnt_pos + 3 * j)).norm(), label);
      if (mj_type == mjJNT_HINGE || mj_type == mjJNT_SLIDE) {
        axis.Update((joint.axis.normalized() - V3(m_.jnt_axis + 3 * j)).norm(), label);
        const int q = m_.jnt_qposadr[j];
        ref.Update(std::max(std::abs(joint.ref - m_.qpos0[q]), std::abs(joint.springref - m_.qpos_spring[q])), label);
      }
      if (mj_type != mjJNT_FREE) {
        if (joint.limited != (m_.jnt_limited[j] != 0)) {
          if (limited_mismatches++ == 0) first_limited = label;
        } else if (joint.limited) {
          range.Update(std::max(std::abs(joint.range[0] - m_.jnt_range[2 * j]),
                                std::abs(joint.range[1] - m_.jnt_range[2 * j + 1])), label);
        }
      }
      const int d = m_.jnt_dofadr[j];
      params.Update(Relative(joint.armature, m_.dof_armature[d]), label + " armature");
      params.Update(Relative(joint.damping, m_.dof_damping[d]), label + " damping");
      params.Update(Relative(joint.frictionloss, m_.dof_frictionloss[d]), label + " frictionloss");
      params.Update(Relative(joint.stiffness, m_.jnt_stiffness[j]), label + " stiffness");
    }
    report_.Add("joint names, types, bodies, addresses", "count", mismatches, 0, first);
    report_.Add("joint anchor", "m", anchor.value, o_.kinematics_tolerance_m, anchor.where);
    report_.Add("joint axis", "unit vector", axis.value, o_.kinematics_tolerance_m, axis.where);
    report_.Add("joint limited flags", "count", limited_mismatches, 0, first_limited);
    report_.Add("joint range", "rad or m", range.value, o_.kinematics_tolerance_m, range.where);
    report_.Add("joint ref and springref", "rad or m", ref.value, o_.kinematics_tolerance_m, ref.where);
    report_.Add("joint armature, damping, frictionloss, stiffness", "relative", params.value, tol, params.where);
  }

  void Actuators() {
    const double tol = o_.parameter_tolerance;
    if (!actuators_match_) {
      for (const char* what : {"actuator names, kinds, joints", "actuator gear and gains", "actuator ctrl range",
                               "actuator force range (with joint actuatorfrcrange)"})
        NotComparable(what, "", tol, "nu differs");
      return;
    }
    int mismatches = 0;
    std::string first;
    MaxTracker gains, ctrl, force;
    for (int a = 0; a < m_.nu; ++a) {
      const Actuator& act = r_.actuators[a];
      const std::string name = MjName(m_, mjOBJ_ACTUATOR, a);
      const std::string label = Label("actuator", a, name);
      const MjActuator mj = DescribeActuator(m_, a);
      if (!mj.known || act.name != name || act.type != mj.type || act.joint != m_.actuator_trnid[2 * a]) {
        if (mismatches++ == 0) first = label + (mj.known ? "" : " (a kind the project does not model)");
        continue;
      }
      gains.Update(Relative(act.gear, m_.actuator_gear[6 * a]), label + " gear");
      if (mj.type == ActuatorType::kMotor) gains.Update(Relative(1.0, mj.gain), label + " gain");
      if (mj.type == ActuatorType::kPosition) gains.Update(Relative(act.kp, mj.kp), label + " kp");
      if (mj.type != ActuatorType::kMotor) gains.Update(Relative(act.kv, mj.kv), label + " kv");
      const bool mj_ctrl = m_.actuator_ctrllimited[a] != 0;
      if (act.ctrl_limited != mj_ctrl)
        ctrl.Update(INFINITY, label + " ctrllimited differs");
      else if (mj_ctrl)
        ctrl.Update(std::max(std::abs(act.ctrl_range[0] - m_.actuator_ctrlrange[2 * a]),
                             std::abs(act.ctrl_range[1] - m_.actuator_ctrlrange[2 * a + 1])), label);
      double range[2];
      const bool limited = EffectiveForceRange(r_, act, range);
      const bool mj_force = m_.actuator_forcelimited[a] != 0;
      if (limited != mj_force)
        force.Update(INFINITY, label + " forcelimited differs");
      else if (mj_force)
        force.Update(std::max(Relative(range[0], m_.actuator_forcerange[2 * a]),
                              Relative(range[1], m_.actuator_forcerange[2 * a + 1])), label);
    }
    report_.Add("actuator names, kinds, joints", "count", mismatches, 0, first);
    report_.Add("actuator gear and gains", "relative", gains.value, tol, gains.where);
    report_.Add("actuator ctrl range", "ctrl units", ctrl.value, o_.kinematics_tolerance_m, ctrl.where);
    report_.Add("actuator force range (with joint actuatorfrcrange)", "relative", force.value, tol, force.where);
  }

  void OptionsAndKeyframes() {
    report_.Add("timestep", "relative", Relative(r_.options.timestep, m_.opt.timestep), o_.parameter_tolerance);
    report_.Add("gravity", "m/s^2", (r_.options.gravity - V3(m_.opt.gravity)).norm(), o_.parameter_tolerance);
    report_.Add("integrator (implicitfast = implicit)", "count", MjIntegrator(r_.options.integrator) != m_.opt.integrator, 0,
                std::string(ToString(r_.options.integrator)));
    if (static_cast<int>(r_.keyframes.size()) != m_.nkey || !joints_match_ || !actuators_match_) {
      if (m_.nkey > 0 || !r_.keyframes.empty()) NotComparable("keyframes (qpos, qvel, ctrl)", "", o_.kinematics_tolerance_m, "sizes differ");
      return;
    }
    MaxTracker key;
    for (int k = 0; k < m_.nkey; ++k) {
      const Keyframe& frame = r_.keyframes[k];
      const std::string label = Label("key", k, frame.name);
      auto compare = [&](const VecX& ours, const mjtNum* theirs, int n, const char* what) {
        if (ours.size() != n) {
          key.Update(INFINITY, label + " " + what + " size");
          return;
        }
        for (int i = 0; i < n; ++i) key.Update(std::abs(ours[i] - theirs[i]), label + " " + what + "[" + std::to_string(i) + "]");
      };
      compare(frame.qpos, m_.key_qpos + k * m_.nq, m_.nq, "qpos");
      compare(frame.qvel, m_.key_qvel + k * m_.nv, m_.nv, "qvel");
      compare(frame.ctrl, m_.key_ctrl + k * m_.nu, m_.nu, "ctrl");
    }
    if (m_.nkey > 0) report_.Add("keyframes (qpos, qvel, ctrl)", "qpos units", key.value, o_.kinematics_tolerance_m, key.where);
  }

  void CompareKinematics() {
    const std::string n = std::to_string(o_.configurations);
    const std::vector<std::string> rows = {"FK body positions, " + n + " random configurations",
                                           "FK body orientations", "FK site positions", "centre of mass",
                                           "body COM Jacobians", "mass matrix (relative to max |M|)"};
    if (!bodies_match_ || !joints_match_ || static_cast<int>(r_.sites.size()) != m_.nsite) {
      for (const std::string& row : rows) NotComparable(row, "", o_.kinematics_tolerance_m, "model sizes differ");
      return;
    }
    sim::Kinematics kin(r_);
    MjDataPtr data(mj_makeData(&m_));
    ConfigurationSampler sampler(r_, o_.seed);
    const int nv = m_.nv;
    std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv), full(static_cast<size_t>(nv) * nv);
    Matrix3X our_jacp(3, nv), our_jacr(3, nv);
    MatX our_mass;
    MaxTracker pos, rot, site, com, jac, mass;
    VecX q(r_.nq());
    for (int c = 0; c < o_.configurations; ++c) {
      sampler.Sample(&q);
      for (int i = 0; i < m_.nq; ++i) data->qpos[i] = q[i];
      // Position stages only: kinematics, COM frames, composite inertia (no collisions).
      mj_kinematics(&m_, data.get());
      mj_comPos(&m_, data.get());
      mj_crb(&m_, data.get());
      kin.ComputeForward(q);
      const std::string at = " @ config " + std::to_string(c);
      for (int b = 0; b < m_.nbody; ++b) {
        const std::string label = MjName(m_, mjOBJ_BODY, b) + at;
        pos.Update((kin.body_position(b) - V3(data->xpos + 3 * b)).norm(), label);
        rot.Update(AngleBetween(kin.body_quaternion(b), Q4(data->xquat + 4 * b)), label);
        mj_jacBodyCom(&m_, data.get(), jacp.data(), jacr.data(), b);
        kin.BodyComJacobian(b, &our_jacp, &our_jacr);
        double worst = 0;
        for (int row = 0; row < 3; ++row)
          for (int d = 0; d < nv; ++d)
            worst = std::max({worst, std::abs(our_jacp(row, d) - jacp[row * nv + d]),
                              std::abs(our_jacr(row, d) - jacr[row * nv + d])});
        jac.Update(worst, label);
      }
      for (int s = 0; s < m_.nsite; ++s)
        site.Update((kin.site_position(s) - V3(data->site_xpos + 3 * s)).norm(), MjName(m_, mjOBJ_SITE, s) + at);
      com.Update((kin.CenterOfMass() - V3(data->subtree_com)).norm(), "config " + std::to_string(c));
      if (nv > 0) {
        mj_fullM(&m_, full.data(), data->qM);
        kin.ComputeMassMatrix(&our_mass);
        double worst = 0, scale = 0;
        for (int i = 0; i < nv; ++i)
          for (int j = 0; j < nv; ++j) {
            worst = std::max(worst, std::abs(our_mass(i, j) - full[static_cast<size_t>(i) * nv + j]));
            scale = std::max(scale, std::abs(full[static_cast<size_t>(i) * nv + j]));
          }
        mass.Update(scale > 0 ? worst / scale : worst, "config " + std::to_string(c));
      }
    }
    report_.Add(rows[0], "m", pos.value, o_.kinematics_tolerance_m, pos.where);
    report_.Add(rows[1], "rad", rot.value, o_.kinematics_tolerance_m, rot.where);
    report_.Add(rows[2], "m", site.value, o_.kinematics_tolerance_m, site.where);
    report_.Add(rows[3], "m", com.value, o_.kinematics_tolerance_m, com.where);
    report_.Add(rows[4], "m/rad", jac.value, o_.kinematics_tolerance_m, jac.where);
    report_.Add(rows[5], "relative", mass.value, o_.dynamics_tolerance, mass.where);
  }

  const RobotModel& r_;
  const mjModel& m_;
  const ModelParityOptions& o_;
  CheckReport& report_;
  bool bodies_match_ = false;
  bool joints_match_ = false;
  bool actuators_match_ = false;
};

}  // namespace

CheckReport CheckParityWithMujoco(const RobotModel& ours, const std::string& source_path, const ModelParityOptions& options) {
  CheckReport report;
  report.file = source_path;
  report.reference = "MuJoCo 2.2.2 (mj_loadXML of the 2.2.2-compatible equivalent)";
  MjModelPtr model;
  try {
    CompatOptions compat_options;
    compat_options.urdf_floating_base = options.urdf_floating_base;
    const CompatModel compat = MakeMujoco222Compatible(source_path, compat_options);
    // One note per kind of change (with its first instance); every change in the details.
    std::vector<std::string> kinds;
    std::map<std::string, std::pair<int, std::string>> by_kind;
    for (const CompatChange& change : compat.changes) {
      report.details.push_back("2.2.2 equivalent: " + change.where + ": " + change.change);
      auto [it, fresh] = by_kind.emplace(change.kind, std::make_pair(0, change.where + ": " + change.change));
      if (fresh) kinds.push_back(change.kind);
      ++it->second.first;
    }
    for (const std::string& kind : kinds) {
      const auto& [count, first] = by_kind[kind];
      report.notes.push_back("2.2.2 equivalent, " + kind + " (" + std::to_string(count) + "x): " + first +
                             (count > 1 ? " ..." : ""));
    }
    model = CompileMujocoText(compat);
  } catch (const InputError& error) {
    report.notes.push_back(std::string("reference not built: ") + error.what());
    report.Add("MuJoCo 2.2.2 compiles the reference", "", NAN, 0, "failed");
    return report;
  }
  ParityChecker checker(ours, *model, options, &report);
  checker.Run();
  report.notes.push_back("random configurations: seed " + std::to_string(options.seed) +
                         "; limited joints uniform in range, unlimited hinges in [-pi, pi), free joints within 1 m of qpos0 with uniform orientation");
  return report;
}

}  // namespace rfb::sim
