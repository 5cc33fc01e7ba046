#include "sim/bullet/bullet_simulator.h"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <LinearMath/btAabbUtil2.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "sim/bullet/joint_space_inertia.h"
#include "sim/bullet/multibody_plan.h"
#include "sim/bullet/plane_contact.h"
#include "sim/bullet/row_solver.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

using bullet::JointSpaceInertia;
using bullet::LinkPlan;
using bullet::MultibodyPlan;
using bullet::Pose;
using bullet::RowKind;
using bullet::RowSolver;
using bullet::TreePlan;

// Bullet collision margin (m) of boxes, cylinders, hulls and ellipsoids. Boxes, cylinders and
// ellipsoids keep their outer size (the margin rounds their edges); hulls grow by it, which
// matters only for hull-hull (self) contacts: hull-plane contacts use the exact vertices.
constexpr double kShapeMargin = 0.001;
// Joint-limit rows exist once a joint is this close to a limit (rad or m), or closer than one
// step of travel.
constexpr double kLimitMargin = 0.05;
// |qvel| above this is an explosion (the interface's definition of kDiverged).
constexpr double kDivergedVelocity = 1e4;
constexpr double kDivergedPosition = 1e6;

btVector3 Bt(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 Eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btQuaternion Bt(const Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }
Quat Eig(const btQuaternion& q) { return Quat(q.w(), q.x(), q.y(), q.z()); }
btTransform Bt(const Pose& p) { return btTransform(Bt(p.quat), Bt(p.pos)); }
Pose Eig(const btTransform& t) { return {Eig(t.getOrigin()), Eig(t.getRotation())}; }

// What a collision object is, for filtering, materials and reporting.
struct ColliderInfo {
  int id = 0;           // stable index: creation order (manifold sort key)
  int tree = -1;        // -1: welded to the world
  int link = -1;        // TreePlan link index
  int weld = 0;         // MuJoCo weld id of its bodies (0 = the world)
  int parent_weld = 0;  // weld id of the weld body's parent
  int contype = 0;      // OR over its geoms
  int conaffinity = 0;
  std::vector<int> geoms;  // per compound child; -1 is the ground plane of SimulatorOptions
  std::vector<int> bodies; // RobotModel bodies of its geoms (sorted, unique; empty for the ground)
};

// Body pairs that never collide (MuJoCo <contact><exclude>), as (smaller, larger) index pairs.
using ExcludeSet = std::vector<std::pair<int, int>>;

bool Excluded(const ExcludeSet& excludes, int body_a, int body_b) {
  const std::pair<int, int> key = std::minmax(body_a, body_b);
  return std::binary_search(excludes.begin(), excludes.end(), key);
}

const ColliderInfo& InfoOf(const btCollisionObject* object) {
  return *static_cast<const ColliderInfo*>(object->getUserPointer());
}

int GeomOfChild(const ColliderInfo& info, int child) {
  if (info.geoms.size() == 1 || child < 0 || child >= static_cast<int>(info.geoms.size())) return info.geoms[0];
  return info.geoms[child];
}

// Broadphase filter: MuJoCo's body-level rules (same weld, parent-child welds), the
// self-collision option, and a conservative contype/conaffinity test on the geom masks' union.
// Exact per-geom masks are applied to each contact point.
class PairFilter : public btOverlapFilterCallback {
 public:
  bool self_collision = true;
  const ExcludeSet* excludes = nullptr;
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    const ColliderInfo& a = InfoOf(static_cast<btCollisionObject*>(p0->m_clientObject));
    const ColliderInfo& b = InfoOf(static_cast<btCollisionObject*>(p1->m_clientObject));
    if (a.tree < 0 && b.tree < 0) return false;
    if (a.weld == b.weld) return false;
    if (a.weld != 0 && b.weld != 0 && (a.weld == b.parent_weld || b.weld == a.parent_weld)) return false;
    if (!self_collision && a.tree >= 0 && a.tree == b.tree) return false;
    if (!((a.contype & b.conaffinity) || (b.contype & a.conaffinity))) return false;
    return !AllExcluded(a, b);
  }

 private:
  bool AllExcluded(const ColliderInfo& a, const ColliderInfo& b) const {
    if (excludes->empty() || a.bodies.empty() || b.bodies.empty()) return false;
    for (int x : a.bodies)
      for (int y : b.bodies)
        if (!Excluded(*excludes, x, y)) return false;
    return true;
  }
};

// Runs the narrow phase only for pairs that can touch now. Bullet keeps a broadphase pair while
// the two objects' tree volumes (padded by 5 cm) overlap and runs its narrow phase whatever the
// objects' current boxes; on the G1 most such pairs are neighbouring limbs, whose compound
// algorithm then tests every child's box and finds nothing. Skipped here, with the same outcome:
//   - pairs whose current boxes are apart: every moving collider is a compound, and a compound's
//     algorithm only runs children whose boxes, which lie inside the compound's, overlap the
//     other object's box;
//   - pairs of a static plane and an object whose box lies farther above it than the
//     speculative distance: no point of it could become a solver row.
// Every object's box is Bullet's: the shape's, padded by the contact-breaking threshold.
class PairDispatcher : public btCollisionDispatcher {
 public:
  PairDispatcher(btCollisionConfiguration* config, double speculative_distance)
      : btCollisionDispatcher(config), speculative_distance_(speculative_distance) {
    setNearCallback(&NearCallback);
  }

 private:
  static void NearCallback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher, const btDispatcherInfo& info) {
    const btBroadphaseProxy* a = pair.m_pProxy0;
    const btBroadphaseProxy* b = pair.m_pProxy1;
    if (!TestAabbAgainstAabb2(a->m_aabbMin, a->m_aabbMax, b->m_aabbMin, b->m_aabbMax)) return;
    const double reach = static_cast<PairDispatcher&>(dispatcher).speculative_distance_;
    if (AboveStaticPlane(a, b, reach) || AboveStaticPlane(b, a, reach)) return;
    defaultNearCallback(pair, dispatcher, info);
  }

  // Whether `plane` is a static plane and the box of `other` lies more than `reach` above it.
  static bool AboveStaticPlane(const btBroadphaseProxy* plane, const btBroadphaseProxy* other, double reach) {
    const auto* object = static_cast<const btCollisionObject*>(plane->m_clientObject);
    if (object->getCollisionShape()->getShapeType() != STATIC_PLANE_PROXYTYPE) return false;
    const auto* shape = static_cast<const btStaticPlaneShape*>(object->getCollisionShape());
    const btTransform& pose = object->getWorldTransform();
    const btVector3 normal = pose.getBasis() * shape->getPlaneNormal();
    const double offset = normal.dot(pose * (shape->getPlaneNormal() * shape->getPlaneConstant()));
    const btVector3 center = 0.5 * (other->m_aabbMin + other->m_aabbMax);
    const btVector3 half = 0.5 * (other->m_aabbMax - other->m_aabbMin);
    const double lowest = normal.dot(center) - half.dot(normal.absolute()) - offset;
    return lowest > reach;
  }

  double speculative_distance_;  // m
};

// The world with the step broken into its parts: Bullet's collision detection and position
// integration, around the backend's own unconstrained velocity and constraint solve.
class StepWorld : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;
  void Collide(double dt) {
    getDispatchInfo().m_timeStep = dt;
    getDispatchInfo().m_stepCount = 0;
    performDiscreteCollisionDetection();
  }
  void IntegratePositions(double dt) { integrateMultiBodyTransforms(dt); }
};

// MuJoCo's per-contact parameters from the two geoms (mj_contactParam): the higher priority
// takes all; equal priorities take the maximum of condim and of each friction coefficient.
struct ContactMaterial {
  Vec3 friction = Vec3::Zero();  // sliding, torsional, rolling
  int condim = 3;
};

struct JointMap {
  int joint = -1;
  JointType type = JointType::kHinge;
  int link = -1;       // Bullet link index
  int dof = 0;         // index of its first dof in Bullet's velocity vector (6 + offset)
  int dof_count = 1;
  Quat link_in_body = Quat::Identity();  // rotation of the Bullet link frame in the body frame
};

struct LinkState {
  Pose pose;                      // link frame (COM, principal axes), world
  Vec3 omega = Vec3::Zero();      // world
  Vec3 velocity = Vec3::Zero();   // of the COM, world
};

