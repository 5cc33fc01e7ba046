#include "bench/parity/engine_parity.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

#include "sim/control/pd_control.h"
#include "sim/env/standing_pose.h"
#include "sim/util/error.h"

namespace rfb::parity {

using namespace rfb::sim;  // the harness speaks the simulator's types throughout

namespace {

using Clock = std::chrono::steady_clock;

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c);
  return buffer;
}

void AddMetric(ScenarioResult& r, const std::string& name, double value, const std::string& unit) {
  r.metrics.push_back({name, value, unit});
}

std::string Prefix(Engine engine) { return std::string(ToString(engine)) + "."; }

// The body that carries the free joint (the pelvis of the G1).
int RootBody(const RobotModel& model) {
  for (const Joint& j : model.joints)
    if (j.type == JointType::kFree) return j.body;
  return -1;
}

int RootQposAddress(const RobotModel& model) {
  for (const Joint& j : model.joints)
    if (j.type == JointType::kFree) return j.qpos_address;
  return -1;
}

void RequireFreeJoint(const RobotModel& model, const std::string& scenario) {
  if (RootBody(model) < 0) throw InputError(model.source_file + ": scenario '" + scenario + "' needs a floating base (free joint)");
}

SimulatorOptions MakeOptions(const EngineParityOptions& p, bool ground, bool gravity, bool self_collision, bool fixed_base) {
  SimulatorOptions o;
  o.timestep = p.dt;
  o.ground_plane = ground;
  o.ground_friction = p.ground_friction;
  o.gravity = gravity;
  o.self_collision = self_collision;
  o.fixed_base = fixed_base;
  return o;
}

