// sim::Simulator: one interface, two engines (Bullet btMultiBody and MuJoCo 2.2.2).
//
// A simulator is built from a RobotModel and steps it under joint torques only. Everything that is
// control (PD actuation, decimation, observations, terminations) lives above this interface
// (sim/control, sim/env), so both engines run the very same controller code and a cross-engine gap
// is a physics gap. State uses the RobotModel's qpos/qvel layout in both engines (free joint: xyz,
// quat wxyz; velocity: linear in world, angular in the body frame, as MuJoCo).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim {

enum class Engine { kBullet, kMuJoCo };
const char* ToString(Engine engine);
Engine ParseEngine(const std::string& name);  // "bullet" | "mujoco"; InputError otherwise

// Options that are not part of the robot file.
struct SimulatorOptions {
  double timestep = 0.005;             // s; overrides the model's option when > 0
  bool ground_plane = true;            // an infinite plane z = 0
  double ground_friction = 1.0;        // sliding friction of the ground
  bool gravity = true;                 // false: zero gravity (conservation tests)
  bool self_collision = true;          // between bodies whose contype/conaffinity allow it
  bool fixed_base = false;             // weld the free joint's body to the world (fixed-base tests only)
};

struct BodyState {
  Vec3 pos = Vec3::Zero();             // body frame origin, world
  Quat quat = Quat::Identity();        // body orientation, world
  Vec3 lin_vel = Vec3::Zero();         // velocity of the body frame origin, world
  Vec3 ang_vel = Vec3::Zero();         // angular velocity, world
};

struct GroundContact {
  int body = -1;                       // RobotModel body index touching the ground
  Vec3 pos = Vec3::Zero();             // contact point, world
  double normal_force = 0.0;           // N, >= 0
};

enum class StepStatus { kOk, kNonFinite, kDiverged };
const char* ToString(StepStatus status);

// An opaque full snapshot (positions, velocities, warm-start data where the engine has it).
struct SimState {
  double time = 0.0;
  VecX qpos, qvel;
  std::vector<double> engine_data;
};

class Simulator {
 public:
  virtual ~Simulator() = default;

  virtual Engine engine() const = 0;
  virtual const RobotModel& model() const = 0;
  virtual double timestep() const = 0;
  virtual double time() const = 0;

  // Sets the full state; velocities zero when qvel is empty.
  virtual void Reset(const VecX& qpos, const VecX& qvel) = 0;

  // Joint-space generalized forces for the next steps, size nv (free-joint entries must be 0:
  // nothing pushes the root). Actuator torques are already clamped by the caller (sim/control).
  virtual void SetJointTorques(const VecX& tau) = 0;

  // Advances n steps with the current torques. Returns kNonFinite/kDiverged and stops early when
  // the state stops being finite or explodes (|qvel| > 1e4); the episode must then end.
  virtual StepStatus Step(int n = 1) = 0;

  virtual VecX qpos() const = 0;
  virtual VecX qvel() const = 0;
  virtual BodyState body_state(int body) const = 0;
  virtual std::vector<GroundContact> ground_contacts() const = 0;
  // The actuation the engine applied in the last step, as joint-space generalized forces (size
  // nv, model layout), read back from the engine rather than taken from the command: MuJoCo's
  // qfrc_applied + qfrc_actuator after mj_step; Bullet's joint torques as fed to the multibody
  // (btMultiBody::getJointTorqueMultiDof) less the passive damping and spring terms the backend
  // adds to them. Zero after Reset until the first step; not part of SimState.
  virtual VecX applied_joint_forces() const = 0;
  // Kinetic + gravitational potential energy, J.
  virtual double mechanical_energy() const = 0;

  virtual SimState SaveState() const = 0;
  virtual void RestoreState(const SimState& state) = 0;
};

// Builds a simulator of the given engine. Throws InputError for models the engine cannot build.
std::unique_ptr<Simulator> MakeSimulator(Engine engine, const RobotModel& model, const SimulatorOptions& options);

// A scene file's flat floor (a plane geom of the world body at z = 0): both engines add their
// own ground plane, the same way, so the file's plane is switched off and its friction goes to
// options->ground_friction. Throws InputError for a floor plane that is not flat at z = 0.
void AdoptSceneFloor(RobotModel* model, SimulatorOptions* options);

// Whether this build has the engine's backend (MakeSimulator throws InputError for one it lacks).
bool EngineAvailable(Engine engine);

}  // namespace rfb::sim
