#include "sim/kin/configuration_sampler.h"

#include <algorithm>
#include <cmath>

namespace rfb::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

ConfigurationSampler::ConfigurationSampler(const RobotModel& model, uint64_t seed)
    : model_(model), reference_(model.ReferenceQpos()), rng_(seed) {}

VecX ConfigurationSampler::Sample() {
  VecX qpos(model_.nq());
  Sample(&qpos);
  return qpos;
}

void ConfigurationSampler::Sample(VecX* qpos) {
  VecX& q = *qpos;
  if (q.size() != model_.nq()) q.resize(model_.nq());
  // Uniform unit quaternion (Shoemake 1992), written as w, x, y, z.
  auto random_rotation = [this](double* wxyz) {
    const double u1 = rng_.Uniform(), u2 = rng_.Uniform(), u3 = rng_.Uniform();
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    wxyz[0] = a * std::sin(2 * kPi * u2);
    wxyz[1] = a * std::cos(2 * kPi * u2);
    wxyz[2] = b * std::sin(2 * kPi * u3);
    wxyz[3] = b * std::cos(2 * kPi * u3);
  };
  for (const Joint& joint : model_.joints) {
    const int a = joint.qpos_address;
    switch (joint.type) {
      case JointType::kFree:
        for (int k = 0; k < 3; ++k) q[a + k] = reference_[a + k] + rng_.Uniform(-1.0, 1.0);
        random_rotation(&q[a + 3]);
        break;
      case JointType::kBall:
        if (joint.limited && joint.range[1] > 0) {
          // A random axis (uniform on the sphere) and an angle within the cone.
          const double z = rng_.Uniform(-1.0, 1.0), phi = rng_.Uniform(0.0, 2 * kPi);
          const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
          const double half = 0.5 * rng_.Uniform(0.0, joint.range[1]);
          q[a] = std::cos(half);
          q[a + 1] = std::sin(half) * r * std::cos(phi);
          q[a + 2] = std::sin(half) * r * std::sin(phi);
          q[a + 3] = std::sin(half) * z;
        } else {
          random_rotation(&q[a]);
        }
        break;
      case JointType::kHinge:
        q[a] = joint.limited ? rng_.Uniform(joint.range[0], joint.range[1]) : rng_.Uniform(-kPi, kPi);
        break;
      case JointType::kSlide:
        q[a] = joint.limited ? rng_.Uniform(joint.range[0], joint.range[1])
                             : reference_[a] + rng_.Uniform(-1.0, 1.0);
        break;
    }
  }
}

}  // namespace rfb::sim
