// The MuJoCo backend of sim::Simulator, on libmujoco 2.2.2.
//
// The RobotModel is written out as a 2.2.2-compatible MJCF (sim/mujoco/mjcf_writer.h) without
// actuators and compiled with mj_loadXML from an in-memory VFS. Joint torques go through
// qfrc_applied, so MuJoCo applies exactly the torques the caller computed (sim/control), as Bullet
// does. Semantics shared with the Bullet backend:
//   - qpos/qvel in the RobotModel's layout (a permutation is applied if MuJoCo orders differently);
//   - Reset zeroes time, the torque command and the solver warm start;
//   - ground_contacts() are the contacts of the last step (those whose forces acted during it);
//   - body_state() and mechanical_energy() describe the current state (computed on demand);
//   - fixed_base: the root free joint is left out and the root body is welded at the pose that
//     the free-joint entries of qpos give at Reset; qpos() repeats that pose, qvel() zeros there.
// Contact friction follows MuJoCo: the larger of the two geoms' coefficients, or the
// higher-priority geom's. Energy: MuJoCo's (kinetic energy includes joint armature; potential
// includes joint springs).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <vector>

#include "sim/env/simulator.h"
#include "sim/mujoco/mjcf_writer.h"

namespace rfb::sim {

class MujocoSimulator final : public Simulator {
 public:
  // Throws InputError when MuJoCo rejects the model (its message is passed on).
  MujocoSimulator(const RobotModel& model, const SimulatorOptions& options);
  ~MujocoSimulator() override;
  MujocoSimulator(const MujocoSimulator&) = delete;
  MujocoSimulator& operator=(const MujocoSimulator&) = delete;

  Engine engine() const override { return Engine::kMuJoCo; }
  const RobotModel& model() const override { return model_; }
  double timestep() const override { return m_->opt.timestep; }
  double time() const override { return d_->time; }

  void Reset(const VecX& qpos, const VecX& qvel) override;
  void SetJointTorques(const VecX& tau) override;
  StepStatus Step(int n = 1) override;

  VecX qpos() const override;
  VecX qvel() const override;
  BodyState body_state(int body) const override;
  std::vector<GroundContact> ground_contacts() const override;
  VecX applied_joint_forces() const override { return applied_; }
  double mechanical_energy() const override;

  SimState SaveState() const override;
  void RestoreState(const SimState& state) override;

  // The compiled model and data, for inspection (tests, tools). Do not step them directly.
  const mjModel* mj_model() const { return m_; }
  const mjData* mj_data() const { return d_; }
  const MjcfDocument& document() const { return document_; }

 private:
  struct Segment {                     // one joint's slice in both layouts
    int model_address, mj_address, size;
  };
  void UpdateDerivedQuantities() const;
  void ForwardKeepingQpos();
  void SetState(const VecX& qpos, const VecX& qvel);
  StepStatus CheckState(const int warnings_before[3]) const;

  RobotModel model_;
  SimulatorOptions options_;
  MjcfDocument document_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::vector<Segment> qpos_map_, qvel_map_;
  std::vector<int> mj_body_of_model_body_;   // -1 never (every body is written)
  int welded_root_ = -1;                      // mjModel body id of the fixed-base root, or -1
  int free_qpos_address_ = -1, free_dof_address_ = -1;  // RobotModel addresses of that free joint
  VecX applied_;                              // qfrc_applied + qfrc_actuator of the last step, model layout
  mutable bool derived_current_ = false;      // xpos/cvel/energy match qpos/qvel
  mutable std::vector<mjtNum> qpos_scratch_;
};

// The factory MakeSimulator(Engine::kMuJoCo, ...) calls.
std::unique_ptr<Simulator> MakeMujocoSimulator(const RobotModel& model, const SimulatorOptions& options);

}  // namespace rfb::sim
