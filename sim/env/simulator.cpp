#include "sim/env/simulator.h"

#include <cmath>

#include "sim/bullet/bullet_simulator.h"
#include "sim/util/error.h"
#ifdef RFB_WITH_MUJOCO
#include "sim/mujoco/mujoco_simulator.h"
#endif

namespace rfb::sim {

const char* ToString(Engine engine) {
  switch (engine) {
    case Engine::kBullet: return "bullet";
    case Engine::kMuJoCo: return "mujoco";
  }
  return "?";
}

Engine ParseEngine(const std::string& name) {
  if (name == "bullet") return Engine::kBullet;
  if (name == "mujoco") return Engine::kMuJoCo;
  throw InputError("engine: expected 'bullet' or 'mujoco', got '" + name + "'");
}

const char* ToString(StepStatus status) {
  switch (status) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kNonFinite: return "non-finite state";
    case StepStatus::kDiverged: return "diverged (|qvel| > 1e4)";
  }
  return "?";
}

bool EngineAvailable(Engine engine) {
  switch (engine) {
    case Engine::kBullet: return true;  // Bullet is a required dependency
#ifdef RFB_WITH_MUJOCO
    case Engine::kMuJoCo: return true;
#else
    case Engine::kMuJoCo: return false;
#endif
  }
  return false;
}

void AdoptSceneFloor(RobotModel* model, SimulatorOptions* options) {
  for (Geom& g : model->geoms) {
    if (g.body != 0 || g.type != GeomType::kPlane || !g.collides()) continue;
    const Vec3 normal = g.quat.normalized() * Vec3::UnitZ();
    if (std::abs(g.pos.z()) > 1e-9 || normal.z() < 1.0 - 1e-9)
      ThrowInputError(g.source.file, g.source.line, "geom '" + g.name + "': only a flat floor plane at z = 0 is supported as ground");
    options->ground_friction = g.friction[0];
    g.contype = 0;
    g.conaffinity = 0;
  }
}

std::unique_ptr<Simulator> MakeSimulator(Engine engine, const RobotModel& model, const SimulatorOptions& options) {
  switch (engine) {
    case Engine::kBullet:
      return MakeBulletSimulator(model, options);
    case Engine::kMuJoCo:
#ifdef RFB_WITH_MUJOCO
      return MakeMujocoSimulator(model, options);
#else
      throw InputError("engine 'mujoco': this build has no MuJoCo backend (configure with -DRFB_WITH_MUJOCO=ON)");
#endif
  }
  throw InputError("unknown engine");
}

}  // namespace rfb::sim
