#include "sim/env/tracking_terms.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

namespace rfb::sim {
namespace {

// One registry per kind of term (rewards, terminations, events): name -> definition.
template <typename Definition>
class Registry {
 public:
  explicit Registry(std::vector<Definition> built_in) {
    for (Definition& d : built_in) terms_[d.name] = std::move(d);
  }
  void Add(Definition d) {
    std::lock_guard<std::mutex> lock(mutex_);
    terms_[d.name] = std::move(d);
  }
  const Definition* Find(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = terms_.find(name);
    return it == terms_.end() ? nullptr : &it->second;  // std::map nodes are stable
  }
  std::vector<std::string> Names() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    for (const auto& [name, d] : terms_) names.push_back(name);
    return names;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, Definition> terms_;
};

double Squared(double x) { return x * x; }

// exp(-error / sigma^2) with error a squared quantity.
double ExpKernel(double squared_error, const TermParameters& p) { return std::exp(-squared_error / Squared(p.at("sigma"))); }

template <typename Fn>
double MeanOverBodies(const TrackingFrame& f, Fn&& fn) {
  const size_t n = f.robot_pos.size();
  if (n == 0) return 0.0;
  double sum = 0.0;
  for (size_t b = 0; b < n; ++b) sum += fn(b);
  return sum / static_cast<double>(n);
}

std::vector<RewardTermDefinition> BuiltInRewards() {
  std::vector<RewardTermDefinition> r;
  r.push_back({"anchor_pos", "exp(-|anchor position error|^2 / sigma^2), raw reference", {{"sigma", 0.3}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return ExpKernel((f.ref_pos[f.anchor] - f.robot_pos[f.anchor]).squaredNorm(), p);
               }});
  r.push_back({"anchor_ori", "exp(-anchor orientation error^2 / sigma^2), raw reference", {{"sigma", 0.4}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return ExpKernel(Squared(OrientationError(f.ref_quat[f.anchor], f.robot_quat[f.anchor])), p);
               }});
  r.push_back({"body_pos", "exp(-mean body position error^2 / sigma^2), re-anchored reference", {{"sigma", 0.3}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return ExpKernel(MeanOverBodies(f, [&](size_t b) { return (f.ref_pos_anchored[b] - f.robot_pos[b]).squaredNorm(); }), p);
               }});
  r.push_back({"body_ori", "exp(-mean body orientation error^2 / sigma^2), re-anchored reference", {{"sigma", 0.4}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return ExpKernel(MeanOverBodies(f, [&](size_t b) { return Squared(OrientationError(f.ref_quat_anchored[b], f.robot_quat[b])); }), p);
               }});
  r.push_back({"body_lin_vel", "exp(-mean body linear velocity error^2 / sigma^2), world", {{"sigma", 1.0}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return ExpKernel(MeanOverBodies(f, [&](size_t b) { return (f.ref_lin_vel[b] - f.robot_lin_vel[b]).squaredNorm(); }), p);
               }});
  r.push_back({"body_ang_vel", "exp(-mean body angular velocity error^2 / sigma^2), world", {{"sigma", 3.14}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return ExpKernel(MeanOverBodies(f, [&](size_t b) { return (f.ref_ang_vel[b] - f.robot_ang_vel[b]).squaredNorm(); }), p);
               }});
  r.push_back({"action_rate", "sum of squared action changes", {},
               [](const TrackingFrame& f, const TermParameters&) { return (f.action - f.last_action).squaredNorm(); }});
  r.push_back({"joint_limit", "sum over joints of the distance outside the soft limits, rad", {},
               [](const TrackingFrame& f, const TermParameters&) {
                 double sum = 0.0;
                 for (Eigen::Index i = 0; i < f.joint_pos.size(); ++i)
                   sum += std::max(0.0, f.soft_lower[i] - f.joint_pos[i]) + std::max(0.0, f.joint_pos[i] - f.soft_upper[i]);
                 return sum;
               }});
  r.push_back({"undesired_contacts", "bodies outside the allowed list with ground force > threshold (N)", {{"threshold", 1.0}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 double count = 0.0;
                 for (Eigen::Index b = 0; b < f.contact_force.size(); ++b)
                   if (!f.contact_allowed[b] && f.contact_force[b] > p.at("threshold")) count += 1.0;
                 return count;
               }});
  r.push_back({"alive", "1 per step", {}, [](const TrackingFrame&, const TermParameters&) { return 1.0; }});
  return r;
}

double GravityZ(const Quat& q) { return (q.conjugate() * Vec3(0.0, 0.0, -1.0)).z(); }

std::vector<TerminationTermDefinition> BuiltInTerminations() {
  std::vector<TerminationTermDefinition> t;
  t.push_back({"anchor_height", "|reference anchor z - anchor z| > threshold (m)", {{"threshold", 0.25}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return std::abs(f.ref_pos[f.anchor].z() - f.robot_pos[f.anchor].z()) > p.at("threshold");
               }});
  t.push_back({"anchor_orientation", "|projected gravity z difference of the anchor| > threshold", {{"threshold", 0.8}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return std::abs(GravityZ(f.ref_quat[f.anchor]) - GravityZ(f.robot_quat[f.anchor])) > p.at("threshold");
               }});
  t.push_back({"end_effector_height", "any end effector's |z error| > threshold (m), re-anchored reference", {{"threshold", 0.25}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 for (int b : f.end_effectors)
                   if (std::abs(f.ref_pos_anchored[b].z() - f.robot_pos[b].z()) > p.at("threshold")) return true;
                 return false;
               }});
  t.push_back({"body_position_error", "mean body position error > threshold (m), raw reference (PHC)", {{"threshold", 0.5}},
               [](const TrackingFrame& f, const TermParameters& p) {
                 return MeanOverBodies(f, [&](size_t b) { return (f.ref_pos[b] - f.robot_pos[b]).norm(); }) > p.at("threshold");
               }});
  return t;
}

double Uniform(SplitMix64Stream& rng, double range) { return rng.Uniform(-range, range); }

std::vector<EventTermDefinition> BuiltInEvents() {
  std::vector<EventTermDefinition> e;
  e.push_back({"reference_state_noise", "uniform noise on the reference start state",
               {{"pos_xy", 0.05}, {"pos_z", 0.01}, {"roll_pitch", 0.1}, {"yaw", 0.2}, {"lin_vel_xy", 0.5}, {"lin_vel_z", 0.2},
                {"ang_vel_xy", 0.52}, {"ang_vel_z", 0.78}, {"joint_pos", 0.1}},
               {EventMode::kReset},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 VecX& q = *c.qpos;
                 VecX& v = *c.qvel;
                 const int r = c.root_qpos, d = c.root_dof;
                 q[r] += Uniform(rng, p.at("pos_xy"));
                 q[r + 1] += Uniform(rng, p.at("pos_xy"));
                 q[r + 2] += Uniform(rng, p.at("pos_z"));
                 const double roll = Uniform(rng, p.at("roll_pitch")), pitch = Uniform(rng, p.at("roll_pitch")),
                              yaw = Uniform(rng, p.at("yaw"));
                 const Quat noise = Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(pitch, Vec3::UnitY())) *
                                    Quat(Eigen::AngleAxisd(roll, Vec3::UnitX()));
                 const Quat root = (noise * Quat(q[r + 3], q[r + 4], q[r + 5], q[r + 6])).normalized();
                 q.segment<4>(r + 3) << root.w(), root.x(), root.y(), root.z();
                 v[d] += Uniform(rng, p.at("lin_vel_xy"));
                 v[d + 1] += Uniform(rng, p.at("lin_vel_xy"));
                 v[d + 2] += Uniform(rng, p.at("lin_vel_z"));
                 const Vec3 w(Uniform(rng, p.at("ang_vel_xy")), Uniform(rng, p.at("ang_vel_xy")), Uniform(rng, p.at("ang_vel_z")));
                 v.segment<3>(d + 3) += root.conjugate() * w;  // qvel's angular part is in the body frame
                 for (int a : *c.joint_qpos) q[a] += Uniform(rng, p.at("joint_pos"));
               }});
  e.push_back({"push", "a velocity kick of the root",
               {{"lin_vel_xy", 0.5}, {"lin_vel_z", 0.2}, {"ang_vel_xy", 0.52}, {"ang_vel_z", 0.78}},
               {EventMode::kInterval, EventMode::kReset},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 VecX& v = *c.qvel;
                 const int d = c.root_dof, r = c.root_qpos;
                 v[d] += Uniform(rng, p.at("lin_vel_xy"));
                 v[d + 1] += Uniform(rng, p.at("lin_vel_xy"));
                 v[d + 2] += Uniform(rng, p.at("lin_vel_z"));
                 const Quat root = Quat((*c.qpos)[r + 3], (*c.qpos)[r + 4], (*c.qpos)[r + 5], (*c.qpos)[r + 6]).normalized();
                 const Vec3 w(Uniform(rng, p.at("ang_vel_xy")), Uniform(rng, p.at("ang_vel_xy")), Uniform(rng, p.at("ang_vel_z")));
                 v.segment<3>(d + 3) += root.conjugate() * w;
               }});
  e.push_back({"ground_friction", "ground sliding friction uniform in [min, max]", {{"min", 0.3}, {"max", 1.2}}, {EventMode::kStartup},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 c.world->ground_friction = rng.Uniform(p.at("min"), p.at("max"));
               }});
  e.push_back({"anchor_com", "anchor body centre-of-mass offset uniform in +-(x, y, z) m", {{"x", 0.025}, {"y", 0.05}, {"z", 0.05}},
               {EventMode::kStartup},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 c.world->anchor_com_offset = Vec3(Uniform(rng, p.at("x")), Uniform(rng, p.at("y")), Uniform(rng, p.at("z")));
               }});
  e.push_back({"pd_gains", "kp and kd scales per joint, uniform in [kp_min, kp_max], [kd_min, kd_max]",
               {{"kp_min", 0.9}, {"kp_max", 1.1}, {"kd_min", 0.9}, {"kd_max", 1.1}}, {EventMode::kStartup},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 for (Eigen::Index i = 0; i < c.world->kp_scale.size(); ++i) {
                   c.world->kp_scale[i] = rng.Uniform(p.at("kp_min"), p.at("kp_max"));
                   c.world->kd_scale[i] = rng.Uniform(p.at("kd_min"), p.at("kd_max"));
                 }
               }});
  e.push_back({"joint_offset", "PD target offsets per joint uniform in +-range rad (joint calibration error)", {{"range", 0.01}},
               {EventMode::kStartup},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 for (Eigen::Index i = 0; i < c.world->joint_offset.size(); ++i) c.world->joint_offset[i] = Uniform(rng, p.at("range"));
               }});
  e.push_back({"action_delay", "a delay of 0..max_steps control steps", {{"max_steps", 1.0}}, {EventMode::kStartup},
               [](EventContext& c, const TermParameters& p, SplitMix64Stream& rng) {
                 const int most = static_cast<int>(std::lround(std::max(0.0, p.at("max_steps"))));
                 c.world->action_delay = static_cast<int>(rng.Below(static_cast<std::uint64_t>(most) + 1));
               }});
  return e;
}

