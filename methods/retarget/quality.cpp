#include "methods/retarget/quality.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rfb::retarget {
namespace {

constexpr double kPlantedHeightM = 0.02;
constexpr double kPlantedSpeedMS = 0.05;
constexpr int kMinStanceFrames = 3;
constexpr double kPlantedFloatM = 0.02;   // a robot sole this high under a planted human foot floats
constexpr double kAtBoundRad = 1e-6;      // a joint this close to a range bound is held by it

// Robot heel and toe sites (columns of ReferenceMotion::sole_points: 0 left heel, 1 left toe,
// 3 right heel, 4 right toe).
constexpr int kRobotFootPoints[2][2] = {{0, 1}, {3, 4}};
// Height of the G1's ankle-roll axis above its sole plane (the sole sites sit 0.035 m below it).
constexpr double kRobotAnkleSoleOffsetM = 0.035;

}  // namespace

ClipQuality EvaluateReference(const std::string& id, const ReferenceMotion& ref, const motion::JointPositions& human,
                              double source_fps, const sim::RobotModel& model) {
  ClipQuality q;
  q.id = id;
  q.frames = ref.num_frames();
  q.source_frames = static_cast<int>(human.rows());
  q.height_ratio = ref.height_ratio;
  q.ground_shift_m = ref.ground_shift_m;
  const int T = q.frames;
  const std::vector<Keypoint>& keypoints = DefaultKeypoints();
  const int K = static_cast<int>(keypoints.size());

  // Keypoint errors.
  q.keypoint_mean_error_m.assign(K, 0.0);
  q.keypoint_max_error_m.assign(K, 0.0);
  double feet = 0.0, all = 0.0;
  for (int k = 0; k < K; ++k) {
    q.keypoint_names.push_back(keypoints[k].name);
    for (int t = 0; t < T; ++t) {
      const double e = (ref.keypoint_positions.row(t).segment<3>(3 * k) - ref.keypoint_targets.row(t).segment<3>(3 * k)).norm();
      q.keypoint_mean_error_m[k] += e / T;
      q.keypoint_max_error_m[k] = std::max(q.keypoint_max_error_m[k], e);
    }
    all += q.keypoint_mean_error_m[k] / K;
    if (keypoints[k].name == "left_toe" || keypoints[k].name == "right_toe") feet += q.keypoint_mean_error_m[k] / 2;
    if (keypoints[k].name == "pelvis") q.pelvis_mean_error_m = q.keypoint_mean_error_m[k];
  }
  q.feet_mean_error_m = feet;
  q.mean_error_m = all;

  // Joint limits and speeds, by joint name.
  std::vector<char> at_bound(T, 0);
  for (std::size_t j = 0; j < ref.joint_names.size(); ++j) {
    const sim::Joint& joint = model.joints[model.FindJoint(ref.joint_names[j])];
    for (int t = 0; t < T; ++t) {
      const double v = ref.joint_pos(t, static_cast<Eigen::Index>(j));
      if (joint.limited) {
        const double excess = std::max(joint.range[0] - v, v - joint.range[1]);
        if (excess > 1e-9) {
          ++q.joint_limit_violations;
          q.max_limit_excess_rad = std::max(q.max_limit_excess_rad, excess);
        }
        if (excess > -kAtBoundRad) at_bound[t] = 1;
      }
      const double speed = std::abs(ref.joint_vel(t, static_cast<Eigen::Index>(j)));
      if (speed > q.peak_joint_speed_rad_s) {
        q.peak_joint_speed_rad_s = speed;
        q.peak_joint = ref.joint_names[j];
      }
    }
  }

  for (int t = 0; t < T; ++t) q.joint_limit_active_frames += at_bound[t];

  // Feet, same metric code at the same (source) frame times. The human's points are its ankle
  // joints (0.045 m above the sole) and toe joints (on it); the robot's are the same kind of
  // points: ankle-roll sites (0.035 m above the sole) and toe sites (on it). The robot's heel
  // and toe sites (both on the sole) give a second set.
  RowMatrix robot_points(T, 12), robot_soles(T, 12);
  for (int s = 0; s < 2; ++s) {
    robot_points.middleCols<3>(6 * s) = ref.ankle_points.middleCols<3>(3 * s);
    robot_points.middleCols<3>(6 * s + 3) = ref.sole_points.middleCols<3>(3 * kRobotFootPoints[s][1]);
    for (int p = 0; p < 2; ++p)
      robot_soles.middleCols<3>(3 * (2 * s + p)) = ref.sole_points.middleCols<3>(3 * kRobotFootPoints[s][p]);
  }
  metrics::PhysicsArtifactOptions robot_options;
  robot_options.feet.up = metrics::UpAxis::kZ;
  robot_options.feet.floor_height_m = 0.0;
  robot_options.feet.points = {{0, kRobotAnkleSoleOffsetM}, {1, 0.0}, {2, kRobotAnkleSoleOffsetM}, {3, 0.0}};
  q.robot = metrics::ComputePhysicsArtifacts(ResampleLinear(robot_points, ref.fps, source_fps), robot_options);
  metrics::PhysicsArtifactOptions sole_options;
  sole_options.feet = metrics::SolePointsZUp({0, 1, 2, 3});
  q.robot_sole_sites = metrics::ComputePhysicsArtifacts(ResampleLinear(robot_soles, ref.fps, source_fps), sole_options);
  q.human = metrics::ComputePhysicsArtifacts(human);

  // Stances of the human feet and the robot feet's drift during them.
  const int toes[2] = {motion::kLeftFoot, motion::kRightFoot};
  const int S = static_cast<int>(human.rows());
  const RowMatrix soles_at_source = ResampleLinear(ref.sole_points, ref.fps, source_fps);  // 6 sole sites
  double planted_height_sum = 0.0;
  for (int s = 0; s < 2; ++s) {
    std::vector<char> planted(S, 0);
    for (int t = 0; t + 1 < S; ++t) {
      const Eigen::Vector3d a = motion::JointAt(human, t, toes[s]), b = motion::JointAt(human, t + 1, toes[s]);
      const double horizontal = std::hypot(b.x() - a.x(), b.z() - a.z()) * source_fps;
      planted[t] = a.y() <= kPlantedHeightM && b.y() <= kPlantedHeightM && horizontal < kPlantedSpeedMS;
    }
    for (int begin = 0; begin < S;) {
      if (!planted[begin]) {
        ++begin;
        continue;
      }
      int end = begin;
      while (end < S && planted[end]) ++end;  // frames [begin, end] are on the spot
      if (end - begin + 1 >= kMinStanceFrames) {
        ++q.stances;
        const int first = static_cast<int>(std::ceil(begin * ref.fps / source_fps - 1e-9));
        const int last = std::min(T - 1, static_cast<int>(std::floor(end * ref.fps / source_fps + 1e-9)));
        // The robot's toe site, the point that corresponds to the planted human toe (a heel may
        // lift or pivot about a planted toe).
        double drift = 0.0;
        for (int p = 1; p < 2; ++p) {
          const int c = 3 * kRobotFootPoints[s][p];
          for (int t = first; t <= last; ++t) {
            const double dx = ref.sole_points(t, c) - ref.sole_points(first, c);
            const double dy = ref.sole_points(t, c + 1) - ref.sole_points(first, c + 1);
            drift = std::max(drift, std::hypot(dx, dy));
          }
        }
        q.max_stance_drift_m = std::max(q.max_stance_drift_m, drift);
        if (drift > 0.01) ++q.stances_over_1cm;
        // The human toe's own drift over the same stance, for comparison.
        double human_drift = 0.0;
        const Eigen::Vector3d start = motion::JointAt(human, begin, toes[s]);
        for (int t = begin; t <= std::min(end, S - 1); ++t) {
          const Eigen::Vector3d p = motion::JointAt(human, t, toes[s]);
          human_drift = std::max(human_drift, std::hypot(p.x() - start.x(), p.z() - start.z()));
        }
        if (human_drift > 0.01) ++q.human_stances_over_1cm;
        // The robot foot's lowest sole point while the human foot is planted.
        for (int t = begin; t <= std::min(end, static_cast<int>(soles_at_source.rows()) - 1); ++t) {
          double lowest = std::numeric_limits<double>::infinity();
          for (int p = 0; p < 3; ++p) lowest = std::min(lowest, soles_at_source(t, 3 * (3 * s + p) + 2));
          ++q.planted_foot_frames;
          if (lowest > kPlantedFloatM) ++q.planted_float_frames;
          planted_height_sum += lowest;
          q.planted_sole_height_max_m = std::max(q.planted_sole_height_max_m, lowest);
        }
      }
      begin = end + 1;
    }
  }

  q.planted_sole_height_mean_m = q.planted_foot_frames > 0 ? planted_height_sum / q.planted_foot_frames : 0.0;

  // IK diagnostics.
  double iterations = 0.0;
  for (int t = 0; t < T; ++t) {
    const FrameDiagnostics& d = ref.frames[t];
    if (!d.converged) q.non_converged_frames.push_back(t);
    if (d.speed_limited) ++q.speed_limited_frames;
    iterations += d.iterations_stage1 + d.iterations_stage2;
  }
  q.mean_iterations = T > 0 ? iterations / T : 0.0;
  return q;
}

