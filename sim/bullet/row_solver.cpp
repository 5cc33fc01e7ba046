#include "sim/bullet/row_solver.h"

#include <BulletCollision/NarrowPhaseCollision/btManifoldPoint.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/bullet/joint_space_inertia.h"

namespace rfb::sim::bullet {

int RowSolver::AddBody(btMultiBody* mb, const JointSpaceInertia* inertia) {
  Body b;
  b.mb = mb;
  b.inertia = inertia;
  b.size = 6 + mb->getNumDofs();
  b.delta = Eigen::VectorXd::Zero(b.size);
  bodies_.push_back(std::move(b));
  return static_cast<int>(bodies_.size()) - 1;
}

int RowSolver::BodyId(const btMultiBody* mb) const {
  for (size_t i = 0; i < bodies_.size(); ++i)
    if (bodies_[i].mb == mb) return static_cast<int>(i);
  throw std::logic_error("RowSolver: unregistered multibody");
}

std::vector<SolverRow>& RowSolver::List(RowKind kind) {
  switch (kind) {
    case RowKind::kJoint: return joint_;
    case RowKind::kNormal: return normal_;
    case RowKind::kFriction: return friction_;
    case RowKind::kSpinning: return spinning_;
    case RowKind::kRolling: return rolling_;
  }
  return joint_;
}

void RowSolver::BeginRows() {
  joint_.clear();
  normal_.clear();
  friction_.clear();
  spinning_.clear();
  rolling_.clear();
  index_.clear();
  value_.clear();
  response_.clear();
  for (Body& b : bodies_) b.delta.setZero();
}

void RowSolver::Append(int body, const double* jac, const double* given_response, int* sparse, int* count,
                       int* response) {
  const Body& b = bodies_[body];
  *sparse = static_cast<int>(index_.size());
  *response = static_cast<int>(response_.size());
  for (int k = 0; k < b.size; ++k) {
    if (jac[k] == 0.0) continue;
    index_.push_back(k);
    value_.push_back(jac[k]);
  }
  *count = static_cast<int>(index_.size()) - *sparse;
  if (given_response) {
    response_.insert(response_.end(), given_response, given_response + b.size);
  } else {
    response_.insert(response_.end(), jac, jac + b.size);
    b.inertia->SolveInPlace(response_.data() + *response);  // K^-1 J^T
  }
}

int RowSolver::AddRow(RowKind kind, int body_a, const double* jac_a, const double* response_a, int body_b,
                      const double* jac_b, const double* response_b, double* relative_velocity) {
  SolverRow row;
  row.body_a = body_a;
  row.body_b = body_b;
  const size_t index_mark = index_.size(), response_mark = response_.size();
  double denominator = 0.0, velocity = 0.0;
  auto add = [&](int body, const double* jac, const double* given_response, int* sparse, int* count, int* response) {
    Append(body, jac, given_response, sparse, count, response);
    const btScalar* v = bodies_[body].mb->getVelocityVector();
    for (int k = *sparse; k < *sparse + *count; ++k) {
      denominator += value_[k] * response_[*response + index_[k]];
      velocity += value_[k] * v[index_[k]];
    }
  };
  add(body_a, jac_a, response_a, &row.sparse_a, &row.count_a, &row.response_a);
  if (body_b >= 0) add(body_b, jac_b, response_b, &row.sparse_b, &row.count_b, &row.response_b);
  if (!(denominator > 1e-12)) {  // no effective mass (a fixed base, a degenerate direction)
    index_.resize(index_mark);
    value_.resize(index_mark);
    response_.resize(response_mark);
    return -1;
  }
  row.diagonal_inverse = 1.0 / denominator;
  if (relative_velocity) *relative_velocity = velocity;
  std::vector<SolverRow>& list = List(kind);
  list.push_back(row);
  return static_cast<int>(list.size()) - 1;
}

int RowSolver::AddEmptyRow(RowKind kind) {
  SolverRow row;
  row.lower = row.upper = 0.0;
  std::vector<SolverRow>& list = List(kind);
  list.push_back(row);
  return static_cast<int>(list.size()) - 1;
}

double RowSolver::Dot(const SolverRow& row) const {
  double dot = 0.0;
  if (row.body_a >= 0) {
    const double* dv = bodies_[row.body_a].delta.data();
    for (int k = row.sparse_a; k < row.sparse_a + row.count_a; ++k) dot += value_[k] * dv[index_[k]];
  }
  if (row.body_b >= 0) {
    const double* dv = bodies_[row.body_b].delta.data();
    for (int k = row.sparse_b; k < row.sparse_b + row.count_b; ++k) dot += value_[k] * dv[index_[k]];
  }
  return dot;
}

void RowSolver::Apply(const SolverRow& row, double impulse) {
  if (impulse == 0.0) return;
  if (row.body_a >= 0) {
    Body& b = bodies_[row.body_a];
    b.delta.noalias() += impulse * Eigen::Map<const Eigen::VectorXd>(response_.data() + row.response_a, b.size);
  }
  if (row.body_b >= 0) {
    Body& b = bodies_[row.body_b];
    b.delta.noalias() += impulse * Eigen::Map<const Eigen::VectorXd>(response_.data() + row.response_b, b.size);
  }
}

// Bullet's resolveSingleConstraintRowGeneric: one Gauss-Seidel update of one row, clamped.
// Returns the velocity change along the row.
double RowSolver::SolveRow(SolverRow& row) {
  if (row.body_a < 0 && row.body_b < 0) return 0.0;
  double delta = row.rhs - Dot(row) * row.diagonal_inverse;
  const double sum = row.impulse + delta;
  const double clamped = std::clamp(sum, row.lower, row.upper);
  delta = clamped - row.impulse;
  row.impulse = clamped;
  Apply(row, delta);
  return delta / row.diagonal_inverse;
}

// Bullet's resolveConeFrictionConstraintRows: both rows updated from the same velocities, then
// the pair projected radially onto the disc of radius `bound` (mu N).
double RowSolver::SolvePair(SolverRow& a, SolverRow& b, double bound) {
  const bool live_a = a.body_a >= 0 || a.body_b >= 0, live_b = b.body_a >= 0 || b.body_b >= 0;
  const double sum_a = live_a ? a.impulse + a.rhs - Dot(a) * a.diagonal_inverse : 0.0;
  const double sum_b = live_b ? b.impulse + b.rhs - Dot(b) * b.diagonal_inverse : 0.0;
  const double norm2 = sum_a * sum_a + sum_b * sum_b;
  double scale = 1.0;
  if (norm2 > bound * bound) scale = norm2 > 0.0 ? bound / std::sqrt(norm2) : 0.0;
  const double new_a = sum_a * scale, new_b = sum_b * scale;
  const double delta_a = new_a - a.impulse, delta_b = new_b - b.impulse;
  a.impulse = new_a;
  b.impulse = new_b;
  double change = 0.0;
  if (live_a) {
    Apply(a, delta_a);
    change += delta_a / a.diagonal_inverse;
  }
  if (live_b) {
    Apply(b, delta_b);
    change += delta_b / b.diagonal_inverse;
  }
  return change;
}

int RowSolver::Solve(int max_iterations, double residual) {
  int sweeps = 0;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    ++sweeps;
    double worst = 0.0;
    auto track = [&](double change) { worst = std::max(worst, change * change); };
    const int nj = static_cast<int>(joint_.size());
    for (int j = 0; j < nj; ++j) track(SolveRow(joint_[(iteration & 1) ? j : nj - 1 - j]));
    for (SolverRow& row : normal_) track(SolveRow(row));
    for (SolverRow& row : spinning_) {
      const double n = normal_[row.normal].impulse;
      row.lower = -row.friction * n;
      row.upper = row.friction * n;
      track(SolveRow(row));
    }
    for (size_t k = 0; k + 1 < rolling_.size(); k += 2)
      track(SolvePair(rolling_[k], rolling_[k + 1], rolling_[k].friction * normal_[rolling_[k].normal].impulse));
    for (size_t k = 0; k + 1 < friction_.size(); k += 2)
      track(SolvePair(friction_[k], friction_[k + 1], friction_[k].friction * normal_[friction_[k].normal].impulse));
    if (worst <= residual) break;
  }
  // Write-back: impulses into the contact points (read for ground_contacts), velocities.
  for (size_t i = 0; i < normal_.size(); ++i) {
    btManifoldPoint* p = normal_[i].point;
    if (!p) continue;
    p->m_appliedImpulse = normal_[i].impulse;
    p->m_appliedImpulseLateral1 = 0.0;
    p->m_appliedImpulseLateral2 = 0.0;
  }
  for (size_t k = 0; k + 1 < friction_.size(); k += 2) {
    btManifoldPoint* p = normal_[friction_[k].normal].point;
    if (!p) continue;
    p->m_appliedImpulseLateral1 = friction_[k].impulse;
    p->m_appliedImpulseLateral2 = friction_[k + 1].impulse;
  }
  for (Body& b : bodies_) b.mb->applyDeltaVeeMultiDof(b.delta.data(), 1.0);
  return sweeps;
}

}  // namespace rfb::sim::bullet
