// The noise schedule and the DDIM sampling rule of MLD's latent diffusion (REFERENCES.md §9):
// 1000 training steps with a "scaled linear" beta schedule from 0.00085 to 0.012, DDIM with 50
// steps (eta = 0) at inference, classifier-free guidance. The same numbers as diffusers'
// DDPMScheduler / DDIMScheduler configured as MLD configures them (beta_schedule
// "scaled_linear", set_alpha_to_one false, steps_offset 1, "leading" timestep spacing). Plain
// numbers, no torch: the denoiser's training and sampling code applies them to tensors.
//
// Notation: alpha_bar(t) = prod_{s <= t} (1 - beta_s); a noised latent is
//   x_t = sqrt(alpha_bar(t)) x_0 + sqrt(1 - alpha_bar(t)) eps,   eps ~ N(0, I),
// and the denoiser predicts eps from (x_t, t, text).
#pragma once

#include <vector>

namespace rfb::generator {

struct NoiseSchedule {
  std::vector<double> betas;          // per training step t = 0..T-1
  std::vector<double> alphas_cumprod;  // alpha_bar(t)
  // alpha_bar "before" step 0, the target of the last DDIM step: alphas_cumprod[0] (diffusers'
  // set_alpha_to_one = false, as MLD), not 1.
  double final_alpha_cumprod = 0.0;

  int steps() const { return static_cast<int>(betas.size()); }
  // beta_t = (sqrt(beta_start) + t (sqrt(beta_end) - sqrt(beta_start)) / (T - 1))^2.
  static NoiseSchedule ScaledLinear(int steps = 1000, double beta_start = 0.00085, double beta_end = 0.012);
};

// The DDIM sampling timesteps, from the noisiest: with ratio = train_steps / sample_steps
// (integer division), t_k = (sample_steps - 1 - k) ratio + offset, k = 0..sample_steps-1
// (1000 and 50 steps, offset 1: 981, 961, ..., 1). Throws std::invalid_argument unless
// 1 <= sample_steps <= train_steps and every t_k < train_steps.
std::vector<int> DdimTimesteps(int train_steps, int sample_steps, int offset = 1);

// One deterministic DDIM step (eta = 0) from timestep t to t_prev (t_prev < 0: to the final
// alpha_bar) as x_prev = x_scale x_t + eps_scale eps_hat, where eps_hat is the denoiser's
// prediction: x_0_hat = (x_t - sqrt(1 - a_t) eps_hat) / sqrt(a_t), x_prev = sqrt(a_prev) x_0_hat
// + sqrt(1 - a_prev) eps_hat.
struct DdimStep {
  double x_scale = 0.0;
  double eps_scale = 0.0;
};
DdimStep DdimStepCoefficients(const NoiseSchedule& schedule, int t, int t_prev);

// Classifier-free guidance: eps_uncond + scale (eps_cond - eps_uncond); MLD samples with scale
// 7.5 and trains with 10% of the captions dropped (the unconditional case).
constexpr double kGuidanceScale = 7.5;
constexpr double kCaptionDropout = 0.1;
inline double GuidedNoise(double eps_uncond, double eps_cond, double scale = kGuidanceScale) {
  return eps_uncond + scale * (eps_cond - eps_uncond);
}

}  // namespace rfb::generator
