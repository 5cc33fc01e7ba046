// Contacts between primitive shapes and planes, generated from scratch every step.
//
// Bullet's stock convex-plane algorithm adds one point per step and relies on the persistent
// manifold to accumulate a support polygon over several steps. That makes the contact set (and
// so the dynamics) depend on history, which breaks bit-identical save/restore, and it is slow to
// build a stable support for the G1's 1 cm foot capsules. This algorithm returns the full set in
// one call, like MuJoCo's primitive-plane colliders:
//   sphere: 1 point; capsule: both end caps (2); box: the up to 4 deepest corners; cylinder: the
//   lowest rim points of both discs plus two more on each disc 120 degrees away, up to 4 deepest;
//   ellipsoid: its support point (1); convex hull: the deepest vertex and up to 3 more spread out.
// Points are reported when their signed distance is below `speculative_distance` (positive
// distances become speculative contacts in the solver: they only stop an approach).
#pragma once

#include <BulletCollision/CollisionDispatch/btActivatingCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCollisionCreateFunc.h>
#include <BulletCollision/CollisionShapes/btConvexInternalShape.h>

#include <memory>
#include <vector>

class btCollisionDispatcher;
class btPersistentManifold;

namespace rfb::sim::bullet {

// An exact ellipsoid (radii along the local axes) for GJK/EPA: support point R^2 d / |R d| of the
// core shrunk by the collision margin, plus the margin.
class EllipsoidShape : public btConvexInternalShape {
 public:
  BT_DECLARE_ALIGNED_ALLOCATOR();
  EllipsoidShape(const btVector3& radii, btScalar margin);

  const btVector3& radii() const { return radii_; }

  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& dir) const override;
  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* dirs, btVector3* out, int n) const override;
  void getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const override;
  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override;
  const char* getName() const override { return "RfbEllipsoid"; }

 private:
  btVector3 radii_;  // full radii (core + margin)
  btVector3 core_;   // radii minus the margin
};

class PrimitivePlaneAlgorithm : public btActivatingCollisionAlgorithm {
 public:
  PrimitivePlaneAlgorithm(btPersistentManifold* manifold, const btCollisionAlgorithmConstructionInfo& ci,
                          const btCollisionObjectWrapper* body0, const btCollisionObjectWrapper* body1, bool swapped,
                          btScalar speculative_distance);
  ~PrimitivePlaneAlgorithm() override;

  void processCollision(const btCollisionObjectWrapper* body0, const btCollisionObjectWrapper* body1,
                        const btDispatcherInfo& info, btManifoldResult* result) override;
  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&, btManifoldResult*) override {
    return 1.0;
  }
  void getAllContactManifolds(btManifoldArray& manifolds) override;

  struct CreateFunc : public btCollisionAlgorithmCreateFunc {
    explicit CreateFunc(bool swapped, btScalar speculative_distance) : speculative_distance_(speculative_distance) {
      m_swapped = swapped;
    }
    btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci,
                                                   const btCollisionObjectWrapper* body0,
                                                   const btCollisionObjectWrapper* body1) override;
    btScalar speculative_distance_;
  };

 private:
  btPersistentManifold* manifold_ = nullptr;
  bool owns_manifold_ = false;
  bool swapped_ = false;  // body0 is the plane
  btScalar speculative_distance_;
};

// Registers the algorithm for {sphere, capsule, box, cylinder, convex hull, ellipsoid} x plane
// (both orders) on `dispatcher`. The returned functions must outlive the dispatcher's use.
std::vector<std::unique_ptr<btCollisionAlgorithmCreateFunc>> RegisterPlaneContacts(btCollisionDispatcher* dispatcher,
                                                                                   btScalar speculative_distance);

// Size the dispatcher's algorithm pool must allow (btDefaultCollisionConstructionInfo).
int PlaneContactAlgorithmSize();

}  // namespace rfb::sim::bullet
