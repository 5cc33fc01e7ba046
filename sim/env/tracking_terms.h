// The terms of the tracking environment (sim/env/tracking_env.h), mjlab-manager style: each a
// small named function in a registry, composed by the environment's TOML config with a weight
// and parameters, as the observation terms are (sim/env/observation_terms.h). The defaults are
// mjlab's tracking task (REFERENCES.md §4a).
//
// All of them read one TrackingFrame: the robot's and the reference's tracked bodies at one
// control step. "Re-anchored" reference poses: the reference bodies moved rigidly so that the
// reference anchor sits at the robot anchor's xy, keeps its own height, and has its yaw turned
// onto the robot anchor's (mjlab's body_pos_relative_w); body pose errors compare against those,
// anchor errors against the raw reference.
//
// Rewards (value per control step; the environment multiplies by weight * control dt):
//   anchor_pos        exp(-|p_ref,a - p_a|^2 / sigma^2)                   sigma 0.3 m
//   anchor_ori        exp(-angle(q_ref,a, q_a)^2 / sigma^2)               sigma 0.4 rad
//   body_pos          exp(-mean_b |p~_ref,b - p_b|^2 / sigma^2)           sigma 0.3 m (re-anchored)
//   body_ori          exp(-mean_b angle(q~_ref,b, q_b)^2 / sigma^2)       sigma 0.4 rad (re-anchored)
//   body_lin_vel      exp(-mean_b |v_ref,b - v_b|^2 / sigma^2)            sigma 1.0 m/s (world)
//   body_ang_vel      exp(-mean_b |w_ref,b - w_b|^2 / sigma^2)            sigma 3.14 rad/s (world)
//   action_rate       sum_i (a_i - a_prev,i)^2                            (use a negative weight)
//   joint_limit       sum_i of how far q_i is outside its soft limits, rad (negative weight)
//   undesired_contacts  number of bodies outside the allowed list whose ground contact force
//                     exceeds `threshold` N (1 N)                         (negative weight)
//   alive             1
// Terminations (true ends the episode as a failure; time-outs are the environment's own):
//   anchor_height     |z_ref,a - z_a| > threshold (0.25 m)
//   anchor_orientation  |g_ref,a,z - g_a,z| > threshold (0.8), g = gravity in the anchor frame
//   end_effector_height any end effector's |z~_ref - z| > threshold (0.25 m)
//   body_position_error mean_b |p_ref,b - p_b| > threshold (0.5 m, raw reference: PHC's rule)
// Observation terms (added to the observation registry; need the tracking frame):
//   reference_anchor_pos_b  3   reference anchor position in the robot anchor's frame
//   reference_anchor_ori_b  6   first two columns of R_a^T R_ref,a (row-major)
//   reference_anchor_lin_vel_b, reference_anchor_ang_vel_b  3 each  the reference anchor's
//                                velocities in the robot anchor's frame
//   reference_joint_pos_ahead  n  the reference's joint angles `seconds` ahead (0.1 s) minus
//                                this step's: what the actor must start moving towards now (a
//                                fast onset from rest is invisible in this step's angles and
//                                velocities); clamped at the clip's end
//   body_pos_b             3B   robot tracked bodies' positions in the robot anchor's frame
//   body_ori_b             6B   their orientations relative to the anchor, two columns each
// Events (sim/env/tracking_env.h applies them): see EventTermDefinition.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sim/env/observation_terms.h"
#include "sim/env/reference_clip.h"
#include "sim/util/random.h"

