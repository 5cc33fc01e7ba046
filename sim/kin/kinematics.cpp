#include "sim/kin/kinematics.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rfb::sim {

namespace {

// Quaternion (w, x, y, z) stored at qpos[address], normalised; identity when it is zero.
Quat QuatFromQpos(const Eigen::Ref<const VecX>& qpos, int address) {
  Quat q(qpos[address], qpos[address + 1], qpos[address + 2], qpos[address + 3]);
  const double norm = q.norm();
  if (!(norm > 1e-15)) return Quat::Identity();
  q.coeffs() /= norm;
  return q;
}

}  // namespace

Kinematics::Kinematics(const RobotModel& model) {
  nq_ = model.nq();
  nv_ = model.nv();
  const int nbody = static_cast<int>(model.bodies.size());
  if (nbody == 0) throw std::invalid_argument("Kinematics: model has no world body");
  bodies_.resize(nbody);
  dofs_.resize(nv_);
  for (int b = 0; b < nbody; ++b) {
    const Body& body = model.bodies[b];
    BodyData& data = bodies_[b];
    data.parent = body.parent;
    data.pos = body.pos;
    data.quat = body.quat.normalized();
    data.mass = body.inertial.mass;
    data.com = body.inertial.com;
    data.inertia = body.inertial.inertia;
    total_mass_ += data.mass;
    data.joint_begin = static_cast<int>(joints_.size());
    int previous_dof = b > 0 ? bodies_[body.parent].last_dof : -1;
    for (int joint_index : body.joints) {
      const Joint& joint = model.joints[joint_index];
      if (joint.qpos_address < 0 || joint.dof_address < 0)
        throw std::invalid_argument("Kinematics: RobotModel::Finalize() has not been called");
      JointData j;
      j.type = joint.type;
      j.qpos_address = joint.qpos_address;
      j.dof_address = joint.dof_address;
      j.pos = joint.pos;
      j.axis = joint.axis.norm() > 0 ? joint.axis.normalized() : Vec3::UnitZ();
      j.ref = joint.ref;
      joints_.push_back(j);
      for (int k = 0; k < joint.dof_size(); ++k) {
        const int dof = joint.dof_address + k;
        DofData& d = dofs_.at(dof);
        d.body = b;
        d.parent = previous_dof;
        d.rotational = joint.type == JointType::kHinge || joint.type == JointType::kBall ||
                       (joint.type == JointType::kFree && k >= 3);
        d.armature = joint.armature;
        previous_dof = dof;
      }
    }
    data.joint_end = static_cast<int>(joints_.size());
    data.last_dof = previous_dof;
    data.single_centred_hinge = data.joint_end - data.joint_begin == 1 &&
                                joints_[data.joint_begin].type == JointType::kHinge &&
                                joints_[data.joint_begin].pos.isZero(0.0);
  }
  for (const Site& site : model.sites) {
    SiteData s;
    s.body = site.body;
    s.pos = site.pos;
    s.rot = site.quat.normalized().toRotationMatrix();
    s.rotated = !site.quat.normalized().isApprox(Quat::Identity(), 0.0);
    sites_.push_back(s);
  }
  body_pos_.assign(nbody, Vec3::Zero());
  body_quat_.assign(nbody, Quat::Identity());
  body_rot_.assign(nbody, Mat3::Identity());
  body_com_.assign(nbody, Vec3::Zero());
  site_pos_.assign(sites_.size(), Vec3::Zero());
  site_rot_.assign(sites_.size(), Mat3::Identity());
  composite_mass_.assign(nbody, 0.0);
  composite_moment_.assign(nbody, Vec3::Zero());
  composite_inertia_.assign(nbody, Mat3::Zero());
  dof_omega_.assign(nv_, Vec3::Zero());
  dof_velocity_.assign(nv_, Vec3::Zero());
  ComputeForward(model.ReferenceQpos());
}

