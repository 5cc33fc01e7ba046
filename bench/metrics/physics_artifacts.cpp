#include "bench/metrics/physics_artifacts.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rfb::metrics {

namespace {

constexpr double kMmPerM = 1000.0;
constexpr double kRoundOffM = 1e-9;

Eigen::VectorXd LowestSoleHeight(const PointTrajectories& positions, const PhysicsArtifactOptions& options) {
  if (options.feet.points.empty()) throw std::invalid_argument("physics artifacts need at least one foot point");
  return SoleHeights(positions, options.feet).rowwise().minCoeff();
}

void CheckSameFeet(Eigen::Index a, Eigen::Index b, const char* what) {
  if (a != b) throw std::invalid_argument(std::string(what) + ": one entry per foot expected in every argument");
}

}  // namespace

double PenetrateMm(const PointTrajectories& positions, const PhysicsArtifactOptions& options) {
  if (positions.rows() == 0) return 0.0;
  const Eigen::VectorXd depth = -LowestSoleHeight(positions, options);
  // Depths below 1 nm are round-off of (joint height - sole offset), not penetration.
  return kMmPerM * (depth.array() > kRoundOffM).select(depth.array(), 0.0).mean();
}

double FloatMm(const PointTrajectories& positions, const PhysicsArtifactOptions& options) {
  if (positions.rows() == 0) return 0.0;
  const Eigen::VectorXd lowest = LowestSoleHeight(positions, options);
  return kMmPerM * (lowest.array() > options.float_tolerance_m).select(lowest.array(), 0.0).mean();
}

double SkateMm(const PointTrajectories& positions, const PhysicsArtifactOptions& options) {
  if (positions.rows() < 2) return 0.0;
  const ContactLabels contact = ContactByHeight(positions, options.feet, options.contact_height_m);
  const Eigen::MatrixXd steps = HorizontalSteps(positions, options.feet);
  double total = 0.0;
  for (Eigen::Index t = 0; t < steps.rows(); ++t) {
    double sum = 0.0;
    int count = 0;
    for (Eigen::Index k = 0; k < steps.cols(); ++k)
      if (contact(t, k) && contact(t + 1, k)) {
        sum += steps(t, k);
        ++count;
      }
    if (count > 0) total += sum / count;
  }
  return kMmPerM * total / static_cast<double>(steps.rows());
}

PhysicsArtifacts ComputePhysicsArtifacts(const PointTrajectories& positions, const PhysicsArtifactOptions& options) {
  return {PenetrateMm(positions, options), FloatMm(positions, options), SkateMm(positions, options)};
}

PhysicsArtifacts PoolArtifacts(const std::vector<ClipArtifacts>& clips) {
  PhysicsArtifacts pooled;
  double frames = 0, pairs = 0;
  for (const ClipArtifacts& c : clips) {
    pooled.penetrate_mm += c.artifacts.penetrate_mm * c.frames;
    pooled.float_mm += c.artifacts.float_mm * c.frames;
    pooled.skate_mm += c.artifacts.skate_mm * std::max(c.frames - 1, 0);
    frames += c.frames;
    pairs += std::max(c.frames - 1, 0);
  }
  if (frames > 0) {
    pooled.penetrate_mm /= frames;
    pooled.float_mm /= frames;
  }
  if (pairs > 0) pooled.skate_mm /= pairs;
  return pooled;
}

double SkateReward(const FootPositions& previous, const FootPositions& current, const FootFlags& contact_previous,
                   const FootFlags& contact_current, double length_scale_m) {
  CheckSameFeet(previous.rows(), current.rows(), "SkateReward");
  CheckSameFeet(previous.rows(), contact_previous.size(), "SkateReward");
  CheckSameFeet(previous.rows(), contact_current.size(), "SkateReward");
  double squared = 0.0;
  for (Eigen::Index k = 0; k < current.rows(); ++k)
    if (contact_previous[k] && contact_current[k]) squared += ((current.row(k) - previous.row(k)) / length_scale_m).squaredNorm();
  return std::exp(-squared);
}

double FloatReward(const Eigen::VectorXd& heights_m, const FootFlags& expected_contact, double length_scale_m) {
  CheckSameFeet(heights_m.size(), expected_contact.size(), "FloatReward");
  double squared = 0.0;
  for (Eigen::Index k = 0; k < heights_m.size(); ++k)
    if (expected_contact[k] && heights_m[k] > 0.0) squared += std::pow(heights_m[k] / length_scale_m, 2);
  return std::exp(-squared);
}

double PenetrationReward(const Eigen::VectorXd& heights_m, double length_scale_m) {
  double squared = 0.0;
  for (Eigen::Index k = 0; k < heights_m.size(); ++k)
    if (heights_m[k] < 0.0) squared += std::pow(heights_m[k] / length_scale_m, 2);
  return std::exp(-squared);
}

PlausibilityTerms PlausibilityReward(const FootPositions& previous, const FootPositions& current, const FootFlags& contact_previous,
                                     const FootFlags& contact_current, const Eigen::VectorXd& heights_m,
                                     const FootFlags& expected_contact, double length_scale_m) {
  return {SkateReward(previous, current, contact_previous, contact_current, length_scale_m),
          FloatReward(heights_m, expected_contact, length_scale_m), PenetrationReward(heights_m, length_scale_m)};
}

}  // namespace rfb::metrics
