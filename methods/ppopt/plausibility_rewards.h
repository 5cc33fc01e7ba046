// PP-Opt's forward direction: the plausibility reward J(xi) of the paper (eq. 3-7, REFERENCES.md
// §6) as reward terms of the tracking environment, from bench/metrics' r_sk, r_fl, r_pen on the
// robot's feet (a point per foot: its sole sites' centre, at the lowest site's height;
// sim/env/tracking_terms.h TrackingFrame):
//   foot_skate        r_sk: feet in ground contact in this step and the last, their horizontal
//                     and vertical displacement; sigma 0.005 m (a 5 mm slide per step costs 63%)
//   foot_float        r_fl: feet the reference has on the ground (lowest sole site < 2 cm) but
//                     above it; sigma 0.02 m
//   foot_penetration  r_pen: feet below the ground plane; sigma 0.01 m
// Each term is in (0, 1], 1 = no artifact, exp(-|e / sigma|^2) with e stacked over the feet; the
// config gives each a weight (the tables say which sigma and weights were used). The terms
// register into sim/env's reward registry, so a config can name them once this was called.
#pragma once

namespace rfb::ppopt {

// Adds foot_skate, foot_float and foot_penetration to the reward registry (idempotent).
void RegisterPlausibilityRewardTerms();

}  // namespace rfb::ppopt
