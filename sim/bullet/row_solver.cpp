#include "sim/bullet/row_solver.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>
#include <stdexcept>

namespace rfb::sim::bullet {

RowSolver::RowSolver() {
  m_maxOverrideNumSolverIterations = 0;
  m_fixedBodyId = -1;
}

void RowSolver::SetInverseInertia(btMultiBody* mb, const Eigen::MatrixXd* inverse) {
  for (auto& entry : inverses_)
    if (entry.first == mb) {
      entry.second = inverse;
      return;
    }
  inverses_.emplace_back(mb, inverse);
}

const Eigen::MatrixXd* RowSolver::InverseOf(const btMultiBody* mb) const {
  for (const auto& entry : inverses_)
    if (entry.first == mb) return entry.second;
  throw std::logic_error("RowSolver: multibody without a registered inverse inertia");
}

btMultiBodyConstraintArray& RowSolver::List(RowKind kind) {
  switch (kind) {
    case RowKind::kJoint: return m_multiBodyNonContactConstraints;
    case RowKind::kNormal: return m_multiBodyNormalContactConstraints;
    case RowKind::kFriction: return m_multiBodyFrictionContactConstraints;
    case RowKind::kSpinning: return m_multiBodySpinningFrictionContactConstraints;
    case RowKind::kRolling: return m_multiBodyTorsionalFrictionContactConstraints;
  }
  return m_multiBodyNonContactConstraints;
}

void RowSolver::BeginRows() {
  m_multiBodyNonContactConstraints.resize(0);
  m_multiBodyNormalContactConstraints.resize(0);
  m_multiBodyFrictionContactConstraints.resize(0);
  m_multiBodyTorsionalFrictionContactConstraints.resize(0);
  m_multiBodySpinningFrictionContactConstraints.resize(0);
  m_data.m_jacobians.resize(0);
  m_data.m_deltaVelocitiesUnitImpulse.resize(0);
  m_data.m_deltaVelocities.resize(0);
  for (const auto& entry : inverses_) const_cast<btMultiBody*>(entry.first)->setCompanionId(-1);
}

int RowSolver::AppendBody(btMultiBody* mb, const btScalar* jac, btMultiBodySolverConstraint& row, bool side_a) {
  const int n = 6 + mb->getNumDofs();
  if (mb->getCompanionId() < 0) {  // first row of this body: its slot of solver velocity deltas
    mb->setCompanionId(m_data.m_deltaVelocities.size());
    m_data.m_deltaVelocities.resize(m_data.m_deltaVelocities.size() + n, 0.0);
  }
  const int jac_index = m_data.m_jacobians.size();
  m_data.m_jacobians.resize(jac_index + n, 0.0);
  m_data.m_deltaVelocitiesUnitImpulse.resize(jac_index + n, 0.0);
  btScalar* j = &m_data.m_jacobians[jac_index];
  btScalar* response = &m_data.m_deltaVelocitiesUnitImpulse[jac_index];
  const Eigen::MatrixXd& inverse = *InverseOf(mb);
  Eigen::Map<Eigen::VectorXd> out(response, n);
  for (int k = 0; k < n; ++k) {
    j[k] = jac[k];
    if (jac[k] != 0.0) out.noalias() += inverse.col(k) * jac[k];  // K^-1 J^T, J is sparse
  }
  if (side_a) {
    row.m_deltaVelAindex = mb->getCompanionId();
    row.m_jacAindex = jac_index;
  } else {
    row.m_deltaVelBindex = mb->getCompanionId();
    row.m_jacBindex = jac_index;
  }
  return jac_index;
}

int RowSolver::AddRow(RowKind kind, btMultiBody* mb_a, const btScalar* jac_a, btMultiBody* mb_b,
                      const btScalar* jac_b, btScalar* relative_velocity) {
  btMultiBodyConstraintArray& list = List(kind);
  btMultiBodySolverConstraint& row = list.expandNonInitializing();
  row = btMultiBodySolverConstraint();
  const btVector3 zero(0, 0, 0);
  row.m_relpos1CrossNormal = row.m_contactNormal1 = row.m_relpos2CrossNormal = row.m_contactNormal2 = zero;
  row.m_angularComponentA = row.m_angularComponentB = zero;
  row.m_appliedImpulse = 0;
  row.m_appliedPushImpulse = 0;
  row.m_friction = 0;
  row.m_rhs = 0;
  row.m_cfm = 0;
  row.m_rhsPenetration = 0;
  row.m_lowerLimit = -BT_LARGE_FLOAT;
  row.m_upperLimit = BT_LARGE_FLOAT;
  row.m_originalContactPoint = nullptr;
  row.m_overrideNumSolverIterations = 0;
  row.m_frictionIndex = 0;
  row.m_deltaVelAindex = row.m_deltaVelBindex = row.m_jacAindex = row.m_jacBindex = -1;

  double denominator = 0.0;
  double velocity = 0.0;
  const int ja = AppendBody(mb_a, jac_a, row, true);
  row.m_multiBodyA = mb_a;
  {
    const int n = 6 + mb_a->getNumDofs();
    const btScalar* v = mb_a->getVelocityVector();
    for (int k = 0; k < n; ++k) {
      denominator += m_data.m_jacobians[ja + k] * m_data.m_deltaVelocitiesUnitImpulse[ja + k];
      velocity += m_data.m_jacobians[ja + k] * v[k];
    }
  }
  if (mb_b) {
    const int jb = AppendBody(mb_b, jac_b, row, false);
    row.m_multiBodyB = mb_b;
    const int n = 6 + mb_b->getNumDofs();
    const btScalar* v = mb_b->getVelocityVector();
    for (int k = 0; k < n; ++k) {
      denominator += m_data.m_jacobians[jb + k] * m_data.m_deltaVelocitiesUnitImpulse[jb + k];
      velocity += m_data.m_jacobians[jb + k] * v[k];
    }
  }
  if (!(denominator > SIMD_EPSILON)) {  // no effective mass (e.g. a fixed base): drop the row
    list.pop_back();
    return -1;
  }
  row.m_jacDiagABInv = 1.0 / denominator;
  if (relative_velocity) *relative_velocity = velocity;
  return list.size() - 1;
}

int RowSolver::AddEmptyRow(RowKind kind) {
  btMultiBodyConstraintArray& list = List(kind);
  btMultiBodySolverConstraint& row = list.expandNonInitializing();
  row = btMultiBodySolverConstraint();
  const btVector3 zero(0, 0, 0);
  row.m_relpos1CrossNormal = row.m_contactNormal1 = row.m_relpos2CrossNormal = row.m_contactNormal2 = zero;
  row.m_angularComponentA = row.m_angularComponentB = zero;
  row.m_appliedImpulse = 0;
  row.m_appliedPushImpulse = 0;
  row.m_friction = 0;
  row.m_rhs = 0;
  row.m_cfm = 0;
  row.m_rhsPenetration = 0;
  row.m_lowerLimit = 0;
  row.m_upperLimit = 0;
  row.m_jacDiagABInv = 1;  // Bullet divides by it for the residual
  row.m_originalContactPoint = nullptr;
  row.m_overrideNumSolverIterations = 0;
  row.m_frictionIndex = 0;
  row.m_deltaVelAindex = row.m_deltaVelBindex = row.m_jacAindex = row.m_jacBindex = -1;
  return list.size() - 1;
}

void RowSolver::Solve(const btContactSolverInfo& info) {
  m_maxOverrideNumSolverIterations = 0;
  // No rigid bodies take part: Bullet's rigid-body pools stay empty, so the iterations and the
  // finish touch only the multibody rows set up above.
  solveGroupCacheFriendlyIterations(nullptr, 0, nullptr, 0, nullptr, 0, info, nullptr);
  solveGroupCacheFriendlyFinish(nullptr, 0, info);
}

}  // namespace rfb::sim::bullet
