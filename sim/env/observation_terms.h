// Policy observations assembled from named terms (mjlab style): each term is a small function
// of the robot's state at one control step, and a deploy file composes them, in its order, each
// with its own scale (one number, or one per entry) and parameters:
//     obs = [ scale_1 * term_1(state), scale_2 * term_2(state), ... ]
// The built-in terms (frames as in the legged_gym / unitree_rl_gym deploy scripts, REFERENCES.md
// §4; qvel of the free joint: linear in world, angular in the body frame):
//   base_ang_vel        3   angular velocity of the root body, in its own frame
//   projected_gravity   3   the unit gravity direction (0, 0, -1) in the root body's frame
//   base_lin_vel        3   linear velocity of the root body, in its own frame
//   velocity_command    3   the commanded (vx, vy, yaw rate)
//   joint_pos_rel       n   policy joints' angles minus their default angles, policy order
//   joint_pos           n   policy joints' angles
//   joint_vel           n   policy joints' velocities
//   last_action         n   the policy's previous output (zero at the first step)
//   gait_phase          2   sin and cos of 2 pi phase, phase = (t mod period) / period;
//                           parameter `period` (s, default 0.8)
//   reference_joint_pos n   a reference motion's joint angles at this step (trackers)
//   reference_joint_vel n   a reference motion's joint velocities at this step (trackers)
// Reference terms need an ObservationContext::reference; a runner without one rejects them
// when the observation is built. The tracking environment's terms (reference anchor and body
// poses, sim/env/tracking_terms.h) need ObservationContext::tracking. New terms register with
// RegisterObservationTerm.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "sim/env/simulator.h"
#include "sim/model/robot_model.h"

namespace rfb::sim {

struct TrackingFrame;  // sim/env/tracking_terms.h

// A reference motion's values at one control step, in the policy's joint order.
struct ReferenceFrame {
  VecX joint_pos, joint_vel;
};

// Everything a term may read at one control step.
struct ObservationContext {
  const RobotModel* model = nullptr;
  const Simulator* sim = nullptr;      // may be null (terms below read qpos/qvel only)
  VecX qpos, qvel;                     // the current state, RobotModel layout
  double time = 0.0;                   // s, simulation time
  int root_qpos = -1, root_dof = -1;   // addresses of the free joint; -1 for a fixed base
  std::vector<int> joint_qpos, joint_dof;  // addresses of the policy joints, policy order
  VecX default_joint_pos;              // policy order
  VecX last_action;                    // policy order
  Vec3 velocity_command = Vec3::Zero();
  const ReferenceFrame* reference = nullptr;
  const TrackingFrame* tracking = nullptr;  // the tracking environment's frame (null elsewhere)
};

// The root body's orientation (identity for a fixed base).
Quat RootOrientation(const ObservationContext& context);

// The heading of an orientation: its rotation about the world z axis, rad, in (-pi, pi].
double Yaw(const Quat& q);

using TermParameters = std::map<std::string, double>;

// One entry of the term registry.
struct ObservationTermDefinition {
  std::string name;
  std::string description;
  TermParameters parameters;           // the parameters it accepts, with their defaults
  bool needs_floating_base = false;
  bool needs_reference = false;
  // Its size for the policy's joint count and the tracking environment's tracked-body count.
  std::function<int(int num_joints, int num_bodies)> size;
  // Writes size(...) values into out.
  std::function<void(const ObservationContext&, const TermParameters&, double* out)> compute;
  bool needs_tracking = false;         // reads ObservationContext::tracking
};

// Adds (or replaces) a term in the process-wide registry.
void RegisterObservationTerm(ObservationTermDefinition definition);
// nullptr when unknown.
const ObservationTermDefinition* FindObservationTerm(const std::string& name);
std::vector<std::string> ObservationTermNames();  // sorted

// One term as a deploy file configures it.
struct ObservationTermConfig {
  std::string term;
  std::vector<double> scale = {1.0};   // one value, or one per entry of the term
  TermParameters parameters;           // overrides of the term's defaults
  std::string where;                   // "deploy.toml:31" for error messages
};

// Where a term's values sit in the observation vector.
struct ObservationSlice {
  std::string term;
  int offset = 0, size = 0;
};

// The configured terms, checked against the registry and the policy's joint count.
class ObservationBuilder {
 public:
  ObservationBuilder() = default;
  // Throws InputError (at the term's `where`) for an unknown term or parameter, a scale of the
  // wrong length, a floating-base term on a fixed-base model, a reference term when
  // `have_reference` is false, or a tracking term when `tracked_bodies` is 0 (no tracking frame).
  ObservationBuilder(const std::vector<ObservationTermConfig>& terms, int num_joints, bool floating_base,
                     bool have_reference, double clip = std::numeric_limits<double>::infinity(), int tracked_bodies = 0);

  int size() const { return size_; }
  const std::vector<ObservationSlice>& layout() const { return layout_; }

  // The scaled, clipped observation for the context.
  void Compute(const ObservationContext& context, VecX* observation) const;

 private:
  struct Term {
    const ObservationTermDefinition* definition = nullptr;
    TermParameters parameters;
    VecX scale;                        // size of the term
    int offset = 0;
  };
  std::vector<Term> terms_;
  std::vector<ObservationSlice> layout_;
  int size_ = 0;
  double clip_ = std::numeric_limits<double>::infinity();
};

}  // namespace rfb::sim
