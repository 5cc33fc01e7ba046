#include "bench/metrics/tracking_metrics.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rfb::metrics {
namespace {

[[noreturn]] void Invalid(const std::string& what) { throw std::invalid_argument("tracking metrics: " + what); }

void Check(const TrackedEpisode& e) {
  const Eigen::Index frames = e.sim_joints.rows();
  if (frames == 0) Invalid("an episode without frames");
  if (e.sim_joints.cols() == 0 || e.sim_bodies.cols() == 0 || e.sim_bodies.cols() % 3 != 0)
    Invalid("expected joints and 3 columns per key body");
  auto same = [&](const RowMatrix& m, Eigen::Index cols, const char* name) {
    if (m.rows() != frames || m.cols() != cols)
      Invalid(std::string(name) + " is " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + ", expected " +
              std::to_string(frames) + " x " + std::to_string(cols));
    if (!m.allFinite()) Invalid(std::string(name) + " has non-finite values");
  };
  same(e.sim_joints, e.sim_joints.cols(), "sim_joints");
  same(e.ref_joints, e.sim_joints.cols(), "ref_joints");
  same(e.sim_bodies, e.sim_bodies.cols(), "sim_bodies");
  same(e.ref_bodies, e.sim_bodies.cols(), "ref_bodies");
  same(e.sim_anchor, 3, "sim_anchor");
  same(e.ref_anchor, 3, "ref_anchor");
  if (e.sim_anchor_yaw.size() != frames || e.ref_anchor_yaw.size() != frames) Invalid("expected one anchor yaw per frame");
  if (!e.sim_anchor_yaw.allFinite() || !e.ref_anchor_yaw.allFinite()) Invalid("anchor yaw has non-finite values");
  if (e.reference_frames < frames)
    Invalid("the episode has " + std::to_string(frames) + " frames, more than the reference's " + std::to_string(e.reference_frames));
}

Eigen::Vector3d Body(const RowMatrix& m, Eigen::Index t, Eigen::Index b) { return m.row(t).segment<3>(3 * b).transpose(); }

// Mean over frames and bodies of |a - b| for per-frame body matrices.
double MeanBodyDistance(const RowMatrix& a, const RowMatrix& b) {
  const Eigen::Index bodies = a.cols() / 3;
  double sum = 0.0;
  for (Eigen::Index t = 0; t < a.rows(); ++t)
    for (Eigen::Index k = 0; k < bodies; ++k) sum += (Body(a, t, k) - Body(b, t, k)).norm();
  return sum / static_cast<double>(a.rows() * bodies);
}

// Per-body positions minus the root's (body 0), every frame.
RowMatrix RootRelative(const RowMatrix& m) {
  RowMatrix out = m;
  for (Eigen::Index t = 0; t < m.rows(); ++t)
    for (Eigen::Index k = 0; k < m.cols() / 3; ++k) out.row(t).segment<3>(3 * k) -= m.row(t).segment<3>(0);
  return out;
}

// The k-th finite difference along frames (k = 1, 2).
RowMatrix Difference(const RowMatrix& m, int order) {
  RowMatrix d = m;
  for (int i = 0; i < order; ++i) d = (d.bottomRows(d.rows() - 1) - d.topRows(d.rows() - 1)).eval();
  return d;
}

void Accumulate(TrackingMetrics& sum, const TrackingMetrics& m) {
  sum.e_mpjpe_rad += m.e_mpjpe_rad;
  sum.e_mpkpe_m += m.e_mpkpe_m;
  sum.mpjpe_g_mm += m.mpjpe_g_mm;
  sum.mpjpe_l_mm += m.mpjpe_l_mm;
  sum.vel_error_mm_per_frame += m.vel_error_mm_per_frame;
  sum.accel_error_mm_per_frame2 += m.accel_error_mm_per_frame2;
}

TrackingMetrics Divide(TrackingMetrics sum, int n) {
  sum.e_mpjpe_rad /= n;
  sum.e_mpkpe_m /= n;
  sum.mpjpe_g_mm /= n;
  sum.mpjpe_l_mm /= n;
  sum.vel_error_mm_per_frame /= n;
  sum.accel_error_mm_per_frame2 /= n;
  return sum;
}

}  // namespace

