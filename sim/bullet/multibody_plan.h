// How a RobotModel maps onto Bullet multibodies, as plain data (no Bullet types).
//
// Bullet's btMultiBody differs from MuJoCo's body tree in three ways that this plan absorbs:
//   - every Bullet link frame sits at the link's centre of mass on its principal axes, with a
//     diagonal inertia; MuJoCo bodies have a frame of their own and a full inertia tensor;
//   - a Bullet link has exactly one inboard joint; a MuJoCo body may have none (it is welded to
//     its parent) or several (applied in sequence);
//   - a Bullet multibody has one base; a MuJoCo model may hold several trees under the world.
// So: each tree (a child of the world) becomes one multibody; a body without joints is merged
// into its parent's link ("group"); a body with k joints becomes k-1 massless links whose frames
// are the body frame, then one link carrying the group's mass. Geoms welded to the world (world
// body, jointless roots) become static collision objects.
#pragma once

#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim::bullet {

// A rigid transform: x_parent = quat * x_child + pos.
struct Pose {
  Vec3 pos = Vec3::Zero();
  Quat quat = Quat::Identity();

  Vec3 operator*(const Vec3& x) const { return quat * x + pos; }
  Pose operator*(const Pose& child) const { return {quat * child.pos + pos, quat * child.quat}; }
  Pose Inverse() const {
    Quat inv = quat.conjugate();
    return {-(inv * pos), inv};
  }
};

enum class InboardJoint { kNone, kHinge, kSlide, kBall };

struct LinkPlan {
  int parent = -1;              // index into TreePlan::links; -1 for the base (links[0])
  int joint = -1;               // RobotModel joint of the inboard joint; -1 for the base
  InboardJoint type = InboardJoint::kNone;
  int body = -1;                // RobotModel body whose frame this link moves with (group root)
  bool massless = false;        // intermediate link of a body with several joints
  Pose frame_in_body;           // Bullet link frame (COM, principal axes) in the body frame
  double mass = 0.0;            // kg (group total)
  Vec3 inertia = Vec3::Zero();  // principal moments about the COM, kg m^2
  // Inboard joint in Bullet's setup terms (btMultiBody::setupRevolute and friends), q = 0:
  Quat rot_parent_to_this = Quat::Identity();  // rotates parent-link coordinates into this link's
  Vec3 parent_com_to_pivot = Vec3::Zero();     // parent link frame
  Vec3 pivot_to_com = Vec3::Zero();            // this link frame
  Vec3 axis = Vec3::UnitZ();                   // this link frame (hinge, slide)
  // Collision geoms of the group (child index i of the link's compound shape is geoms[i]).
  std::vector<int> geoms;
  std::vector<Pose> geom_in_link;
};

struct TreePlan {
  int root_body = -1;           // the child of the world this tree starts at
  int free_joint = -1;          // RobotModel free joint of the root, -1 when none
  bool floating = false;        // base moves freely (a free joint, not overridden by fixed_base)
  // Fixed bases: the base frame is a fixed pose in the world. When `base_from_qpos` the pose
  // comes from the free joint's qpos at Reset (fixed_base option); otherwise it is constant.
  bool base_from_qpos = false;
  Pose fixed_base_pose;         // world pose of the base frame when !floating && !base_from_qpos
  std::vector<LinkPlan> links;  // links[0] is the base; Bullet link index = plan index - 1
  int dof_count = 0;            // Bullet joint dofs (excludes the 6 base dofs)
};

// Where a RobotModel body is: on a Bullet link (tree >= 0) or welded to the world (tree = -1).
struct BodyPlacement {
  int tree = -1;
  int link = -1;                // index into TreePlan::links
  Pose body_in_link;            // body frame in the link frame (in the world when tree = -1)
};

struct MultibodyPlan {
  std::vector<TreePlan> trees;
  std::vector<BodyPlacement> bodies;  // one per RobotModel body
  // MuJoCo's weld ids (body_weldid): the nearest ancestor-or-self with a joint, 0 for the world.
  std::vector<int> weld;
  std::vector<int> static_geoms;      // collision geoms welded to the world
  std::vector<Pose> static_geom_pose; // their world poses
};

// Builds the plan. fixed_base welds the free joint's body to the world (its pose then comes from
// qpos). Throws InputError for what Bullet cannot represent (a free joint below the root or
// combined with other joints, a plane on a moving body, a moving group without mass).
MultibodyPlan BuildMultibodyPlan(const RobotModel& model, bool fixed_base);

// Mass, centre of mass and inertia (about the COM, in `frame` axes) of a set of bodies, each
// given with its pose in `frame`.
struct MassProperties {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();
};

// Principal axes of a symmetric inertia: rotation whose columns are the axes (right-handed)
// and the moments along them, sorted ascending. Deterministic for repeated moments.
void PrincipalAxes(const Mat3& inertia, Quat* axes, Vec3* moments);

// Bounding-sphere radius of a collision geom about its own frame origin (m).
double GeomBoundingRadius(const RobotModel& model, const Geom& geom);

}  // namespace rfb::sim::bullet
