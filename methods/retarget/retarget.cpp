#include "methods/retarget/retarget.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "methods/retarget/body_frames.h"
#include "sim/model/load_model.h"
#include "sim/util/error.h"

namespace rfb::retarget {

using motion::Joint;
using sim::Quat;

const std::vector<Keypoint>& DefaultKeypoints() {
  // GMR's G1 <- SMPL map with joint-centre sites of data/robots/g1/g1_29dof.xml. Two choices
  // differ from GMR's body names: the shoulder is the shoulder-roll site (the G1's shoulder
  // joint centre; GMR's shoulder-yaw link origin is 10 cm down the upper arm), and the torso
  // (SMPL spine3, at the chest) has no position target because the G1's torso link origin is
  // at the waist: it is matched by orientation only.
  static const std::vector<Keypoint> keypoints = {
      {"pelvis", "pelvis", motion::kPelvis, 0.9, 100, 100},
      {"left_hip", "left_hip_roll", motion::kLeftHip, 0.9, 0, 0},
      {"right_hip", "right_hip_roll", motion::kRightHip, 0.9, 0, 0},
      {"left_knee", "left_knee", motion::kLeftKnee, 0.9, 0, 10},
      {"right_knee", "right_knee", motion::kRightKnee, 0.9, 0, 10},
      {"left_toe", "left_toe", motion::kLeftFoot, 0.9, 100, 100},
      {"right_toe", "right_toe", motion::kRightFoot, 0.9, 100, 100},
      {"left_shoulder", "left_shoulder_roll", motion::kLeftShoulder, 0.8, 0, 10},
      {"right_shoulder", "right_shoulder_roll", motion::kRightShoulder, 0.8, 0, 10},
      {"left_elbow", "left_elbow", motion::kLeftElbow, 0.8, 0, 10},
      {"right_elbow", "right_elbow", motion::kRightElbow, 0.8, 0, 10},
      {"left_wrist", "left_wrist_yaw", motion::kLeftWrist, 0.8, 0, 10},
      {"right_wrist", "right_wrist_yaw", motion::kRightWrist, 0.8, 0, 10},
  };
  return keypoints;
}

const std::array<std::string, 6>& SolePointSites() {
  static const std::array<std::string, 6> names = {"left_heel", "left_toe", "left_sole",
                                                   "right_heel", "right_toe", "right_sole"};
  return names;
}

void ValidateHumanJoints(const motion::JointPositions& joints, const std::string& source) {
  const std::string where = source.empty() ? "motion" : source;
  if (joints.cols() != 3 * motion::kNumJoints)
    ThrowInputError(where, 0, "expected " + std::to_string(motion::kNumJoints) + " joints (" +
                                  std::to_string(3 * motion::kNumJoints) + " columns), found " +
                                  std::to_string(joints.cols()) + " columns");
  if (joints.rows() < 2)
    ThrowInputError(where, 0, "expected at least 2 frames, found " + std::to_string(joints.rows()));
  for (Eigen::Index t = 0; t < joints.rows(); ++t)
    for (Eigen::Index c = 0; c < joints.cols(); ++c)
      if (!std::isfinite(joints(t, c)))
        ThrowInputError(where, 0, "non-finite value at frame " + std::to_string(t) + ", joint " +
                                      motion::JointNames()[c / 3] + " (expected finite positions)");
  for (Eigen::Index t = 0; t < joints.rows(); ++t)
    for (int j = 1; j < motion::kNumJoints; ++j) {
      const double length =
          (motion::JointAt(joints, static_cast<int>(t), j) - motion::JointAt(joints, static_cast<int>(t), motion::kParents[j])).norm();
      if (!(length > 1e-6))
        ThrowInputError(where, 0, "zero-length bone " + motion::JointNames()[motion::kParents[j]] + " -> " +
                                      motion::JointNames()[j] + " at frame " + std::to_string(t) +
                                      " (expected every bone longer than 1e-6 m)");
    }
}

RowMatrix ResampleLinear(const RowMatrix& frames, double from_fps, double to_fps) {
  if (!(from_fps > 0) || !(to_fps > 0)) throw std::invalid_argument("ResampleLinear: frame rates must be positive");
  if (frames.rows() < 1) return frames;
  const double duration = (frames.rows() - 1) / from_fps;
  const Eigen::Index out_rows = static_cast<Eigen::Index>(std::floor(duration * to_fps + 1e-9)) + 1;
  RowMatrix out(out_rows, frames.cols());
  for (Eigen::Index i = 0; i < out_rows; ++i) {
    const double source = i * from_fps / to_fps;
    const Eigen::Index i0 = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(source)), frames.rows() - 1);
    const Eigen::Index i1 = std::min<Eigen::Index>(i0 + 1, frames.rows() - 1);
    const double f = source - static_cast<double>(i0);
    out.row(i) = (1.0 - f) * frames.row(i0) + f * frames.row(i1);
  }
  return out;
}