namespace rfb::sim {

// The robot and the reference at one control step, tracked bodies in config order.
struct TrackingFrame {
  double episode_time = 0.0;           // s since the episode started
  double reference_time = 0.0;         // s into the reference clip
  int anchor = 0;                      // index of the anchor among the tracked bodies
  std::vector<int> end_effectors;      // indices among the tracked bodies
  std::vector<Vec3> robot_pos, robot_lin_vel, robot_ang_vel;  // world
  std::vector<Quat> robot_quat;
  std::vector<Vec3> ref_pos, ref_lin_vel, ref_ang_vel;        // world, as the clip has them
  std::vector<Quat> ref_quat;
  std::vector<Vec3> ref_pos_anchored;  // re-anchored (see above)
  std::vector<Quat> ref_quat_anchored;
  VecX joint_pos, joint_vel;           // policy joints, policy order
  VecX ref_joint_pos, ref_joint_vel;
  const ReferenceClip* clip = nullptr;        // the reference clip, for terms that look ahead in it
  const std::vector<int>* clip_joints = nullptr;  // clip joint per policy joint
  VecX soft_lower, soft_upper;         // soft joint limits, policy order
  VecX action, last_action;            // this step's policy output and the one before
  VecX contact_force;                  // per RobotModel body: ground normal force, N
  std::vector<char> contact_allowed;   // per RobotModel body
  // Feet (bodies.sole_sites grouped by body, config order): a point per foot at the centre of
  // its sole sites horizontally and at the lowest of them vertically.
  std::vector<Vec3> foot_pos, previous_foot_pos;           // robot, world (previous: last step)
  std::vector<char> foot_contact, previous_foot_contact;   // robot: ground force on the foot > 1 N
  std::vector<char> ref_foot_contact;  // reference: its lowest sole site within 2 cm of the ground
};

// Fills ref_pos_anchored / ref_quat_anchored from ref_* and the robot anchor.
void ReanchorReference(TrackingFrame* frame);

// Rotation angle between two orientations, rad, in [0, pi].
double OrientationError(const Quat& a, const Quat& b);

struct RewardTermDefinition {
  std::string name;
  std::string description;
  TermParameters parameters;           // accepted parameters with their defaults
  std::function<double(const TrackingFrame&, const TermParameters&)> compute;
};

struct TerminationTermDefinition {
  std::string name;
  std::string description;
  TermParameters parameters;
  std::function<bool(const TrackingFrame&, const TermParameters&)> compute;
};

enum class EventMode { kStartup, kReset, kInterval };
const char* ToString(EventMode mode);  // "startup", "reset", "interval"

// What a startup event may change in one world, drawn once when the world is built.
struct WorldRandomization {
  double ground_friction = 1.0;        // sliding friction of the ground plane
  Vec3 anchor_com_offset = Vec3::Zero();  // m, added to the anchor body's centre of mass
  VecX kp_scale, kd_scale;             // per policy joint, multiply the nominal gains
  VecX joint_offset;                   // rad per policy joint, added to every PD target
  int action_delay = 0;                // control steps between a policy output and its use
};

// What an event sees and may change.
struct EventContext {
  EventMode mode = EventMode::kReset;
  WorldRandomization* world = nullptr; // startup events
  VecX* qpos = nullptr;                // reset and interval events: the state to change
  VecX* qvel = nullptr;
  int root_qpos = -1, root_dof = -1;
  const std::vector<int>* joint_qpos = nullptr;  // policy joints' qpos addresses
};

struct EventTermDefinition {
  std::string name;
  std::string description;
  TermParameters parameters;
  std::vector<EventMode> modes;        // the modes it may be configured in
  std::function<void(EventContext&, const TermParameters&, SplitMix64Stream&)> apply;
};
// Built-in events:
//   reference_state_noise (reset)  uniform noise on the start state: pos_xy 0.05, pos_z 0.01 m,
//                          roll_pitch 0.1, yaw 0.2 rad, lin_vel_xy 0.5, lin_vel_z 0.2 m/s,
//                          ang_vel_xy 0.52, ang_vel_z 0.78 rad/s (world), joint_pos 0.1 rad
//   push (interval)        a velocity kick of the root: lin_vel_xy 0.5, lin_vel_z 0.2,
//                          ang_vel_xy 0.52, ang_vel_z 0.78
//   ground_friction (startup)  uniform in [min 0.3, max 1.2]
//   anchor_com (startup)   anchor body COM offset uniform in +-(x 0.025, y 0.05, z 0.05) m
//   pd_gains (startup)     kp, kd scales uniform in [kp_min 0.9, kp_max 1.1], [kd_min 0.9, kd_max 1.1]
//   joint_offset (startup) default joint offsets uniform in +-range (0.01 rad)
//   action_delay (startup) a delay uniform in {0, ..., max_steps (1)} control steps

void RegisterRewardTerm(RewardTermDefinition definition);
void RegisterTerminationTerm(TerminationTermDefinition definition);
void RegisterEventTerm(EventTermDefinition definition);
const RewardTermDefinition* FindRewardTerm(const std::string& name);  // nullptr when unknown
const TerminationTermDefinition* FindTerminationTerm(const std::string& name);
const EventTermDefinition* FindEventTerm(const std::string& name);
std::vector<std::string> RewardTermNames();  // sorted
std::vector<std::string> TerminationTermNames();
std::vector<std::string> EventTermNames();

// The tracking observation terms, for the observation registry's built-in list.
void AppendTrackingObservationTerms(std::vector<ObservationTermDefinition>* terms);

}  // namespace rfb::sim
