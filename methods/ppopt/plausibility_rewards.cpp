#include "methods/ppopt/plausibility_rewards.h"

#include "bench/metrics/physics_artifacts.h"
#include "sim/env/tracking_terms.h"

namespace rfb::ppopt {
namespace {

metrics::FootPositions Positions(const std::vector<sim::Vec3>& feet) {
  metrics::FootPositions out(static_cast<Eigen::Index>(feet.size()), 3);
  for (size_t k = 0; k < feet.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = feet[k].transpose();
  return out;
}

metrics::FootFlags Flags(const std::vector<char>& flags) {
  metrics::FootFlags out(static_cast<Eigen::Index>(flags.size()));
  for (size_t k = 0; k < flags.size(); ++k) out[static_cast<Eigen::Index>(k)] = flags[k] != 0;
  return out;
}

Eigen::VectorXd Heights(const std::vector<sim::Vec3>& feet) {  // the ground is z = 0
  Eigen::VectorXd h(static_cast<Eigen::Index>(feet.size()));
  for (size_t k = 0; k < feet.size(); ++k) h[static_cast<Eigen::Index>(k)] = feet[k].z();
  return h;
}

}  // namespace

void RegisterPlausibilityRewardTerms() {
  sim::RegisterRewardTerm({"foot_skate", "PP-Opt r_sk: displacement of feet in contact in both steps, exp(-|e/sigma|^2)",
                           {{"sigma", 0.005}}, [](const sim::TrackingFrame& f, const sim::TermParameters& p) {
                             if (f.foot_pos.empty() || f.previous_foot_pos.size() != f.foot_pos.size()) return 1.0;
                             return metrics::SkateReward(Positions(f.previous_foot_pos), Positions(f.foot_pos),
                                                         Flags(f.previous_foot_contact), Flags(f.foot_contact), p.at("sigma"));
                           }});
  sim::RegisterRewardTerm({"foot_float", "PP-Opt r_fl: feet the reference has on the ground but above it, exp(-|e/sigma|^2)",
                           {{"sigma", 0.02}}, [](const sim::TrackingFrame& f, const sim::TermParameters& p) {
                             if (f.foot_pos.empty()) return 1.0;
                             return metrics::FloatReward(Heights(f.foot_pos), Flags(f.ref_foot_contact), p.at("sigma"));
                           }});
  sim::RegisterRewardTerm({"foot_penetration", "PP-Opt r_pen: feet below the ground, exp(-|e/sigma|^2)", {{"sigma", 0.01}},
                           [](const sim::TrackingFrame& f, const sim::TermParameters& p) {
                             if (f.foot_pos.empty()) return 1.0;
                             return metrics::PenetrationReward(Heights(f.foot_pos), p.at("sigma"));
                           }});
}

}  // namespace rfb::ppopt
