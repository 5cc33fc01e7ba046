// The joint-space inertia of a btMultiBody, with joint armature and implicit damping folded in.
//
// Bullet's Featherstone solver has no joint armature (rotor inertia) and applies damping only as
// explicit forces. MuJoCo's model is M(q) + diag(armature) for the inertia, and its Euler
// integrator treats joint damping implicitly: (M + A + h D) dv = h f + J^T lambda. This class
// builds K = M(q) + diag(extra) by the composite-rigid-body algorithm on Bullet's own link data
// (in Bullet's generalized coordinates: base angular velocity in world, base COM velocity in
// world, then the joint velocities) and factors it, so that the backend can solve K x = b for
//   - the unconstrained velocity: K (v_u - v) = h Q, with Q = tau - C(q, v) the generalized
//     force by Newton-Euler (GeneralizedForce); with extra = 0 this is Bullet's own explicit step
//     v* = v + h M^-1 Q (its articulated-body algorithm), which the backend therefore skips;
//   - every constraint row's response K^-1 J^T in the sequential-impulse solver.
// With extra = 0 the solve equals Bullet's own response (calcAccelerationDeltasMultiDof).
//
// Tree sparsity: K[i][j] is nonzero only when dof j is dof i, an ancestor or a descendant of it
// in the kinematic tree (each dof's parent is the previous dof of its link, else the last dof of
// the nearest ancestor link with dofs; the 6 base dofs form a chain at the root). Ordered parents
// first (Bullet's order), K factors as L^T D L with L unit lower triangular of the same sparsity
// (Featherstone, "Rigid Body Dynamics Algorithms" section 6.5): no fill-in, O(n d^2) to factor
// and O(n d) per solve (d = tree depth in dofs; the G1: n = 35, d <= 13), instead of a dense
// O(n^3) Cholesky and inverse. Row i of L is stored as the values for its ancestors in
// ascending order, so an ancestor's own ancestors are a prefix of the row; in Bullet's order the
// ancestors of a dof are a few runs of consecutive dofs (base, then each link chain), so the
// solves work on contiguous blocks.
#pragma once

#include <Eigen/Core>
#include <vector>

class btMultiBody;

namespace rfb::sim::bullet {

using VecX = Eigen::VectorXd;
using Mat6 = Eigen::Matrix<double, 6, 6>;

class JointSpaceInertia {
 public:
  // Sizes buffers for `mb` (its links must be set up and finalized).
  explicit JointSpaceInertia(const btMultiBody& mb);

  int size() const { return n_; }  // 6 + joint dofs

  // Builds and factors K at the multibody's current configuration (its link caches must be
  // current). extra_diagonal has one entry per joint dof (armature + h * damping); the base
  // gets none. Returns false when K is not positive definite (a moving part without mass or
  // inertia).
  bool Compute(const btMultiBody& mb, const VecX& extra_diagonal);

  // x <- K^-1 x in place (size() entries), with the factors of the last successful Compute. For
  // a fixed base the base dofs do not exist: their entries are ignored and set to zero.
  void SolveInPlace(double* x) const;

  // The generalized force Q = tau - C(q, v) at the multibody's current state (size() entries),
  // so that M(q) qdd = Q without constraints: the joint torques and the base and link forces
  // and torques the multibody holds (world axes, at the COMs; gravity is one), less the
  // velocity-product terms (Coriolis, centrifugal, gyroscopic), by the recursive Newton-Euler
  // algorithm with zero acceleration. Bullet's explicit step (its articulated-body algorithm) is
  // v* = v + h M^-1 Q. Uses the link transforms of the last Compute (same configuration).
  void GeneralizedForce(const btMultiBody& mb, double* out);

 private:
  // Index of the entry for ancestor dof `ancestor` in row `dof` of lower_.
  int Entry(int dof, int ancestor) const { return row_start_[dof] + depth_[ancestor]; }

  struct Run {  // consecutive ancestors [first, first + count), at lower_[row start + offset...]
    int first = 0, count = 0, offset = 0;
  };

  int n_ = 0;
  int nlinks_ = 0;
  int first_dof_ = 0;              // 0 for a floating base, 6 for a fixed one (no base dofs)
  std::vector<int> depth_;         // number of ancestor dofs
  std::vector<int> row_start_;     // start of each dof's row in lower_ / ancestors_
  std::vector<int> ancestors_;     // each dof's ancestors, ascending
  std::vector<Run> runs_;          // each dof's ancestors as runs, from run_start_[dof]
  std::vector<int> run_start_;
  std::vector<double> lower_;      // K below the diagonal, then L, along ancestors_
  std::vector<double> diagonal_;   // K's diagonal, then D
  std::vector<Mat6> composite_;    // [0] base, [i + 1] link i, in each link's COM frame
  std::vector<Mat6> to_child_;     // motion transform parent -> link i
  // GeneralizedForce's per-link buffers ([0] base, [i + 1] link i, link frames).
  std::vector<Eigen::Matrix<double, 6, 1>> velocity_, bias_acceleration_, force_;
  std::vector<Eigen::Matrix3d> world_to_link_;
};

}  // namespace rfb::sim::bullet