namespace {

constexpr int kRootDofs = 6;
// Height of the G1's ankle-roll axis above its sole plane (the sole sites sit 0.035 m below it).
constexpr double kRobotAnkleHeightM = 0.035;
constexpr int kRootQpos = 7;

// The orientation tasks: a G1 site whose frame follows a frame derived from bone directions.
enum class FrameKind { kPelvis, kTorso, kLeftShin, kRightShin, kLeftFoot, kRightFoot, kLeftForearm, kRightForearm };
constexpr int kNumFrames = 8;
const char* const kFrameSites[kNumFrames] = {"pelvis",    "torso",     "left_knee",  "right_knee",
                                             "left_toe",  "right_toe", "left_elbow", "right_elbow"};

// Positions of the points the frames are built from (robot world), for one frame of motion.
struct FramePoints {
  Vec3 pelvis, spine1, spine3, neck, left_collar, right_collar;
  Vec3 hip[2], knee[2], ankle[2], toe[2], shoulder[2], elbow[2], wrist[2];  // [0] left, [1] right
};

FramePoints HumanPoints(const RowMatrix& joints, Eigen::Index t) {
  auto at = [&](int j) { return Vec3(joints.row(t).segment<3>(3 * j).transpose()); };
  FramePoints p;
  p.pelvis = at(motion::kPelvis);
  p.spine1 = at(motion::kSpine1);
  p.spine3 = at(motion::kSpine3);
  p.neck = at(motion::kNeck);
  p.left_collar = at(motion::kLeftCollar);
  p.right_collar = at(motion::kRightCollar);
  const int hips[2] = {motion::kLeftHip, motion::kRightHip}, knees[2] = {motion::kLeftKnee, motion::kRightKnee},
            ankles[2] = {motion::kLeftAnkle, motion::kRightAnkle}, toes[2] = {motion::kLeftFoot, motion::kRightFoot},
            shoulders[2] = {motion::kLeftShoulder, motion::kRightShoulder},
            elbows[2] = {motion::kLeftElbow, motion::kRightElbow}, wrists[2] = {motion::kLeftWrist, motion::kRightWrist};
  for (int s = 0; s < 2; ++s) {
    p.hip[s] = at(hips[s]);
    p.knee[s] = at(knees[s]);
    p.ankle[s] = at(ankles[s]);
    p.toe[s] = at(toes[s]);
    p.shoulder[s] = at(shoulders[s]);
    p.elbow[s] = at(elbows[s]);
    p.wrist[s] = at(wrists[s]);
  }
  return p;
}

// Bone-direction frames of the limbs and feet given the trunk frames (the fallback axes).
Mat3 LimbFrame(FrameKind kind, const FramePoints& p, const Mat3& pelvis, const Mat3& torso, const double flat_pitch[2]) {
  switch (kind) {
    case FrameKind::kLeftShin:
    case FrameKind::kRightShin: {
      const int s = kind == FrameKind::kLeftShin ? 0 : 1;
      return HingeSegmentFrame(p.hip[s], p.knee[s], p.ankle[s], pelvis.col(1), 1.0, 2);
    }
    case FrameKind::kLeftFoot:
    case FrameKind::kRightFoot: {
      const int s = kind == FrameKind::kLeftFoot ? 0 : 1;
      const Mat3 shin = HingeSegmentFrame(p.hip[s], p.knee[s], p.ankle[s], pelvis.col(1), 1.0, 2);
      return FootFrame(p.ankle[s], p.toe[s], flat_pitch[s], shin.col(1));
    }
    case FrameKind::kLeftForearm:
    case FrameKind::kRightForearm: {
      const int s = kind == FrameKind::kLeftForearm ? 0 : 1;
      return HingeSegmentFrame(p.shoulder[s], p.elbow[s], p.wrist[s], torso.col(1), -1.0, 0);
    }
    default:
      return Mat3::Identity();
  }
}

Vec3 RotationError(const Mat3& target, const Mat3& current) {
  const Eigen::AngleAxisd aa(Quat(target * current.transpose()).normalized());
  return aa.angle() * aa.axis();
}

Eigen::Vector4d Wxyz(const Quat& q) { return {q.w(), q.x(), q.y(), q.z()}; }

}  // namespace

struct Retargeter::Impl {
  RetargetOptions options;
  sim::RobotModel model;
  std::vector<Keypoint> keypoints;
  std::vector<int> keypoint_sites;
  int frame_sites[kNumFrames] = {};
  Mat3 frame_offset[kNumFrames];     // link frame in the derived frame (from the stand pose)
  std::vector<int> sole_sites;
  // Ancestor dofs of each site's body (sorted), to assemble the normal equations sparsely.
  std::vector<std::vector<int>> site_dofs;
  sim::VecX stand_qpos;
  std::vector<int> hinge_qpos;       // qpos address of every hinge (29), qpos order
  std::vector<int> hinge_dof;
  sim::VecX lower, upper;            // joint ranges of the hinges
  sim::VecX max_speed;               // speed limit of the hinges (rad/s), with velocity_limit
  std::vector<std::string> joint_names, body_names;
  double robot_pelvis_height = 0.0;  // pelvis above the soles, straight legs (zero pose)
  double robot_flat_pitch = 0.0;     // pitch of ankle roll -> toe site when the sole is flat
  int nq = 0, nv = 0;

  int Site(const std::string& name) const {
    const int s = model.FindSite(name);
    if (s < 0) ThrowInputError(options.model_path, 0, "the robot model has no site '" + name + "' (retargeting needs it)");
    return s;
  }
};

