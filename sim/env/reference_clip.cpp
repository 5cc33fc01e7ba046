#include "sim/env/reference_clip.h"

#include <algorithm>
#include <cmath>

#include "sim/kin/kinematics.h"
#include "sim/util/error.h"

namespace rfb::sim {
namespace {

Quat QuatAt(const RowMatrix& quats, int frame, int body) {
  const auto q = quats.row(frame).segment<4>(4 * body);
  return Quat(q[0], q[1], q[2], q[3]);
}

Vec3 Vec3At(const RowMatrix& m, int frame, int body) { return m.row(frame).segment<3>(3 * body).transpose(); }

// World angular velocity that turns `from` into `to` in `seconds`.
Vec3 AngularVelocity(const Quat& from, const Quat& to, double seconds) {
  Quat delta = to * from.conjugate();
  if (delta.w() < 0.0) delta.coeffs() *= -1.0;  // the short way round
  const Eigen::AngleAxisd aa(delta.normalized());
  return aa.axis() * aa.angle() / seconds;
}

}  // namespace

int ReferenceClip::FindBody(const std::string& body) const {
  const auto it = std::find(body_names.begin(), body_names.end(), body);
  return it == body_names.end() ? -1 : static_cast<int>(it - body_names.begin());
}

int ReferenceClip::FindJoint(const std::string& joint) const {
  const auto it = std::find(joint_names.begin(), joint_names.end(), joint);
  return it == joint_names.end() ? -1 : static_cast<int>(it - joint_names.begin());
}

void ValidateReferenceClip(const ReferenceClip& clip) {
  const std::string where = (clip.source.empty() ? clip.name : clip.source) + ": ";
  if (!(clip.fps > 0.0) || !std::isfinite(clip.fps)) throw InputError(where + "fps: expected a positive frame rate");
  const int T = clip.frames();
  if (T < 2) throw InputError(where + "joint_pos: expected at least 2 frames, found " + std::to_string(T));
  const int J = static_cast<int>(clip.joint_names.size());
  const int B = static_cast<int>(clip.body_names.size());
  auto check = [&](const RowMatrix& m, int cols, const char* field) {
    if (m.rows() != T || m.cols() != cols)
      throw InputError(where + field + ": expected " + std::to_string(T) + " x " + std::to_string(cols) + ", found " +
                       std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
    if (!m.allFinite()) throw InputError(where + field + ": holds non-finite values");
  };
  check(clip.joint_pos, J, "joint_pos");
  check(clip.joint_vel, J, "joint_vel");
  check(clip.body_pos_w, 3 * B, "body_pos_w");
  check(clip.body_quat_w, 4 * B, "body_quat_w");
  check(clip.body_lin_vel_w, 3 * B, "body_lin_vel_w");
  check(clip.body_ang_vel_w, 3 * B, "body_ang_vel_w");
  for (int t = 0; t < T; ++t)
    for (int b = 0; b < B; ++b) {
      const double norm = clip.body_quat_w.row(t).segment<4>(4 * b).norm();
      if (std::abs(norm - 1.0) > 1e-3)
        throw InputError(where + "body_quat_w: frame " + std::to_string(t) + ", body '" + clip.body_names[b] +
                         "': expected a unit quaternion, norm " + std::to_string(norm));
    }
}

ReferenceClip ReferenceClipFromQpos(const RobotModel& model, const RowMatrix& qpos, double fps, const std::string& name) {
  if (qpos.cols() != model.nq())
    throw InputError(name + ": qpos has " + std::to_string(qpos.cols()) + " columns; the model has nq = " + std::to_string(model.nq()));
  if (qpos.rows() < 2) throw InputError(name + ": expected at least 2 frames");
  if (!(fps > 0.0)) throw InputError(name + ": expected fps > 0");
  ReferenceClip clip;
  clip.name = name;
  clip.fps = fps;
  std::vector<int> hinge_qpos;
  for (const Joint& j : model.joints)
    if (j.type == JointType::kHinge) {
      clip.joint_names.push_back(j.name);
      hinge_qpos.push_back(j.qpos_address);
    }
  for (size_t b = 1; b < model.bodies.size(); ++b) clip.body_names.push_back(model.bodies[b].name);
  const int T = static_cast<int>(qpos.rows());
  const int J = static_cast<int>(hinge_qpos.size());
  const int B = static_cast<int>(clip.body_names.size());
  clip.joint_pos.resize(T, J);
  clip.body_pos_w.resize(T, 3 * B);
  clip.body_quat_w.resize(T, 4 * B);
  Kinematics kin(model);
  for (int t = 0; t < T; ++t) {
    kin.ComputeForward(qpos.row(t).transpose());
    for (int j = 0; j < J; ++j) clip.joint_pos(t, j) = qpos(t, hinge_qpos[j]);
    for (int b = 0; b < B; ++b) {
      clip.body_pos_w.row(t).segment<3>(3 * b) = kin.body_position(b + 1).transpose();
      Quat q = kin.body_quaternion(b + 1).normalized();
      if (t > 0 && q.coeffs().dot(QuatAt(clip.body_quat_w, t - 1, b).coeffs()) < 0.0) q.coeffs() *= -1.0;
      clip.body_quat_w.row(t).segment<4>(4 * b) << q.w(), q.x(), q.y(), q.z();
    }
  }
  clip.joint_vel.resize(T, J);
  clip.body_lin_vel_w.resize(T, 3 * B);
  clip.body_ang_vel_w.resize(T, 3 * B);
  for (int t = 0; t < T; ++t) {
    const int a = std::max(0, t - 1), b = std::min(T - 1, t + 1);
    const double span = (b - a) / fps;
    clip.joint_vel.row(t) = (clip.joint_pos.row(b) - clip.joint_pos.row(a)) / span;
    clip.body_lin_vel_w.row(t) = (clip.body_pos_w.row(b) - clip.body_pos_w.row(a)) / span;
    for (int body = 0; body < B; ++body)
      clip.body_ang_vel_w.row(t).segment<3>(3 * body) =
          AngularVelocity(QuatAt(clip.body_quat_w, a, body), QuatAt(clip.body_quat_w, b, body), span).transpose();
  }
  return clip;
}

JointSpeedPeak PeakJointSpeed(const ReferenceClip& clip) {
  JointSpeedPeak peak;
  for (int t = 0; t < clip.frames(); ++t)
    for (int j = 0; j < static_cast<int>(clip.joint_vel.cols()); ++j)
      if (std::abs(clip.joint_vel(t, j)) > peak.speed) peak = {std::abs(clip.joint_vel(t, j)), j, t};
  return peak;
}

void SampleReferenceClip(const ReferenceClip& clip, double t, const std::vector<int>& bodies, ReferenceSample* out) {
  const int T = clip.frames();
  const double x = std::clamp(t * clip.fps, 0.0, static_cast<double>(T - 1));
  const int f0 = std::min(static_cast<int>(std::floor(x)), T - 1);
  const int f1 = std::min(f0 + 1, T - 1);
  const double w = x - f0;
  out->joint_pos = (1.0 - w) * clip.joint_pos.row(f0).transpose() + w * clip.joint_pos.row(f1).transpose();
  out->joint_vel = (1.0 - w) * clip.joint_vel.row(f0).transpose() + w * clip.joint_vel.row(f1).transpose();
  const size_t n = bodies.size();
  out->body_pos.resize(n);
  out->body_quat.resize(n);
  out->body_lin_vel.resize(n);
  out->body_ang_vel.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const int b = bodies[i];
    out->body_pos[i] = (1.0 - w) * Vec3At(clip.body_pos_w, f0, b) + w * Vec3At(clip.body_pos_w, f1, b);
    out->body_lin_vel[i] = (1.0 - w) * Vec3At(clip.body_lin_vel_w, f0, b) + w * Vec3At(clip.body_lin_vel_w, f1, b);
    out->body_ang_vel[i] = (1.0 - w) * Vec3At(clip.body_ang_vel_w, f0, b) + w * Vec3At(clip.body_ang_vel_w, f1, b);
    out->body_quat[i] = QuatAt(clip.body_quat_w, f0, b).normalized().slerp(w, QuatAt(clip.body_quat_w, f1, b).normalized());
  }
}

}  // namespace rfb::sim
