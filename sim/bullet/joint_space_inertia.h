// The joint-space inertia of a btMultiBody, with joint armature and implicit damping folded in.
//
// Bullet's Featherstone solver has no joint armature (rotor inertia) and applies damping only as
// explicit forces. MuJoCo's model is M(q) + diag(armature) for the inertia, and its Euler
// integrator treats joint damping implicitly: (M + A + h D) dv = h f + J^T lambda. This class
// builds K = M(q) + diag(extra) by the composite-rigid-body algorithm on Bullet's own link data
// (in Bullet's generalized coordinates: base angular velocity in world, base COM velocity in
// world, then the joint velocities), and its inverse, which the backend uses for
//   - the unconstrained velocity: v_u = v* - K^-1 (A + h D)(v* - v_old), where v* is Bullet's
//     explicit step with M alone (exact: K (v_u - v_old) = M (v* - v_old));
//   - every constraint row's response K^-1 J^T in the sequential-impulse solver.
// With extra = 0 the inverse equals Bullet's own response (calcAccelerationDeltasMultiDof).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

class btMultiBody;

namespace rfb::sim::bullet {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;
using Mat6 = Eigen::Matrix<double, 6, 6>;

class JointSpaceInertia {
 public:
  // Sizes buffers for `mb` (its links must be set up and finalized).
  explicit JointSpaceInertia(const btMultiBody& mb);

  int size() const { return n_; }  // 6 + joint dofs

  // Mass matrix at the multibody's current configuration (its link caches must be current).
  // extra_diagonal has one entry per joint dof (armature + h * damping); the base gets none.
  // Returns false when K is not positive definite (a moving part without mass or inertia).
  bool Compute(const btMultiBody& mb, const VecX& extra_diagonal);

  const MatX& mass_matrix() const { return mass_; }  // M (no extra), n x n
  const MatX& inverse() const { return inverse_; }   // K^-1; zero base rows/cols for a fixed base

 private:
  int n_ = 0;
  int nlinks_ = 0;
  std::vector<Mat6> composite_;  // [0] base, [i + 1] link i, in each link's COM frame
  std::vector<Mat6> to_child_;   // motion transform parent -> link i
  MatX mass_;
  MatX k_;
  MatX inverse_;
  Eigen::LLT<MatX> llt_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> force_;
};

}  // namespace rfb::sim::bullet