namespace {

// Everything one clip's IK needs: targets of the current frame and scratch buffers.
struct Solver {
  const Retargeter::Impl& r;
  sim::Kinematics kin;
  std::vector<Vec3> position_targets;
  std::vector<double> position_weights;
  Mat3 rotation_targets[kNumFrames];
  double rotation_weights[kNumFrames] = {};
  double floor_weight = 100.0;  // sole sites below z = 0 are pushed up with this weight
  // No-slip: a sole site that was within contact height in the previous frame and still is keeps
  // its previous horizontal position (weight no_slip_weight; 0 = off).
  double no_slip_weight = 0.0;
  double contact_height = 0.02;
  bool has_previous = false;
  std::vector<Vec3> previous_soles;
  sim::Matrix3X jacp, jacr;
  Eigen::MatrixXd H;
  Eigen::VectorXd g, delta;
  sim::VecX lower, upper;  // bounds of the hinges for this frame
  Eigen::LLT<Eigen::MatrixXd> llt;

  explicit Solver(const Retargeter::Impl& impl)
      : r(impl), kin(impl.model), position_targets(impl.keypoints.size()), position_weights(impl.keypoints.size()),
        jacp(3, impl.nv), jacr(3, impl.nv), H(impl.nv, impl.nv), g(impl.nv), delta(impl.nv), llt(impl.nv) {}

  // The objective the steps minimise, at the configuration of the last ComputeForward: the
  // weighted task errors, in units of a weight-100 position task (metres).
  double TaskError() const {
    constexpr double kReference = 100.0;
    double sum = 0.0;
    for (std::size_t k = 0; k < position_targets.size(); ++k)
      if (position_weights[k] > 0)
        sum += std::pow(position_weights[k] / kReference, 2) *
               (position_targets[k] - kin.site_position(r.keypoint_sites[k])).squaredNorm();
    for (int f = 0; f < kNumFrames; ++f)
      if (rotation_weights[f] > 0)
        sum += std::pow(rotation_weights[f] / kReference, 2) *
               RotationError(rotation_targets[f], kin.site_rotation(r.frame_sites[f])).squaredNorm();
    for (int site : r.sole_sites)
      sum += std::pow(floor_weight / kReference, 2) * std::pow(std::min(0.0, kin.site_position(site).z()), 2);
    for (std::size_t i = 0; i < r.sole_sites.size(); ++i)
      if (NoSlipActive(i)) sum += std::pow(no_slip_weight / kReference, 2) * NoSlipError(i).squaredNorm();
    return std::sqrt(sum);
  }

  bool NoSlipActive(std::size_t i) const {
    return no_slip_weight > 0 && has_previous && previous_soles[i].z() <= contact_height &&
           kin.site_position(r.sole_sites[i]).z() <= contact_height;
  }
  Vec3 NoSlipError(std::size_t i) const {
    Vec3 e = previous_soles[i] - kin.site_position(r.sole_sites[i]);
    e.z() = 0.0;
    return e;
  }

  // Adds w^2 J^T J and w^2 J^T e of one task; `rows` selects the rows of a position task
  // (bit 0 x, 1 y, 2 z).
  void AddTask(int site, const Vec3& error, double weight, bool rotation, int rows = 7) {
    if (rotation)
      kin.SiteJacobian(site, nullptr, &jacr);
    else
      kin.SiteJacobian(site, &jacp, nullptr);
    sim::Matrix3X& J = rotation ? jacr : jacp;
    for (int row = 0; row < 3; ++row)
      if (!(rows & (1 << row))) J.row(row).setZero();
    const std::vector<int>& dofs = r.site_dofs[site];
    const double w2 = weight * weight;
    for (std::size_t a = 0; a < dofs.size(); ++a) {
      const int i = dofs[a];
      g(i) += w2 * J.col(i).dot(error);
      for (std::size_t b = a; b < dofs.size(); ++b) {
        const int j = dofs[b];
        const double h = w2 * J.col(i).dot(J.col(j));
        H(i, j) += h;
        if (i != j) H(j, i) += h;
      }
    }
  }