// A link's spatial Jacobian (6 x n: its angular velocity, then its COM's linear velocity, in
// world axes) and K^-1 times its transpose (n x 6). A contact row at point p of the link with
// directions (angular a, linear b) has J = jacobian^T w and K^-1 J^T = response w, with
// w = (a + (p - com) x b, b): 6 tree solves per link that touches something, once per step,
// instead of one per row.
struct LinkResponse {
  int epoch = -1;  // BulletSimulator::row_epoch_ these were built for
  btVector3 com;   // world
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
  Eigen::Matrix<double, Eigen::Dynamic, 6> response;
};

struct Tree {
  const TreePlan* plan = nullptr;
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::unique_ptr<JointSpaceInertia> inertia;
  int solver_body = -1;                   // id in RowSolver
  std::vector<JointMap> joints;
  VecX armature, damping, frictionloss;  // per Bullet joint dof
  VecX extra_inertia;                     // armature + h * damping
  VecX velocity_before;                   // Bullet velocity vector at the start of an RK4 step's solve
  VecX unconstrained_velocity;            // v_u of the Euler step (UnconstrainedVelocities' buffer)
  std::vector<LinkState> links;           // cache for queries (plan link order)
  std::vector<LinkResponse> link_responses;  // [Bullet link + 1]; [0] the base
};

class BulletSimulator final : public Simulator {
 public:
  BulletSimulator(const RobotModel& model, const SimulatorOptions& options, const BulletSettings& settings);
  ~BulletSimulator() override;

  Engine engine() const override { return Engine::kBullet; }
  const RobotModel& model() const override { return model_; }
  double timestep() const override { return dt_; }
  double time() const override { return time_; }

  void Reset(const VecX& qpos, const VecX& qvel) override;
  void SetJointTorques(const VecX& tau) override;
  StepStatus Step(int n) override;

  VecX qpos() const override;
  VecX qvel() const override;
  BodyState body_state(int body) const override;
  std::vector<GroundContact> ground_contacts() const override;
  VecX applied_joint_forces() const override { return applied_; }
  double mechanical_energy() const override;

  SimState SaveState() const override;
  void RestoreState(const SimState& state) override;

 private:
  void BuildStatics();
  void BuildTree(int index);
  btCollisionShape* MakeShape(const Geom& geom);
  ColliderInfo* NewInfo();

  StepStatus StepOnce();
  StepStatus StepRk4();
  void AddJointForces(Tree& tree);
  bool UnconstrainedVelocities();
  VecX SmoothAcceleration(Tree& tree);
  void AddJointRows();
  void AddContactRows();
  void AddContact(btPersistentManifold* manifold, btManifoldPoint& cp);
  bool PointAllowed(const btPersistentManifold* manifold, const btManifoldPoint& cp) const;
  ContactMaterial Combine(int geom_a, int geom_b) const;
  void BeginRows();
  const LinkResponse& LinkResponseOf(Tree& tree, int link);
  void ContactRowSide(Tree& tree, int link, const btVector3& point, const btVector3& angular, const btVector3& linear,
                      VecX* jac, VecX* response);
  int AddContactRow(RowKind kind, btPersistentManifold* manifold, const btManifoldPoint& cp,
                    const btVector3& angular, const btVector3& linear, double* relative_velocity);
  StepStatus CheckState() const;

  void SetTreeState(Tree& tree, const VecX& qpos, const VecX& qvel);
  void ClearContacts();
  void AfterStateChange();  // colliders and caches follow the multibody state
  void EnsureLinkStates() const;
  std::vector<double> RawState() const;

  RobotModel model_;
  SimulatorOptions options_;
  BulletSettings settings_;
  MultibodyPlan plan_;
  ExcludeSet excludes_;
  double dt_ = 0.005;
  double erp_ = 0.25;   // fraction of a position error removed per step: h / error_time_constant
  double time_ = 0.0;
  Vec3 gravity_ = Vec3::Zero();
  VecX tau_;
  VecX applied_;        // the command's part of the joint torques fed to the multibodies (model layout)
  bool tau_finite_ = true;
  StepStatus failed_ = StepStatus::kOk;

  // Bullet objects, destroyed in reverse order (the world before what it refers to).
  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<PairDispatcher> dispatcher_;
  std::vector<std::unique_ptr<btCollisionAlgorithmCreateFunc>> plane_funcs_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  PairFilter filter_;
  std::unique_ptr<btMultiBodyConstraintSolver> world_solver_;  // required by the world, not used
  std::unique_ptr<StepWorld> world_;
  RowSolver solver_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<ColliderInfo>> infos_;
  std::vector<std::unique_ptr<btCollisionObject>> statics_;
  std::vector<Tree> trees_;

  std::vector<btPersistentManifold*> manifolds_;  // of the last step, in solver order
  mutable bool link_states_valid_ = false;
  // Scratch.
  btAlignedObjectArray<btScalar> scratch_r_;
  btAlignedObjectArray<btVector3> scratch_v_;
  btAlignedObjectArray<btMatrix3x3> scratch_m_;
  btAlignedObjectArray<btQuaternion> scratch_q_;
  int row_epoch_ = 0;  // counts BeginRows: a link response is valid in the epoch it was built
  VecX jac_a_, jac_b_, response_a_, response_b_;
  mutable std::vector<btVector3> omega_scratch_, vel_scratch_;
};

BulletSimulator::BulletSimulator(const RobotModel& model, const SimulatorOptions& options,
                                 const BulletSettings& settings)
    : model_(model), options_(options), settings_(settings) {
  model_.Finalize();
  dt_ = options.timestep > 0.0 ? options.timestep : model_.options.timestep;
  if (!(dt_ > 0.0) || !std::isfinite(dt_)) throw InputError("Bullet simulator: timestep must be positive");
  gravity_ = options.gravity ? model_.options.gravity : Vec3::Zero();
  plan_ = bullet::BuildMultibodyPlan(model_, options.fixed_base);
  tau_ = VecX::Zero(model_.nv());
  applied_ = VecX::Zero(model_.nv());

  btDefaultCollisionConstructionInfo construction;
  construction.m_customCollisionAlgorithmMaxElementSize = bullet::PlaneContactAlgorithmSize();
  config_ = std::make_unique<btDefaultCollisionConfiguration>(construction);
  // Convex-convex pairs (self-collision between links) get one point per step, as MuJoCo 2.2.2's
  // general convex collider gives (no perturbed extra queries).
  config_->setConvexConvexMultipointIterations(0, 0);
  dispatcher_ = std::make_unique<PairDispatcher>(config_.get(), settings_.speculative_distance);
  plane_funcs_ = bullet::RegisterPlaneContacts(dispatcher_.get(), settings_.speculative_distance);
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  filter_.self_collision = options.self_collision;
  for (const ContactExclude& e : model_.contact_excludes) excludes_.push_back(std::minmax(e.body1, e.body2));
  std::sort(excludes_.begin(), excludes_.end());
  filter_.excludes = &excludes_;
  broadphase_->getOverlappingPairCache()->setOverlapFilterCallback(&filter_);
  world_solver_ = std::make_unique<btMultiBodyConstraintSolver>();
  world_ = std::make_unique<StepWorld>(dispatcher_.get(), broadphase_.get(), world_solver_.get(), config_.get());
  world_->setGravity(Bt(gravity_));

  if (settings_.solver_iterations < 1 || !(settings_.error_time_constant > 0.0) || !(settings_.speculative_distance >= 0.0))
    throw InputError("Bullet settings: iterations >= 1, error time constant > 0, speculative distance >= 0");
  erp_ = std::min(1.0, dt_ / settings_.error_time_constant);

  BuildStatics();
  for (size_t t = 0; t < plan_.trees.size(); ++t) BuildTree(static_cast<int>(t));
  Reset(model_.ReferenceQpos(), VecX());
}

BulletSimulator::~BulletSimulator() {
  for (Tree& tree : trees_) {
    for (auto& col : tree.colliders) world_->removeCollisionObject(col.get());
    world_->removeMultiBody(tree.mb.get());
  }
  for (auto& object : statics_) world_->removeCollisionObject(object.get());
}

ColliderInfo* BulletSimulator::NewInfo() {
  infos_.push_back(std::make_unique<ColliderInfo>());
  infos_.back()->id = static_cast<int>(infos_.size()) - 1;
  return infos_.back().get();
}

