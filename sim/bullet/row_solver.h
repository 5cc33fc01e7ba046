// Bullet's multibody sequential-impulse solver, fed with rows whose responses include armature.
//
// btMultiBodyConstraintSolver builds each row's response with btMultiBody's own inverse inertia
// (no armature). RowSolver keeps Bullet's iteration kernel (projected Gauss-Seidel over joint
// rows, normal contacts, and cone-projected friction pairs, then the write-back of impulses to
// the manifold points) but lets the caller set up the rows: each row's response is K^-1 J^T
// with the caller's joint-space inertia K (see joint_space_inertia.h), and its right-hand side
// uses Bullet's formulas. The row lists and their meaning are Bullet's:
//   kJoint     - m_multiBodyNonContactConstraints (joint friction, joint limits)
//   kNormal    - m_multiBodyNormalContactConstraints
//   kFriction  - m_multiBodyFrictionContactConstraints, two per normal row, solved as a pair
//                inside the circular cone |f| <= mu N
//   kSpinning  - torsional friction about the normal, |tau| <= mu_t N
//   kRolling   - rolling friction, two per normal row, cone-projected like friction
#pragma once

#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>

#include <Eigen/Core>
#include <utility>
#include <vector>

namespace rfb::sim::bullet {

enum class RowKind { kJoint, kNormal, kFriction, kSpinning, kRolling };

class RowSolver : public btMultiBodyConstraintSolver {
 public:
  BT_DECLARE_ALIGNED_ALLOCATOR();
  RowSolver();

  // Registers the inverse joint-space inertia used for `mb`'s responses (kept by pointer).
  void SetInverseInertia(btMultiBody* mb, const Eigen::MatrixXd* inverse);

  // Drops all rows of the previous step.
  void BeginRows();

  // Appends a row with Jacobian rows jac_a (for mb_a, 6 + dofs entries) and optionally jac_b
  // (another multibody; pass null for a static partner). Sets the response, the diagonal
  // 1 / (J K^-1 J^T) and zeroes the rest; returns the row's index in its list, or -1 when the
  // row has no effective mass (then nothing is appended). *relative_velocity gets J v.
  int AddRow(RowKind kind, btMultiBody* mb_a, const btScalar* jac_a, btMultiBody* mb_b, const btScalar* jac_b,
             btScalar* relative_velocity);
  // A friction row that touches no body (for contacts without friction: Bullet expects two
  // friction rows per normal row).
  int AddEmptyRow(RowKind kind);

  btMultiBodySolverConstraint& row(RowKind kind, int index) { return List(kind)[index]; }
  int row_count(RowKind kind) { return List(kind).size(); }

  // Runs Bullet's iterations and write-back (impulses into the manifold points of normal rows).
  void Solve(const btContactSolverInfo& info);

 private:
  btMultiBodyConstraintArray& List(RowKind kind);
  const Eigen::MatrixXd* InverseOf(const btMultiBody* mb) const;
  // Appends jac and its response for one body; returns the Jacobian index.
  int AppendBody(btMultiBody* mb, const btScalar* jac, btMultiBodySolverConstraint& row, bool side_a);

  std::vector<std::pair<const btMultiBody*, const Eigen::MatrixXd*>> inverses_;
  std::vector<btMultiBody*> touched_;
};

}  // namespace rfb::sim::bullet