RowMatrix ReanchoredReference(const TrackedEpisode& e) {
  Check(e);
  RowMatrix out(e.ref_bodies.rows(), e.ref_bodies.cols());
  for (Eigen::Index t = 0; t < e.ref_bodies.rows(); ++t) {
    const double yaw = e.sim_anchor_yaw(t) - e.ref_anchor_yaw(t);
    const double c = std::cos(yaw), s = std::sin(yaw);
    const Eigen::Vector3d ref_anchor = e.ref_anchor.row(t).transpose();
    const Eigen::Vector3d target(e.sim_anchor(t, 0), e.sim_anchor(t, 1), ref_anchor.z());
    for (Eigen::Index k = 0; k < e.ref_bodies.cols() / 3; ++k) {
      const Eigen::Vector3d d = Body(e.ref_bodies, t, k) - ref_anchor;
      out.row(t).segment<3>(3 * k) = (target + Eigen::Vector3d(c * d.x() - s * d.y(), s * d.x() + c * d.y(), d.z())).transpose();
    }
  }
  return out;
}

TrackingMetrics ComputeTrackingMetrics(const TrackedEpisode& e) {
  Check(e);
  TrackingMetrics m;
  const Eigen::Index frames = e.sim_joints.rows(), bodies = e.sim_bodies.cols() / 3;
  for (Eigen::Index t = kPhcGraceFrames; t < frames && m.failed_at_frame < 0; ++t) {
    double sum = 0.0;
    for (Eigen::Index k = 0; k < bodies; ++k) sum += (Body(e.sim_bodies, t, k) - Body(e.ref_bodies, t, k)).norm();
    if (sum / static_cast<double>(bodies) > kPhcFailureDistanceM) m.failed_at_frame = static_cast<int>(t);
  }
  m.success = !e.terminated && m.failed_at_frame < 0 && frames == e.reference_frames;
  m.e_mpjpe_rad = (e.sim_joints - e.ref_joints).cwiseAbs().mean();
  m.e_mpkpe_m = MeanBodyDistance(e.sim_bodies, ReanchoredReference(e));
  m.mpjpe_g_mm = 1000.0 * MeanBodyDistance(e.sim_bodies, e.ref_bodies);
  m.mpjpe_l_mm = 1000.0 * MeanBodyDistance(RootRelative(e.sim_bodies), RootRelative(e.ref_bodies));
  if (frames >= 2) m.vel_error_mm_per_frame = 1000.0 * MeanBodyDistance(Difference(e.sim_bodies, 1), Difference(e.ref_bodies, 1));
  if (frames >= 3) m.accel_error_mm_per_frame2 = 1000.0 * MeanBodyDistance(Difference(e.sim_bodies, 2), Difference(e.ref_bodies, 2));
  return m;
}

TrackingSummary SummariseTracking(const std::vector<TrackingMetrics>& episodes) {
  TrackingSummary s;
  s.episodes = static_cast<int>(episodes.size());
  if (episodes.empty()) return s;
  TrackingMetrics all, successful;
  for (const TrackingMetrics& m : episodes) {
    Accumulate(all, m);
    if (m.success) {
      ++s.successes;
      Accumulate(successful, m);
    }
  }
  s.success_rate = static_cast<double>(s.successes) / s.episodes;
  s.all = Divide(all, s.episodes);
  if (s.successes > 0) s.successful = Divide(successful, s.successes);
  return s;
}

std::map<std::string, TrackingSummary> SummariseTrackingByCategory(const std::vector<TrackedEpisode>& episodes,
                                                                   const std::vector<TrackingMetrics>& metrics) {
  if (episodes.size() != metrics.size())
    Invalid(std::to_string(episodes.size()) + " episodes for " + std::to_string(metrics.size()) + " metric sets");
  std::map<std::string, std::vector<TrackingMetrics>> groups;
  for (size_t i = 0; i < episodes.size(); ++i) groups[episodes[i].category].push_back(metrics[i]);
  std::map<std::string, TrackingSummary> out;
  for (const auto& [category, members] : groups) out[category] = SummariseTracking(members);
  return out;
}

}  // namespace rfb::metrics
