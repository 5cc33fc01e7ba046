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
//
// Known differences from MuJoCo 2.2.2 (what limits parity; measured numbers in the tests and in
// `rfb sim parity`):
//   - contacts, joint limits and joint friction are hard velocity-level constraints (Bullet's
//     kind) with speculative points and Baumgarte correction (time constant
//     BulletSettings::error_time_constant); MuJoCo's are soft (solref/solimp), so MuJoCo rests a
//     few mm deeper and its limits give a little. Geom solref, solimp, solmix, margin and gap
//     are not used;
//   - friction: a circular cone |f_t| <= mu N (Bullet 3.24's), whatever the model's `cone`;
//     MuJoCo's default pyramid is anisotropic. Torsional and rolling friction are per contact
//     point;
//   - the constraint solve is projected Gauss-Seidel (BulletSettings::solver_iterations sweeps),
//     MuJoCo's is Newton: a box on the ground keeps ~5e-6 m/s of residual motion;
//   - primitive-plane contact sets differ in detail (a cylinder uses 6 rim candidates, a hull its
//     4 most spread vertices within reach); convex-convex pairs give one point, as MuJoCo 2.2.2's
//     general collider does, but capsule-capsule also one (MuJoCo: up to two);
//   - the integrators "implicit"/"implicitfast" run as Euler with implicit joint damping (exact
//     for damping; MuJoCo's also differentiate other velocity-dependent forces); with "RK4" the
//     constraint impulses are a first-order step (MuJoCo solves them in every stage).
// Armature: exact (see joint_space_inertia.h). Measured against MuJoCo on the fixed-base G1
// tracking 0.3 rad sinusoids with its tracking gains at 5 ms for 5 s from the standing pose (no
// contact, no limits; tests/sim/bullet_armature_test.cpp), the joint-angle RMSE between the
// engines is 0.0017 rad (project G1) and 0.0022 rad (mjlab capsule G1); lumping the armature
// into the link inertia about the joint axis instead gives 0.039 and 0.070 rad, and without
// armature explicit PD diverges within 0.5 s.
//
// Speed. Per Euler step, one tree-sparse L^T D L factorisation of K serves everything
// (joint_space_inertia.h): the unconstrained velocity is one solve with Newton-Euler forces
// (Bullet's own articulated-body pass is not run) and each link in contact gets 6 solves from
// which all its rows' Jacobians and responses are combined (Bullet's per-row Jacobian is not
// used); the narrow phase skips pairs whose current boxes are apart. Project G1 standing on the
// ground at 5 ms: ~28k steps/s of one thread's CPU time (bench_sim_bullet BM_BulletStep/0;
// ~16k with a dense Cholesky, an explicit inverse and Bullet's pass). In the tracking
// environment's step the inertia build takes ~22%, collision ~21%, contact rows ~19%, the
// row solve ~14%, Newton-Euler ~7% (bench/micro/tracking_env.cpp).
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
