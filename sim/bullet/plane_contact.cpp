#include "sim/bullet/plane_contact.h"

#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <LinearMath/btConvexHullComputer.h>

#include <algorithm>
#include <cmath>
#include <new>
#include <stdexcept>

namespace rfb::sim::bullet {

// ---------------------------------------------------------------------------------------------
// Custom convex shapes

void CustomConvexShape::batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* dirs, btVector3* out,
                                                                          int n) const {
  for (int i = 0; i < n; ++i) out[i] = localGetSupportingVertexWithoutMargin(dirs[i]);
}

EllipsoidShape::EllipsoidShape(const btVector3& radii, btScalar margin)
    : CustomConvexShape(Kind::kEllipsoid), radii_(radii) {
  const btScalar m = std::min(margin, btScalar(0.5) * radii[radii.minAxis()]);
  setMargin(m);
  core_ = radii_ - btVector3(m, m, m);
}

btVector3 EllipsoidShape::localGetSupportingVertexWithoutMargin(const btVector3& dir) const {
  const btVector3 scaled = dir * core_;  // R d
  const btScalar len = scaled.length();
  if (len < SIMD_EPSILON) return btVector3(core_.x(), 0, 0);
  return scaled * core_ / len;  // R^2 d / |R d|
}

void EllipsoidShape::getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const {
  const btMatrix3x3& r = t.getBasis();
  btVector3 half;
  for (int k = 0; k < 3; ++k) half[k] = (r.getRow(k) * radii_).length();
  aabb_min = t.getOrigin() - half;
  aabb_max = t.getOrigin() + half;
}

void EllipsoidShape::calculateLocalInertia(btScalar mass, btVector3& inertia) const {
  const btVector3 r2 = radii_ * radii_;
  inertia = btVector3(r2.y() + r2.z(), r2.x() + r2.z(), r2.x() + r2.y()) * (mass / 5);
}

HullShape::HullShape(const std::vector<btVector3>& points, btScalar margin) : CustomConvexShape(Kind::kHull) {
  std::vector<double> coords;
  coords.reserve(points.size() * 3);
  for (const btVector3& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  btConvexHullComputer hull;
  hull.compute(coords.data(), 3 * static_cast<int>(sizeof(double)), static_cast<int>(points.size()), 0.0, 0.0);
  if (hull.vertices.size() < 4 || hull.faces.size() < 4) throw std::invalid_argument("the mesh's convex hull has no volume");
  const int n = hull.vertices.size();
  vertices_.resize(n);
  for (int i = 0; i < n; ++i) vertices_[i] = hull.vertices[i];
  std::vector<std::vector<int>> adjacency(n);
  for (int e = 0; e < hull.edges.size(); ++e)
    adjacency[hull.edges[e].getSourceVertex()].push_back(hull.edges[e].getTargetVertex());
  offsets_.assign(1, 0);
  for (std::vector<int>& a : adjacency) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
    adjacency_.insert(adjacency_.end(), a.begin(), a.end());
    offsets_.push_back(static_cast<int>(adjacency_.size()));
  }
  aabb_min_ = aabb_max_ = vertices_[0];
  for (int i = 1; i < n; ++i) {
    aabb_min_.setMin(vertices_[i]);
    aabb_max_.setMax(vertices_[i]);
  }
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z) {
        if (x == 0 && y == 0 && z == 0) continue;
        const btVector3 dir(x, y, z);
        int best = 0;
        for (int i = 1; i < n; ++i)
          if (dir.dot(vertices_[i]) > dir.dot(vertices_[best])) best = i;
        seeds_.push_back(best);
      }
  setMargin(margin);
}

int HullShape::SupportIndex(const btVector3& dir) const {
  int best = seeds_[0];
  btScalar best_dot = dir.dot(vertices_[best]);
  for (size_t s = 1; s < seeds_.size(); ++s) {
    const btScalar d = dir.dot(vertices_[seeds_[s]]);
    if (d > best_dot || (d == best_dot && seeds_[s] < best)) best = seeds_[s], best_dot = d;
  }
  for (;;) {
    int next = best;
    btScalar next_dot = best_dot;
    for (const int* it = neighbours_begin(best); it != neighbours_end(best); ++it) {
      const btScalar d = dir.dot(vertices_[*it]);
      if (d > next_dot) next = *it, next_dot = d;
    }
    if (next == best) return best;
    best = next;
    best_dot = next_dot;
  }
}

