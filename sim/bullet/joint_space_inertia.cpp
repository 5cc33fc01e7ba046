#include "sim/bullet/joint_space_inertia.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace rfb::sim::bullet {
namespace {

// At most 3 dofs per Bullet link (spherical, planar): fixed-capacity blocks, no allocation.
using LinkBlock = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 3>;

Eigen::Matrix3d ToEigen(const btMatrix3x3& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m[r][c];
  return out;
}

Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// Spatial inertia at the COM on principal axes, (angular, linear) ordering.
Mat6 LinkInertia(double mass, const btVector3& moments) {
  Mat6 out = Mat6::Zero();
  out.diagonal() << moments.x(), moments.y(), moments.z(), mass, mass, mass;
  return out;
}

using Vec6 = Eigen::Matrix<double, 6, 1>;

// Spatial cross products (angular; linear): v x m for motion vectors, v x* f for forces.
Vec6 CrossMotion(const Vec6& v, const Vec6& m) {
  Vec6 out;
  out.head<3>() = v.head<3>().cross(m.head<3>());
  out.tail<3>() = v.head<3>().cross(m.tail<3>()) + v.tail<3>().cross(m.head<3>());
  return out;
}

Vec6 CrossForce(const Vec6& v, const Vec6& f) {
  Vec6 out;
  out.head<3>() = v.head<3>().cross(f.head<3>()) + v.tail<3>().cross(f.tail<3>());
  out.tail<3>() = v.head<3>().cross(f.tail<3>());
  return out;
}

// Motion subspace of link i: one column per dof, (angular; linear) in the link frame.
LinkBlock Subspace(const btMultibodyLink& link) {
  LinkBlock s(6, link.m_dofCount);
  for (int d = 0; d < link.m_dofCount; ++d) {
    s.col(d).head<3>() = ToEigen(link.getAxisTop(d));
    s.col(d).tail<3>() = ToEigen(link.getAxisBottom(d));
  }
  return s;
}

}  // namespace

JointSpaceInertia::JointSpaceInertia(const btMultiBody& mb)
    : n_(6 + mb.getNumDofs()),
      nlinks_(mb.getNumLinks()),
      first_dof_(mb.hasFixedBase() ? 6 : 0),
      depth_(n_, 0),
      row_start_(n_ + 1, 0),
      diagonal_(n_, 0.0),
      composite_(nlinks_ + 1),
      to_child_(nlinks_),
      velocity_(nlinks_ + 1),
      bias_acceleration_(nlinks_ + 1),
      force_(nlinks_ + 1),
      world_to_link_(nlinks_ + 1) {
  // Parent dof of every dof (-1 at the root), then each dof's ancestor list.
  std::vector<int> parent(n_, -1);
  for (int k = first_dof_ + 1; k < 6; ++k) parent[k] = k - 1;
  std::vector<int> last_dof(nlinks_, -1);  // last dof of each link or of its nearest ancestor with dofs
  for (int i = 0; i < nlinks_; ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    const int p = mb.getParent(i);
    const int inboard = p >= 0 ? last_dof[p] : (first_dof_ == 0 ? 5 : -1);
    const int first = 6 + link.m_dofOffset;
    for (int d = 0; d < link.m_dofCount; ++d) parent[first + d] = d == 0 ? inboard : first + d - 1;
    last_dof[i] = link.m_dofCount > 0 ? first + link.m_dofCount - 1 : inboard;
  }
  run_start_.assign(n_ + 1, 0);
  for (int k = first_dof_; k < n_; ++k) {
    row_start_[k] = static_cast<int>(ancestors_.size());
    for (int a = parent[k]; a >= 0; a = parent[a]) ancestors_.push_back(a);
    std::reverse(ancestors_.begin() + row_start_[k], ancestors_.end());
    depth_[k] = static_cast<int>(ancestors_.size()) - row_start_[k];
    run_start_[k] = static_cast<int>(runs_.size());
    for (int m = 0; m < depth_[k]; ++m) {
      const int a = ancestors_[row_start_[k] + m];
      if (runs_.size() > static_cast<size_t>(run_start_[k]) && runs_.back().first + runs_.back().count == a)
        ++runs_.back().count;
      else
        runs_.push_back({a, 1, m});
    }
  }
  row_start_[n_] = static_cast<int>(ancestors_.size());
  run_start_[n_] = static_cast<int>(runs_.size());
  lower_.assign(ancestors_.size(), 0.0);
}

