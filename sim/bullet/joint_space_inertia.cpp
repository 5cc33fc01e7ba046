#include "sim/bullet/joint_space_inertia.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

namespace rfb::sim::bullet {
namespace {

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

// Motion subspace of link i: one column per dof, (angular; linear) in the link frame.
Eigen::Matrix<double, 6, Eigen::Dynamic> Subspace(const btMultibodyLink& link) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> s(6, link.m_dofCount);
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
      composite_(nlinks_ + 1),
      to_child_(nlinks_),
      mass_(MatX::Zero(n_, n_)),
      k_(MatX::Zero(n_, n_)),
      inverse_(MatX::Zero(n_, n_)),
      llt_(n_),
      force_(6, 3) {}

bool JointSpaceInertia::Compute(const btMultiBody& mb, const VecX& extra_diagonal) {
  const bool floating = !mb.hasFixedBase();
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

  mass_.setZero();
  const Eigen::Matrix3d base_rot = ToEigen(btMatrix3x3(mb.getWorldToBaseRot()));  // world -> base
  for (int i = 0; i < nlinks_; ++i) {
    const btMultibodyLink& link = mb.getLink(i);
    const int k = link.m_dofCount;
    if (k == 0) continue;
    const auto s = Subspace(link);
    const int col = 6 + link.m_dofOffset;
    force_.resize(6, k);
    force_ = composite_[i + 1] * s;
    mass_.block(col, col, k, k) = s.transpose() * force_;
    for (int j = i;;) {
      force_ = to_child_[j].transpose() * force_;  // now in the parent's frame
      const int p = mb.getParent(j);
      if (p < 0) {
        if (floating) {
          Eigen::Matrix<double, 6, Eigen::Dynamic> base_block(6, k);
          base_block.topRows<3>() = base_rot.transpose() * force_.topRows<3>();
          base_block.bottomRows<3>() = base_rot.transpose() * force_.bottomRows<3>();
          mass_.block(0, col, 6, k) = base_block;
          mass_.block(col, 0, k, 6) = base_block.transpose();
        }
        break;
      }
      const btMultibodyLink& pl = mb.getLink(p);
      if (pl.m_dofCount > 0) {
        const int pcol = 6 + pl.m_dofOffset;
        const Eigen::MatrixXd block = Subspace(pl).transpose() * force_;
        mass_.block(pcol, col, pl.m_dofCount, k) = block;
        mass_.block(col, pcol, k, pl.m_dofCount) = block.transpose();
      }
      j = p;
    }
  }
  if (floating) {
    Mat6 s0 = Mat6::Zero();
    s0.topLeftCorner<3, 3>() = base_rot;
    s0.bottomRightCorner<3, 3>() = base_rot;
    mass_.topLeftCorner<6, 6>() = s0.transpose() * composite_[0] * s0;
  }

  k_ = mass_;
  k_.diagonal().tail(n_ - 6) += extra_diagonal;
  if (!floating) k_.topLeftCorner<6, 6>().setIdentity();  // base dofs do not exist
  llt_.compute(k_);
  if (llt_.info() != Eigen::Success) return false;
  inverse_.setIdentity();
  llt_.solveInPlace(inverse_);
  if (!floating) {
    inverse_.topRows<6>().setZero();
    inverse_.leftCols<6>().setZero();
  }
  return inverse_.allFinite();
}

}  // namespace rfb::sim::bullet