btCollisionShape* BulletSimulator::MakeShape(const Geom& g) {
  std::unique_ptr<btCollisionShape> shape;
  switch (g.type) {
    case GeomType::kSphere: shape = std::make_unique<btSphereShape>(g.size[0]); break;
    case GeomType::kCapsule: shape = std::make_unique<btCapsuleShapeZ>(g.size[0], 2.0 * g.size[1]); break;
    case GeomType::kCylinder: {
      auto cylinder = std::make_unique<btCylinderShapeZ>(btVector3(g.size[0], g.size[0], g.size[1]));
      cylinder->setMargin(std::min(kShapeMargin, 0.5 * std::min(g.size[0], g.size[1])));
      shape = std::move(cylinder);
      break;
    }
    case GeomType::kBox: {
      auto box = std::make_unique<btBoxShape>(Bt(g.size));
      box->setMargin(std::min(kShapeMargin, 0.5 * g.size.minCoeff()));
      shape = std::move(box);
      break;
    }
    case GeomType::kEllipsoid: shape = std::make_unique<bullet::EllipsoidShape>(Bt(g.size), kShapeMargin); break;
    case GeomType::kMesh: {
      // MuJoCo collides with the convex hull of a mesh.
      const Mesh& mesh = model_.meshes[g.mesh];
      std::vector<btVector3> points;
      points.reserve(mesh.vertices.size());
      for (const Eigen::Vector3f& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
      try {
        shape = std::make_unique<bullet::HullShape>(points, kShapeMargin);
      } catch (const std::invalid_argument& e) {
        ThrowInputError(g.source.file, g.source.line, "geom '" + g.name + "': " + e.what());
      }
      break;
    }
    case GeomType::kPlane: {
      // A plane through the geom frame's origin, normal along its z axis (placed by the object).
      shape = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0);
      break;
    }
  }
  shapes_.push_back(std::move(shape));
  return shapes_.back().get();
}

void BulletSimulator::BuildStatics() {
  auto add_static = [&](btCollisionShape* shape, const Pose& pose, int geom) {
    ColliderInfo* info = NewInfo();
    info->geoms = {geom};
    if (geom >= 0) info->bodies = {model_.geoms[geom].body};
    info->contype = geom >= 0 ? model_.geoms[geom].contype : 1;
    info->conaffinity = geom >= 0 ? model_.geoms[geom].conaffinity : 1;
    auto object = std::make_unique<btCollisionObject>();
    object->setCollisionShape(shape);
    object->setWorldTransform(Bt(pose));
    object->setCollisionFlags(object->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    object->setUserPointer(info);
    object->setUserIndex(info->id);
    world_->addCollisionObject(object.get(), btBroadphaseProxy::StaticFilter,
                               btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    statics_.push_back(std::move(object));
  };
  if (options_.ground_plane) {
    shapes_.push_back(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0));
    add_static(shapes_.back().get(), Pose{}, -1);
  }
  for (size_t k = 0; k < plan_.static_geoms.size(); ++k) {
    const int g = plan_.static_geoms[k];
    add_static(MakeShape(model_.geoms[g]), plan_.static_geom_pose[k], g);
  }
}

void BulletSimulator::BuildTree(int index) {
  const TreePlan& tp = plan_.trees[index];
  Tree tree;
  tree.plan = &tp;
  const LinkPlan& base = tp.links[0];
  const int nlinks = static_cast<int>(tp.links.size()) - 1;
  tree.mb = std::make_unique<btMultiBody>(nlinks, base.mass, Bt(base.inertia), !tp.floating, /*canSleep=*/false);
  btMultiBody& mb = *tree.mb;
  for (int l = 1; l <= nlinks; ++l) {
    const LinkPlan& lp = tp.links[l];
    const int i = l - 1;
    const int parent = lp.parent - 1;
    const btQuaternion rot = Bt(lp.rot_parent_to_this);
    switch (lp.type) {
      case bullet::InboardJoint::kHinge:
        mb.setupRevolute(i, lp.mass, Bt(lp.inertia), parent, rot, Bt(lp.axis), Bt(lp.parent_com_to_pivot),
                         Bt(lp.pivot_to_com), false);
        break;
      case bullet::InboardJoint::kSlide:
        mb.setupPrismatic(i, lp.mass, Bt(lp.inertia), parent, rot, Bt(lp.axis), Bt(lp.parent_com_to_pivot),
                          Bt(lp.pivot_to_com), false);
        break;
      case bullet::InboardJoint::kBall:
        mb.setupSpherical(i, lp.mass, Bt(lp.inertia), parent, rot, Bt(lp.parent_com_to_pivot), Bt(lp.pivot_to_com),
                          false);
        break;
      case bullet::InboardJoint::kNone: break;
    }
  }
  mb.finalizeMultiDof();
  // Bullet's defaults that are not physics: velocity-proportional damping of every link (0.04),
  // a clamp of every coordinate velocity at 100, and sleeping.
  mb.setLinearDamping(0);
  mb.setAngularDamping(0);
  mb.setMaxCoordinateVelocity(BT_LARGE_FLOAT);
  mb.setCanSleep(false);
  mb.setHasSelfCollision(true);
  mb.setUseGyroTerm(true);
  world_->addMultiBody(&mb);

  // Joint maps and per-dof parameters.
  const int ndof = mb.getNumDofs();
  tree.armature = VecX::Zero(ndof);
  tree.damping = VecX::Zero(ndof);
  tree.frictionloss = VecX::Zero(ndof);
  for (int l = 1; l <= nlinks; ++l) {
    const LinkPlan& lp = tp.links[l];
    const Joint& jnt = model_.joints[lp.joint];
    JointMap jm;
    jm.joint = lp.joint;
    jm.type = jnt.type;
    jm.link = l - 1;
    jm.dof = 6 + mb.getLink(l - 1).m_dofOffset;
    jm.dof_count = mb.getLink(l - 1).m_dofCount;
    jm.link_in_body = lp.frame_in_body.quat;
    if (jnt.type == JointType::kBall && jnt.stiffness != 0.0)
      ThrowInputError(jnt.source.file, jnt.source.line, "joint '" + jnt.name + "': ball-joint stiffness is not supported by the Bullet backend");
    for (int k = 0; k < jm.dof_count; ++k) {
      tree.armature[jm.dof - 6 + k] = jnt.armature;
      tree.damping[jm.dof - 6 + k] = jnt.damping;
      tree.frictionloss[jm.dof - 6 + k] = jnt.frictionloss;
    }
    tree.joints.push_back(jm);
  }
  tree.extra_inertia = tree.armature + dt_ * tree.damping;
  tree.inertia = std::make_unique<JointSpaceInertia>(mb);
  tree.velocity_before = VecX::Zero(6 + ndof);
  tree.unconstrained_velocity = VecX::Zero(6 + ndof);
  tree.links.resize(tp.links.size());
  tree.link_responses.resize(tp.links.size());
  for (LinkResponse& r : tree.link_responses) {
    r.jacobian.resize(6, 6 + ndof);
    r.response.resize(6 + ndof, 6);
  }

  // One compound collider per link that carries collision geoms.
  for (int l = 0; l <= nlinks; ++l) {
    const LinkPlan& lp = tp.links[l];
    if (lp.geoms.empty()) continue;
    auto compound = std::make_unique<btCompoundShape>(true, static_cast<int>(lp.geoms.size()));
    ColliderInfo* info = NewInfo();
    info->tree = index;
    info->link = l;
    info->weld = plan_.weld[lp.body];
    info->parent_weld = info->weld != 0 ? plan_.weld[model_.bodies[info->weld].parent] : 0;
    for (size_t k = 0; k < lp.geoms.size(); ++k) {
      const Geom& g = model_.geoms[lp.geoms[k]];
      compound->addChildShape(Bt(lp.geom_in_link[k]), MakeShape(g));
      info->geoms.push_back(lp.geoms[k]);
      info->bodies.push_back(g.body);
      info->contype |= g.contype;
      info->conaffinity |= g.conaffinity;
    }
    std::sort(info->bodies.begin(), info->bodies.end());
    info->bodies.erase(std::unique(info->bodies.begin(), info->bodies.end()), info->bodies.end());
    auto col = std::make_unique<btMultiBodyLinkCollider>(&mb, l - 1);
    col->setCollisionShape(compound.get());
    shapes_.push_back(std::move(compound));
    col->setUserPointer(info);
    col->setUserIndex(info->id);
    const bool fixed = l == 0 && !tp.floating;
    if (fixed) col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    col->setActivationState(DISABLE_DEACTIVATION);
    world_->addCollisionObject(col.get(), fixed ? btBroadphaseProxy::StaticFilter : btBroadphaseProxy::DefaultFilter,
                               btBroadphaseProxy::AllFilter);
    if (l == 0)
      mb.setBaseCollider(col.get());
    else
      mb.getLink(l - 1).m_collider = col.get();
    tree.colliders.push_back(std::move(col));
  }
  tree.solver_body = solver_.AddBody(tree.mb.get(), tree.inertia.get());
  trees_.push_back(std::move(tree));
}

// --- State ----------------------------------------------------------------------------------

void BulletSimulator::SetTreeState(Tree& tree, const VecX& qpos, const VecX& qvel) {
  const TreePlan& tp = *tree.plan;
  btMultiBody& mb = *tree.mb;
  const bool has_vel = qvel.size() > 0;
  Pose base_body = tp.fixed_base_pose;
  Vec3 v_body = Vec3::Zero(), w_body = Vec3::Zero();
  if (tp.free_joint >= 0) {
    const Joint& fj = model_.joints[tp.free_joint];
    const int a = fj.qpos_address;
    base_body.pos = qpos.segment<3>(a);
    base_body.quat = Quat(qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]).normalized();
    if (has_vel && tp.floating) {
      v_body = qvel.segment<3>(fj.dof_address);
      w_body = qvel.segment<3>(fj.dof_address + 3);
    }
  }
  const Pose base_link = base_body * tp.links[0].frame_in_body;
  mb.setBasePos(Bt(base_link.pos));
  mb.setWorldToBaseRot(Bt(base_link.quat).inverse());
  const Vec3 omega = base_body.quat * w_body;  // world
  mb.setBaseOmega(Bt(omega));
  mb.setBaseVel(Bt(v_body + omega.cross(base_link.pos - base_body.pos)));  // of the COM

  for (const JointMap& jm : tree.joints) {
    const Joint& jnt = model_.joints[jm.joint];
    if (jm.type == JointType::kBall) {
      const int a = jnt.qpos_address;
      const Quat q_body = Quat(qpos[a], qpos[a + 1], qpos[a + 2], qpos[a + 3]).normalized();
      const Quat q_link = jm.link_in_body.conjugate() * q_body * jm.link_in_body;
      const double pos[4] = {q_link.x(), q_link.y(), q_link.z(), q_link.w()};
      mb.setJointPosMultiDof(jm.link, pos);
      const Vec3 w = has_vel ? Vec3(jm.link_in_body.conjugate() * Vec3(qvel.segment<3>(jnt.dof_address))) : Vec3::Zero();
      const double vel[3] = {w.x(), w.y(), w.z()};
      mb.setJointVelMultiDof(jm.link, vel);
    } else {
      const double q = qpos[jnt.qpos_address] - jnt.ref;
      const double v = has_vel ? qvel[jnt.dof_address] : 0.0;
      mb.setJointPosMultiDof(jm.link, &q);
      mb.setJointVelMultiDof(jm.link, &v);
    }
  }
}

