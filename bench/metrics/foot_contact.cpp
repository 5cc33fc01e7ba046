#include "bench/metrics/foot_contact.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rfb::metrics {

namespace {

constexpr double kHumanML3DAnkleSoleOffsetM = 0.045;

void CheckPoints(const PointTrajectories& positions, const FootModel& feet) {
  if (positions.cols() % 3 != 0) throw std::invalid_argument("point trajectories need 3 columns per point");
  for (const FootPoint& p : feet.points)
    if (p.point < 0 || 3 * p.point + 2 >= positions.cols())
      throw std::invalid_argument("foot point " + std::to_string(p.point) + " is not in the trajectories (" +
                                  std::to_string(positions.cols() / 3) + " points)");
}

int UpColumn(UpAxis up) { return up == UpAxis::kY ? 1 : 2; }

// The two horizontal columns for the up axis.
std::pair<int, int> HorizontalColumns(UpAxis up) { return up == UpAxis::kY ? std::make_pair(0, 2) : std::make_pair(0, 1); }

}  // namespace

FootModel HumanML3DFeet() {
  FootModel feet;
  feet.up = UpAxis::kY;
  feet.floor_height_m = 0.0;
  feet.points = {{7, kHumanML3DAnkleSoleOffsetM}, {8, kHumanML3DAnkleSoleOffsetM}, {10, 0.0}, {11, 0.0}};
  return feet;
}

FootModel SolePointsZUp(const std::vector<int>& points) {
  FootModel feet;
  feet.up = UpAxis::kZ;
  for (int p : points) feet.points.push_back({p, 0.0});
  return feet;
}

Eigen::MatrixXd SoleHeights(const PointTrajectories& positions, const FootModel& feet) {
  CheckPoints(positions, feet);
  const int up = UpColumn(feet.up);
  Eigen::MatrixXd heights(positions.rows(), feet.points.size());
  for (std::size_t k = 0; k < feet.points.size(); ++k)
    heights.col(k) = positions.col(3 * feet.points[k].point + up).array() - feet.floor_height_m - feet.points[k].sole_offset_m;
  return heights;
}

Eigen::MatrixXd HorizontalSteps(const PointTrajectories& positions, const FootModel& feet) {
  CheckPoints(positions, feet);
  const auto [a, b] = HorizontalColumns(feet.up);
  const Eigen::Index steps = std::max<Eigen::Index>(positions.rows() - 1, 0);
  Eigen::MatrixXd out(steps, feet.points.size());
  for (std::size_t k = 0; k < feet.points.size(); ++k) {
    const int base = 3 * feet.points[k].point;
    for (Eigen::Index t = 0; t < steps; ++t)
      out(t, k) = std::hypot(positions(t + 1, base + a) - positions(t, base + a), positions(t + 1, base + b) - positions(t, base + b));
  }
  return out;
}

ContactLabels ContactByHeight(const PointTrajectories& positions, const FootModel& feet, double max_height_m) {
  return SoleHeights(positions, feet).array() <= max_height_m;
}

ContactLabels ContactByVelocity(const PointTrajectories& positions, const FootModel& feet, double fps, double max_speed_m_s) {
  CheckPoints(positions, feet);
  if (!(fps > 0)) throw std::invalid_argument("ContactByVelocity: fps must be positive");
  ContactLabels labels(positions.rows(), feet.points.size());
  const double max_step = max_speed_m_s / fps;
  for (std::size_t k = 0; k < feet.points.size(); ++k) {
    const int base = 3 * feet.points[k].point;
    for (Eigen::Index t = 0; t < positions.rows(); ++t) {
      const Eigen::Index from = positions.rows() < 2 ? 0 : std::min<Eigen::Index>(t, positions.rows() - 2);
      const Eigen::Index to = std::min<Eigen::Index>(from + 1, positions.rows() - 1);
      const double step = (positions.row(to).segment<3>(base) - positions.row(from).segment<3>(base)).norm();
      labels(t, k) = step <= max_step;
    }
  }
  return labels;
}

ContactLabels ContactByHeightAndVelocity(const PointTrajectories& positions, const FootModel& feet, double max_height_m, double fps,
                                         double max_speed_m_s) {
  return ContactByHeight(positions, feet, max_height_m) && ContactByVelocity(positions, feet, fps, max_speed_m_s);
}

}  // namespace rfb::metrics
