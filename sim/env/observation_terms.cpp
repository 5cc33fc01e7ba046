#include "sim/env/observation_terms.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "sim/env/tracking_terms.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& message) {
  throw InputError(where.empty() ? message : where + ": " + message);
}

Vec3 RootLinearVelocityWorld(const ObservationContext& c) {
  return c.root_dof < 0 ? Vec3::Zero() : Vec3(c.qvel.segment<3>(c.root_dof));
}

void Write3(const Vec3& v, double* out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

int Three(int, int) { return 3; }
int Joints(int n, int) { return n; }

std::vector<ObservationTermDefinition> BuiltInTerms() {
  std::vector<ObservationTermDefinition> terms;
  terms.push_back({"base_ang_vel", "root angular velocity in the root frame (rad/s)", {}, true, false, Three,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     Write3(c.qvel.segment<3>(c.root_dof + 3), out);  // already in the body frame
                   }});
  terms.push_back({"projected_gravity", "unit gravity direction (0, 0, -1) in the root frame", {}, true, false, Three,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     Write3(RootOrientation(c).conjugate() * Vec3(0.0, 0.0, -1.0), out);
                   }});
  terms.push_back({"base_lin_vel", "root linear velocity in the root frame (m/s)", {}, true, false, Three,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     Write3(RootOrientation(c).conjugate() * RootLinearVelocityWorld(c), out);
                   }});
  terms.push_back({"velocity_command", "commanded (vx, vy, yaw rate)", {}, false, false, Three,
                   [](const ObservationContext& c, const TermParameters&, double* out) { Write3(c.velocity_command, out); }});
  terms.push_back({"joint_pos_rel", "policy joint angles minus the default angles", {}, false, false, Joints,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     for (size_t i = 0; i < c.joint_qpos.size(); ++i) out[i] = c.qpos[c.joint_qpos[i]] - c.default_joint_pos[i];
                   }});
  terms.push_back({"joint_pos", "policy joint angles", {}, false, false, Joints,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     for (size_t i = 0; i < c.joint_qpos.size(); ++i) out[i] = c.qpos[c.joint_qpos[i]];
                   }});
  terms.push_back({"joint_vel", "policy joint velocities", {}, false, false, Joints,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     for (size_t i = 0; i < c.joint_dof.size(); ++i) out[i] = c.qvel[c.joint_dof[i]];
                   }});
  terms.push_back({"last_action", "the policy's previous output", {}, false, false, Joints,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     for (Eigen::Index i = 0; i < c.last_action.size(); ++i) out[i] = c.last_action[i];
                   }});
  terms.push_back({"gait_phase", "sin, cos of 2 pi (t mod period) / period", {{"period", 0.8}}, false, false,
                   [](int, int) { return 2; },
                   [](const ObservationContext& c, const TermParameters& p, double* out) {
                     const double period = p.at("period");
                     const double phase = std::fmod(c.time, period) / period;
                     out[0] = std::sin(2.0 * std::numbers::pi * phase);
                     out[1] = std::cos(2.0 * std::numbers::pi * phase);
                   }});
  terms.push_back({"reference_joint_pos", "reference motion joint angles at this step", {}, false, true, Joints,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     if (c.reference->joint_pos.size() != static_cast<Eigen::Index>(c.joint_qpos.size()))
                       throw std::invalid_argument("reference_joint_pos: the reference has the wrong joint count");
                     for (Eigen::Index i = 0; i < c.reference->joint_pos.size(); ++i) out[i] = c.reference->joint_pos[i];
                   }});
  terms.push_back({"reference_joint_vel", "reference motion joint velocities at this step", {}, false, true, Joints,
                   [](const ObservationContext& c, const TermParameters&, double* out) {
                     if (c.reference->joint_vel.size() != static_cast<Eigen::Index>(c.joint_dof.size()))
                       throw std::invalid_argument("reference_joint_vel: the reference has the wrong joint count");
                     for (Eigen::Index i = 0; i < c.reference->joint_vel.size(); ++i) out[i] = c.reference->joint_vel[i];
                   }});
  AppendTrackingObservationTerms(&terms);
  return terms;
}