void BulletSimulator::ClearContacts() {
  for (int i = 0; i < dispatcher_->getNumManifolds(); ++i) dispatcher_->getManifoldByIndexInternal(i)->clearManifold();
  manifolds_.clear();
}

void BulletSimulator::AfterStateChange() {
  for (Tree& tree : trees_) tree.mb->updateCollisionObjectWorldTransforms(scratch_q_, scratch_v_);
  link_states_valid_ = false;
}

void BulletSimulator::Reset(const VecX& qpos, const VecX& qvel) {
  if (qpos.size() != model_.nq())
    throw InputError("Reset: qpos has " + std::to_string(qpos.size()) + " entries, the model has nq = " + std::to_string(model_.nq()));
  if (qvel.size() != 0 && qvel.size() != model_.nv())
    throw InputError("Reset: qvel has " + std::to_string(qvel.size()) + " entries, the model has nv = " + std::to_string(model_.nv()));
  for (Tree& tree : trees_) SetTreeState(tree, qpos, qvel);
  time_ = 0.0;
  tau_.setZero();  // a new episode starts without a command (as the MuJoCo backend does)
  applied_.setZero();
  tau_finite_ = true;
  failed_ = qpos.allFinite() && qvel.allFinite() ? StepStatus::kOk : StepStatus::kNonFinite;
  ClearContacts();
  AfterStateChange();
}

void BulletSimulator::SetJointTorques(const VecX& tau) {
  if (tau.size() != model_.nv())
    throw InputError("SetJointTorques: tau has " + std::to_string(tau.size()) + " entries, the model has nv = " + std::to_string(model_.nv()));
  tau_finite_ = tau.allFinite();
  if (tau_finite_)
    for (const Joint& j : model_.joints)
      if (j.type == JointType::kFree && !tau.segment<6>(j.dof_address).isZero(0.0))
        throw std::invalid_argument("SetJointTorques: the free joint '" + j.name + "' got a nonzero force: nothing may push the root");
  tau_ = tau;
}

VecX BulletSimulator::qpos() const {
  VecX q = VecX::Zero(model_.nq());
  for (const Tree& tree : trees_) {
    const TreePlan& tp = *tree.plan;
    const btMultiBody& mb = *tree.mb;
    if (tp.free_joint >= 0) {
      // The base quaternion itself, not one rebuilt from a rotation matrix: keeps its sign.
      const Pose link{Eig(mb.getBasePos()), Eig(mb.getWorldToBaseRot().inverse())};
      const Pose body = link * tp.links[0].frame_in_body.Inverse();
      const int a = model_.joints[tp.free_joint].qpos_address;
      q.segment<3>(a) = body.pos;
      q.segment<4>(a + 3) << body.quat.w(), body.quat.x(), body.quat.y(), body.quat.z();
    }
    for (const JointMap& jm : tree.joints) {
      const Joint& jnt = model_.joints[jm.joint];
      const btScalar* p = mb.getJointPosMultiDof(jm.link);
      if (jm.type == JointType::kBall) {
        const Quat q_body = jm.link_in_body * Quat(p[3], p[0], p[1], p[2]) * jm.link_in_body.conjugate();
        q.segment<4>(jnt.qpos_address) << q_body.w(), q_body.x(), q_body.y(), q_body.z();
      } else {
        q[jnt.qpos_address] = p[0] + jnt.ref;
      }
    }
  }
  return q;
}

VecX BulletSimulator::qvel() const {
  VecX v = VecX::Zero(model_.nv());
  for (const Tree& tree : trees_) {
    const TreePlan& tp = *tree.plan;
    const btMultiBody& mb = *tree.mb;
    if (tp.free_joint >= 0 && tp.floating) {
      const Pose link{Eig(mb.getBasePos()), Eig(mb.getWorldToBaseRot().inverse())};
      const Pose body = link * tp.links[0].frame_in_body.Inverse();
      const Vec3 omega = Eig(mb.getBaseOmega());
      const int d = model_.joints[tp.free_joint].dof_address;
      v.segment<3>(d) = Eig(mb.getBaseVel()) + omega.cross(body.pos - link.pos);
      v.segment<3>(d + 3) = body.quat.conjugate() * omega;
    }
    for (const JointMap& jm : tree.joints) {
      const Joint& jnt = model_.joints[jm.joint];
      const btScalar* w = mb.getJointVelMultiDof(jm.link);
      if (jm.type == JointType::kBall)
        v.segment<3>(jnt.dof_address) = jm.link_in_body * Vec3(w[0], w[1], w[2]);
      else
        v[jnt.dof_address] = w[0];
    }
  }
  return v;
}

void BulletSimulator::EnsureLinkStates() const {
  if (link_states_valid_) return;
  for (const Tree& tree_const : trees_) {
    Tree& tree = const_cast<Tree&>(tree_const);
    btMultiBody& mb = *tree.mb;
    auto& self = const_cast<BulletSimulator&>(*this);
    mb.forwardKinematics(self.scratch_q_, self.scratch_v_);
    const int nlinks = mb.getNumLinks();
    omega_scratch_.resize(nlinks + 1);
    vel_scratch_.resize(nlinks + 1);
    mb.compTreeLinkVelocities(omega_scratch_.data(), vel_scratch_.data());
    for (int l = 0; l <= nlinks; ++l) {
      LinkState& s = tree.links[l];
      s.pose = Eig(l == 0 ? mb.getBaseWorldTransform() : mb.getLink(l - 1).m_cachedWorldTransform);
      s.omega = s.pose.quat * Eig(omega_scratch_[l]);
      s.velocity = s.pose.quat * Eig(vel_scratch_[l]);
    }
  }
  link_states_valid_ = true;
}