QualitySummary SummarizeQuality(const std::vector<ClipQuality>& clips) {
  QualitySummary s;
  s.clips = static_cast<int>(clips.size());
  if (clips.empty()) return s;
  s.keypoint_names = clips[0].keypoint_names;
  s.keypoint_mean_error_m.assign(s.keypoint_names.size(), 0.0);
  std::vector<metrics::ClipArtifacts> robot, soles, human;
  for (const ClipQuality& c : clips) {
    s.frames += c.frames;
    for (std::size_t k = 0; k < s.keypoint_mean_error_m.size() && k < c.keypoint_mean_error_m.size(); ++k)
      s.keypoint_mean_error_m[k] += c.keypoint_mean_error_m[k] * c.frames;
    s.feet_mean_error_m += c.feet_mean_error_m * c.frames;
    s.pelvis_mean_error_m += c.pelvis_mean_error_m * c.frames;
    s.mean_error_m += c.mean_error_m * c.frames;
    s.joint_limit_violations += c.joint_limit_violations;
    s.joint_limit_active_frames += c.joint_limit_active_frames;
    s.planted_foot_frames += c.planted_foot_frames;
    s.planted_float_frames += c.planted_float_frames;
    s.planted_sole_height_mean_m += c.planted_sole_height_mean_m * c.planted_foot_frames;
    s.planted_sole_height_max_m = std::max(s.planted_sole_height_max_m, c.planted_sole_height_max_m);
    robot.push_back({c.robot, c.source_frames});
    soles.push_back({c.robot_sole_sites, c.source_frames});
    human.push_back({c.human, c.source_frames});
    s.stances += c.stances;
    s.stances_over_1cm += c.stances_over_1cm;
    s.human_stances_over_1cm += c.human_stances_over_1cm;
    s.max_stance_drift_m = std::max(s.max_stance_drift_m, c.max_stance_drift_m);
    s.peak_joint_speed_rad_s = std::max(s.peak_joint_speed_rad_s, c.peak_joint_speed_rad_s);
    s.non_converged_frames += static_cast<long long>(c.non_converged_frames.size());
    if (!c.non_converged_frames.empty()) ++s.clips_with_non_converged_frames;
    s.speed_limited_frames += c.speed_limited_frames;
  }
  const double n = static_cast<double>(std::max<long long>(1, s.frames));
  for (double& e : s.keypoint_mean_error_m) e /= n;
  s.feet_mean_error_m /= n;
  s.pelvis_mean_error_m /= n;
  s.mean_error_m /= n;
  s.joint_limit_active_fraction = static_cast<double>(s.joint_limit_active_frames) / n;
  if (s.planted_foot_frames > 0) {
    s.planted_float_fraction = static_cast<double>(s.planted_float_frames) / static_cast<double>(s.planted_foot_frames);
    s.planted_sole_height_mean_m /= static_cast<double>(s.planted_foot_frames);
  }
  s.robot = metrics::PoolArtifacts(robot);
  s.robot_sole_sites = metrics::PoolArtifacts(soles);
  s.human = metrics::PoolArtifacts(human);
  return s;
}

}  // namespace rfb::retarget
