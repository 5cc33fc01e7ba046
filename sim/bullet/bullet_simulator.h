// The Bullet backend of sim::Simulator: Bullet 3.24 btMultiBody (double precision) built from a
// RobotModel. What it models and how, in short (details at the definitions):
//   - one btMultiBody per tree under the world; free joint = floating base, otherwise a fixed
//     base; hinge/slide/ball joints; link frames at each link's COM on its principal axes;
//   - joint armature and viscous damping exactly as MuJoCo's Euler integrator treats them: the
//     inertia is M + diag(armature) and damping is implicit, (M + A + h D) dv = h f + J^T lambda
//     (joint_space_inertia.h); Coulomb joint friction (frictionloss) and joint limits as
//     constraint rows, solved with contacts by Bullet's sequential-impulse method over sparse,
//     armature-aware rows (row_solver.h);
//   - collisions: ground plane, sphere, capsule, cylinder, box, ellipsoid (exact support
//     function), mesh (its convex hull, with a hill-climbing support function); contype/
//     conaffinity, <contact><exclude> and MuJoCo's parent-child filter; friction, condim and
//     priority combined per contact as MuJoCo does (the higher priority wins, else the maximum),
//     not Bullet's product; primitive-plane contacts as full sets every step (plane_contact.h),
//     one point per other convex pair (MuJoCo 2.2.2's general convex collider gives one too);
//   - integration: semi-implicit Euler (Bullet's), or classical RK4 for the smooth dynamics when
//     the model says integrator="RK4" (constraint impulses then a first-order step);
//   - determinism: contacts are regenerated every step and solved in a sorted order, so a step
//     depends only on the state; SaveState holds Bullet's raw state and the torque command, and
//     RestoreState continues bit-identically (also in another simulator of the same model).
// Reset zeroes time and the torque command.
#pragma once

#include <memory>

#include "sim/env/simulator.h"

namespace rfb::sim {

// Numerical settings of the Bullet backend (the defaults are what MakeSimulator uses).
struct BulletSettings {
  // Sequential-impulse sweeps per step, at most, and the early exit: a sweep whose largest
  // squared velocity change is below `solver_residual` ((m/s)^2 or (rad/s)^2) is the last.
  int solver_iterations = 20;
  double solver_residual = 1e-10;
  // Contact points closer than this (m) become solver rows (positive distances are
  // speculative: they can only stop an approach).
  double speculative_distance = 0.01;
  // Penetrations and joint-limit violations decay with this time constant (s); the fraction
  // removed per step (Bullet's ERP) is h / tau. 0.02 s is MuJoCo's default contact time
  // constant; at h = 5 ms it gives 0.25, near Bullet's default ERP of 0.2.
  double error_time_constant = 0.02;
};

// Builds the Bullet simulator. Throws InputError for models it cannot represent (see
// sim/bullet/multibody_plan.h) and for ball joints with stiffness.
std::unique_ptr<Simulator> MakeBulletSimulator(const RobotModel& model, const SimulatorOptions& options,
                                               const BulletSettings& settings = {});

}  // namespace rfb::sim