BodyState BulletSimulator::body_state(int body) const {
  if (body < 0 || body >= static_cast<int>(model_.bodies.size()))
    throw std::out_of_range("body_state: body " + std::to_string(body) + " out of range");
  const bullet::BodyPlacement& place = plan_.bodies[body];
  BodyState s;
  if (place.tree < 0) {
    s.pos = place.body_in_link.pos;
    s.quat = place.body_in_link.quat;
    return s;
  }
  EnsureLinkStates();
  const LinkState& link = trees_[place.tree].links[place.link];
  const Pose pose = link.pose * place.body_in_link;
  s.pos = pose.pos;
  s.quat = pose.quat;
  s.ang_vel = link.omega;
  s.lin_vel = link.velocity + link.omega.cross(pose.pos - link.pose.pos);
  return s;
}

double BulletSimulator::mechanical_energy() const {
  EnsureLinkStates();
  double energy = 0.0;
  for (const Tree& tree : trees_) {
    const btMultiBody& mb = *tree.mb;
    for (size_t l = 0; l < tree.links.size(); ++l) {
      const double mass = l == 0 ? mb.getBaseMass() : mb.getLinkMass(static_cast<int>(l) - 1);
      const Vec3 moments = Eig(l == 0 ? mb.getBaseInertia() : mb.getLinkInertia(static_cast<int>(l) - 1));
      const LinkState& s = tree.links[l];
      const Vec3 w_local = s.pose.quat.conjugate() * s.omega;
      energy += 0.5 * (mass * s.velocity.squaredNorm() + w_local.dot(moments.cwiseProduct(w_local)));
      energy -= mass * gravity_.dot(s.pose.pos);
    }
    // Rotor kinetic energy of the armature (MuJoCo's qM holds it) and joint springs.
    const btScalar* v = mb.getVelocityVector();
    for (int k = 0; k < mb.getNumDofs(); ++k) energy += 0.5 * tree.armature[k] * v[6 + k] * v[6 + k];
    for (const JointMap& jm : tree.joints) {
      const Joint& jnt = model_.joints[jm.joint];
      if (jnt.stiffness == 0.0 || jm.type == JointType::kBall) continue;
      const double q = mb.getJointPos(jm.link) + jnt.ref;
      energy += 0.5 * jnt.stiffness * (q - jnt.springref) * (q - jnt.springref);
    }
  }
  for (size_t b = 1; b < model_.bodies.size(); ++b)  // world-welded bodies: constant, as in MuJoCo
    if (plan_.bodies[b].tree < 0)
      energy -= model_.bodies[b].inertial.mass * gravity_.dot(plan_.bodies[b].body_in_link * model_.bodies[b].inertial.com);
  return energy;
}

std::vector<GroundContact> BulletSimulator::ground_contacts() const {
  std::vector<GroundContact> out;
  for (const btPersistentManifold* m : manifolds_) {
    const ColliderInfo& a = InfoOf(m->getBody0());
    const ColliderInfo& b = InfoOf(m->getBody1());
    if ((a.tree < 0) == (b.tree < 0)) continue;  // robot-robot or (impossible) static-static
    const bool robot_is_a = a.tree >= 0;
    for (int j = 0; j < m->getNumContacts(); ++j) {
      const btManifoldPoint& cp = m->getContactPoint(j);
      if (!(cp.getAppliedImpulse() > 0.0) && cp.getDistance() > 0.0) continue;
      const int geom = robot_is_a ? GeomOfChild(a, cp.m_index0) : GeomOfChild(b, cp.m_index1);
      GroundContact c;
      c.body = model_.geoms[geom].body;
      c.pos = 0.5 * (Eig(cp.getPositionWorldOnA()) + Eig(cp.getPositionWorldOnB()));
      c.normal_force = std::max(0.0, cp.getAppliedImpulse() / dt_);
      out.push_back(c);
    }
  }
  return out;
}

std::vector<double> BulletSimulator::RawState() const {
  std::vector<double> data(tau_.data(), tau_.data() + tau_.size());
  for (const Tree& tree : trees_) {
    const btMultiBody& mb = *tree.mb;
    const btVector3 p = mb.getBasePos();
    const btQuaternion q = mb.getWorldToBaseRot();
    data.insert(data.end(), {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()});
    for (int i = 0; i < mb.getNumLinks(); ++i) {
      const btScalar* jp = mb.getJointPosMultiDof(i);
      data.insert(data.end(), jp, jp + mb.getLink(i).m_posVarCount);
    }
    const btScalar* v = mb.getVelocityVector();
    data.insert(data.end(), v, v + 6 + mb.getNumDofs());
  }
  return data;
}

SimState BulletSimulator::SaveState() const {
  SimState s;
  s.time = time_;
  s.qpos = qpos();
  s.qvel = qvel();
  s.engine_data = RawState();
  return s;
}

void BulletSimulator::RestoreState(const SimState& state) {
  if (state.engine_data.empty()) {  // a state made by hand or by the other engine
    Reset(state.qpos, state.qvel);
    time_ = state.time;
    return;
  }
  const size_t expected = RawState().size();
  if (state.engine_data.size() != expected)
    throw InputError("RestoreState: engine data has " + std::to_string(state.engine_data.size()) +
                     " numbers, this Bullet model needs " + std::to_string(expected));
  const double* d = state.engine_data.data();
  tau_ = Eigen::Map<const VecX>(d, model_.nv());
  tau_finite_ = tau_.allFinite();
  d += model_.nv();
  for (Tree& tree : trees_) {
    btMultiBody& mb = *tree.mb;
    mb.setBasePos(btVector3(d[0], d[1], d[2]));
    mb.setWorldToBaseRot(btQuaternion(d[3], d[4], d[5], d[6]));
    d += 7;
    for (int i = 0; i < mb.getNumLinks(); ++i) {
      mb.setJointPosMultiDof(i, d);
      d += mb.getLink(i).m_posVarCount;
    }
    mb.setBaseOmega(btVector3(d[0], d[1], d[2]));
    mb.setBaseVel(btVector3(d[3], d[4], d[5]));
    for (int i = 0; i < mb.getNumLinks(); ++i) mb.setJointVelMultiDof(i, d + 6 + mb.getLink(i).m_dofOffset);
    d += 6 + mb.getNumDofs();
  }
  time_ = state.time;
  failed_ = StepStatus::kOk;
  ClearContacts();
  AfterStateChange();
  failed_ = CheckState();
}

// --- Stepping -------------------------------------------------------------------------------

StepStatus BulletSimulator::Step(int n) {
  for (int i = 0; i < n; ++i) {
    const StepStatus status = StepOnce();
    if (status != StepStatus::kOk) return status;
  }
  return StepStatus::kOk;
}

StepStatus BulletSimulator::CheckState() const {
  bool diverged = false;
  for (const Tree& tree : trees_) {
    const btMultiBody& mb = *tree.mb;
    const btScalar* v = mb.getVelocityVector();
    for (int k = 0; k < 6 + mb.getNumDofs(); ++k) {
      if (!std::isfinite(v[k])) return StepStatus::kNonFinite;
      diverged |= std::abs(v[k]) > kDivergedVelocity;
    }
    const btVector3 p = mb.getBasePos();
    if (!std::isfinite(p.x() + p.y() + p.z())) return StepStatus::kNonFinite;
    diverged |= p.length() > kDivergedPosition;
    for (int i = 0; i < mb.getNumLinks(); ++i)
      for (int k = 0; k < mb.getLink(i).m_posVarCount; ++k)
        if (!std::isfinite(mb.getJointPosMultiDof(i)[k])) return StepStatus::kNonFinite;
  }
  return diverged ? StepStatus::kDiverged : StepStatus::kOk;
}