bool JointSpaceInertia::Compute(const btMultiBody& mb, const VecX& extra_diagonal) {
  const bool floating = first_dof_ == 0;
  composite_[0] = LinkInertia(mb.getBaseMass(), mb.getBaseInertia());
  for (int i = 0; i < nlinks_; ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    composite_[i + 1] = LinkInertia(link.m_mass, link.m_inertiaLocal);
    // v_child = E v_parent - r x (E w_parent): r is parent COM -> this COM in this frame.
    const Eigen::Matrix3d e = ToEigen(btMatrix3x3(link.m_cachedRotParentToThis));
    Mat6& x = to_child_[i];
    x.setZero();
    x.topLeftCorner<3, 3>() = e;
    x.bottomRightCorner<3, 3>() = e;
    x.bottomLeftCorner<3, 3>() = -Skew(ToEigen(link.m_cachedRVector)) * e;
  }
  // Composite inertias, leaves first (Bullet orders parents before children).
  for (int i = nlinks_ - 1; i >= 0; --i)
    composite_[mb.getParent(i) + 1] += to_child_[i].transpose() * composite_[i + 1] * to_child_[i];

  // K's entries on the tree's (dof, ancestor) pairs: every one is written below.
  const Eigen::Matrix3d base_rot = ToEigen(btMatrix3x3(mb.getWorldToBaseRot()));  // world -> base
  for (int i = 0; i < nlinks_; ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    const int k = link.m_dofCount;
    if (k == 0) continue;
    const LinkBlock s = Subspace(link);
    const int col = 6 + link.m_dofOffset;
    LinkBlock force = composite_[i + 1] * s;
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> own = s.transpose() * force;
    for (int a = 0; a < k; ++a) {
      diagonal_[col + a] = own(a, a) + extra_diagonal[col - 6 + a];
      for (int b = 0; b < a; ++b) lower_[Entry(col + a, col + b)] = own(a, b);
    }
    for (int j = i;;) {
      force = to_child_[j].transpose() * force;  // now in the parent's frame
      const int p = mb.getParent(j);
      if (p < 0) {
        if (floating)  // base angular then linear velocity, both in world axes
          for (int a = 0; a < k; ++a) {
            const Eigen::Vector3d angular = base_rot.transpose() * force.col(a).head<3>();
            const Eigen::Vector3d linear = base_rot.transpose() * force.col(a).tail<3>();
            for (int b = 0; b < 3; ++b) {
              lower_[Entry(col + a, b)] = angular[b];
              lower_[Entry(col + a, 3 + b)] = linear[b];
            }
          }
        break;
      }
      const btMultibodyLink& pl = mb.getLink(p);
      if (pl.m_dofCount > 0) {
        const int pcol = 6 + pl.m_dofOffset;
        const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> block = Subspace(pl).transpose() * force;
        for (int a = 0; a < k; ++a)
          for (int b = 0; b < pl.m_dofCount; ++b) lower_[Entry(col + a, pcol + b)] = block(b, a);
      }
      j = p;
    }
  }
  if (floating) {
    Mat6 s0 = Mat6::Zero();
    s0.topLeftCorner<3, 3>() = base_rot;
    s0.bottomRightCorner<3, 3>() = base_rot;
    const Mat6 base = s0.transpose() * composite_[0] * s0;
    for (int a = 0; a < 6; ++a) {
      diagonal_[a] = base(a, a);
      for (int b = 0; b < a; ++b) lower_[Entry(a, b)] = base(a, b);
    }
  }

  // K = L^T D L in place, leaves first: eliminating dof k changes only its ancestors' entries.
  // Ancestor i sits at position depth(i) of row k, and its own ancestors are the row before it.
  for (int k = n_ - 1; k >= first_dof_; --k) {
    const double d = diagonal_[k];
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    double* row = lower_.data() + row_start_[k];
    for (int m = depth_[k] - 1; m >= 0; --m) {
      const int i = ancestors_[row_start_[k] + m];
      const double a = row[m] / d;
      diagonal_[i] -= a * row[m];
      double* row_i = lower_.data() + row_start_[i];
      for (int p = 0; p < m; ++p) row_i[p] -= a * row[p];
      row[m] = a;
    }
  }
  return true;
}

