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
// (A hull's candidates are the vertices within reach found by walking its graph from the
// support vertex.) Points are reported when their signed distance is below
// `speculative_distance` (positive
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

// Convex shapes of our own (Bullet's CUSTOM_CONVEX_SHAPE_TYPE), for GJK/EPA through their
// support function and for the plane contacts below.
class CustomConvexShape : public btConvexInternalShape {
 public:
  enum class Kind { kEllipsoid, kHull };
  explicit CustomConvexShape(Kind kind) : kind_(kind) { m_shapeType = CUSTOM_CONVEX_SHAPE_TYPE; }
  Kind kind() const { return kind_; }
  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* dirs, btVector3* out, int n) const override;

 private:
  Kind kind_;
};

// An exact ellipsoid (radii along the local axes): support point R^2 d / |R d| of the core
// shrunk by the collision margin, plus the margin.
class EllipsoidShape : public CustomConvexShape {
 public:
  BT_DECLARE_ALIGNED_ALLOCATOR();
  EllipsoidShape(const btVector3& radii, btScalar margin);

  const btVector3& radii() const { return radii_; }

  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& dir) const override;
  void getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const override;
  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override;
  const char* getName() const override { return "RfbEllipsoid"; }

 private:
  btVector3 radii_;  // full radii (core + margin)
  btVector3 core_;   // radii minus the margin
};

// The convex hull of a mesh (MuJoCo collides with the hull of a mesh), with a support function
// that climbs the hull's vertex graph instead of scanning every vertex: the G1's link hulls have
// up to 5000 vertices. The climb starts from the best of 26 precomputed extreme vertices (along
// the axes, face and space diagonals of a cube) and moves to the best neighbour while that
// improves (ties to the lower index), so the result is a global maximum (the hull is convex) and
// depends on nothing but the direction.
class HullShape : public CustomConvexShape {
 public:
  BT_DECLARE_ALIGNED_ALLOCATOR();
  // Builds the hull of `points`; throws std::invalid_argument when it has no volume.
  HullShape(const std::vector<btVector3>& points, btScalar margin);

  int vertex_count() const { return static_cast<int>(vertices_.size()); }
  const btVector3& vertex(int i) const { return vertices_[i]; }
  // Index of a vertex maximising dir . v.
  int SupportIndex(const btVector3& dir) const;
  // Neighbours of vertex i in the hull's edge graph.
  const int* neighbours_begin(int i) const { return adjacency_.data() + offsets_[i]; }
  const int* neighbours_end(int i) const { return adjacency_.data() + offsets_[i + 1]; }

  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& dir) const override;
  void getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const override;
  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override;
  const char* getName() const override { return "RfbHull"; }

 private:
  btAlignedObjectArray<btVector3> vertices_;
  std::vector<int> offsets_, adjacency_;  // CSR adjacency
  std::vector<int> seeds_;                // extreme vertices along 26 directions
  btVector3 aabb_min_, aabb_max_;         // local, without margin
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

// Registers the algorithm for {sphere, capsule, box, cylinder, convex hull, custom convex} x plane
// (both orders) on `dispatcher`. The returned functions must outlive the dispatcher's use.
std::vector<std::unique_ptr<btCollisionAlgorithmCreateFunc>> RegisterPlaneContacts(btCollisionDispatcher* dispatcher,
                                                                                   btScalar speculative_distance);

// Size the dispatcher's algorithm pool must allow (btDefaultCollisionConstructionInfo).
int PlaneContactAlgorithmSize();

}  // namespace rfb::sim::bullet