// Joint torques of the command plus the passive ones at the multibody's current state:
// damping -d qdot (with the Euler step this is the explicit half of implicit damping, the rest
// is in K) and springs -k (q - springref).
// What the multibody then holds, less those passive terms, is read back into applied_.
void BulletSimulator::AddJointForces(Tree& tree) {
  btMultiBody& mb = *tree.mb;
  const btScalar* v = mb.getVelocityVector();
  for (const JointMap& jm : tree.joints) {
    const Joint& jnt = model_.joints[jm.joint];
    if (jm.type == JointType::kBall) {
      const Vec3 t = jm.link_in_body.conjugate() * Vec3(tau_.segment<3>(jnt.dof_address));
      for (int k = 0; k < 3; ++k) mb.addJointTorqueMultiDof(jm.link, k, t[k] - jnt.damping * v[jm.dof + k]);
      const btScalar* fed = mb.getJointTorqueMultiDof(jm.link);
      Vec3 command;
      for (int k = 0; k < 3; ++k) command[k] = fed[k] + jnt.damping * v[jm.dof + k];
      applied_.segment<3>(jnt.dof_address) = jm.link_in_body * command;
    } else {
      const double damping = jnt.damping * v[jm.dof];
      const double spring = jnt.stiffness != 0.0 ? jnt.stiffness * (mb.getJointPos(jm.link) + jnt.ref - jnt.springref) : 0.0;
      double t = tau_[jnt.dof_address] - damping;
      if (jnt.stiffness != 0.0) t -= spring;
      mb.addJointTorqueMultiDof(jm.link, 0, t);
      applied_[jnt.dof_address] = mb.getJointTorqueMultiDof(jm.link)[0] + damping + spring;
    }
  }
}

// The Euler step's unconstrained velocity of every tree, with armature and implicit damping:
// K (v_u - v) = h Q with K = M + A + h D and Q = tau - C(q, v) (gravity, the command, the
// passive joint forces: the damping in Q is the explicit -D v, which K makes implicit). Bullet's
// own explicit step (its articulated-body algorithm, v* = v + h M^-1 Q) is not needed: the
// factored K gives v_u in one solve and stays for the constraint rows. Leaves the link world
// frames current for the rows (LinkResponseOf) and no forces on the multibodies.
bool BulletSimulator::UnconstrainedVelocities() {
  for (Tree& tree : trees_) {
    btMultiBody& mb = *tree.mb;
    mb.clearForcesAndTorques();
    if (!mb.hasFixedBase()) mb.addBaseForce(Bt(gravity_) * mb.getBaseMass());
    for (int i = 0; i < mb.getNumLinks(); ++i) mb.addLinkForce(i, Bt(gravity_) * mb.getLinkMass(i));
    AddJointForces(tree);
    if (!tree.inertia->Compute(mb, tree.extra_inertia)) return false;
    VecX& v = tree.unconstrained_velocity;
    tree.inertia->GeneralizedForce(mb, v.data());
    v *= dt_;
    tree.inertia->SolveInPlace(v.data());
    v += Eigen::Map<const VecX>(mb.getVelocityVector(), v.size());
    if (!mb.hasFixedBase()) {
      mb.setBaseOmega(btVector3(v[0], v[1], v[2]));
      mb.setBaseVel(btVector3(v[3], v[4], v[5]));
    }
    for (int i = 0; i < mb.getNumLinks(); ++i) mb.setJointVelMultiDof(i, v.data() + 6 + mb.getLink(i).m_dofOffset);
    mb.clearForcesAndTorques();
    mb.forwardKinematics(scratch_q_, scratch_v_);
  }
  return true;
}

StepStatus BulletSimulator::StepOnce() {
  if (failed_ != StepStatus::kOk) return failed_;
  if (!tau_finite_) return failed_ = StepStatus::kNonFinite;
  if (model_.options.integrator == Integrator::kRK4) return StepRk4();
  ClearContacts();  // contacts are regenerated from the current state: no history
  world_->Collide(dt_);
  if (!UnconstrainedVelocities()) return failed_ = StepStatus::kDiverged;
  BeginRows();
  AddJointRows();
  AddContactRows();
  solver_.Solve(settings_.solver_iterations, settings_.solver_residual);
  world_->IntegratePositions(dt_);
  time_ += dt_;
  link_states_valid_ = false;
  failed_ = CheckState();
  return failed_;
}

namespace {

// Bullet's position coordinates of a multibody in stepPositionsMultiDof's layout: base
// world-to-base quaternion (x, y, z, w), base COM position, then each link's joint positions.
std::vector<double> RawPositions(const btMultiBody& mb) {
  const btQuaternion q = mb.getWorldToBaseRot();
  const btVector3 p = mb.getBasePos();
  std::vector<double> out = {q.x(), q.y(), q.z(), q.w(), p.x(), p.y(), p.z()};
  for (int i = 0; i < mb.getNumLinks(); ++i) {
    const btScalar* jp = mb.getJointPosMultiDof(i);
    out.insert(out.end(), jp, jp + mb.getLink(i).m_posVarCount);
  }
  return out;
}

void SetRawPositions(btMultiBody& mb, const std::vector<double>& pq) {
  mb.setWorldToBaseRot(btQuaternion(pq[0], pq[1], pq[2], pq[3]));
  mb.setBasePos(btVector3(pq[4], pq[5], pq[6]));
  const double* d = pq.data() + 7;
  for (int i = 0; i < mb.getNumLinks(); ++i) {
    mb.setJointPosMultiDof(i, d);
    d += mb.getLink(i).m_posVarCount;
  }
}

void SetVelocities(btMultiBody& mb, const VecX& v) {
  if (!mb.hasFixedBase()) {
    mb.setBaseOmega(btVector3(v[0], v[1], v[2]));
    mb.setBaseVel(btVector3(v[3], v[4], v[5]));
  }
  for (int i = 0; i < mb.getNumLinks(); ++i) mb.setJointVelMultiDof(i, v.data() + 6 + mb.getLink(i).m_dofOffset);
}

// q0 advanced by h * v on the configuration manifold (Bullet's exponential map for quaternions).
std::vector<double> Advance(btMultiBody& mb, const std::vector<double>& q0, double h, const VecX& v) {
  std::vector<double> q = q0;
  VecX velocity = v;
  mb.stepPositionsMultiDof(h, q.data(), velocity.data());
  return q;
}

}  // namespace

// Generalized acceleration of the smooth dynamics at the multibody's current state: gravity,
// the command and passive joint forces (damping explicit, as MuJoCo's RK4 does), through
// Featherstone's algorithm, then armature: a = a_M - K^-1 A a_M with K = M + A.
VecX BulletSimulator::SmoothAcceleration(Tree& tree) {
  btMultiBody& mb = *tree.mb;
  const int n = 6 + mb.getNumDofs();
  mb.clearForcesAndTorques();
  if (!mb.hasFixedBase()) mb.addBaseForce(Bt(gravity_) * mb.getBaseMass());
  for (int i = 0; i < mb.getNumLinks(); ++i) mb.addLinkForce(i, Bt(gravity_) * mb.getLinkMass(i));
  AddJointForces(tree);
  mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, scratch_r_, scratch_v_, scratch_m_, false, false, false);
  VecX a = Eigen::Map<const VecX>(&scratch_r_[mb.getNumDofs()], n);
  mb.clearForcesAndTorques();
  if (tree.armature.size() > 0 && tree.armature.maxCoeff() > 0.0) {
    if (!tree.inertia->Compute(mb, tree.armature)) return VecX::Constant(n, std::numeric_limits<double>::quiet_NaN());
    VecX g = VecX::Zero(n);
    g.tail(n - 6) = tree.armature.cwiseProduct(a.tail(n - 6));
    tree.inertia->SolveInPlace(g.data());
    a -= g;
  }
  return a;
}

