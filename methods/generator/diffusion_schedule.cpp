#include "methods/generator/diffusion_schedule.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rfb::generator {

NoiseSchedule NoiseSchedule::ScaledLinear(int steps, double beta_start, double beta_end) {
  if (steps < 2) throw std::invalid_argument("NoiseSchedule: needs at least 2 steps, got " + std::to_string(steps));
  if (!(beta_start > 0 && beta_start < beta_end && beta_end < 1))
    throw std::invalid_argument("NoiseSchedule: expected 0 < beta_start < beta_end < 1");
  NoiseSchedule s;
  const double a = std::sqrt(beta_start), b = std::sqrt(beta_end);
  double cumprod = 1.0;
  for (int t = 0; t < steps; ++t) {
    const double root = a + (b - a) * t / (steps - 1);
    s.betas.push_back(root * root);
    cumprod *= 1.0 - s.betas.back();
    s.alphas_cumprod.push_back(cumprod);
  }
  s.final_alpha_cumprod = s.alphas_cumprod.front();
  return s;
}

std::vector<int> DdimTimesteps(int train_steps, int sample_steps, int offset) {
  if (sample_steps < 1 || sample_steps > train_steps)
    throw std::invalid_argument("DdimTimesteps: expected 1 <= sample steps <= " + std::to_string(train_steps) + ", got " +
                                std::to_string(sample_steps));
  const int ratio = train_steps / sample_steps;
  std::vector<int> out;
  for (int k = 0; k < sample_steps; ++k) out.push_back((sample_steps - 1 - k) * ratio + offset);
  if (out.front() >= train_steps || out.back() < 0)
    throw std::invalid_argument("DdimTimesteps: offset " + std::to_string(offset) + " puts a timestep outside 0.." +
                                std::to_string(train_steps - 1));
  return out;
}

DdimStep DdimStepCoefficients(const NoiseSchedule& schedule, int t, int t_prev) {
  if (t < 0 || t >= schedule.steps() || t_prev >= t)
    throw std::invalid_argument("DdimStepCoefficients: expected 0 <= t_prev < t < " + std::to_string(schedule.steps()) + ", got t " +
                                std::to_string(t) + ", t_prev " + std::to_string(t_prev));
  const double a_t = schedule.alphas_cumprod[static_cast<size_t>(t)];
  const double a_prev = t_prev >= 0 ? schedule.alphas_cumprod[static_cast<size_t>(t_prev)] : schedule.final_alpha_cumprod;
  DdimStep step;
  step.x_scale = std::sqrt(a_prev / a_t);
  step.eps_scale = std::sqrt(1.0 - a_prev) - std::sqrt(a_prev) * std::sqrt(1.0 - a_t) / std::sqrt(a_t);
  return step;
}

}  // namespace rfb::generator