Registry<RewardTermDefinition>& Rewards() {
  static Registry<RewardTermDefinition> r(BuiltInRewards());
  return r;
}
Registry<TerminationTermDefinition>& Terminations() {
  static Registry<TerminationTermDefinition> r(BuiltInTerminations());
  return r;
}
Registry<EventTermDefinition>& Events() {
  static Registry<EventTermDefinition> r(BuiltInEvents());
  return r;
}

// The first two columns of a rotation matrix, row-major (mjlab's orientation observation).
void WriteTwoColumns(const Mat3& m, double* out) {
  for (int row = 0; row < 3; ++row) {
    out[2 * row] = m(row, 0);
    out[2 * row + 1] = m(row, 1);
  }
}

}  // namespace

const char* ToString(EventMode mode) {
  switch (mode) {
    case EventMode::kStartup: return "startup";
    case EventMode::kReset: return "reset";
    case EventMode::kInterval: return "interval";
  }
  return "?";
}

double OrientationError(const Quat& a, const Quat& b) {
  const double dot = std::min(1.0, std::abs(a.normalized().coeffs().dot(b.normalized().coeffs())));
  return 2.0 * std::acos(dot);
}

void ReanchorReference(TrackingFrame* f) {
  const Vec3& robot = f->robot_pos[f->anchor];
  const Vec3& ref = f->ref_pos[f->anchor];
  const Quat turn(Eigen::AngleAxisd(Yaw(f->robot_quat[f->anchor] * f->ref_quat[f->anchor].conjugate()), Vec3::UnitZ()));
  const Vec3 origin(robot.x(), robot.y(), ref.z());
  const size_t n = f->ref_pos.size();
  f->ref_pos_anchored.resize(n);
  f->ref_quat_anchored.resize(n);
  for (size_t b = 0; b < n; ++b) {
    f->ref_pos_anchored[b] = origin + turn * (f->ref_pos[b] - ref);
    f->ref_quat_anchored[b] = turn * f->ref_quat[b];
  }
}

