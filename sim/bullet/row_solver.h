// The constraint solve of the Bullet backend: Bullet's sequential-impulse method (projected
// Gauss-Seidel) over rows whose responses include armature.
//
// btMultiBodyConstraintSolver builds each row's response with btMultiBody's own inverse inertia,
// which has no armature, and runs dense loops over all 6 + n dofs of a multibody for every row.
// RowSolver keeps Bullet's method, row formulas and order (joint rows in alternating order, then
// normal contacts, torsional friction, rolling-friction pairs, sliding-friction pairs; the
// friction pairs projected onto the circular cone |f| <= mu N as Bullet 3.24 does) and changes
// two things:
//   - each row's response is K^-1 J^T with the caller's joint-space inertia K (armature and
//     implicit damping included, see joint_space_inertia.h);
//   - Jacobians are stored sparse (a foot contact touches 12 of the G1's 41 dofs) and the
//     solver's velocity changes are applied to the multibodies once, at the end.
// Row kinds:
//   kJoint     joint friction and joint limits (one multibody)
//   kNormal    contact normal, impulse in [0, inf)
//   kFriction  sliding friction: two rows per normal row, projected as a pair
//   kSpinning  torsional friction, |impulse| <= mu_t * normal impulse
//   kRolling   rolling friction: two rows per normal row, projected as a pair
#pragma once

#include <Eigen/Core>
#include <vector>

class btMultiBody;
class btManifoldPoint;

namespace rfb::sim::bullet {

class JointSpaceInertia;

enum class RowKind { kJoint, kNormal, kFriction, kSpinning, kRolling };

struct SolverRow {
  // Filled by AddRow.
  int body_a = -1, body_b = -1;     // indices of the registered multibodies (-1: none)
  int sparse_a = 0, count_a = 0;    // nonzeros of J_a: [sparse_a, sparse_a + count_a)
  int sparse_b = 0, count_b = 0;
  int response_a = 0, response_b = 0;  // offsets of K^-1 J^T in the dense response store
  double diagonal_inverse = 0.0;    // 1 / (J K^-1 J^T)
  // Set by the caller.
  double rhs = 0.0;                 // target impulse change from zero: (v_target - J v) * diagonal_inverse
  double lower = -1e30, upper = 1e30;
  double friction = 0.0;            // friction rows: coefficient times the normal impulse bounds them
  int normal = -1;                  // friction rows: their normal row
  btManifoldPoint* point = nullptr; // normal rows: where the impulses are written back
  // Result.
  double impulse = 0.0;
};

class RowSolver {
 public:
  // Registers a multibody and its joint-space inertia (kept by pointer; factored before rows
  // are added); returns its id.
  int AddBody(btMultiBody* mb, const JointSpaceInertia* inertia);
  int BodyId(const btMultiBody* mb) const;

  void BeginRows();

  // Appends a row with dense Jacobian rows jac_a (6 + dofs entries of body a) and optionally
  // jac_b (another body; -1 for a static partner), with their responses K^-1 J^T when the
  // caller has them (response_a/b; nullptr: solved here). Computes the diagonal; returns the
  // row's index in its list, or -1 when the row has no effective mass (nothing is appended).
  // *relative_velocity gets J v.
  int AddRow(RowKind kind, int body_a, const double* jac_a, const double* response_a, int body_b, const double* jac_b,
             const double* response_b, double* relative_velocity);
  // A row that touches nothing (keeps friction rows paired with normal rows).
  int AddEmptyRow(RowKind kind);

  SolverRow& row(RowKind kind, int index) { return List(kind)[index]; }
  int row_count(RowKind kind) { return static_cast<int>(List(kind).size()); }

  // Sweeps until the largest squared velocity change of a sweep is <= residual (or the
  // iteration limit), writes normal and friction impulses into the manifold points, and adds
  // the velocity changes to the multibodies. Returns the number of sweeps.
  int Solve(int max_iterations, double residual);

 private:
  struct Body {
    btMultiBody* mb = nullptr;
    const JointSpaceInertia* inertia = nullptr;
    int size = 0;            // 6 + dofs
    Eigen::VectorXd delta;   // velocity change accumulated by the solve
  };
  std::vector<SolverRow>& List(RowKind kind);
  void Append(int body, const double* jac, const double* given_response, int* sparse, int* count, int* response);
  double Dot(const SolverRow& row) const;  // J * delta v
  void Apply(const SolverRow& row, double impulse);
  double SolveRow(SolverRow& row);
  double SolvePair(SolverRow& a, SolverRow& b, double bound);

  std::vector<Body> bodies_;
  std::vector<SolverRow> joint_, normal_, friction_, spinning_, rolling_;
  std::vector<int> index_;         // sparse Jacobian column indices
  std::vector<double> value_;      // sparse Jacobian values
  std::vector<double> response_;   // dense responses, one block of `size` per row and body
};

}  // namespace rfb::sim::bullet