struct Registry {
  std::mutex mutex;
  std::map<std::string, ObservationTermDefinition> terms;
  Registry() {
    for (ObservationTermDefinition& d : BuiltInTerms()) terms[d.name] = std::move(d);
  }
};

Registry& TheRegistry() {
  static Registry registry;
  return registry;
}

}  // namespace

Quat RootOrientation(const ObservationContext& c) {
  if (c.root_qpos < 0) return Quat::Identity();
  const int a = c.root_qpos + 3;
  return Quat(c.qpos[a], c.qpos[a + 1], c.qpos[a + 2], c.qpos[a + 3]).normalized();
}

double Yaw(const Quat& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

void RegisterObservationTerm(ObservationTermDefinition definition) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.terms[definition.name] = std::move(definition);
}

const ObservationTermDefinition* FindObservationTerm(const std::string& name) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  const auto it = r.terms.find(name);
  return it == r.terms.end() ? nullptr : &it->second;  // std::map nodes are stable
}

std::vector<std::string> ObservationTermNames() {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, d] : r.terms) names.push_back(name);
  return names;
}

ObservationBuilder::ObservationBuilder(const std::vector<ObservationTermConfig>& terms, int num_joints, bool floating_base,
                                       bool have_reference, double clip, int tracked_bodies)
    : clip_(clip) {
  if (!(clip > 0.0)) throw InputError("observation clip must be > 0");
  if (terms.empty()) throw InputError("the observation has no terms");
  for (const ObservationTermConfig& config : terms) {
    const ObservationTermDefinition* d = FindObservationTerm(config.term);
    if (!d) {
      std::string known;
      for (const std::string& n : ObservationTermNames()) known += (known.empty() ? "" : ", ") + n;
      Fail(config.where, "unknown observation term '" + config.term + "' (known: " + known + ")");
    }
    if (d->needs_floating_base && !floating_base)
      Fail(config.where, "observation term '" + d->name + "' needs a floating base (a free joint); the model has none");
    if (d->needs_reference && !have_reference)
      Fail(config.where, "observation term '" + d->name + "' needs a reference motion, and this run has none");
    if (d->needs_tracking && tracked_bodies <= 0)
      Fail(config.where, "observation term '" + d->name + "' is a tracking-environment term (rfb track); this run has no tracking frame");
    Term t;
    t.definition = d;
    t.parameters = d->parameters;
    for (const auto& [key, value] : config.parameters) {
      if (!d->parameters.count(key)) {
        std::string known;
        for (const auto& [k, v] : d->parameters) known += (known.empty() ? "" : ", ") + k;
        Fail(config.where, "observation term '" + d->name + "' has no parameter '" + key + "' (it takes: " +
                               (known.empty() ? "none" : known) + ")");
      }
      if (!std::isfinite(value)) Fail(config.where, "observation term '" + d->name + "': parameter '" + key + "' must be finite");
      t.parameters[key] = value;
    }
    for (const char* positive : {"period", "seconds"})
      if (t.parameters.count(positive) && !(t.parameters[positive] > 0.0))
        Fail(config.where, "observation term '" + d->name + "': " + positive + " must be > 0");
    const int n = d->size(num_joints, tracked_bodies);
    if (config.scale.size() == 1) {
      t.scale = VecX::Constant(n, config.scale[0]);
    } else if (static_cast<int>(config.scale.size()) == n) {
      t.scale = Eigen::Map<const VecX>(config.scale.data(), n);
    } else {
      Fail(config.where, "observation term '" + d->name + "': scale has " + std::to_string(config.scale.size()) +
                             " values; expected 1 or " + std::to_string(n));
    }
    if (!t.scale.allFinite()) Fail(config.where, "observation term '" + d->name + "': scale must be finite");
    t.offset = size_;
    layout_.push_back({d->name, size_, n});
    size_ += n;
    terms_.push_back(std::move(t));
  }
}

void ObservationBuilder::Compute(const ObservationContext& context, VecX* observation) const {
  observation->resize(size_);
  for (const Term& t : terms_) {
    double* out = observation->data() + t.offset;
    t.definition->compute(context, t.parameters, out);
    for (Eigen::Index i = 0; i < t.scale.size(); ++i) out[i] = std::clamp(out[i] * t.scale[i], -clip_, clip_);
  }
}

}  // namespace rfb::sim
