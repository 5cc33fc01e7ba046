// Motion-tracking metrics of a robot following a reference motion (REFERENCES.md §5, the PHC/UHC
// evaluation convention as RoboGhost and BeyondMimic report it). Pure functions on Eigen arrays:
// no simulator, no files.
//
// An episode is what the robot did (`sim`) and what it should have done (`ref`), frame by frame
// at the policy rate: joint angles (frames x joints, rad) and key-body positions (frames x 3B,
// body b at columns 3b..3b+2, world frame, Z-up, m), plus the anchor body (the torso) of each:
// its position and yaw. Body 0 of the key bodies is the root (pelvis) for the root-relative
// error. The G1's 14 key bodies: pelvis, hip roll, knee, ankle roll, torso, shoulder roll,
// elbow, wrist yaw links, both sides.
//
// Metrics of an episode
//   success: the PHC rule. The episode fails when the mean over key bodies of |p_sim - p_ref|
//     (global, not re-anchored) exceeds 0.5 m at any frame after the first 2, or when a
//     termination fired; it succeeds when it reached the reference's last frame without failing.
//   E_mpjpe (rad): mean over actuated joints and frames of |q_sim - q_ref|, the per-joint mean
//     (RoboGhost logs the L2 norm of the DoF error vector instead; ours is that norm / sqrt(J)
//     only for equal errors, so compare like with like).
//   E_mpkpe (m): mean over key bodies and frames of |p_sim - p_ref'|, p_ref' the reference
//     re-anchored (mjlab's error_body_pos): p_ref' = R_yaw (p_ref - a_ref) + (a_sim.x, a_sim.y,
//     a_ref.z), with a the anchor position and R_yaw the rotation about z by yaw(sim anchor) -
//     yaw(ref anchor).
//   mpjpe_g (mm): mean global key-body position error, no re-anchoring.
//   mpjpe_l (mm): mean root-relative error: p - p_root on both sides.
//   vel_error (mm/frame): mean |Δp_sim - Δp_ref| of the key bodies between consecutive frames;
//   accel_error (mm/frame^2): mean |Δ²p_sim - Δ²p_ref| (second differences), as PHC computes them.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace rfb::metrics {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct TrackedEpisode {
  RowMatrix sim_joints, ref_joints;   // frames x joints, rad
  RowMatrix sim_bodies, ref_bodies;   // frames x 3B, m (world, Z-up); body 0 = root
  RowMatrix sim_anchor, ref_anchor;   // frames x 3: the anchor body's position, m
  Eigen::VectorXd sim_anchor_yaw, ref_anchor_yaw;  // frames: the anchor's heading about z, rad
  int reference_frames = 0;  // frames of the whole reference clip (the episode may end earlier)
  bool terminated = false;   // a termination term fired (fall, anchor or end-effector error, ...)
  std::string category;      // the clip's motion category ("" = none)
};

constexpr double kPhcFailureDistanceM = 0.5;
constexpr int kPhcGraceFrames = 2;

struct TrackingMetrics {
  bool success = false;
  int failed_at_frame = -1;   // first frame past the grace frames with mean error > 0.5 m (-1 = none)
  double e_mpjpe_rad = 0.0;
  double e_mpkpe_m = 0.0;
  double mpjpe_g_mm = 0.0;
  double mpjpe_l_mm = 0.0;
  double vel_error_mm_per_frame = 0.0;    // 0 for a single frame
  double accel_error_mm_per_frame2 = 0.0; // 0 for fewer than 3 frames
};

// Throws std::invalid_argument naming the field when shapes disagree, there are no frames, more
// frames than the reference has, or a value is not finite.
TrackingMetrics ComputeTrackingMetrics(const TrackedEpisode& episode);

// The reference's key bodies re-anchored onto the robot's anchor (see the header comment).
RowMatrix ReanchoredReference(const TrackedEpisode& episode);

// Means over episodes (each episode counts once, whatever its length).
struct TrackingSummary {
  int episodes = 0;
  int successes = 0;
  double success_rate = 0.0;
  TrackingMetrics all;                        // means over all episodes (success: unused)
  std::optional<TrackingMetrics> successful;  // means over the successful ones (none: nullopt)
};
TrackingSummary SummariseTracking(const std::vector<TrackingMetrics>& episodes);
// The same per category (episodes and their metrics matched by index).
std::map<std::string, TrackingSummary> SummariseTrackingByCategory(const std::vector<TrackedEpisode>& episodes,
                                                                   const std::vector<TrackingMetrics>& metrics);

}  // namespace rfb::metrics
