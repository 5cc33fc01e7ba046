// How fast are HumanML3D features computed from joints, and joints recovered from features?
// Counter: frames_per_s (joint frames in, or feature rows in), one thread.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>

#include "methods/motion/features.h"

namespace {

using rfb::motion::HumanML3DSkeleton;
using rfb::motion::JointPositions;

// A turning, swinging clip on the default target skeleton (forward kinematics), `frames` long.
JointPositions SwingingClip(int frames) {
  const auto& skeleton = HumanML3DSkeleton();
  JointPositions joints(frames, 3 * skeleton.num_joints);
  for (int t = 0; t < frames; ++t) {
    const Eigen::Quaterniond heading(Eigen::AngleAxisd(0.02 * t, Eigen::Vector3d::UnitY()));
    std::vector<Eigen::Quaterniond> global(skeleton.num_joints, heading);
    joints.row(t).segment<3>(0) << 0.03 * t, 0.9 + 0.02 * std::sin(0.4 * t), 0.01 * t;
    for (int j = 1; j < skeleton.num_joints; ++j) {
      const Eigen::Vector3d axis = Eigen::Vector3d(std::sin(1.3 * j), std::cos(0.7 * j), 0.5).normalized();
      global[j] = global[skeleton.parents[j]] * Eigen::Quaterniond(Eigen::AngleAxisd(0.4 * std::sin(0.2 * t + j), axis));
      joints.row(t).segment<3>(3 * j) = joints.row(t).segment<3>(3 * skeleton.parents[j]) +
                                        (global[j] * (skeleton.target_bone_lengths[j] * skeleton.raw_offsets[j])).transpose();
    }
  }
  return joints;
}

void BM_FeaturesFromJoints(benchmark::State& state) {
  const JointPositions joints = SwingingClip(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto features = rfb::motion::FeaturesFromJoints(joints);
    benchmark::DoNotOptimize(features.data());
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(joints.rows()) * state.iterations(), benchmark::Counter::kIsRate);
}
// 40 and 196 frames: HumanML3D's shortest and longest clips.
BENCHMARK(BM_FeaturesFromJoints)->Arg(40)->Arg(196)->Unit(benchmark::kMicrosecond);

void BM_JointsFromFeatures(benchmark::State& state) {
  const auto features = rfb::motion::FeaturesFromJoints(SwingingClip(static_cast<int>(state.range(0)) + 1));
  for (auto _ : state) {
    auto joints = rfb::motion::JointsFromFeatures(features);
    benchmark::DoNotOptimize(joints.data());
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(features.rows()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_JointsFromFeatures)->Arg(40)->Arg(196)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
