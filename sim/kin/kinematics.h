// sim::Kinematics: forward kinematics, Jacobians, centre of mass and the joint-space mass matrix
// of a RobotModel, with Eigen only (no simulator).
//
// Conventions are MuJoCo's (mj_kinematics, mj_jac, mj_fullM), so results can be compared with
// libmujoco number for number:
//   - a hinge or slide joint moves by (qpos - ref) about/along its axis through its anchor; the
//     joints of one body apply in declaration order, each in the frame left by the previous one;
//   - a free joint sets the body's world pose directly from qpos (xyz, quaternion wxyz);
//   - qvel of a free joint is (linear velocity of the body origin in the world frame, angular
//     velocity in the body frame); a ball joint's 3 dofs rotate about the body frame's axes;
//   - the mass matrix M(q) includes joint armature on its diagonal (MuJoCo's qM).
//
// A Kinematics object copies the numbers it needs from the model and owns all scratch buffers:
// after construction, ComputeForward, the Jacobians (given output matrices of the right size) and
// ComputeMassMatrix do not allocate.
#pragma once

#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim {

using Matrix3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using MatX = Eigen::MatrixXd;

class Kinematics {
 public:
  explicit Kinematics(const RobotModel& model);

  int nq() const { return nq_; }
  int nv() const { return nv_; }
  int nbody() const { return static_cast<int>(bodies_.size()); }
  int nsite() const { return static_cast<int>(sites_.size()); }
  double total_mass() const { return total_mass_; }  // kg, sum over all bodies

  // Forward kinematics from qpos (size nq): world poses of all bodies, their centres of mass,
  // all sites, and the world axes and anchors of all dofs. Quaternions in qpos need not be
  // normalised (they are normalised for use, as MuJoCo does).
  void ComputeForward(const Eigen::Ref<const VecX>& qpos);

  // Results of the last ComputeForward (world frame; rotations map local to world vectors).
  const Vec3& body_position(int body) const { return body_pos_[body]; }
  const Mat3& body_rotation(int body) const { return body_rot_[body]; }
  const Quat& body_quaternion(int body) const { return body_quat_[body]; }
  const Vec3& body_com(int body) const { return body_com_[body]; }  // body's own COM
  const Vec3& site_position(int site) const { return site_pos_[site]; }
  const Mat3& site_rotation(int site) const { return site_rot_[site]; }

  // Centre of mass of the whole model (m, world); zero when the model has no mass.
  Vec3 CenterOfMass() const;

  // Jacobians at a point moving with `body`, given in world coordinates: jacp (3 x nv) maps qvel
  // to the point's linear velocity, jacr (3 x nv) to the body's angular velocity, both in the
  // world frame (MuJoCo's mj_jac). Either pointer may be null; a matrix of the wrong size is
  // resized (that allocates; pass 3 x nv matrices in hot loops).
  void PointJacobian(int body, const Vec3& world_point, Matrix3X* jacp, Matrix3X* jacr) const;
  void BodyJacobian(int body, Matrix3X* jacp, Matrix3X* jacr) const;     // at the body origin
  void BodyComJacobian(int body, Matrix3X* jacp, Matrix3X* jacr) const;  // at the body's COM
  void SiteJacobian(int site, Matrix3X* jacp, Matrix3X* jacr) const;
  // Jacobian of the whole model's centre of mass (3 x nv).
  void CenterOfMassJacobian(Matrix3X* jacp) const;

  // Joint-space mass matrix (nv x nv, symmetric, armature on the diagonal) at the configuration
  // of the last ComputeForward, by the composite-rigid-body algorithm.
  void ComputeMassMatrix(MatX* mass_matrix);

 private:
  struct BodyData {
    int parent = -1;
    Vec3 pos = Vec3::Zero();
    Quat quat = Quat::Identity();
    double mass = 0.0;
    Vec3 com = Vec3::Zero();
    Mat3 inertia = Mat3::Zero();  // about the COM, body axes
    int joint_begin = 0;          // range into joints_
    int joint_end = 0;
    int last_dof = -1;            // last dof of this body or its nearest ancestor with dofs
    bool single_centred_hinge = false;  // exactly one hinge, anchored at the body origin
  };
  struct JointData {
    JointType type = JointType::kHinge;
    int qpos_address = 0;
    int dof_address = 0;
    Vec3 pos = Vec3::Zero();
    Vec3 axis = Vec3::UnitZ();    // unit
    double ref = 0.0;
  };
  struct SiteData {
    int body = 0;
    Vec3 pos = Vec3::Zero();
    Mat3 rot = Mat3::Identity();  // site frame in the body frame
    bool rotated = false;         // rot is not the identity
  };
  // Motion subspace of one dof in the world frame: rotation about `axis` through `anchor`, or
  // translation along `axis`.
  struct DofData {
    int body = 0;
    int parent = -1;              // previous dof on the path to the root; -1 at the root
    bool rotational = true;
    double armature = 0.0;
    Vec3 axis = Vec3::UnitZ();    // world, from ComputeForward
    Vec3 anchor = Vec3::Zero();   // world, from ComputeForward
  };

  void CheckSize(Matrix3X* jac) const;
  // The general joint chain of one body (any joint types and anchors), MuJoCo's mj_kinematics.
  void ApplyJoints(const BodyData& body, const Eigen::Ref<const VecX>& qpos, Vec3* pos, Quat* quat,
                   bool* orient_dofs_by_body);

  int nq_ = 0;
  int nv_ = 0;
  double total_mass_ = 0.0;
  std::vector<BodyData> bodies_;
  std::vector<JointData> joints_;  // in body order
  std::vector<SiteData> sites_;
  std::vector<DofData> dofs_;

  // Results of ComputeForward.
  std::vector<Vec3> body_pos_;
  std::vector<Quat> body_quat_;
  std::vector<Mat3> body_rot_;
  std::vector<Vec3> body_com_;
  std::vector<Vec3> site_pos_;
  std::vector<Mat3> site_rot_;

  // Scratch for ComputeMassMatrix: composite inertias about a common reference point.
  std::vector<double> composite_mass_;
  std::vector<Vec3> composite_moment_;  // sum of m * (com - reference)
  std::vector<Mat3> composite_inertia_; // rotational inertia about the reference point
  std::vector<Vec3> dof_omega_;         // spatial motion of each dof: angular part
  std::vector<Vec3> dof_velocity_;      // linear velocity of the point at the reference
};

}  // namespace rfb::sim
