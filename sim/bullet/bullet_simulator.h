// The Bullet backend of sim::Simulator: Bullet 3.24 btMultiBody (double precision) built from a
// RobotModel. What it models and how, in short (details at the definitions):
//   - one btMultiBody per tree under the world; free joint = floating base, otherwise a fixed
//     base; hinge/slide/ball joints; link frames at each link's COM on its principal axes;
//   - joint armature and viscous damping exactly as MuJoCo's Euler integrator treats them: the
//     inertia is M + diag(armature) and damping is implicit, (M + A + h D) dv = h f + J^T lambda
//     (joint_space_inertia.h); Coulomb joint friction (frictionloss) and joint limits as
//     constraint rows in Bullet's solver;
//   - collisions: ground plane, sphere, capsule, cylinder, box, ellipsoid (exact support
//     function), mesh (convex hull of its vertices); contype/conaffinity and MuJoCo's parent-
//     child filter; friction, condim and priority combined per contact as MuJoCo does (the
//     higher priority wins, else the maximum), not Bullet's product;
//   - determinism: contacts are regenerated every step and solved in a sorted order, so a step
//     depends only on the state; SaveState holds Bullet's raw state and the torque command, and
//     RestoreState continues bit-identically (also in another simulator of the same model).
#pragma once

#include <memory>

#include "sim/env/simulator.h"

namespace rfb::sim {

// Builds the Bullet simulator. Throws InputError for models it cannot represent (see
// sim/bullet/multibody_plan.h) and for ball joints with stiffness.
std::unique_ptr<Simulator> MakeBulletSimulator(const RobotModel& model, const SimulatorOptions& options);

}  // namespace rfb::sim