  // One damped least-squares step with the hinge bounds as an active set; returns the step.
  const Eigen::VectorXd& Step(const sim::VecX& q, double damping) {
    H.setZero();
    g.setZero();
    for (std::size_t k = 0; k < position_targets.size(); ++k) {
      if (!(position_weights[k] > 0)) continue;
      const int site = r.keypoint_sites[k];
      AddTask(site, position_targets[k] - kin.site_position(site), position_weights[k], false);
    }
    for (int f = 0; f < kNumFrames; ++f) {
      if (!(rotation_weights[f] > 0)) continue;
      const int site = r.frame_sites[f];
      AddTask(site, RotationError(rotation_targets[f], kin.site_rotation(site)), rotation_weights[f], true);
    }
    // The floor as a one-sided task: only sole points below it are pushed up.
    for (int site : r.sole_sites) {
      const double z = kin.site_position(site).z();
      if (z < 0) AddTask(site, Vec3(0, 0, -z), floor_weight, false, 4);
    }
    for (std::size_t i = 0; i < r.sole_sites.size(); ++i)
      if (NoSlipActive(i)) AddTask(r.sole_sites[i], NoSlipError(i), no_slip_weight, false, 3);
    H.diagonal().array() += damping;
    const Eigen::MatrixXd H_free = H;
    const Eigen::VectorXd g_free = g;
    std::vector<char> fixed(r.nv, 0);
    llt.compute(H);
    delta = llt.solve(g);
    for (int pass = 0; pass < 4; ++pass) {
      bool changed = false;
      for (std::size_t h = 0; h < r.hinge_dof.size(); ++h) {
        const int d = r.hinge_dof[h];
        if (fixed[d]) continue;
        const double value = q(r.hinge_qpos[h]) + delta(d);
        if (value > upper(h) || value < lower(h)) {
          fixed[d] = 1;
          changed = true;
        }
      }
      if (!changed) break;
      // Fixed hinges move exactly to their bound; the others are solved for with that known.
      H = H_free;
      g = g_free;
      for (std::size_t h = 0; h < r.hinge_dof.size(); ++h) {
        const int d = r.hinge_dof[h];
        if (!fixed[d]) continue;
        const double qv = q(r.hinge_qpos[h]);
        const double target = std::clamp(qv + delta(d), lower(h), upper(h));
        delta(d) = target - qv;
      }
      for (int d = 0; d < r.nv; ++d) {
        if (!fixed[d]) continue;
        g -= H_free.col(d) * delta(d);
      }
      for (int d = 0; d < r.nv; ++d) {
        if (!fixed[d]) continue;
        const double value = delta(d);
        H.row(d).setZero();
        H.col(d).setZero();
        H(d, d) = 1.0;
        g(d) = value;
      }
      llt.compute(H);
      delta = llt.solve(g);
    }
    return delta;
  }

  void Integrate(const Eigen::VectorXd& step, sim::VecX* q) const {
    q->segment<3>(0) += step.segment<3>(0);
    Quat root((*q)(3), (*q)(4), (*q)(5), (*q)(6));
    const Vec3 w = step.segment<3>(3);
    const double angle = w.norm();
    if (angle > 0) root = root * Quat(Eigen::AngleAxisd(angle, w / angle));
    root.normalize();
    (*q)(3) = root.w();
    (*q)(4) = root.x();
    (*q)(5) = root.y();
    (*q)(6) = root.z();
    for (std::size_t h = 0; h < r.hinge_dof.size(); ++h) {
      double& value = (*q)(r.hinge_qpos[h]);
      value = std::clamp(value + step(r.hinge_dof[h]), lower(h), upper(h));
    }
  }

  // One IK stage from *q; returns iterations used and sets *converged.
  int Solve(sim::VecX* q, int max_iterations, bool* converged) {
    kin.ComputeForward(*q);
    double error = TaskError();
    sim::VecX trial(q->size());
    int iterations = 0;
    *converged = true;
    while (iterations < max_iterations) {
      double damping = r.options.damping;
      bool accepted = false;
      double new_error = error;
      for (int attempt = 0; attempt < 3 && !accepted; ++attempt, damping *= 100.0) {
        trial = *q;
        Integrate(Step(*q, damping), &trial);
        kin.ComputeForward(trial);
        new_error = TaskError();
        accepted = new_error <= error;
        if (!accepted) kin.ComputeForward(*q);
      }
      ++iterations;
      if (!accepted) break;  // no descent left: a (constrained) minimum
      *q = trial;
      const double improvement = error - new_error;
      error = new_error;
      if (improvement < r.options.convergence_tolerance) return iterations;
    }
    if (iterations >= max_iterations) *converged = false;
    return iterations;
  }
};

// Height of the human pelvis above the floor with straight legs and flat feet: the pelvis ->
// hip offset along the pelvis' up axis (mean over frames), the thigh and shin lengths (means),
// and the ankle's height over a flat foot (foot length times the sine of its flat pitch).
double HumanStraightPelvisHeight(const RowMatrix& joints, const double flat_pitch[2]) {
  double total = 0.0;
  for (int s = 0; s < 2; ++s) {
    double down = 0.0, thigh = 0.0, shin = 0.0, foot = 0.0;
    for (Eigen::Index t = 0; t < joints.rows(); ++t) {
      const FramePoints p = HumanPoints(joints, t);
      const Mat3 pelvis = TrunkFrame(p.hip[1], p.hip[0], p.spine1 - p.pelvis);
      down -= pelvis.col(2).dot(p.hip[s] - p.pelvis);
      thigh += (p.knee[s] - p.hip[s]).norm();
      shin += (p.ankle[s] - p.knee[s]).norm();
      foot += (p.toe[s] - p.ankle[s]).norm();
    }
    total += (down + thigh + shin + foot * std::sin(std::max(0.0, flat_pitch[s]))) / static_cast<double>(joints.rows());
  }
  return total / 2.0;
}

// Frames (at the output rate) where a human toe is planted (within 2 cm of the floor, moving
// less than 5 cm/s): [s][0]; and where the whole foot is, the ankle moving less than 5 cm/s too: [s][1].
struct Planted {
  bool toe[2] = {false, false};
  bool foot[2] = {false, false};
};
std::vector<Planted> PlantedFeet(const RowMatrix& joints, double fps) {
  const Eigen::Index T = joints.rows();
  std::vector<Planted> planted(T);
  for (Eigen::Index t = 0; t < T; ++t) {
    const Eigen::Index a = std::min(t, T - 2), b = a + 1;
    const FramePoints p = HumanPoints(joints, a), n = HumanPoints(joints, b);
    for (int s = 0; s < 2; ++s) {
      planted[t].toe[s] = HumanPoints(joints, t).toe[s].z() <= 0.02 && (n.toe[s] - p.toe[s]).norm() * fps < 0.05;
      planted[t].foot[s] = planted[t].toe[s] && (n.ankle[s] - p.ankle[s]).norm() * fps < 0.05;
    }
  }
  return planted;
}

// Pitch of each human foot (ankle -> toe) when it stands flat: the median over the frames where
// the toe is on the floor and still; asin(0.045 m / foot length) (the ankle's sole offset of
// bench/metrics HumanML3DFeet) when the clip has no such frame.
void HumanFlatPitch(const RowMatrix& joints, double fps, double out[2]) {
  for (int s = 0; s < 2; ++s) {
    std::vector<double> pitches;
    double length = 0.0;
    for (Eigen::Index t = 0; t < joints.rows(); ++t) {
      const FramePoints p = HumanPoints(joints, t);
      length += (p.toe[s] - p.ankle[s]).norm();
      if (t + 1 >= joints.rows()) continue;
      const FramePoints next = HumanPoints(joints, t + 1);
      const double speed = (next.toe[s] - p.toe[s]).norm() * fps;
      if (p.toe[s].z() < 0.02 && speed < 0.1) pitches.push_back(FootPitch(p.ankle[s], p.toe[s]));
    }
    length /= static_cast<double>(joints.rows());
    if (pitches.empty()) {
      out[s] = std::asin(std::clamp(0.045 / std::max(length, 0.05), 0.0, 0.9));
    } else {
      std::nth_element(pitches.begin(), pitches.begin() + pitches.size() / 2, pitches.end());
      out[s] = std::clamp(pitches[pitches.size() / 2], -0.5, 1.0);
    }
  }
}

}  // namespace

