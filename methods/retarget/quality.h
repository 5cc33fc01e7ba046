// Quality of a retargeted G1 reference, per clip and pooled over clips (`rfb retarget --report`).
//
//   keypoint error   distance of each robot keypoint site to its scaled human target, per
//                    keypoint (mean and max over frames), and the means over the feet (toes),
//                    the pelvis and all keypoints; metres
//   joint limits     frame-joint pairs outside the model's range (any excess above 1e-9 rad):
//                    0 by construction (the IK's box constraints keep every joint in range), so
//                    reported under "by construction" only; what can move is how often the IK
//                    needs its bounds: frames with a joint at a bound of its range (1e-6 rad)
//   feet             Penetrate, Float, Skate (bench/metrics/physics_artifacts.h, the same code for
//                    both) of the human source (HumanML3D feet: ankle joints 0.045 m above the
//                    sole, toe joints on it; Y-up) and of the robot's corresponding points
//                    (ankle-roll sites 0.035 m above the sole, toe sites on it; Z-up, floor z = 0),
//                    and of the robot's heel and toe sites (both on the sole). The robot's points
//                    are resampled to the source frame times first, so Skate is millimetres per
//                    source frame on both sides
//   stances          runs of at least 3 source frames where a human foot is planted (toe sole
//                    within 2 cm of the floor, toe moving less than 5 cm/s); for each, the largest
//                    horizontal distance the robot's toe site moves from where it was at the
//                    start of the stance (and how many stances the human toe itself drifts
//                    more than 1 cm in)
//   planted feet     per source frame and foot inside a human stance (below), the height of the
//                    robot foot's lowest sole point (heel, toe, sole-centre sites, resampled to the
//                    source frame times): frames where it floats above 2 cm, its mean and max.
//                    (The robot's Penetrate is 0 by construction: the ground alignment puts the
//                    lowest sole point of the clip on z = 0; it is reported under "by
//                    construction" only. These are the foot-height quantities that can move.)
//   joint speed      peak |joint_vel| and the joint where it happens
//   IK               frames flagged as not converged (listed), frames held by the speed limit,
//                    mean iterations
#pragma once

#include <string>
#include <vector>

#include "bench/metrics/physics_artifacts.h"
#include "methods/motion/skeleton.h"
#include "methods/retarget/retarget.h"

namespace rfb::retarget {

struct ClipQuality {
  std::string id;
  int frames = 0;                    // output frames
  int source_frames = 0;
  double height_ratio = 0.0;
  double ground_shift_m = 0.0;
  std::vector<std::string> keypoint_names;
  std::vector<double> keypoint_mean_error_m;
  std::vector<double> keypoint_max_error_m;
  double feet_mean_error_m = 0.0;    // both toes
  double pelvis_mean_error_m = 0.0;
  double mean_error_m = 0.0;         // all keypoints
  int joint_limit_violations = 0;   // by construction 0 (IK box constraints)
  double max_limit_excess_rad = 0.0;
  int joint_limit_active_frames = 0;  // output frames with some joint within 1e-6 rad of a range bound
  metrics::PhysicsArtifacts robot;  // penetrate_mm: by construction 0 (ground alignment)   // ankle-roll and toe sites, at the source frame times
  metrics::PhysicsArtifacts robot_sole_sites;  // heel and toe sites, at the source frame times
  metrics::PhysicsArtifacts human;
  int stances = 0;
  int stances_over_1cm = 0;
  int human_stances_over_1cm = 0;    // stances whose human toe itself drifts more than 1 cm
  double max_stance_drift_m = 0.0;
  int planted_foot_frames = 0;       // source frame x foot pairs inside a human stance
  int planted_float_frames = 0;      // of those, the robot foot's lowest sole point above 2 cm
  double planted_sole_height_mean_m = 0.0;  // that height, mean over the planted pairs
  double planted_sole_height_max_m = 0.0;
  double peak_joint_speed_rad_s = 0.0;
  std::string peak_joint;
  std::vector<int> non_converged_frames;
  int speed_limited_frames = 0;
  double mean_iterations = 0.0;      // stage 1 + stage 2, per frame
};

// `human` is the clip as given to Retarget (Y-up, at `source_fps`); `model` gives the ranges.
ClipQuality EvaluateReference(const std::string& id, const ReferenceMotion& reference, const motion::JointPositions& human,
                              double source_fps, const sim::RobotModel& model);

// Pooled over clips: frame-weighted means of the errors and artifacts, sums of counts, maxima.
struct QualitySummary {
  int clips = 0;
  long long frames = 0;
  std::vector<std::string> keypoint_names;
  std::vector<double> keypoint_mean_error_m;
  double feet_mean_error_m = 0.0, pelvis_mean_error_m = 0.0, mean_error_m = 0.0;
  long long joint_limit_violations = 0;
  long long joint_limit_active_frames = 0;
  double joint_limit_active_fraction = 0.0;  // of the output frames
  metrics::PhysicsArtifacts robot, robot_sole_sites, human;
  int stances = 0, stances_over_1cm = 0, human_stances_over_1cm = 0;
  double max_stance_drift_m = 0.0;
  long long planted_foot_frames = 0, planted_float_frames = 0;
  double planted_float_fraction = 0.0;       // planted_float_frames / planted_foot_frames
  double planted_sole_height_mean_m = 0.0;   // weighted by planted pairs
  double planted_sole_height_max_m = 0.0;
  double peak_joint_speed_rad_s = 0.0;
  long long non_converged_frames = 0;
  int clips_with_non_converged_frames = 0;
  long long speed_limited_frames = 0;
};
QualitySummary SummarizeQuality(const std::vector<ClipQuality>& clips);

}  // namespace rfb::retarget