void JointSpaceInertia::SolveInPlace(double* x) const {
  for (int k = 0; k < first_dof_; ++k) x[k] = 0.0;
  // L^T z = x, leaves first; zeros (the dofs a sparse Jacobian does not touch) pass nothing on.
  for (int k = n_ - 1; k >= first_dof_; --k) {
    const double xk = x[k];
    if (xk == 0.0) continue;
    const double* row = lower_.data() + row_start_[k];
    for (int r = run_start_[k]; r < run_start_[k + 1]; ++r) {
      const Run& run = runs_[r];
      for (int t = 0; t < run.count; ++t) x[run.first + t] -= row[run.offset + t] * xk;
    }
  }
  for (int k = first_dof_; k < n_; ++k) x[k] /= diagonal_[k];
  // L x = D^-1 z, root first.
  for (int k = first_dof_; k < n_; ++k) {
    const double* row = lower_.data() + row_start_[k];
    double sum = x[k];
    for (int r = run_start_[k]; r < run_start_[k + 1]; ++r) {
      const Run& run = runs_[r];
      for (int t = 0; t < run.count; ++t) sum -= row[run.offset + t] * x[run.first + t];
    }
    x[k] = sum;
  }
}

void JointSpaceInertia::GeneralizedForce(const btMultiBody& mb, double* out) {
  const bool floating = first_dof_ == 0;
  // Net force on a body at zero acceleration: I a + v x* I v - (applied force and torque).
  auto net_force = [](const Mat6& inertia, const Vec6& v, const Vec6& a, const Eigen::Matrix3d& world_to_body,
                      const btVector3& force, const btVector3& torque) {
    Vec6 applied;
    applied << world_to_body * ToEigen(torque), world_to_body * ToEigen(force);
    return Vec6(inertia * a + CrossForce(v, inertia * v) - applied);
  };
  // Base: velocity (omega, COM velocity) in its frame; zero generalized acceleration means a
  // constant world COM velocity, whose spatial acceleration is (0, -omega x v).
  world_to_link_[0] = ToEigen(btMatrix3x3(mb.getWorldToBaseRot()));
  const Eigen::Matrix3d& base_rot = world_to_link_[0];
  const Eigen::Vector3d omega = ToEigen(mb.getBaseOmega()), v = ToEigen(mb.getBaseVel());
  velocity_[0].setZero();
  bias_acceleration_[0].setZero();
  if (floating) {
    velocity_[0] << base_rot * omega, base_rot * v;
    bias_acceleration_[0].tail<3>() = -(base_rot * omega.cross(v));
  }
  force_[0] = net_force(LinkInertia(mb.getBaseMass(), mb.getBaseInertia()), velocity_[0], bias_acceleration_[0], base_rot, mb.getBaseForce(),
                        mb.getBaseTorque());
  for (int i = 0; i < nlinks_; ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    const int p = mb.getParent(i) + 1;
    const LinkBlock s = Subspace(link);
    const Vec6 joint_velocity = s * Eigen::Map<const Eigen::VectorXd>(mb.getJointVelMultiDof(i), link.m_dofCount);
    velocity_[i + 1] = to_child_[i] * velocity_[p] + joint_velocity;
    bias_acceleration_[i + 1] = to_child_[i] * bias_acceleration_[p] + CrossMotion(velocity_[i + 1], joint_velocity);
    world_to_link_[i + 1] = to_child_[i].topLeftCorner<3, 3>() * world_to_link_[p];
    force_[i + 1] = net_force(LinkInertia(link.m_mass, link.m_inertiaLocal), velocity_[i + 1], bias_acceleration_[i + 1], world_to_link_[i + 1],
                              mb.getLinkForce(i), mb.getLinkTorque(i));
  }
  for (int i = nlinks_ - 1; i >= 0; --i) {
    const btMultibodyLink& link = mb.getLink(i);
    const LinkBlock s = Subspace(link);
    for (int d = 0; d < link.m_dofCount; ++d)
      out[6 + link.m_dofOffset + d] = link.m_jointTorque[d] - s.col(d).dot(force_[i + 1]);
    force_[mb.getParent(i) + 1] += to_child_[i].transpose() * force_[i + 1];
  }
  for (int k = 0; k < 3; ++k) {
    out[k] = floating ? -(base_rot.transpose() * force_[0].head<3>())[k] : 0.0;
    out[3 + k] = floating ? -(base_rot.transpose() * force_[0].tail<3>())[k] : 0.0;
  }
}

}  // namespace rfb::sim::bullet