btVector3 HullShape::localGetSupportingVertexWithoutMargin(const btVector3& dir) const {
  return vertices_[SupportIndex(dir)];
}

void HullShape::getAabb(const btTransform& t, btVector3& aabb_min, btVector3& aabb_max) const {
  const btVector3 center = t * (btScalar(0.5) * (aabb_max_ + aabb_min_));
  const btVector3 half = btScalar(0.5) * (aabb_max_ - aabb_min_) + btVector3(getMargin(), getMargin(), getMargin());
  const btMatrix3x3 abs_basis = t.getBasis().absolute();
  const btVector3 extent(abs_basis[0].dot(half), abs_basis[1].dot(half), abs_basis[2].dot(half));
  aabb_min = center - extent;
  aabb_max = center + extent;
}

void HullShape::calculateLocalInertia(btScalar mass, btVector3& inertia) const {
  const btVector3 s = aabb_max_ - aabb_min_;  // box approximation; masses come from the model
  inertia = btVector3(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(), s.x() * s.x() + s.y() * s.y()) *
            (mass / 12);
}

// ---------------------------------------------------------------------------------------------
// PrimitivePlaneAlgorithm

namespace {

struct Candidate {
  btVector3 point;  // on the convex surface, world
  btScalar distance;
};

// Tangential area of triangle (a, b, c) seen along the plane normal.
btScalar TriangleArea(const btVector3& a, const btVector3& b, const btVector3& c, const btVector3& n) {
  return btFabs((b - a).cross(c - a).dot(n));
}

// Keeps at most 4 points: the deepest, then the ones that spread the support polygon most.
void KeepSupport(std::vector<Candidate>& c, const btVector3& n) {
  if (c.size() <= 4) return;
  std::vector<Candidate> kept;
  auto take = [&](size_t i) {
    kept.push_back(c[i]);
    c.erase(c.begin() + static_cast<long>(i));
  };
  size_t best = 0;
  for (size_t i = 1; i < c.size(); ++i)
    if (c[i].distance < c[best].distance) best = i;
  take(best);
  auto tangential = [&](const btVector3& v) { return v - n * v.dot(n); };
  best = 0;
  btScalar best_value = -1;
  for (size_t i = 0; i < c.size(); ++i) {
    const btScalar d = tangential(c[i].point - kept[0].point).length2();
    if (d > best_value) best_value = d, best = i;
  }
  take(best);
  best = 0;
  best_value = -1;
  for (size_t i = 0; i < c.size(); ++i) {
    const btScalar a = TriangleArea(kept[0].point, kept[1].point, c[i].point, n);
    if (a > best_value) best_value = a, best = i;
  }
  take(best);
  best = 0;
  best_value = -1;
  for (size_t i = 0; i < c.size(); ++i) {
    const btVector3& p = c[i].point;
    const btScalar a = TriangleArea(kept[0].point, kept[1].point, p, n) + TriangleArea(kept[1].point, kept[2].point, p, n) +
                       TriangleArea(kept[2].point, kept[0].point, p, n);
    if (a > best_value) best_value = a, best = i;
  }
  take(best);
  c = std::move(kept);
}

// A point on the rim of a disc (centre c, axis a, radius r) at `angle` from reference `u`.
btVector3 RimPoint(const btVector3& c, const btVector3& u, const btVector3& w, btScalar r, btScalar angle) {
  return c + (u * btCos(angle) + w * btSin(angle)) * r;
}

}  // namespace

PrimitivePlaneAlgorithm::PrimitivePlaneAlgorithm(btPersistentManifold* manifold,
                                                 const btCollisionAlgorithmConstructionInfo& ci,
                                                 const btCollisionObjectWrapper* body0,
                                                 const btCollisionObjectWrapper* body1, bool swapped,
                                                 btScalar speculative_distance)
    : btActivatingCollisionAlgorithm(ci, body0, body1),
      manifold_(manifold),
      swapped_(swapped),
      speculative_distance_(speculative_distance) {
  const btCollisionObjectWrapper* convex = swapped ? body1 : body0;
  const btCollisionObjectWrapper* plane = swapped ? body0 : body1;
  if (!manifold_ && m_dispatcher->needsCollision(convex->getCollisionObject(), plane->getCollisionObject())) {
    manifold_ = m_dispatcher->getNewManifold(convex->getCollisionObject(), plane->getCollisionObject());
    manifold_->setContactBreakingThreshold(speculative_distance_);
    owns_manifold_ = true;
  }
}