void Kinematics::ApplyJoints(const BodyData& body, const Eigen::Ref<const VecX>& qpos, Vec3* pos_out, Quat* quat_out,
                             bool* orient_dofs_by_body) {
  Vec3& pos = *pos_out;
  Quat& quat = *quat_out;
  for (int ji = body.joint_begin; ji < body.joint_end; ++ji) {
    const JointData& joint = joints_[ji];
    const int qa = joint.qpos_address;
    const int da = joint.dof_address;
    switch (joint.type) {
      case JointType::kFree: {
        pos = qpos.segment<3>(qa);
        quat = QuatFromQpos(qpos, qa + 3);
        for (int k = 0; k < 3; ++k) {
          dofs_[da + k].axis = Vec3::Unit(k);
          dofs_[da + k].anchor = pos;
          dofs_[da + 3 + k].anchor = pos;
        }
        *orient_dofs_by_body = true;
        break;
      }
      case JointType::kSlide: {
        const Vec3 axis = quat * joint.axis;
        dofs_[da].axis = axis;
        dofs_[da].anchor = pos + quat * joint.pos;
        pos += axis * (qpos[qa] - joint.ref);
        break;
      }
      case JointType::kHinge:
      case JointType::kBall: {
        const Vec3 anchor = pos + quat * joint.pos;
        if (joint.type == JointType::kHinge) {
          dofs_[da].axis = quat * joint.axis;
          dofs_[da].anchor = anchor;
          quat = quat * Quat(Eigen::AngleAxisd(qpos[qa] - joint.ref, joint.axis));
        } else {
          for (int k = 0; k < 3; ++k) dofs_[da + k].anchor = anchor;
          quat = quat * QuatFromQpos(qpos, qa);
          *orient_dofs_by_body = true;
        }
        // Rotation about the anchor, not about the body origin.
        pos = anchor - quat * joint.pos;
        break;
      }
    }
  }
}

void Kinematics::ComputeForward(const Eigen::Ref<const VecX>& qpos) {
  if (qpos.size() != nq_)
    throw std::invalid_argument("Kinematics: qpos has size " + std::to_string(qpos.size()) +
                                ", expected nq = " + std::to_string(nq_));
  const int nbody = static_cast<int>(bodies_.size());
  body_com_[0] = body_pos_[0] + body_rot_[0] * bodies_[0].com;
  for (int b = 1; b < nbody; ++b) {
    const BodyData& body = bodies_[b];
    const int parent = body.parent;
    // The body frame in the world, before its joints move it.
    Vec3 pos = body_pos_[parent] + body_rot_[parent] * body.pos;
    Quat quat = body_quat_[parent] * body.quat;
    bool orient_dofs_by_body = false;  // free and ball dofs take the body's final axes
    if (body.single_centred_hinge) {
      // The common case, kept cheap: one hinge through the body origin. Its world axis is the
      // same before and after its own rotation, so it is read off the final frame below.
      const JointData& joint = joints_[body.joint_begin];
      const double half = 0.5 * (qpos[joint.qpos_address] - joint.ref);
      const double s = std::sin(half);
      quat = quat * Quat(std::cos(half), s * joint.axis.x(), s * joint.axis.y(), s * joint.axis.z());
    } else if (body.joint_end > body.joint_begin) {
      ApplyJoints(body, qpos, &pos, &quat, &orient_dofs_by_body);
    }
    quat.normalize();
    const Mat3 rot = quat.toRotationMatrix();
    body_quat_[b] = quat;
    body_rot_[b] = rot;
    body_pos_[b] = pos;
    body_com_[b] = pos + rot * body.com;
    if (body.single_centred_hinge) {
      const JointData& joint = joints_[body.joint_begin];
      dofs_[joint.dof_address].axis = rot * joint.axis;
      dofs_[joint.dof_address].anchor = pos;
    } else if (orient_dofs_by_body) {
      // MuJoCo's convention: the rotational dofs of free and ball joints turn about the axes of
      // the body's final frame.
      for (int ji = body.joint_begin; ji < body.joint_end; ++ji) {
        const JointData& joint = joints_[ji];
        const int first = joint.dof_address + (joint.type == JointType::kFree ? 3 : 0);
        if (joint.type == JointType::kFree || joint.type == JointType::kBall)
          for (int k = 0; k < 3; ++k) dofs_[first + k].axis = rot.col(k);
      }
    }
  }
  for (size_t s = 0; s < sites_.size(); ++s) {
    const SiteData& site = sites_[s];
    const Mat3& rot = body_rot_[site.body];
    site_pos_[s] = body_pos_[site.body] + rot * site.pos;
    site_rot_[s] = site.rotated ? Mat3(rot * site.rot) : rot;
  }
}

Vec3 Kinematics::CenterOfMass() const {
  if (!(total_mass_ > 0.0)) return Vec3::Zero();
  Vec3 weighted = Vec3::Zero();
  for (size_t b = 0; b < bodies_.size(); ++b) weighted += bodies_[b].mass * body_com_[b];
  return weighted / total_mass_;
}

void Kinematics::CheckSize(Matrix3X* jac) const {
  if (jac != nullptr && jac->cols() != nv_) jac->resize(3, nv_);
}

