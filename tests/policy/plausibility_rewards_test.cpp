// PP-Opt's plausibility reward terms in the tracking environment's registry
// (methods/ppopt/plausibility_rewards.h), on hand-made feet.
#include <gtest/gtest.h>

#include <cmath>

#include "methods/ppopt/plausibility_rewards.h"
#include "sim/env/tracking_terms.h"

namespace rfb::ppopt {
namespace {

double Term(const std::string& name, const sim::TrackingFrame& f) {
  const sim::RewardTermDefinition* d = sim::FindRewardTerm(name);
  EXPECT_NE(d, nullptr) << name;
  return d ? d->compute(f, d->parameters) : NAN;
}

TEST(PlausibilityRewards, TypicalArtifactsCostTheirDocumentedShare) {
  RegisterPlausibilityRewardTerms();
  sim::TrackingFrame f;
  f.previous_foot_pos = {sim::Vec3(0.0, 0.1, 0.0), sim::Vec3(0.0, -0.1, 0.0)};
  f.foot_pos = {sim::Vec3(0.005, 0.1, 0.0), sim::Vec3(0.0, -0.1, 0.0)};  // the left foot slides 5 mm
  f.previous_foot_contact = {1, 1};
  f.foot_contact = {1, 1};
  f.ref_foot_contact = {1, 1};
  EXPECT_NEAR(Term("foot_skate", f), std::exp(-1.0), 1e-12);  // sigma 5 mm
  EXPECT_DOUBLE_EQ(Term("foot_float", f), 1.0);
  EXPECT_DOUBLE_EQ(Term("foot_penetration", f), 1.0);
  f.foot_contact = {0, 1};  // lifted: a moving swing foot is not a skate
  EXPECT_DOUBLE_EQ(Term("foot_skate", f), 1.0);
  f.foot_pos[1].z() = 0.02;  // 2 cm above the ground where the reference stands on it
  EXPECT_NEAR(Term("foot_float", f), std::exp(-1.0), 1e-12);
  f.ref_foot_contact = {1, 0};  // the reference lifts that foot too: no float
  EXPECT_DOUBLE_EQ(Term("foot_float", f), 1.0);
  f.foot_pos[0].z() = -0.01;  // 1 cm into the ground
  EXPECT_NEAR(Term("foot_penetration", f), std::exp(-1.0), 1e-12);
}

}  // namespace
}  // namespace rfb::ppopt
