#include "sim/bullet/multibody_plan.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "sim/util/error.h"

namespace rfb::sim::bullet {
namespace {

[[noreturn]] void Fail(const SourceLocation& where, const std::string& message) {
  ThrowInputError(where.file, where.line, message);
}

Pose BodyPose(const Body& body) { return {body.pos, body.quat.normalized()}; }

bool HasFreeJoint(const RobotModel& model, const Body& body) {
  for (int j : body.joints)
    if (model.joints[j].type == JointType::kFree) return true;
  return false;
}

InboardJoint ToInboard(JointType type) {
  switch (type) {
    case JointType::kHinge: return InboardJoint::kHinge;
    case JointType::kSlide: return InboardJoint::kSlide;
    case JointType::kBall: return InboardJoint::kBall;
    case JointType::kFree: break;
  }
  return InboardJoint::kNone;
}

int DofCount(InboardJoint type) {
  switch (type) {
    case InboardJoint::kHinge:
    case InboardJoint::kSlide: return 1;
    case InboardJoint::kBall: return 3;
    case InboardJoint::kNone: break;
  }
  return 0;
}

// Mass properties of the bodies of one group, in the group root's frame.
MassProperties GroupMass(const RobotModel& model, const std::vector<int>& members,
                         const std::vector<Pose>& pose_in_root) {
  MassProperties out;
  Vec3 weighted = Vec3::Zero();
  for (size_t k = 0; k < members.size(); ++k) {
    const Inertial& in = model.bodies[members[k]].inertial;
    out.mass += in.mass;
    weighted += in.mass * (pose_in_root[k] * in.com);
  }
  if (out.mass <= 0.0) return out;
  out.com = weighted / out.mass;
  for (size_t k = 0; k < members.size(); ++k) {
    const Inertial& in = model.bodies[members[k]].inertial;
    const Mat3 r = pose_in_root[k].quat.toRotationMatrix();
    const Vec3 d = pose_in_root[k] * in.com - out.com;
    out.inertia += r * in.inertia * r.transpose() + in.mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  return out;
}

}  // namespace

void PrincipalAxes(const Mat3& inertia, Quat* axes, Vec3* moments) {
  const Mat3 sym = 0.5 * (inertia + inertia.transpose());
  const bool diagonal = sym(0, 1) == 0.0 && sym(0, 2) == 0.0 && sym(1, 2) == 0.0;
  if (diagonal) {  // keep the body axes exactly: no rounding from the eigen solver
    *axes = Quat::Identity();
    *moments = sym.diagonal();
    return;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig(sym);
  Mat3 r = eig.eigenvectors();
  if (r.determinant() < 0.0) r.col(2) = -r.col(2);
  *axes = Quat(r).normalized();
  *moments = eig.eigenvalues();
}

double GeomBoundingRadius(const RobotModel& model, const Geom& g) {
  switch (g.type) {
    case GeomType::kSphere: return g.size[0];
    case GeomType::kCapsule: return g.size[0] + g.size[1];
    case GeomType::kCylinder: return std::hypot(g.size[0], g.size[1]);
    case GeomType::kBox: return g.size.norm();
    case GeomType::kEllipsoid: return g.size.maxCoeff();
    case GeomType::kMesh: {
      double r = 0.0;
      if (g.mesh >= 0)
        for (const Eigen::Vector3f& v : model.meshes[g.mesh].vertices) r = std::max(r, v.cast<double>().norm());
      return r;
    }
    case GeomType::kPlane: break;
  }
  return 0.0;
}

MultibodyPlan BuildMultibodyPlan(const RobotModel& model, bool fixed_base) {
  const int nbody = static_cast<int>(model.bodies.size());
  MultibodyPlan plan;
  plan.bodies.resize(nbody);
  plan.weld.assign(nbody, 0);

  // A body "moves" when it has a joint MuJoCo keeps: with fixed_base the free joint is welded.
  auto moving_joints = [&](int b) {
    std::vector<int> out;
    for (int j : model.bodies[b].joints)
      if (!(fixed_base && model.joints[j].type == JointType::kFree)) out.push_back(j);
    return out;
  };

  // Group roots and poses in the group root frame.
  std::vector<int> group_root(nbody, 0);
  std::vector<Pose> pose_in_group(nbody);
  for (int b = 1; b < nbody; ++b) {
    const Body& body = model.bodies[b];
    const bool free_root = HasFreeJoint(model, body);
    if (free_root) {
      if (body.parent != 0) Fail(body.source, "body '" + body.name + "': a free joint is only allowed on a child of the world");
      if (body.joints.size() != 1) Fail(body.source, "body '" + body.name + "': a free joint cannot be combined with other joints");
    }
    plan.weld[b] = moving_joints(b).empty() ? plan.weld[body.parent] : b;
    if (!body.joints.empty() || body.parent == 0) {
      group_root[b] = b;
      pose_in_group[b] = Pose{};
    } else {
      group_root[b] = group_root[body.parent];
      pose_in_group[b] = pose_in_group[body.parent] * BodyPose(body);
    }
  }

  // World pose of each world-welded group root (jointless children of the world, chained).
  // A group is static when its root is the world or a jointless child of the world.
  auto is_static_group = [&](int root) { return root == 0 || model.bodies[root].joints.empty(); };

  std::vector<int> tree_of_body(nbody, -1);
  std::vector<int> link_of_group(nbody, -1);  // last link index of each movable group root
  std::vector<std::vector<int>> members(nbody);
  for (int b = 1; b < nbody; ++b) members[group_root[b]].push_back(b);

  for (int b = 1; b < nbody; ++b) {
    const Body& body = model.bodies[b];
    if (group_root[b] != b) continue;  // only group roots create links
    const int parent = body.parent;

    // Which tree, and the parent link (with its frame in the parent group root's frame).
    int tree = -1;
    int parent_link = 0;
    Pose parent_link_in_parent_root;   // (R_par, o_par)
    Pose this_root_in_parent_root;     // (Q, p): this body in the parent group root frame
    if (parent == 0) {
      TreePlan t;
      t.root_body = b;
      if (HasFreeJoint(model, body)) {
        t.free_joint = body.joints[0];
        t.floating = !fixed_base;
        t.base_from_qpos = fixed_base;
      } else {
        // Fixed base: at the world origin when the root has joints, at the root body's pose
        // when it has none (its geoms are then static and its children hang off the base).
        t.fixed_base_pose = body.joints.empty() ? BodyPose(body) : Pose{};
      }
      LinkPlan base;
      base.body = (t.free_joint >= 0 || body.joints.empty()) ? b : 0;
      t.links.push_back(base);
      plan.trees.push_back(std::move(t));
      tree = static_cast<int>(plan.trees.size()) - 1;
      parent_link = 0;
      if (plan.trees[tree].free_joint < 0 && !body.joints.empty()) this_root_in_parent_root = BodyPose(body);
    } else {
      const int proot = group_root[parent];
      tree = tree_of_body[proot];
      parent_link = link_of_group[proot];
      parent_link_in_parent_root = plan.trees[tree].links[parent_link].frame_in_body;
      this_root_in_parent_root = pose_in_group[parent] * BodyPose(body);
    }
    TreePlan& t = plan.trees[tree];
    tree_of_body[b] = tree;

    std::vector<Pose> member_pose;
    for (int m : members[b]) member_pose.push_back(pose_in_group[m]);
    const MassProperties mass = GroupMass(model, members[b], member_pose);
    Quat principal;
    Vec3 moments;
    PrincipalAxes(mass.inertia, &principal, &moments);
    if (mass.mass > 0.0)
      for (int k = 0; k < 3; ++k) moments[k] = std::max(moments[k], 1e-12);  // keep D > 0 for point masses
    else
      moments.setZero();
    const Pose com_frame{mass.mass > 0.0 ? mass.com : Vec3::Zero(), mass.mass > 0.0 ? principal : Quat::Identity()};

    std::vector<int> joints;  // the joints that become Bullet links (a free joint is the base)
    for (int j : body.joints)
      if (model.joints[j].type != JointType::kFree) joints.push_back(j);
    int link_index = 0;
    if (t.free_joint >= 0 && parent == 0) {
      // The base carries the group (floating, or fixed at the free joint's qpos).
      LinkPlan& base = t.links[0];
      base.frame_in_body = com_frame;
      base.mass = mass.mass;
      base.inertia = moments;
      link_index = 0;
    } else if (joints.empty()) {
      link_index = 0;  // a jointless root: its group is static, children attach to the base
    } else {
      int prev = parent_link;
      for (size_t k = 0; k < joints.size(); ++k) {
        const Joint& jnt = model.joints[joints[k]];
        const bool last = k + 1 == joints.size();
        LinkPlan link;
        link.parent = prev;
        link.joint = joints[k];
        link.type = ToInboard(jnt.type);
        link.body = b;
        link.massless = !last;
        link.frame_in_body = last ? com_frame : Pose{};
        link.mass = last ? mass.mass : 0.0;
        link.inertia = last ? moments : Vec3::Zero();
        const Pose par = k == 0 ? parent_link_in_parent_root : Pose{};
        const Pose q = k == 0 ? this_root_in_parent_root : Pose{};
        const Quat child_rot = q.quat * link.frame_in_body.quat;
        link.rot_parent_to_this = (child_rot.conjugate() * par.quat).normalized();
        link.parent_com_to_pivot = par.quat.conjugate() * (q.pos + q.quat * jnt.pos - par.pos);
        link.pivot_to_com = link.frame_in_body.quat.conjugate() * (link.frame_in_body.pos - jnt.pos);
        link.axis = link.frame_in_body.quat.conjugate() * jnt.axis.normalized();
        t.dof_count += DofCount(link.type);
        t.links.push_back(link);
        prev = static_cast<int>(t.links.size()) - 1;
      }
      link_index = prev;
    }
    link_of_group[b] = link_index;

    // Geoms and body placements of the group.
    const bool static_group = is_static_group(b) && t.free_joint < 0;
    const Pose static_root_pose = BodyPose(body);  // jointless child of the world
    LinkPlan& carrier = t.links[link_index];
    for (size_t k = 0; k < members[b].size(); ++k) {
      const int m = members[b][k];
      BodyPlacement& place = plan.bodies[m];
      if (static_group) {
        place.tree = -1;
        place.body_in_link = static_root_pose * member_pose[k];
      } else {
        place.tree = tree;
        place.link = link_index;
        place.body_in_link = carrier.frame_in_body.Inverse() * member_pose[k];
      }
      for (int gi : model.bodies[m].geoms) {
        const Geom& g = model.geoms[gi];
        if (!g.collides()) continue;
        const Pose geom_in_body{g.pos, g.quat.normalized()};
        if (static_group) {
          plan.static_geoms.push_back(gi);
          plan.static_geom_pose.push_back(static_root_pose * member_pose[k] * geom_in_body);
          continue;
        }
        if (g.type == GeomType::kPlane) Fail(g.source, "geom '" + g.name + "': a plane must be attached to the world, not a moving body");
        if (g.type == GeomType::kMesh && (g.mesh < 0 || model.meshes[g.mesh].vertices.size() < 4))
          Fail(g.source, "geom '" + g.name + "': mesh has no vertices to build a convex hull from");
        carrier.geoms.push_back(gi);
        carrier.geom_in_link.push_back(place.body_in_link * geom_in_body);
      }
    }
  }

  // The world body itself.
  for (int gi : model.bodies.empty() ? std::vector<int>{} : model.bodies[0].geoms) {
    const Geom& g = model.geoms[gi];
    if (!g.collides()) continue;
    plan.static_geoms.push_back(gi);
    plan.static_geom_pose.push_back(Pose{g.pos, g.quat.normalized()});
  }
  if (nbody > 0) plan.bodies[0].tree = -1;

  // Trees whose root is jointless and that have no links are pure static geometry.
  std::vector<int> remap(plan.trees.size(), -1);
  std::vector<TreePlan> kept;
  for (size_t i = 0; i < plan.trees.size(); ++i) {
    if (plan.trees[i].links.size() < 2 && plan.trees[i].free_joint < 0) continue;
    remap[i] = static_cast<int>(kept.size());
    kept.push_back(std::move(plan.trees[i]));
  }
  for (BodyPlacement& p : plan.bodies)
    if (p.tree >= 0) p.tree = remap[p.tree];
  plan.trees = std::move(kept);
  return plan;
}

}  // namespace rfb::sim::bullet