void Kinematics::PointJacobian(int body, const Vec3& world_point, Matrix3X* jacp, Matrix3X* jacr) const {
  CheckSize(jacp);
  CheckSize(jacr);
  if (jacp) jacp->setZero();
  if (jacr) jacr->setZero();
  for (int d = bodies_.at(body).last_dof; d >= 0; d = dofs_[d].parent) {
    const DofData& dof = dofs_[d];
    if (dof.rotational) {
      if (jacp) jacp->col(d) = dof.axis.cross(world_point - dof.anchor);
      if (jacr) jacr->col(d) = dof.axis;
    } else if (jacp) {
      jacp->col(d) = dof.axis;
    }
  }
}

void Kinematics::BodyJacobian(int body, Matrix3X* jacp, Matrix3X* jacr) const {
  PointJacobian(body, body_pos_.at(body), jacp, jacr);
}

void Kinematics::BodyComJacobian(int body, Matrix3X* jacp, Matrix3X* jacr) const {
  PointJacobian(body, body_com_.at(body), jacp, jacr);
}

void Kinematics::SiteJacobian(int site, Matrix3X* jacp, Matrix3X* jacr) const {
  PointJacobian(sites_.at(site).body, site_pos_[site], jacp, jacr);
}

void Kinematics::CenterOfMassJacobian(Matrix3X* jacp) const {
  CheckSize(jacp);
  jacp->setZero();
  if (!(total_mass_ > 0.0)) return;
  // d(com)/dq = sum over bodies of (m_b / M) * J_com(b); each dof contributes through every
  // body below it.
  for (size_t b = 1; b < bodies_.size(); ++b) {
    const double weight = bodies_[b].mass / total_mass_;
    if (weight == 0.0) continue;
    for (int d = bodies_[b].last_dof; d >= 0; d = dofs_[d].parent) {
      const DofData& dof = dofs_[d];
      if (dof.rotational)
        jacp->col(d) += weight * dof.axis.cross(body_com_[b] - dof.anchor);
      else
        jacp->col(d) += weight * dof.axis;
    }
  }
}

void Kinematics::ComputeMassMatrix(MatX* mass_matrix) {
  MatX& M = *mass_matrix;
  if (M.rows() != nv_ || M.cols() != nv_) M.resize(nv_, nv_);
  M.setZero();
  const int nbody = static_cast<int>(bodies_.size());
  // Spatial quantities about one reference point near the bodies keeps round-off small.
  const Vec3 reference = CenterOfMass();
  for (int b = 0; b < nbody; ++b) {
    const BodyData& body = bodies_[b];
    const Vec3 offset = body_com_[b] - reference;
    const Mat3& R = body_rot_[b];
    composite_mass_[b] = body.mass;
    composite_moment_[b] = body.mass * offset;
    composite_inertia_[b] = R * body.inertia * R.transpose() +
                            body.mass * (offset.squaredNorm() * Mat3::Identity() - offset * offset.transpose());
  }
  for (int b = nbody - 1; b > 0; --b) {
    const int parent = bodies_[b].parent;
    composite_mass_[parent] += composite_mass_[b];
    composite_moment_[parent] += composite_moment_[b];
    composite_inertia_[parent] += composite_inertia_[b];
  }
  // Each dof's motion as (angular velocity, velocity of the material point at the reference).
  for (int d = 0; d < nv_; ++d) {
    const DofData& dof = dofs_[d];
    if (dof.rotational) {
      dof_omega_[d] = dof.axis;
      dof_velocity_[d] = (dof.anchor - reference).cross(dof.axis);
    } else {
      dof_omega_[d].setZero();
      dof_velocity_[d] = dof.axis;
    }
  }
  // M(i, j) = S_j' * I_composite(body(i)) * S_i for every dof j on the path from i to the root.
  for (int i = 0; i < nv_; ++i) {
    const int b = dofs_[i].body;
    const Vec3& omega = dof_omega_[i];
    const Vec3& velocity = dof_velocity_[i];
    const Vec3 force = composite_mass_[b] * velocity + omega.cross(composite_moment_[b]);
    const Vec3 torque = composite_inertia_[b] * omega + composite_moment_[b].cross(velocity);
    for (int j = i; j >= 0; j = dofs_[j].parent) {
      const double value = dof_omega_[j].dot(torque) + dof_velocity_[j].dot(force);
      M(i, j) = value;
      M(j, i) = value;
    }
    M(i, i) += dofs_[i].armature;
  }
}

}  // namespace rfb::sim