double Yaw(const VecX& qpos, int address) {
  const double w = qpos[address + 3], x = qpos[address + 4], y = qpos[address + 5], z = qpos[address + 6];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

double MaxAbs(const std::vector<VecX>& values) {
  double m = 0.0;
  for (const VecX& v : values)
    if (v.size()) m = std::max(m, v.cwiseAbs().maxCoeff());
  return m;
}

bool BitIdentical(const VecX& a, const VecX& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// Index of the first record where two episodes differ bit for bit, or -1.
int FirstDifference(const PdEpisode& a, const PdEpisode& b) {
  const size_t n = std::max(a.qpos.size(), b.qpos.size());
  for (size_t i = 0; i < n; ++i) {
    if (i >= a.qpos.size() || i >= b.qpos.size()) return static_cast<int>(i);
    if (!BitIdentical(a.qpos[i], b.qpos[i]) || !BitIdentical(a.qvel[i], b.qvel[i])) return static_cast<int>(i);
  }
  return a.status == b.status ? -1 : static_cast<int>(n);
}

// Runs `body` for each engine, turning an exception into a failed scenario with a note.
template <typename Body>
bool ForEachEngine(ScenarioResult& r, const EngineParityOptions& p, Body body) {
  bool ok = true;
  for (Engine engine : p.engines) {
    try {
      ok = body(engine) && ok;
    } catch (const std::exception& e) {
      r.notes.push_back(std::string(ToString(engine)) + ": " + e.what());
      ok = false;
    }
  }
  return ok;
}

bool HaveTwoEngines(ScenarioResult& r, const EngineParityOptions& p) {
  if (p.engines.size() >= 2) return true;
  r.cross_engine_evaluated = false;
  r.notes.push_back("cross-engine comparison not evaluated: one engine only");
  return false;
}

std::string AnkleGainsNote(const RobotModel& model, const PdGains& gains) {
  double min_kp = std::numeric_limits<double>::infinity();
  for (const PdJointGains& g : gains.joints)
    if (model.joints[g.joint].name.find("ankle") != std::string::npos) min_kp = std::min(min_kp, g.kp);
  std::string note = "standing gains: " + gains.source;
  if (std::isfinite(min_kp)) note += Format("; smallest ankle kp %.1f N m/rad", min_kp);
  return note;
}

// --- (a) tracking ---------------------------------------------------------------------------

struct Sinusoid {
  double center, amplitude, frequency_hz, phase;
  double At(double t) const { return center + amplitude * std::sin(2.0 * std::numbers::pi * frequency_hz * t + phase); }
};

std::vector<Sinusoid> TrackingTargets(const RobotModel& model, const PdGains& gains, const VecX& qpos) {
  std::vector<Sinusoid> targets;
  for (size_t i = 0; i < gains.joints.size(); ++i) {
    const Joint& j = model.joints[gains.joints[i].joint];
    double center = qpos[j.qpos_address], room = 0.25;
    if (j.limited) {
      center = std::clamp(center, j.range[0], j.range[1]);
      room = std::min(center - j.range[0], j.range[1] - center);
    }
    const double amplitude = std::min(0.25, 0.8 * room);
    targets.push_back({center, amplitude, 0.5 + 0.5 * static_cast<double>(i % 3), 0.7 * static_cast<double>(i)});
  }
  return targets;
}

ScenarioResult Tracking(const RobotModel& model, const EngineParityOptions& p) {
  ScenarioResult r;
  r.id = "tracking";
  r.criterion = Format("fixed base, no contact, default gains, per-joint sinusoids for %.1f s: joint-angle RMSE between engines < %.3g rad",
                       p.tracking_seconds, p.tracking_rmse_max);
  const PdGains gains = DefaultPdGains(model);
  r.notes.push_back("gains: " + gains.source);
  const VecX stand = StandingQpos(model, p.standing_pose_fallback);
  const std::vector<Sinusoid> targets = TrackingTargets(model, gains, stand);
  VecX start = stand;
  for (size_t i = 0; i < targets.size(); ++i) start[model.joints[gains.joints[i].joint].qpos_address] = targets[i].At(0.0);
  const TargetFunction target = [&](double t, VecX* out) {
    for (size_t i = 0; i < targets.size(); ++i) (*out)[i] = targets[i].At(t);
  };
  std::vector<PdEpisode> episodes;
  const bool engines_ok = ForEachEngine(r, p, [&](Engine engine) {
    auto sim = MakeSimulator(engine, model, MakeOptions(p, false, true, false, true));
    sim->Reset(start, VecX());
    PdController pd(model, gains);
    PdEpisode e = RunPdEpisode(*sim, pd, target, p.tracking_seconds, p.decimation);
    // Tracking error against the target (each engine's own quality, for context).
    double sum = 0.0;
    long count = 0;
    for (size_t k = 0; k < e.qpos.size(); ++k) {
      const double t = e.time[k];
      for (size_t i = 0; i < targets.size(); ++i) {
        const double d = e.qpos[k][model.joints[gains.joints[i].joint].qpos_address] - targets[i].At(t);
        sum += d * d;
        ++count;
      }
    }
    AddMetric(r, Prefix(engine) + "tracking_rmse_vs_target", count ? std::sqrt(sum / count) : 0.0, "rad");
    r.notes.push_back(std::string(ToString(engine)) + ": " + ToString(e.status));
    const bool ok = e.status == StepStatus::kOk;
    episodes.push_back(std::move(e));
    return ok;
  });
  r.passed = engines_ok;
  if (!engines_ok || !HaveTwoEngines(r, p)) return r;
  const PdEpisode &a = episodes[0], &b = episodes[1];
  double sum = 0.0, max_diff = 0.0;
  long count = 0;
  for (size_t k = 0; k < std::min(a.qpos.size(), b.qpos.size()); ++k)
    for (const PdJointGains& g : gains.joints) {
      const int adr = model.joints[g.joint].qpos_address;
      const double d = a.qpos[k][adr] - b.qpos[k][adr];
      sum += d * d;
      max_diff = std::max(max_diff, std::abs(d));
      ++count;
    }
  const double rmse = count ? std::sqrt(sum / count) : 0.0;
  AddMetric(r, "joint_rmse_between_engines", rmse, "rad");
  AddMetric(r, "joint_max_difference", max_diff, "rad");
  r.passed = rmse < p.tracking_rmse_max;
  return r;
}

// --- (b) drop and (c) stand ------------------------------------------------------------------

struct FloatingRun {
  PdEpisode episode;
  double start_z = 0.0;
};

FloatingRun RunHeldPose(Engine engine, const RobotModel& model, const EngineParityOptions& p, const VecX& start, double seconds) {
  const VecX stand = StandingQpos(model, p.standing_pose_fallback);
  PdController pd(model, StandingPdGains(model, p.standing_frequency_hz, p.standing_damping_ratio));
  const VecX hold = pd.TargetFromQpos(stand);
  auto sim = MakeSimulator(engine, model, MakeOptions(p, true, true, true, false));
  sim->Reset(start, VecX());
  FloatingRun run;
  run.start_z = start[RootQposAddress(model) + 2];
  run.episode = RunPdEpisode(*sim, pd, [&](double, VecX* out) { *out = hold; }, seconds, p.decimation);
  return run;
}

ScenarioResult Drop(const RobotModel& model, const EngineParityOptions& p) {
  RequireFreeJoint(model, "drop");
  ScenarioResult r;
  r.id = "drop";
  r.criterion = Format("dropped from %.2f m above the standing pose, pose held by PD for %.1f s: settled pelvis heights equal within %.3g m, no explosion",
                       p.drop_height, p.drop_seconds, p.drop_height_difference_max);
  r.notes.push_back(AnkleGainsNote(model, StandingPdGains(model, p.standing_frequency_hz, p.standing_damping_ratio)));
  const int z = RootQposAddress(model) + 2;
  VecX start = StandingQpos(model, p.standing_pose_fallback);
  start[z] += p.drop_height;
  std::vector<double> settled;
  const bool engines_ok = ForEachEngine(r, p, [&](Engine engine) {
    const FloatingRun run = RunHeldPose(engine, model, p, start, p.drop_seconds);
    const PdEpisode& e = run.episode;
    double sum = 0.0, max_z = -1e9;
    int count = 0;
    const double window_start = p.drop_seconds - p.settle_window_seconds;
    for (size_t k = 0; k < e.qpos.size(); ++k) {
      max_z = std::max(max_z, e.qpos[k][z]);
      if (e.time[k] >= window_start - 1e-9) {
        sum += e.qpos[k][z];
        ++count;
      }
    }
    const double h = count ? sum / count : std::nan("");
    const double speed = MaxAbs(e.qvel);
    AddMetric(r, Prefix(engine) + "settled_pelvis_z", h, "m");
    AddMetric(r, Prefix(engine) + "max_abs_qvel", speed, "rad/s or m/s");
    AddMetric(r, Prefix(engine) + "max_pelvis_z_minus_start", max_z - run.start_z, "m");
    const bool exploded = e.status != StepStatus::kOk || speed > p.explosion_speed || max_z > run.start_z + 0.05;
    r.notes.push_back(std::string(ToString(engine)) + ": " + ToString(e.status) + (exploded ? ", EXPLODED" : ", no explosion"));
    settled.push_back(h);
    return !exploded;
  });
  r.passed = engines_ok;
  if (!engines_ok || !HaveTwoEngines(r, p)) return r;
  const double diff = std::abs(settled[0] - settled[1]);
  AddMetric(r, "settled_pelvis_z_difference", diff, "m");
  r.passed = diff < p.drop_height_difference_max;
  return r;
}

ScenarioResult Stand(const RobotModel& model, const EngineParityOptions& p) {
  RequireFreeJoint(model, "stand");
  ScenarioResult r;
  r.id = "stand";
  r.criterion = Format("standing pose held by PD for %.1f s on flat ground: pelvis z > %.2f m throughout in both engines (drift reported)",
                       p.stand_seconds, p.stand_min_height);
  r.notes.push_back(AnkleGainsNote(model, StandingPdGains(model, p.standing_frequency_hz, p.standing_damping_ratio)));
  const int root = RootQposAddress(model);
  const VecX start = StandingQpos(model, p.standing_pose_fallback);
  std::vector<Eigen::Vector2d> final_xy;
  r.passed = ForEachEngine(r, p, [&](Engine engine) {
    const FloatingRun run = RunHeldPose(engine, model, p, start, p.stand_seconds);
    const PdEpisode& e = run.episode;
    double min_z = start[root + 2];
    for (const VecX& q : e.qpos) min_z = std::min(min_z, q[root + 2]);
    const VecX& last = e.qpos.empty() ? start : e.qpos.back();
    const Eigen::Vector2d xy = last.segment<2>(root) - start.segment<2>(root);
    double yaw = Yaw(last, root) - Yaw(start, root);
    yaw = std::atan2(std::sin(yaw), std::cos(yaw));
    AddMetric(r, Prefix(engine) + "min_pelvis_z", min_z, "m");
    AddMetric(r, Prefix(engine) + "horizontal_drift", xy.norm(), "m");
    AddMetric(r, Prefix(engine) + "height_drift", last[root + 2] - start[root + 2], "m");
    AddMetric(r, Prefix(engine) + "yaw_drift", yaw, "rad");
    AddMetric(r, Prefix(engine) + "seconds_simulated", e.time.empty() ? 0.0 : e.time.back(), "s");
    const bool up = e.status == StepStatus::kOk && min_z > p.stand_min_height;
    r.notes.push_back(std::string(ToString(engine)) + ": " + ToString(e.status) + (up ? ", stayed up" : ", FELL"));
    final_xy.push_back(xy);
    return up;
  });
  if (final_xy.size() == 2) AddMetric(r, "horizontal_drift_difference", (final_xy[0] - final_xy[1]).norm(), "m");
  return r;
}

// --- (d) spin --------------------------------------------------------------------------------

RobotModel ConservativeCopy(const RobotModel& model) {
  RobotModel free = model;
  for (Joint& j : free.joints) {
    j.damping = 0.0;
    j.frictionloss = 0.0;
    j.stiffness = 0.0;
    j.limited = false;
  }
  return free;
}

ScenarioResult Spin(const RobotModel& model, const EngineParityOptions& p) {
  RequireFreeJoint(model, "spin");
  ScenarioResult r;
  r.id = "spin";
  // The RK4 runs check the dynamics to 1e-3: a first-order integrator drifts by O(dt) (MuJoCo
  // Euler: ~6e-3 over 10 s at 1 ms on a G1-like tree), which is the integrator's error, not the
  // dynamics'. The first-order runs check the path everything else uses, to a bound that scales
  // like that error: euler_*_max * dt[ms].
  const Integrator model_integrator = model.options.integrator;
  const Integrator first_order = model_integrator == Integrator::kRK4 ? Integrator::kEuler : model_integrator;
  const std::string first_order_name = ToString(first_order);
  r.criterion = Format("no gravity, contact, damping, friction or joint limits, initial spin, no torque, %.1f s, in both engines: "
                       "with RK4 angular momentum conserved to %.0e (relative); with the first-order integrator the other scenarios use",
                       p.spin_seconds, p.momentum_drift_max) +
                " (" + first_order_name + Format("; Bullet: semi-implicit Euler) momentum and energy drift below %.3g and %.3g x dt[ms]",
                                                 p.euler_momentum_drift_max, p.euler_energy_drift_max);
  RobotModel conservative = ConservativeCopy(model);
  conservative.options.integrator = Integrator::kRK4;
  RobotModel conservative_first_order = ConservativeCopy(model);
  conservative_first_order.options.integrator = first_order;
  const VecX start = StandingQpos(model, p.standing_pose_fallback);
  VecX qvel = VecX::Zero(model.nv());
  for (const Joint& j : model.joints) {
    if (j.type == JointType::kFree) {
      qvel.segment<3>(j.dof_address + 3) = Vec3(0.3, -0.5, 1.0);  // rad/s, body frame
    } else {
      for (int k = 0; k < j.dof_size(); ++k) qvel[j.dof_address + k] = 0.5 * std::sin(1.0 + j.dof_address + k);
    }
  }
  r.passed = true;
  for (double dt : p.spin_dts) {
    EngineParityOptions at_dt = p;
    at_dt.dt = dt;
    const std::string tag = Format("dt%gms", dt * 1000.0);
    struct Drift {
      double momentum = 0.0, energy_final = 0.0, energy_max = 0.0;
      StepStatus status = StepStatus::kOk;
    };
    auto measure = [&](Engine engine, const RobotModel& m) {
      auto sim = MakeSimulator(engine, m, MakeOptions(at_dt, false, false, false, false));
      sim->Reset(start, qvel);
      const Vec3 l0 = AngularMomentumAboutCom(*sim);
      const double e0 = sim->mechanical_energy();
      const int steps = static_cast<int>(std::lround(p.spin_seconds / dt));
      const int every = std::max(1, static_cast<int>(std::lround(0.01 / dt)));
      double momentum_drift = 0.0, energy_drift_max = 0.0;
      StepStatus status = StepStatus::kOk;
      for (int k = 0; k < steps && status == StepStatus::kOk; k += every) {
        status = sim->Step(std::min(every, steps - k));
        momentum_drift = std::max(momentum_drift, (AngularMomentumAboutCom(*sim) - l0).norm() / l0.norm());
        energy_drift_max = std::max(energy_drift_max, std::abs(sim->mechanical_energy() - e0) / std::abs(e0));
      }
      return Drift{momentum_drift, (sim->mechanical_energy() - e0) / std::abs(e0), energy_drift_max, status};
    };
    const double scale = dt * 1000.0;
    const double momentum_bound = p.euler_momentum_drift_max * scale, energy_bound = p.euler_energy_drift_max * scale;
    r.passed = ForEachEngine(r, p, [&](Engine engine) {
      const std::string name = Prefix(engine) + tag + ".";
      const Drift d = measure(engine, conservative);
      AddMetric(r, name + "angular_momentum_drift", d.momentum, "");
      AddMetric(r, name + "energy_drift_final", d.energy_final, "");
      AddMetric(r, name + "energy_drift_max", d.energy_max, "");
      if (d.status != StepStatus::kOk) r.notes.push_back(std::string(ToString(engine)) + " " + tag + " RK4: " + ToString(d.status));
      const bool rk4_ok = d.status == StepStatus::kOk && d.momentum < p.momentum_drift_max;
      const Drift e = measure(engine, conservative_first_order);
      const std::string e_name = name + first_order_name + ".";
      AddMetric(r, e_name + "angular_momentum_drift", e.momentum, "");
      AddMetric(r, e_name + "energy_drift_final", e.energy_final, "");
      AddMetric(r, e_name + "energy_drift_max", e.energy_max, "");
      const bool first_order_ok = e.status == StepStatus::kOk && e.momentum < momentum_bound && e.energy_max < energy_bound;
      if (!first_order_ok)
        r.notes.push_back(std::string(ToString(engine)) + " " + tag + " " + first_order_name + ": " + ToString(e.status) +
                          Format(", momentum drift %.3g (bound %.3g), energy drift %.3g", e.momentum, momentum_bound, e.energy_max) +
                          Format(" (bound %.3g)", energy_bound));
      if (!rk4_ok) r.notes.push_back(std::string(ToString(engine)) + " " + tag + Format(" RK4: momentum drift %.3g", d.momentum));
      return rk4_ok && first_order_ok;
    }) && r.passed;
  }
  return r;
}

// --- (e) limits and bad states ---------------------------------------------------------------

ScenarioResult Limits(const RobotModel& model, const EngineParityOptions& p) {
  ScenarioResult r;
  r.id = "limits";
  r.criterion = Format("saturating PD for %.1f s: every torque the engine applied (read back from it) within the model's effort limits, "
                       "saturation did occur, no force on an unactuated dof; NaN velocity -> non-finite status; unstable PD -> non-ok status, no crash",
                       p.limits_seconds);
  const VecX stand = StandingQpos(model, p.standing_pose_fallback);
  const PdGains stiff = StandingPdGains(model, p.standing_frequency_hz, p.standing_damping_ratio);
  std::vector<int> joints;
  for (const PdJointGains& g : stiff.joints) joints.push_back(g.joint);
  r.passed = ForEachEngine(r, p, [&](Engine engine) {
    const std::string name = Prefix(engine);
    bool ok = true;
    // Saturation: targets 1 rad away, flipping sign every 0.5 s.
    {
      auto sim = MakeSimulator(engine, model, MakeOptions(p, false, true, false, true));
      sim->Reset(stand, VecX());
      PdController pd(model, stiff);
      AppliedEffortMonitor applied(model, joints);  // limits from the model, not from the gains
      const VecX hold = pd.TargetFromQpos(stand);
      StepStatus status = StepStatus::kOk;
      const int steps = static_cast<int>(std::lround(p.limits_seconds / p.dt));
      VecX target = hold;
      for (int k = 0; k < steps && status == StepStatus::kOk; ++k) {
        if (k % p.decimation == 0) {
          const double sign = std::fmod(sim->time(), 1.0) < 0.5 ? 1.0 : -1.0;
          for (int i = 0; i < pd.size(); ++i) target[i] = hold[i] + ((i % 2) ? sign : -sign);
        }
        sim->SetJointTorques(pd.ComputeTorques(sim->qpos(), sim->qvel(), target));
        status = sim->Step(1);
        applied.Record(sim->applied_joint_forces());
      }
      const AppliedEffortStatistics& a = applied.statistics();
      AddMetric(r, name + "limit_violations", static_cast<double>(a.violations), "");
      AddMetric(r, name + "unactuated_force_steps", static_cast<double>(a.unactuated_nonzero), "");
      AddMetric(r, name + "max_applied_over_limit", a.max_over_limit, "");
      AddMetric(r, name + "max_applied_torque", a.max_abs, "N m");
      AddMetric(r, name + "max_requested_over_limit", pd.statistics().max_requested_ratio, "");
      AddMetric(r, name + "saturated_step_fraction", static_cast<double>(pd.statistics().saturated_steps) / std::max(1LL, pd.statistics().steps), "");
      // Saturation did occur in what the engine applied: some torque at its limit (to 1e-9).
      const bool saturated = pd.statistics().max_requested_ratio > 1.0 && a.max_over_limit > 1.0 - 1e-9;
      const bool sat_ok = status == StepStatus::kOk && a.steps == steps && a.violations == 0 && a.unactuated_nonzero == 0 && saturated;
      std::string note = name + "saturation: " + ToString(status) + (sat_ok ? ", applied torques within the limits" : ", FAILED");
      if (a.worst_joint >= 0) note += Format(" (largest applied/limit %.9g", a.max_over_limit) + " at " + model.joints[a.worst_joint].name + ")";
      r.notes.push_back(note);
      ok = ok && sat_ok;
    }
    // A NaN in the state.
    {
      auto sim = MakeSimulator(engine, model, MakeOptions(p, true, true, true, false));
      VecX qvel = VecX::Zero(model.nv());
      qvel[model.nv() - 1] = std::numeric_limits<double>::quiet_NaN();
      sim->Reset(stand, qvel);
      const StepStatus status = sim->Step(10);
      r.notes.push_back(name + "NaN velocity: " + ToString(status));
      ok = ok && status == StepStatus::kNonFinite;
    }
    // An unstable controller: huge unclamped gains, no damping.
    {
      auto sim = MakeSimulator(engine, model, MakeOptions(p, true, true, true, false));
      sim->Reset(stand, VecX());
      PdGains wild = stiff;
      for (PdJointGains& g : wild.joints) {
        g.kp = 1e7;
        g.kd = 0.0;
        g.effort_min = -std::numeric_limits<double>::infinity();
        g.effort_max = std::numeric_limits<double>::infinity();
      }
      PdController pd(model, wild);
      VecX target = pd.TargetFromQpos(stand);
      target.array() += 0.5;
      int steps = 0;
      StepStatus status = StepStatus::kOk;
      while (status == StepStatus::kOk && steps < 2000) {
        status = StepWithPd(*sim, pd, target, 1);
        ++steps;
      }
      AddMetric(r, name + "unstable_pd_steps_until_stop", steps, "");
      r.notes.push_back(name + "unstable PD: " + ToString(status) + " after " + std::to_string(steps) + " steps");
      ok = ok && status != StepStatus::kOk;
    }
    return ok;
  });
  return r;
}

// --- (f) determinism ------------------------------------------------------------------------

ScenarioResult Determinism(const RobotModel& model, const EngineParityOptions& p) {
  RequireFreeJoint(model, "determinism");
  ScenarioResult r;
  r.id = "determinism";
  r.criterion = Format("the drop (%.1f s, contacts) twice from fresh simulators, and a save/restore replay: bit-identical in each engine",
                       p.determinism_seconds);
  const int z = RootQposAddress(model) + 2;
  VecX start = StandingQpos(model, p.standing_pose_fallback);
  start[z] += p.drop_height;
  r.passed = ForEachEngine(r, p, [&](Engine engine) {
    const FloatingRun first = RunHeldPose(engine, model, p, start, p.determinism_seconds);
    const FloatingRun second = RunHeldPose(engine, model, p, start, p.determinism_seconds);
    const int rerun_diff = FirstDifference(first.episode, second.episode);

    // Save halfway, finish, restore, finish again.
    const VecX stand = StandingQpos(model, p.standing_pose_fallback);
    PdController pd(model, StandingPdGains(model, p.standing_frequency_hz, p.standing_damping_ratio));
    const VecX hold = pd.TargetFromQpos(stand);
    const TargetFunction target = [&](double, VecX* out) { *out = hold; };
    auto sim = MakeSimulator(engine, model, MakeOptions(p, true, true, true, false));
    sim->Reset(start, VecX());
    RunPdEpisode(*sim, pd, target, 0.5 * p.determinism_seconds, p.decimation);
    const SimState saved = sim->SaveState();
    const PdEpisode once = RunPdEpisode(*sim, pd, target, 0.5 * p.determinism_seconds, p.decimation);
    sim->RestoreState(saved);
    const PdEpisode again = RunPdEpisode(*sim, pd, target, 0.5 * p.determinism_seconds, p.decimation);
    const int restore_diff = FirstDifference(once, again);

    AddMetric(r, Prefix(engine) + "rerun_first_difference", rerun_diff, "control step, -1 = none");
    AddMetric(r, Prefix(engine) + "restore_first_difference", restore_diff, "control step, -1 = none");
    const bool ok = rerun_diff < 0 && restore_diff < 0 && !first.episode.qpos.empty();
    r.notes.push_back(std::string(ToString(engine)) + (ok ? ": bit-identical" : ": NOT bit-identical"));
    return ok;
  });
  return r;
}

using ScenarioFunction = ScenarioResult (*)(const RobotModel&, const EngineParityOptions&);
struct ScenarioEntry {
  const char* id;
  ScenarioFunction run;
};
constexpr ScenarioEntry kScenarios[] = {{"tracking", Tracking}, {"drop", Drop},     {"stand", Stand},
                                        {"spin", Spin},         {"limits", Limits}, {"determinism", Determinism}};

}  // namespace

const ParityMetric* ScenarioResult::Find(const std::string& name) const {
  for (const ParityMetric& m : metrics)
    if (m.name == name) return &m;
  return nullptr;
}

bool EngineParityReport::passed() const {
  if (scenarios.empty()) return false;
  for (const ScenarioResult& s : scenarios)
    if (!s.passed) return false;
  return true;
}

const std::vector<std::string>& EngineParityScenarioIds() {
  static const std::vector<std::string> ids = [] {
    std::vector<std::string> v;
    for (const ScenarioEntry& e : kScenarios) v.push_back(e.id);
    return v;
  }();
  return ids;
}

ScenarioResult RunEngineParityScenario(const std::string& id, const RobotModel& model, const EngineParityOptions& options) {
  for (const ScenarioEntry& e : kScenarios) {
    if (id != e.id) continue;
    const auto begin = Clock::now();
    ScenarioResult result = e.run(model, options);
    result.wall_seconds = std::chrono::duration<double>(Clock::now() - begin).count();
    if (options.engines.size() < 2 && result.cross_engine_evaluated) {  // every criterion names both engines
      result.cross_engine_evaluated = false;
      result.notes.push_back("run in one engine only: the criterion's 'both engines' is not evaluated");
    }
    return result;
  }
  std::string known;
  for (const std::string& k : EngineParityScenarioIds()) known += (known.empty() ? "" : ", ") + k;
  throw InputError("parity scenario: unknown '" + id + "' (known: " + known + ")");
}

EngineParityReport RunEngineParity(const RobotModel& model, const EngineParityOptions& options) {
  EngineParityReport report;
  report.model = model.source_file.empty() ? model.name : model.source_file;
  report.options = options;
  for (const std::string& id : EngineParityScenarioIds()) report.scenarios.push_back(RunEngineParityScenario(id, model, options));
  return report;
}

}  // namespace rfb::parity
