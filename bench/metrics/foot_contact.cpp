#include "bench/metrics/foot_contact.h"

#include <algorithm>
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

ContactLabels ContactBySquaredStep(const PointTrajectories& positions, const std::vector<int>& points, double max_squared_step) {
  if (positions.cols() % 3 != 0) throw std::invalid_argument("point trajectories need 3 columns per point");
  for (int p : points)
    if (p < 0 || 3 * p + 2 >= positions.cols())
      throw std::invalid_argument("foot point " + std::to_string(p) + " is not in the trajectories (" + std::to_string(positions.cols() / 3) +
                                  " points)");
  const Eigen::Index steps = std::max<Eigen::Index>(positions.rows() - 1, 0);
  ContactLabels labels(steps, static_cast<Eigen::Index>(points.size()));
  for (std::size_t k = 0; k < points.size(); ++k) {
    const int base = 3 * points[k];
    for (Eigen::Index t = 0; t < steps; ++t)
      labels(t, static_cast<Eigen::Index>(k)) =
          (positions.row(t + 1).segment<3>(base) - positions.row(t).segment<3>(base)).squaredNorm() < max_squared_step;
  }
  return labels;
}

ContactLabels ContactByVelocity(const PointTrajectories& positions, const FootModel& feet, double fps, double max_speed_m_s) {
  CheckPoints(positions, feet);
  if (!(fps > 0)) throw std::invalid_argument("ContactByVelocity: fps must be positive");
  std::vector<int> points;
  for (const FootPoint& p : feet.points) points.push_back(p.point);
  const double max_step = max_speed_m_s / fps;
  const ContactLabels steps = ContactBySquaredStep(positions, points, max_step * max_step);
  ContactLabels labels(positions.rows(), static_cast<Eigen::Index>(points.size()));
  if (steps.rows() == 0) {
    labels.setConstant(true);  // a single frame does not move
    return labels;
  }
  labels.topRows(steps.rows()) = steps;
  labels.bottomRows(1) = steps.bottomRows(1);
  return labels;
}

ContactLabels ContactByHeightAndVelocity(const PointTrajectories& positions, const FootModel& feet, double max_height_m, double fps,
                                         double max_speed_m_s) {
  return ContactByHeight(positions, feet, max_height_m) && ContactByVelocity(positions, feet, fps, max_speed_m_s);
}

}  // namespace rfb::metrics