// Classical RK4 for the smooth dynamics (the model asks for integrator="RK4"), then the
// constraint impulses (contacts, limits, joint friction) as one first-order step at the
// start configuration: v = v_rk4 + K^-1 J^T lambda, q advanced with the RK4 velocity average
// plus the impulses' velocity change.
StepStatus BulletSimulator::StepRk4() {
  const double h = dt_;
  ClearContacts();
  world_->Collide(h);
  std::vector<std::vector<double>> start_positions;
  std::vector<VecX> average_velocity;
  for (Tree& tree : trees_) {
    btMultiBody& mb = *tree.mb;
    const int n = 6 + mb.getNumDofs();
    const std::vector<double> q0 = RawPositions(mb);
    const VecX v0 = Eigen::Map<const VecX>(mb.getVelocityVector(), n);
    const VecX a1 = SmoothAcceleration(tree);
    const VecX v2 = v0 + 0.5 * h * a1;
    SetRawPositions(mb, Advance(mb, q0, 0.5 * h, v0));
    SetVelocities(mb, v2);
    const VecX a2 = SmoothAcceleration(tree);
    const VecX v3 = v0 + 0.5 * h * a2;
    SetRawPositions(mb, Advance(mb, q0, 0.5 * h, v2));
    SetVelocities(mb, v3);
    const VecX a3 = SmoothAcceleration(tree);
    const VecX v4 = v0 + h * a3;
    SetRawPositions(mb, Advance(mb, q0, h, v3));
    SetVelocities(mb, v4);
    const VecX a4 = SmoothAcceleration(tree);
    SetRawPositions(mb, q0);
    SetVelocities(mb, v0 + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4));
    average_velocity.push_back((v0 + 2.0 * v2 + 2.0 * v3 + v4) / 6.0);
    start_positions.push_back(q0);
    // Constraint responses at the start configuration: K = M + A (damping was explicit); the
    // link world frames the contact rows use follow it too.
    if (!tree.inertia->Compute(mb, tree.armature)) return failed_ = StepStatus::kDiverged;
    mb.forwardKinematics(scratch_q_, scratch_v_);
  }
  BeginRows();
  AddJointRows();
  AddContactRows();
  for (size_t t = 0; t < trees_.size(); ++t)
    trees_[t].velocity_before = Eigen::Map<const VecX>(trees_[t].mb->getVelocityVector(), trees_[t].velocity_before.size());
  solver_.Solve(settings_.solver_iterations, settings_.solver_residual);
  for (size_t t = 0; t < trees_.size(); ++t) {
    btMultiBody& mb = *trees_[t].mb;
    const int n = 6 + mb.getNumDofs();
    const VecX v_new = Eigen::Map<const VecX>(mb.getVelocityVector(), n);
    VecX position_velocity = average_velocity[t] + (v_new - trees_[t].velocity_before);
    mb.stepPositionsMultiDof(h, nullptr, position_velocity.data());
    mb.updateCollisionObjectWorldTransforms(scratch_q_, scratch_v_);
  }
  time_ += h;
  link_states_valid_ = false;
  failed_ = CheckState();
  return failed_;
}

// --- Constraint rows ------------------------------------------------------------------------

void BulletSimulator::AddJointRows() {
  const double h = dt_;
  for (Tree& tree : trees_) {
    btMultiBody& mb = *tree.mb;
    const int n = 6 + mb.getNumDofs();
    jac_a_.setZero(n);
    const btScalar* v = mb.getVelocityVector();
    // A row on dof `k` with Jacobian sign `s`.
    auto unit_row = [&](int k, double s, double* rel) {
      jac_a_[k] = s;
      const int row = solver_.AddRow(RowKind::kJoint, tree.solver_body, jac_a_.data(), nullptr, -1, nullptr, nullptr, rel);
      jac_a_[k] = 0.0;
      return row;
    };
    // A unilateral limit row: distance `gap` (>= 0 when inside the limit), Bullet's rhs.
    auto set_limit = [&](int row, double gap, double rel) {
      bullet::SolverRow& c = solver_.row(RowKind::kJoint, row);
      double velocity_error = -rel;
      double position_error = 0.0;
      if (gap > 0.0)
        velocity_error -= gap / h;  // speculative: may close the gap, not cross it
      else
        position_error = -gap * erp_ / h;
      c.rhs = (velocity_error + position_error) * c.diagonal_inverse;
      c.lower = 0.0;
      c.upper = 1e30;
    };
    for (const JointMap& jm : tree.joints) {
      const Joint& jnt = model_.joints[jm.joint];
      if (jnt.frictionloss > 0.0) {
        // Coulomb friction: drive the joint velocity to zero with at most frictionloss * h.
        for (int k = 0; k < jm.dof_count; ++k) {
          double rel = 0;
          const int row = unit_row(jm.dof + k, 1.0, &rel);
          if (row < 0) continue;
          bullet::SolverRow& c = solver_.row(RowKind::kJoint, row);
          c.rhs = -rel * c.diagonal_inverse;
          c.lower = -jnt.frictionloss * h;
          c.upper = jnt.frictionloss * h;
        }
      }
      if (!jnt.limited) continue;
      if (jm.type == JointType::kBall) {
        if (!(jnt.range[1] > 0.0)) continue;
        const btScalar* p = mb.getJointPosMultiDof(jm.link);
        const Vec3 xyz(p[0], p[1], p[2]);
        const double s = xyz.norm();
        if (s < 1e-12) continue;  // at the identity: far from any positive limit
        const double angle = 2.0 * std::atan2(s, std::abs(p[3]));
        const Vec3 axis = (p[3] >= 0 ? 1.0 : -1.0) * xyz / s;  // angle grows along +axis
        const double rate = axis.dot(Vec3(v[jm.dof], v[jm.dof + 1], v[jm.dof + 2]));
        const double gap = jnt.range[1] - angle;
        if (gap > kLimitMargin + h * std::max(0.0, rate)) continue;
        for (int k = 0; k < 3; ++k) jac_a_[jm.dof + k] = -axis[k];
        double rel = 0;
        const int row = solver_.AddRow(RowKind::kJoint, tree.solver_body, jac_a_.data(), nullptr, -1, nullptr, nullptr, &rel);
        for (int k = 0; k < 3; ++k) jac_a_[jm.dof + k] = 0.0;
        if (row >= 0) set_limit(row, gap, rel);
        continue;
      }
      const double q = mb.getJointPosMultiDof(jm.link)[0] + jnt.ref;
      const double rate = v[jm.dof];
      const double lower_gap = q - jnt.range[0];
      if (lower_gap < kLimitMargin + h * std::max(0.0, -rate)) {
        double rel = 0;
        const int row = unit_row(jm.dof, 1.0, &rel);
        if (row >= 0) set_limit(row, lower_gap, rel);
      }
      const double upper_gap = jnt.range[1] - q;
      if (upper_gap < kLimitMargin + h * std::max(0.0, rate)) {
        double rel = 0;
        const int row = unit_row(jm.dof, -1.0, &rel);
        if (row >= 0) set_limit(row, upper_gap, rel);
      }
    }
  }
}

bool BulletSimulator::PointAllowed(const btPersistentManifold* m, const btManifoldPoint& cp) const {
  if (cp.getDistance() > settings_.speculative_distance) return false;
  const int ga = GeomOfChild(InfoOf(m->getBody0()), cp.m_index0);
  const int gb = GeomOfChild(InfoOf(m->getBody1()), cp.m_index1);
  const int ta = ga >= 0 ? model_.geoms[ga].contype : 1, aa = ga >= 0 ? model_.geoms[ga].conaffinity : 1;
  const int tb = gb >= 0 ? model_.geoms[gb].contype : 1, ab = gb >= 0 ? model_.geoms[gb].conaffinity : 1;
  if (!((ta & ab) || (tb & aa))) return false;
  return ga < 0 || gb < 0 || !Excluded(excludes_, model_.geoms[ga].body, model_.geoms[gb].body);
}

ContactMaterial BulletSimulator::Combine(int geom_a, int geom_b) const {
  auto get = [&](int g, Vec3* friction, int* condim, int* priority) {
    if (g < 0) {  // the ground plane of SimulatorOptions: MuJoCo's default plane geom
      *friction = Vec3(options_.ground_friction, 0.005, 0.0001);
      *condim = 3;
      *priority = 0;
    } else {
      *friction = model_.geoms[g].friction;
      *condim = model_.geoms[g].condim;
      *priority = model_.geoms[g].priority;
    }
  };
  Vec3 fa, fb;
  int ca, cb, pa, pb;
  get(geom_a, &fa, &ca, &pa);
  get(geom_b, &fb, &cb, &pb);
  ContactMaterial m;
  if (pa != pb) {
    m.friction = pa > pb ? fa : fb;
    m.condim = pa > pb ? ca : cb;
  } else {
    m.friction = fa.cwiseMax(fb);
    m.condim = std::max(ca, cb);
  }
  return m;
}

void BulletSimulator::BeginRows() {
  solver_.BeginRows();
  ++row_epoch_;
}