PrimitivePlaneAlgorithm::~PrimitivePlaneAlgorithm() {
  if (owns_manifold_ && manifold_) m_dispatcher->releaseManifold(manifold_);
}

void PrimitivePlaneAlgorithm::getAllContactManifolds(btManifoldArray& manifolds) {
  if (manifold_ && owns_manifold_) manifolds.push_back(manifold_);
}

void PrimitivePlaneAlgorithm::processCollision(const btCollisionObjectWrapper* body0,
                                               const btCollisionObjectWrapper* body1, const btDispatcherInfo&,
                                               btManifoldResult* result) {
  if (!manifold_) return;
  const btCollisionObjectWrapper* convex = swapped_ ? body1 : body0;
  const btCollisionObjectWrapper* plane = swapped_ ? body0 : body1;
  const auto* plane_shape = static_cast<const btStaticPlaneShape*>(plane->getCollisionShape());
  const btTransform& plane_tr = plane->getWorldTransform();
  const btVector3 n = plane_tr.getBasis() * plane_shape->getPlaneNormal();
  const btScalar d0 = n.dot(plane_tr * (plane_shape->getPlaneNormal() * plane_shape->getPlaneConstant()));
  const btScalar threshold = speculative_distance_;

  const btCollisionShape* shape = convex->getCollisionShape();
  const btTransform& tr = convex->getWorldTransform();
  {  // cheap rejection with the shape's bounding sphere
    btVector3 center;
    btScalar radius;
    shape->getBoundingSphere(center, radius);
    if (n.dot(tr * center) - d0 - radius > threshold) return;
  }
  auto distance = [&](const btVector3& p) { return n.dot(p) - d0; };
  std::vector<Candidate> candidates;
  auto consider = [&](const btVector3& p) {
    const btScalar d = distance(p);
    if (d < threshold) candidates.push_back({p, d});
  };

  switch (shape->getShapeType()) {
    case SPHERE_SHAPE_PROXYTYPE: {
      const btScalar r = static_cast<const btSphereShape*>(shape)->getRadius();
      consider(tr.getOrigin() - n * r);
      break;
    }
    case CAPSULE_SHAPE_PROXYTYPE: {
      const auto* capsule = static_cast<const btCapsuleShape*>(shape);
      const btVector3 axis = tr.getBasis().getColumn(capsule->getUpAxis());
      const btScalar h = capsule->getHalfHeight();
      const btScalar r = capsule->getRadius();
      consider(tr.getOrigin() + axis * h - n * r);
      consider(tr.getOrigin() - axis * h - n * r);
      break;
    }
    case BOX_SHAPE_PROXYTYPE: {
      const btVector3 half = static_cast<const btBoxShape*>(shape)->getHalfExtentsWithMargin();
      for (int i = 0; i < 8; ++i) {
        const btVector3 local((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                              (i & 4) ? half.z() : -half.z());
        consider(tr * local);
      }
      KeepSupport(candidates, n);
      break;
    }
    case CYLINDER_SHAPE_PROXYTYPE: {
      const auto* cylinder = static_cast<const btCylinderShape*>(shape);
      const int up = cylinder->getUpAxis();
      const btVector3 half = cylinder->getHalfExtentsWithMargin();
      const btScalar h = half[up];
      const btScalar r = half[(up + 1) % 3];
      const btVector3 axis = tr.getBasis().getColumn(up);
      // Reference direction on the discs: the steepest descent in the disc plane.
      btVector3 u = -(n - axis * n.dot(axis));
      if (u.length2() < btScalar(1e-12)) u = tr.getBasis().getColumn((up + 1) % 3);
      u.normalize();
      const btVector3 w = axis.cross(u);
      for (int side = -1; side <= 1; side += 2) {
        const btVector3 c = tr.getOrigin() + axis * (h * side);
        for (int k = 0; k < 3; ++k) consider(RimPoint(c, u, w, r, k * btScalar(2 * SIMD_PI / 3)));
      }
      KeepSupport(candidates, n);
      break;
    }
    case CONVEX_HULL_SHAPE_PROXYTYPE: {
      const auto* hull = static_cast<const btConvexHullShape*>(shape);
      for (int i = 0; i < hull->getNumPoints(); ++i) consider(tr * hull->getScaledPoint(i));
      KeepSupport(candidates, n);
      break;
    }
    case CUSTOM_CONVEX_SHAPE_TYPE: {
      const btVector3 dir = tr.getBasis().transpose() * (-n);  // deepest direction, local
      const auto* custom = static_cast<const CustomConvexShape*>(shape);
      if (custom->kind() == CustomConvexShape::Kind::kEllipsoid) {
        const btVector3 r = static_cast<const EllipsoidShape*>(shape)->radii();
        const btVector3 scaled = dir * r;
        const btScalar len = scaled.length();
        if (len > SIMD_EPSILON) consider(tr * (scaled * r / len));
      } else {
        // The deepest vertex, then every vertex within reach connected to it through vertices
        // within reach (a flat face on the ground is walked, the rest of the hull is not).
        const auto* hull = static_cast<const HullShape*>(shape);
        std::vector<int> stack{hull->SupportIndex(dir)};
        std::vector<int> seen = stack;
        while (!stack.empty()) {
          const int v = stack.back();
          stack.pop_back();
          const btVector3 p = tr * hull->vertex(v);
          if (distance(p) >= threshold) continue;
          candidates.push_back({p, distance(p)});
          for (const int* it = hull->neighbours_begin(v); it != hull->neighbours_end(v); ++it)
            if (std::find(seen.begin(), seen.end(), *it) == seen.end()) {
              seen.push_back(*it);
              stack.push_back(*it);
            }
        }
        std::sort(candidates.begin(), candidates.end(),  // a fixed order, whatever the walk
                  [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
        KeepSupport(candidates, n);
      }
      break;
    }
    default:
      return;
  }

  result->setPersistentManifold(manifold_);
  const bool plane_is_b = manifold_->getBody1() == plane->getCollisionObject();
  for (const Candidate& c : candidates) {
    if (plane_is_b)
      result->addContactPoint(n, c.point - n * c.distance, c.distance);
    else
      result->addContactPoint(-n, c.point, c.distance);
  }
}

btCollisionAlgorithm* PrimitivePlaneAlgorithm::CreateFunc::CreateCollisionAlgorithm(
    btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* body0,
    const btCollisionObjectWrapper* body1) {
  void* mem = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(PrimitivePlaneAlgorithm));
  return new (mem) PrimitivePlaneAlgorithm(ci.m_manifold, ci, body0, body1, m_swapped, speculative_distance_);
}

int PlaneContactAlgorithmSize() { return static_cast<int>(sizeof(PrimitivePlaneAlgorithm)); }

std::vector<std::unique_ptr<btCollisionAlgorithmCreateFunc>> RegisterPlaneContacts(btCollisionDispatcher* dispatcher,
                                                                                   btScalar speculative_distance) {
  std::vector<std::unique_ptr<btCollisionAlgorithmCreateFunc>> funcs;
  funcs.push_back(std::make_unique<PrimitivePlaneAlgorithm::CreateFunc>(false, speculative_distance));
  funcs.push_back(std::make_unique<PrimitivePlaneAlgorithm::CreateFunc>(true, speculative_distance));
  const int types[] = {SPHERE_SHAPE_PROXYTYPE, CAPSULE_SHAPE_PROXYTYPE, BOX_SHAPE_PROXYTYPE,
                       CYLINDER_SHAPE_PROXYTYPE, CONVEX_HULL_SHAPE_PROXYTYPE, CUSTOM_CONVEX_SHAPE_TYPE};
  for (int type : types) {
    dispatcher->registerCollisionCreateFunc(type, STATIC_PLANE_PROXYTYPE, funcs[0].get());
    dispatcher->registerCollisionCreateFunc(STATIC_PLANE_PROXYTYPE, type, funcs[1].get());
  }
  return funcs;
}

}  // namespace rfb::sim::bullet