void RegisterRewardTerm(RewardTermDefinition definition) { Rewards().Add(std::move(definition)); }
void RegisterTerminationTerm(TerminationTermDefinition definition) { Terminations().Add(std::move(definition)); }
void RegisterEventTerm(EventTermDefinition definition) { Events().Add(std::move(definition)); }
const RewardTermDefinition* FindRewardTerm(const std::string& name) { return Rewards().Find(name); }
const TerminationTermDefinition* FindTerminationTerm(const std::string& name) { return Terminations().Find(name); }
const EventTermDefinition* FindEventTerm(const std::string& name) { return Events().Find(name); }
std::vector<std::string> RewardTermNames() { return Rewards().Names(); }
std::vector<std::string> TerminationTermNames() { return Terminations().Names(); }
std::vector<std::string> EventTermNames() { return Events().Names(); }

void AppendTrackingObservationTerms(std::vector<ObservationTermDefinition>* terms) {
  auto add = [&](const char* name, const char* description, std::function<int(int, int)> size,
                 std::function<void(const ObservationContext&, const TermParameters&, double*)> compute) {
    ObservationTermDefinition d{name, description, {}, true, false, std::move(size), std::move(compute)};
    d.needs_tracking = true;
    terms->push_back(std::move(d));
  };
  // A world vector seen in the robot anchor's frame, as 3 values.
  auto write_in_anchor_frame = [](const TrackingFrame& f, const Vec3& world, double* out) {
    const Vec3 v = f.robot_quat[f.anchor].conjugate() * world;
    out[0] = v.x();
    out[1] = v.y();
    out[2] = v.z();
  };
  add("reference_anchor_pos_b", "reference anchor position in the robot anchor frame (m)", [](int, int) { return 3; },
      [=](const ObservationContext& c, const TermParameters&, double* out) {
        const TrackingFrame& f = *c.tracking;
        write_in_anchor_frame(f, f.ref_pos[f.anchor] - f.robot_pos[f.anchor], out);
      });
  add("reference_anchor_ori_b", "reference anchor orientation relative to the robot anchor, two columns", [](int, int) { return 6; },
      [](const ObservationContext& c, const TermParameters&, double* out) {
        const TrackingFrame& f = *c.tracking;
        WriteTwoColumns((f.robot_quat[f.anchor].conjugate() * f.ref_quat[f.anchor]).toRotationMatrix(), out);
      });
  // The reference's own motion, which the anchor offset alone shows only as drift: where and how
  // fast the reference is heading (many clips of one kind differ in speed and direction).
  add("reference_anchor_lin_vel_b", "reference anchor linear velocity in the robot anchor frame (m/s)", [](int, int) { return 3; },
      [=](const ObservationContext& c, const TermParameters&, double* out) {
        write_in_anchor_frame(*c.tracking, c.tracking->ref_lin_vel[c.tracking->anchor], out);
      });
  add("reference_anchor_ang_vel_b", "reference anchor angular velocity in the robot anchor frame (rad/s)", [](int, int) { return 3; },
      [=](const ObservationContext& c, const TermParameters&, double* out) {
        write_in_anchor_frame(*c.tracking, c.tracking->ref_ang_vel[c.tracking->anchor], out);
      });
  auto joint_pos_ahead = [](const ObservationContext& c, const TermParameters& p, double* out) {
    const TrackingFrame& f = *c.tracking;
    if (!f.clip || !f.clip_joints) throw std::logic_error("reference_joint_pos_ahead: no clip in the frame");
    thread_local ReferenceSample ahead;  // per worker thread: no allocation per step
    SampleReferenceClip(*f.clip, f.reference_time + p.at("seconds"), {}, &ahead);  // clamps at the clip's end
    for (Eigen::Index i = 0; i < f.ref_joint_pos.size(); ++i)
      out[i] = ahead.joint_pos[(*f.clip_joints)[static_cast<size_t>(i)]] - f.ref_joint_pos[i];
  };
  ObservationTermDefinition ahead{"reference_joint_pos_ahead", "reference joint angles `seconds` ahead minus this step's (rad)",
                                  {{"seconds", 0.1}}, false, false, [](int joints, int) { return joints; }, joint_pos_ahead};
  ahead.needs_tracking = true;
  terms->push_back(std::move(ahead));
  add("body_pos_b", "tracked body positions in the robot anchor frame (m)", [](int, int bodies) { return 3 * bodies; },
      [](const ObservationContext& c, const TermParameters&, double* out) {
        const TrackingFrame& f = *c.tracking;
        const Quat inv = f.robot_quat[f.anchor].conjugate();
        for (size_t b = 0; b < f.robot_pos.size(); ++b) {
          const Vec3 p = inv * (f.robot_pos[b] - f.robot_pos[f.anchor]);
          out[3 * b] = p.x();
          out[3 * b + 1] = p.y();
          out[3 * b + 2] = p.z();
        }
      });
  add("body_ori_b", "tracked body orientations relative to the robot anchor, two columns each", [](int, int bodies) { return 6 * bodies; },
      [](const ObservationContext& c, const TermParameters&, double* out) {
        const TrackingFrame& f = *c.tracking;
        const Quat inv = f.robot_quat[f.anchor].conjugate();
        for (size_t b = 0; b < f.robot_quat.size(); ++b) WriteTwoColumns((inv * f.robot_quat[b]).toRotationMatrix(), out + 6 * b);
      });
}

}  // namespace rfb::sim