// Built from the link world frames of the multibody's last forward kinematics (run by
// UnconstrainedVelocities, and by StepRk4 at the start configuration).
const LinkResponse& BulletSimulator::LinkResponseOf(Tree& tree, int link) {
  LinkResponse& r = tree.link_responses[link + 1];
  if (r.epoch == row_epoch_) return r;
  r.epoch = row_epoch_;
  const btMultiBody& mb = *tree.mb;
  r.com = link < 0 ? mb.getBasePos() : mb.getLink(link).m_cachedWorldTransform.getOrigin();
  r.jacobian.setZero();
  auto set_column = [&](int column, const btVector3& angular, const btVector3& linear) {
    r.jacobian.col(column) << angular.x(), angular.y(), angular.z(), linear.x(), linear.y(), linear.z();
  };
  if (!mb.hasFixedBase()) {  // base angular velocity, then base COM velocity (world)
    const btVector3 arm = r.com - mb.getBasePos();
    for (int i = 0; i < 3; ++i) {
      btVector3 axis(0, 0, 0);
      axis[i] = 1.0;
      set_column(i, axis, axis.cross(arm));
      set_column(3 + i, btVector3(0, 0, 0), axis);
    }
  }
  for (int j = link; j >= 0; j = mb.getParent(j)) {
    const btMultibodyLink& l = mb.getLink(j);
    const btMatrix3x3& rotation = l.m_cachedWorldTransform.getBasis();
    const btVector3 arm = r.com - l.m_cachedWorldTransform.getOrigin();
    for (int d = 0; d < l.m_dofCount; ++d) {
      const btVector3 angular = rotation * l.getAxisTop(d);
      set_column(6 + l.m_dofOffset + d, angular, rotation * l.getAxisBottom(d) + angular.cross(arm));
    }
  }
  r.response = r.jacobian.transpose();
  for (int c = 0; c < 6; ++c) tree.inertia->SolveInPlace(r.response.col(c).data());
  return r;
}

// One side of a contact row: the Jacobian of the velocity of `point` (on `link`) along
// (angular, linear), and its response.
void BulletSimulator::ContactRowSide(Tree& tree, int link, const btVector3& point, const btVector3& angular,
                                     const btVector3& linear, VecX* jac, VecX* response) {
  const LinkResponse& r = LinkResponseOf(tree, link);
  const btVector3 moment = angular + (point - r.com).cross(linear);
  Eigen::Matrix<double, 6, 1> w;
  w << moment.x(), moment.y(), moment.z(), linear.x(), linear.y(), linear.z();
  jac->noalias() = r.jacobian.transpose() * w;
  response->noalias() = r.response * w;
}

// One row for a contact direction: the velocity of A relative to B along (angular, linear),
// which point from B to A. A body that is welded to the world contributes nothing.
int BulletSimulator::AddContactRow(RowKind kind, btPersistentManifold* m, const btManifoldPoint& cp,
                                   const btVector3& angular, const btVector3& linear, double* rel) {
  const ColliderInfo& ia = InfoOf(m->getBody0());
  const ColliderInfo& ib = InfoOf(m->getBody1());
  const bool has_a = ia.tree >= 0, has_b = ib.tree >= 0;
  if (has_a)
    ContactRowSide(trees_[ia.tree], static_cast<const btMultiBodyLinkCollider*>(m->getBody0())->m_link,
                   cp.getPositionWorldOnA(), angular, linear, &jac_a_, &response_a_);
  if (has_b)
    ContactRowSide(trees_[ib.tree], static_cast<const btMultiBodyLinkCollider*>(m->getBody1())->m_link,
                   cp.getPositionWorldOnB(), -angular, -linear, &jac_b_, &response_b_);
  if (has_a && has_b && ia.tree == ib.tree) {  // self-contact: one Jacobian on one multibody
    jac_a_ += jac_b_;
    response_a_ += response_b_;
    return solver_.AddRow(kind, trees_[ia.tree].solver_body, jac_a_.data(), response_a_.data(), -1, nullptr, nullptr, rel);
  }
  if (has_a)
    return solver_.AddRow(kind, trees_[ia.tree].solver_body, jac_a_.data(), response_a_.data(),
                          has_b ? trees_[ib.tree].solver_body : -1, has_b ? jac_b_.data() : nullptr,
                          has_b ? response_b_.data() : nullptr, rel);
  if (has_b)
    return solver_.AddRow(kind, trees_[ib.tree].solver_body, jac_b_.data(), response_b_.data(), -1, nullptr, nullptr, rel);
  return -1;
}

void BulletSimulator::AddContact(btPersistentManifold* m, btManifoldPoint& cp) {
  const double h = dt_;
  const int ga = GeomOfChild(InfoOf(m->getBody0()), cp.m_index0);
  const int gb = GeomOfChild(InfoOf(m->getBody1()), cp.m_index1);
  const ContactMaterial mat = Combine(ga, gb);
  const btVector3 n = cp.m_normalWorldOnB;
  const btVector3 zero(0, 0, 0);
  cp.m_combinedFriction = mat.condim >= 3 ? mat.friction[0] : 0.0;
  cp.m_combinedRestitution = 0.0;

  double rel = 0;
  const int normal = AddContactRow(RowKind::kNormal, m, cp, zero, n, &rel);
  if (normal < 0) return;
  {
    bullet::SolverRow& c = solver_.row(RowKind::kNormal, normal);
    const double distance = cp.getDistance();
    double velocity_error = -rel;
    double position_error = 0.0;
    if (distance > 0.0)
      velocity_error -= distance / h;
    else
      position_error = -distance * erp_ / h;
    c.rhs = (velocity_error + position_error) * c.diagonal_inverse;
    c.lower = 0.0;
    c.upper = 1e10;
    c.point = &cp;
    c.friction = cp.m_combinedFriction;
  }
  // Sliding friction: two tangent rows, solved as a pair inside the circular cone.
  btVector3 t1, t2;
  btPlaneSpace1(n, t1, t2);
  cp.m_lateralFrictionDir1 = t1;
  cp.m_lateralFrictionDir2 = t2;
  for (const btVector3& t : {t1, t2}) {
    int row = -1;
    if (cp.m_combinedFriction > 0.0) row = AddContactRow(RowKind::kFriction, m, cp, zero, t, &rel);
    if (row < 0) {
      row = solver_.AddEmptyRow(RowKind::kFriction);
    } else {
      bullet::SolverRow& c = solver_.row(RowKind::kFriction, row);
      c.rhs = -rel * c.diagonal_inverse;
      c.friction = cp.m_combinedFriction;
    }
    solver_.row(RowKind::kFriction, row).normal = normal;
  }
  // Torsional friction (condim 4 and 6) and rolling friction (condim 6), as angular rows.
  if (mat.condim >= 4 && mat.friction[1] > 0.0) {
    const int row = AddContactRow(RowKind::kSpinning, m, cp, n, zero, &rel);
    if (row >= 0) {
      bullet::SolverRow& c = solver_.row(RowKind::kSpinning, row);
      c.rhs = -rel * c.diagonal_inverse;
      c.friction = mat.friction[1];
      c.normal = normal;
    }
  }
  if (mat.condim >= 6 && mat.friction[2] > 0.0) {
    for (const btVector3& t : {t1, t2}) {
      int row = AddContactRow(RowKind::kRolling, m, cp, t, zero, &rel);
      if (row < 0) {
        row = solver_.AddEmptyRow(RowKind::kRolling);
      } else {
        bullet::SolverRow& c = solver_.row(RowKind::kRolling, row);
        c.rhs = -rel * c.diagonal_inverse;
        c.friction = mat.friction[2];
      }
      solver_.row(RowKind::kRolling, row).normal = normal;
    }
  }
}

void BulletSimulator::AddContactRows() {
  manifolds_.clear();
  for (int i = 0; i < dispatcher_->getNumManifolds(); ++i) {
    btPersistentManifold* m = dispatcher_->getManifoldByIndexInternal(i);
    for (int j = m->getNumContacts() - 1; j >= 0; --j)
      if (!PointAllowed(m, m->getContactPoint(j))) m->removeContactPoint(j);
    if (m->getNumContacts() > 0) manifolds_.push_back(m);
  }
  // The dispatcher's manifold order depends on the history of pair creation; the solver's
  // result depends on row order. Sort by the colliders and compound children involved.
  auto key = [](const btPersistentManifold* m) {
    const btManifoldPoint& cp = m->getContactPoint(0);
    return std::make_tuple(InfoOf(m->getBody0()).id, InfoOf(m->getBody1()).id, cp.m_index0, cp.m_index1);
  };
  std::stable_sort(manifolds_.begin(), manifolds_.end(),
                   [&](const btPersistentManifold* x, const btPersistentManifold* y) { return key(x) < key(y); });
  for (btPersistentManifold* m : manifolds_)
    for (int j = 0; j < m->getNumContacts(); ++j) AddContact(m, m->getContactPoint(j));
}

}  // namespace

std::unique_ptr<Simulator> MakeBulletSimulator(const RobotModel& model, const SimulatorOptions& options,
                                               const BulletSettings& settings) {
  return std::make_unique<BulletSimulator>(model, options, settings);
}

}  // namespace rfb::sim
