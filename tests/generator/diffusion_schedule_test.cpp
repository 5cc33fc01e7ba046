// MLD's noise schedule and DDIM rule: the scaled-linear betas, the 50 DDIM timesteps, and a DDIM
// step that maps a noised latent with its true noise exactly onto the noised latent of the
// earlier timestep.
#include "methods/generator/diffusion_schedule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace rfb::generator {
namespace {

TEST(DiffusionSchedule, ScaledLinearBetasRunFromStartToEndAndAlphaBarIsTheirProduct) {
  const NoiseSchedule s = NoiseSchedule::ScaledLinear();
  ASSERT_EQ(s.steps(), 1000);
  EXPECT_NEAR(s.betas.front(), 0.00085, 1e-15);
  EXPECT_NEAR(s.betas.back(), 0.012, 1e-15);
  // Linear in the square root (not in beta): equal steps of sqrt(beta).
  const double step = (std::sqrt(0.012) - std::sqrt(0.00085)) / 999;
  double product = 1.0;
  for (size_t t = 0; t < 1000; ++t) {
    product *= 1.0 - s.betas[t];
    if (t == 0) continue;
    EXPECT_NEAR(std::sqrt(s.betas[t]) - std::sqrt(s.betas[t - 1]), step, 1e-15) << "t " << t;
    EXPECT_LT(s.alphas_cumprod[t], s.alphas_cumprod[t - 1]);
  }
  EXPECT_NEAR(s.alphas_cumprod.back(), product, 1e-15);
  // Stable Diffusion's schedule (the same settings) ends at alpha_bar = 0.0047.
  EXPECT_NEAR(s.alphas_cumprod.back(), 0.0047, 1e-4);
  EXPECT_EQ(s.final_alpha_cumprod, s.alphas_cumprod.front());
  EXPECT_THROW(NoiseSchedule::ScaledLinear(1), std::invalid_argument);
  EXPECT_THROW(NoiseSchedule::ScaledLinear(1000, 0.02, 0.01), std::invalid_argument);
}

TEST(DiffusionSchedule, DdimTimestepsAreLeadingWithTheOffset) {
  const std::vector<int> t = DdimTimesteps(1000, 50);
  ASSERT_EQ(t.size(), 50u);
  EXPECT_EQ(t.front(), 981);
  EXPECT_EQ(t[1], 961);
  EXPECT_EQ(t.back(), 1);
  EXPECT_EQ(DdimTimesteps(1000, 1000, 0).front(), 999);
  EXPECT_THROW(DdimTimesteps(1000, 0), std::invalid_argument);
  EXPECT_THROW(DdimTimesteps(1000, 1000, 1), std::invalid_argument);  // 1000 is out of range
}

TEST(DiffusionSchedule, DdimStepWithTheTrueNoiseLandsOnTheEarlierNoisedLatent) {
  const NoiseSchedule s = NoiseSchedule::ScaledLinear();
  const double x0 = 0.7, eps = -1.3;
  const std::vector<int> steps = DdimTimesteps(1000, 50);
  for (size_t k = 0; k < steps.size(); ++k) {
    const int t = steps[k], t_prev = k + 1 < steps.size() ? steps[k + 1] : -1;
    const double a_t = s.alphas_cumprod[static_cast<size_t>(t)];
    const double a_prev = t_prev >= 0 ? s.alphas_cumprod[static_cast<size_t>(t_prev)] : s.final_alpha_cumprod;
    const double x_t = std::sqrt(a_t) * x0 + std::sqrt(1 - a_t) * eps;
    const DdimStep step = DdimStepCoefficients(s, t, t_prev);
    EXPECT_NEAR(step.x_scale * x_t + step.eps_scale * eps, std::sqrt(a_prev) * x0 + std::sqrt(1 - a_prev) * eps, 1e-12) << "t " << t;
  }
  EXPECT_THROW(DdimStepCoefficients(s, 10, 10), std::invalid_argument);
  EXPECT_THROW(DdimStepCoefficients(s, 1000, 0), std::invalid_argument);
}

TEST(DiffusionSchedule, GuidanceExtrapolatesFromTheUnconditionalPrediction) {
  EXPECT_DOUBLE_EQ(GuidedNoise(1.0, 1.0), 1.0);          // agreement: nothing to extrapolate
  EXPECT_DOUBLE_EQ(GuidedNoise(0.0, 1.0), 7.5);          // MLD's scale
  EXPECT_DOUBLE_EQ(GuidedNoise(0.5, 1.5, 1.0), 1.5);     // scale 1: the conditional prediction
}

}  // namespace
}  // namespace rfb::generator
