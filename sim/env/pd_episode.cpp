#include "sim/env/pd_episode.h"

namespace rfb::sim {
namespace {
struct MassPoint {
  double mass;
  Vec3 com, com_velocity;
  Mat3 inertia_world;
  Vec3 omega;
};
std::vector<MassPoint> MassPoints(const Simulator& sim) {
  const RobotModel& model = sim.model();
  std::vector<MassPoint> points;
  for (size_t b = 1; b < model.bodies.size(); ++b) {
    const Inertial& in = model.bodies[b].inertial;
    if (!(in.mass > 0.0)) continue;
    const BodyState s = sim.body_state(static_cast<int>(b));
    const Mat3 R = s.quat.normalized().toRotationMatrix();
    const Vec3 arm = R * in.com;
    points.push_back({in.mass, s.pos + arm, s.lin_vel + s.ang_vel.cross(arm), R * in.inertia * R.transpose(), s.ang_vel});
  }
  return points;
}
}  // namespace

Vec3 CenterOfMass(const Simulator& sim) {
  double mass = 0.0;
  Vec3 moment = Vec3::Zero();
  for (const MassPoint& p : MassPoints(sim)) {
    mass += p.mass;
    moment += p.mass * p.com;
  }
  return mass > 0.0 ? Vec3(moment / mass) : Vec3::Zero();
}

Vec3 AngularMomentumAboutCom(const Simulator& sim) {
  const std::vector<MassPoint> points = MassPoints(sim);
  double mass = 0.0;
  Vec3 com = Vec3::Zero(), velocity = Vec3::Zero();
  for (const MassPoint& p : points) {
    mass += p.mass;
    com += p.mass * p.com;
    velocity += p.mass * p.com_velocity;
  }
  if (!(mass > 0.0)) return Vec3::Zero();
  com /= mass;
  velocity /= mass;
  Vec3 l = Vec3::Zero();
  for (const MassPoint& p : points) l += p.mass * (p.com - com).cross(p.com_velocity - velocity) + p.inertia_world * p.omega;
  return l;
}

PdEpisode RunPdEpisode(Simulator& sim, PdController& pd, const TargetFunction& target, double seconds, int decimation) {
  PdEpisode episode;
  const int control_steps = static_cast<int>(std::lround(seconds / (sim.timestep() * decimation)));
  VecX goal = VecX::Zero(pd.size());
  const long long before = pd.statistics().steps;
  for (int k = 0; k < control_steps; ++k) {
    target(sim.time(), &goal);
    episode.status = StepWithPd(sim, pd, goal, decimation);
    episode.time.push_back(sim.time());
    episode.qpos.push_back(sim.qpos());
    episode.qvel.push_back(sim.qvel());
    if (episode.status != StepStatus::kOk) break;
  }
  episode.sim_steps = static_cast<int>(pd.statistics().steps - before);
  episode.pd = pd.statistics();
  return episode;
}

}  // namespace rfb::sim