Retargeter::Retargeter(const RetargetOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.options = options;
  if (!(options.output_fps > 0) || !(options.input_fps > 0)) ThrowInputError("retarget", 0, "frame rates must be positive");
  if (options.max_iterations < 1) ThrowInputError("retarget", 0, "max_iterations must be at least 1");
  r.model = sim::LoadRobotModel(options.model_path);
  r.nq = r.model.nq();
  r.nv = r.model.nv();
  const int root_joint = r.model.bodies.size() > 1 && !r.model.bodies[1].joints.empty() ? r.model.bodies[1].joints[0] : -1;
  if (root_joint < 0 || r.model.joints[root_joint].type != sim::JointType::kFree)
    ThrowInputError(options.model_path, 0, "expected a floating base (free joint on the first body)");
  for (std::size_t j = 0; j < r.model.joints.size(); ++j) {
    const sim::Joint& joint = r.model.joints[j];
    if (joint.type == sim::JointType::kFree) continue;
    if (joint.type != sim::JointType::kHinge)
      ThrowInputError(options.model_path, 0, "joint '" + joint.name + "': expected hinge joints besides the base");
    r.hinge_qpos.push_back(joint.qpos_address);
    r.hinge_dof.push_back(joint.dof_address);
    r.joint_names.push_back(joint.name);
  }
  const int nh = static_cast<int>(r.hinge_qpos.size());
  r.lower.resize(nh);
  r.upper.resize(nh);
  int h = 0;
  for (const sim::Joint& joint : r.model.joints) {
    if (joint.type == sim::JointType::kFree) continue;
    r.lower(h) = joint.limited ? joint.range[0] : -1e9;
    r.upper(h) = joint.limited ? joint.range[1] : 1e9;
    ++h;
  }
  r.max_speed = sim::VecX::Constant(nh, options.max_joint_speed);
  if (!options.joint_speed_limits.empty()) {
    for (const auto& [name, speed] : options.joint_speed_limits) {
      if (std::find(r.joint_names.begin(), r.joint_names.end(), name) == r.joint_names.end())
        ThrowInputError("joint_speed_limits", 0, "'" + name + "' is not a hinge joint of " + options.model_path);
      if (!(speed > 0.0)) ThrowInputError("joint_speed_limits", 0, "the limit of '" + name + "' is not > 0 rad/s");
    }
    for (int k = 0; k < nh; ++k) {
      const auto it = options.joint_speed_limits.find(r.joint_names[k]);
      if (it == options.joint_speed_limits.end())
        ThrowInputError("joint_speed_limits", 0, "no limit for joint '" + r.joint_names[k] + "' (every hinge needs one)");
      r.max_speed(k) = it->second;
    }
  }
  for (std::size_t b = 1; b < r.model.bodies.size(); ++b) r.body_names.push_back(r.model.bodies[b].name);

  r.keypoints = DefaultKeypoints();
  for (Keypoint& k : r.keypoints) k.scale = (k.scale == 0.8 ? options.arm_scale : options.leg_scale);
  for (const Keypoint& k : r.keypoints) r.keypoint_sites.push_back(r.Site(k.robot_site));
  for (int f = 0; f < kNumFrames; ++f) r.frame_sites[f] = r.Site(kFrameSites[f]);
  for (const std::string& name : SolePointSites()) r.sole_sites.push_back(r.Site(name));

  // Ancestor dofs of every site.
  r.site_dofs.resize(r.model.sites.size());
  for (std::size_t s = 0; s < r.model.sites.size(); ++s) {
    std::vector<int>& dofs = r.site_dofs[s];
    for (int b = r.model.sites[s].body; b > 0; b = r.model.bodies[b].parent)
      for (int j : r.model.bodies[b].joints) {
        const sim::Joint& joint = r.model.joints[j];
        for (int d = 0; d < joint.dof_size(); ++d) dofs.push_back(joint.dof_address + d);
      }
    std::sort(dofs.begin(), dofs.end());
  }

  // The stand pose: first-frame guess and the calibration of the derived frames.
  r.stand_qpos = r.model.ReferenceQpos();
  for (const sim::Keyframe& key : r.model.keyframes)
    if (key.name == "stand" && key.qpos.size() == r.nq) r.stand_qpos = key.qpos;
  sim::Kinematics kin(r.model);
  sim::VecX zero = r.model.ReferenceQpos();
  zero.segment<3>(0).setZero();
  kin.ComputeForward(zero);
  auto site = [&](const char* name) { return kin.site_position(r.Site(name)); };
  r.robot_pelvis_height = site("pelvis").z() - 0.5 * (site("left_sole").z() + site("right_sole").z());

  sim::VecX stand = r.stand_qpos;
  stand.segment<3>(0).setZero();
  stand.segment<4>(3) << 1, 0, 0, 0;
  kin.ComputeForward(stand);
  FramePoints p;
  p.pelvis = site("pelvis");
  const char* sides[2] = {"left_", "right_"};
  for (int s = 0; s < 2; ++s) {
    const std::string side = sides[s];
    p.hip[s] = site((side + "hip_roll").c_str());
    p.knee[s] = site((side + "knee").c_str());
    p.ankle[s] = site((side + "ankle_roll").c_str());
    p.toe[s] = site((side + "toe").c_str());
    p.shoulder[s] = site((side + "shoulder_roll").c_str());
    p.elbow[s] = site((side + "elbow").c_str());
    p.wrist[s] = site((side + "wrist_yaw").c_str());
  }
  r.robot_flat_pitch = FootPitch(p.ankle[0], p.toe[0]);
  const double flat[2] = {r.robot_flat_pitch, FootPitch(p.ankle[1], p.toe[1])};
  const Mat3 pelvis = kin.site_rotation(r.frame_sites[0]);
  const Mat3 torso = kin.site_rotation(r.frame_sites[1]);
  for (int f = 0; f < kNumFrames; ++f) {
    const FrameKind kind = static_cast<FrameKind>(f);
    const Mat3 link = kin.site_rotation(r.frame_sites[f]);
    // The trunk frames are matched directly (an upright human trunk is an upright robot trunk).
    const Mat3 derived = (kind == FrameKind::kPelvis || kind == FrameKind::kTorso) ? link : LimbFrame(kind, p, pelvis, torso, flat);
    r.frame_offset[f] = derived.transpose() * link;
  }
}

Retargeter::~Retargeter() = default;

const RetargetOptions& Retargeter::options() const { return impl_->options; }
const sim::RobotModel& Retargeter::model() const { return impl_->model; }

ReferenceMotion Retargeter::Retarget(const motion::JointPositions& joints, const std::string& source) const {
  const Impl& r = *impl_;
  const RetargetOptions& o = r.options;
  ValidateHumanJoints(joints, source);
  const RowMatrix human = ResampleLinear(motion::ToRobotWorld(joints), o.input_fps, o.output_fps);
  const int T = static_cast<int>(human.rows());
  const int K = static_cast<int>(r.keypoints.size());

  ReferenceMotion out;
  out.fps = o.output_fps;
  out.joint_names = r.joint_names;
  out.body_names = r.body_names;
  double flat_pitch[2];
  HumanFlatPitch(human, o.output_fps, flat_pitch);
  out.height_ratio = o.height_ratio > 0 ? o.height_ratio
                                        : o.leg_reach_fraction * r.robot_pelvis_height /
                                              (o.leg_scale * HumanStraightPelvisHeight(human, flat_pitch));
  const std::vector<Planted> planted = PlantedFeet(human, o.output_fps);

  // Targets of every frame: scaled keypoints and derived orientations.
  out.keypoint_targets.resize(T, 3 * K);
  std::vector<std::array<Mat3, kNumFrames>> rotations(T);
  const double root_scale = out.height_ratio * r.keypoints[0].scale;
  for (int t = 0; t < T; ++t) {
    const FramePoints p = HumanPoints(human, t);
    const Vec3 root = root_scale * p.pelvis;
    for (int k = 0; k < K; ++k) {
      const Vec3 joint = human.row(t).segment<3>(3 * r.keypoints[k].human_joint).transpose();
      Vec3 target = k == 0 ? root : Vec3(root + out.height_ratio * r.keypoints[k].scale * (joint - p.pelvis));
      // Toe clearance near the floor is not scaled: below foot_clearance_m a toe target keeps
      // the human toe's height (a foot 2 cm up stays 2 cm up), above it the scaled height
      // continues from there.
      if ((k == 5 || k == 6) && o.foot_clearance_m > 0) {
        const double scale = root_scale;
        const double h = joint.z(), h0 = o.foot_clearance_m;
        target.z() = h <= h0 ? h : h0 + scale * (h - h0);
      }
      out.keypoint_targets.row(t).segment<3>(3 * k) = target.transpose();
    }
    const Mat3 pelvis = TrunkFrame(p.hip[1], p.hip[0], p.spine1 - p.pelvis);
    const Mat3 torso = TrunkFrame(p.right_collar, p.left_collar, p.neck - p.spine3);
    for (int f = 0; f < kNumFrames; ++f) {
      const FrameKind kind = static_cast<FrameKind>(f);
      const Mat3 derived = kind == FrameKind::kPelvis  ? pelvis
                           : kind == FrameKind::kTorso ? torso
                                                       : LimbFrame(kind, p, pelvis, torso, flat_pitch);
      rotations[t][f] = derived * r.frame_offset[f];
    }
  }

  // The IK, frame by frame, warm-started.
  Solver solver(r);
  solver.no_slip_weight = o.no_slip_weight;
  solver.contact_height = o.no_slip_height_m;
  out.qpos.resize(T, r.nq);
  out.frames.resize(T);
  sim::VecX q = r.stand_qpos;
  q.segment<3>(0) = out.keypoint_targets.row(0).segment<3>(0).transpose();
  const Quat root_start(rotations[0][0]);
  q.segment<4>(3) << root_start.w(), root_start.x(), root_start.y(), root_start.z();
  const int nh = static_cast<int>(r.hinge_qpos.size());
  const sim::VecX max_step = r.max_speed / o.output_fps;
  const int toe_keypoint[2] = {5, 6};
  const int foot_frame[2] = {static_cast<int>(FrameKind::kLeftFoot), static_cast<int>(FrameKind::kRightFoot)};
  int toe_start[2] = {-1, -1}, foot_start[2] = {-1, -1};
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < K; ++k) solver.position_targets[k] = out.keypoint_targets.row(t).segment<3>(3 * k).transpose();
    for (int f = 0; f < kNumFrames; ++f) solver.rotation_targets[f] = rotations[t][f];
    // A planted human foot holds its robot foot where the stance began, with more weight.
    double toe_boost[2] = {1.0, 1.0}, foot_boost[2] = {1.0, 1.0};
    for (int s = 0; s < 2; ++s) {
      toe_start[s] = planted[t].toe[s] ? (toe_start[s] < 0 ? t : toe_start[s]) : -1;
      foot_start[s] = planted[t].foot[s] ? (foot_start[s] < 0 ? t : foot_start[s]) : -1;
      if (toe_start[s] >= 0) {
        toe_boost[s] = o.planted_foot_weight_factor;
        solver.position_targets[toe_keypoint[s]] =
            out.keypoint_targets.row(toe_start[s]).segment<3>(3 * toe_keypoint[s]).transpose();
      }
      if (foot_start[s] >= 0) {
        foot_boost[s] = o.planted_foot_weight_factor;
        solver.rotation_targets[foot_frame[s]] = rotations[foot_start[s]][foot_frame[s]];
      }
    }
    solver.lower = r.lower;
    solver.upper = r.upper;
    sim::VecX previous = q;
    if (o.velocity_limit && t > 0)
      for (int h = 0; h < nh; ++h) {
        solver.lower(h) = std::max(r.lower(h), previous(r.hinge_qpos[h]) - max_step(h));
        solver.upper(h) = std::min(r.upper(h), previous(r.hinge_qpos[h]) + max_step(h));
      }
    const int iterations = t == 0 ? std::max(o.first_frame_iterations, o.max_iterations) : o.max_iterations;
    FrameDiagnostics& diag = out.frames[t];
    bool converged1 = true, converged2 = true;
    for (int stage = 1; stage <= 2; ++stage) {
      for (int k = 0; k < K; ++k)
        solver.position_weights[k] = stage == 1 ? r.keypoints[k].weight_stage1 : r.keypoints[k].weight_stage2;
      for (int f = 0; f < kNumFrames; ++f)
        solver.rotation_weights[f] = stage == 1 ? o.orientation_weight_stage1 : o.orientation_weight_stage2;
      for (int s = 0; s < 2; ++s) {
        solver.position_weights[toe_keypoint[s]] *= toe_boost[s];
        solver.rotation_weights[foot_frame[s]] *= foot_boost[s];
      }
      if (stage == 1) diag.iterations_stage1 = solver.Solve(&q, iterations, &converged1);
    }
    diag.iterations_stage2 = solver.Solve(&q, iterations, &converged2);
    diag.converged = converged1 && converged2 && q.allFinite();
    if (o.velocity_limit && t > 0)
      for (int h = 0; h < nh; ++h) {
        const double v = q(r.hinge_qpos[h]);
        if ((v <= solver.lower(h) + 1e-12 && solver.lower(h) > r.lower(h)) ||
            (v >= solver.upper(h) - 1e-12 && solver.upper(h) < r.upper(h)))
          diag.speed_limited = true;
      }
    out.qpos.row(t) = q.transpose();
    // FK of q is current after Solve: remember where the soles are for the no-slip task.
    solver.previous_soles.resize(r.sole_sites.size());
    for (std::size_t i = 0; i < r.sole_sites.size(); ++i) solver.previous_soles[i] = solver.kin.site_position(r.sole_sites[i]);
    solver.has_previous = true;
  }

  // Ground alignment from the robot's feet: the lowest sole point of the clip goes on z = 0.
  // The sole points are the heel, toe and sole sites, and the points 0.035 m straight below the
  // ankle-roll sites (the quality metric's ankle points; lower than the sites when a foot rolls).
  sim::Kinematics& kin = solver.kin;
  double lowest = std::numeric_limits<double>::infinity();
  const int ankle_sites[2] = {r.Site("left_ankle_roll"), r.Site("right_ankle_roll")};
  for (int t = 0; t < T; ++t) {
    kin.ComputeForward(out.qpos.row(t).transpose());
    for (int s : r.sole_sites) lowest = std::min(lowest, kin.site_position(s).z());
    for (int s : ankle_sites) lowest = std::min(lowest, kin.site_position(s).z() - kRobotAnkleHeightM);
  }
  out.ground_shift_m = -lowest;
  out.qpos.col(2).array() += out.ground_shift_m;

  // The reference: poses of every body, keypoints, soles; then velocities.
  const int B = static_cast<int>(r.body_names.size());
  out.joint_pos.resize(T, nh);
  out.body_pos_w.resize(T, 3 * B);
  out.body_quat_w.resize(T, 4 * B);
  out.keypoint_positions.resize(T, 3 * K);
  out.sole_points.resize(T, 3 * static_cast<int>(r.sole_sites.size()));
  out.ankle_points.resize(T, 6);
  std::vector<std::vector<Mat3>> body_rot(T, std::vector<Mat3>(B));
  for (int t = 0; t < T; ++t) {
    kin.ComputeForward(out.qpos.row(t).transpose());
    for (int h = 0; h < nh; ++h) out.joint_pos(t, h) = out.qpos(t, r.hinge_qpos[h]);
    for (int b = 0; b < B; ++b) {
      out.body_pos_w.row(t).segment<3>(3 * b) = kin.body_position(b + 1).transpose();
      Quat quat = kin.body_quaternion(b + 1).normalized();
      if (t > 0) {  // keep the sign continuous over time
        const Eigen::Vector4d prev = out.body_quat_w.row(t - 1).segment<4>(4 * b).transpose();
        if (Wxyz(quat).dot(prev) < 0) quat.coeffs() *= -1.0;
      }
      out.body_quat_w.row(t).segment<4>(4 * b) = Wxyz(quat).transpose();
      body_rot[t][b] = kin.body_rotation(b + 1);
    }
    for (int k = 0; k < K; ++k) out.keypoint_positions.row(t).segment<3>(3 * k) = kin.site_position(r.keypoint_sites[k]).transpose();
    for (std::size_t s = 0; s < r.sole_sites.size(); ++s)
      out.sole_points.row(t).segment<3>(3 * s) = kin.site_position(r.sole_sites[s]).transpose();
    for (int s = 0; s < 2; ++s) out.ankle_points.row(t).segment<3>(3 * s) = kin.site_position(ankle_sites[s]).transpose();
  }
  // The targets stay where the scaled human is (its floor is z = 0 too): the keypoint error
  // includes the ground shift.

  // Central differences (one-sided at the ends).
  const double dt = 1.0 / o.output_fps;
  out.joint_vel.resize(T, nh);
  out.body_lin_vel_w.resize(T, 3 * B);
  out.body_ang_vel_w.resize(T, 3 * B);
  for (int t = 0; t < T; ++t) {
    const int a = std::max(0, t - 1), b = std::min(T - 1, t + 1);
    const double span = (b - a) * dt;
    out.joint_vel.row(t) = (out.joint_pos.row(b) - out.joint_pos.row(a)) / span;
    out.body_lin_vel_w.row(t) = (out.body_pos_w.row(b) - out.body_pos_w.row(a)) / span;
    for (int body = 0; body < B; ++body)
      out.body_ang_vel_w.row(t).segment<3>(3 * body) =
          (RotationError(body_rot[b][body], body_rot[a][body]) / span).transpose();
  }

  // Foot contact: a foot touches when one of its sole points is low and slow.
  const metrics::FootModel soles = metrics::SolePointsZUp({0, 1, 2, 3, 4, 5});
  const metrics::ContactLabels points =
      metrics::ContactByHeightAndVelocity(out.sole_points, soles, o.contact_height_m, o.output_fps, o.contact_speed_m_s);
  out.foot_contact.resize(T, 2);
  for (int t = 0; t < T; ++t) {
    out.foot_contact(t, 0) = points(t, 0) || points(t, 1) || points(t, 2);
    out.foot_contact(t, 1) = points(t, 3) || points(t, 4) || points(t, 5);
  }
  return out;
}

}  // namespace rfb::retarget
