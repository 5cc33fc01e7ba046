// Files of `rfb policy run`: the rollout (.npz) and the summary (.json), both written atomically.
//
// Rollout members (T control steps; float64 unless noted):
//   time [T]            s, after each control step
//   qpos [T, nq], qvel [T, nv]   the state after each control step (RobotModel layout)
//   qpos0 [nq], qvel0 [nv]       the start state
//   observation [T, n_obs], action [T, n_act]   the policy's input and output at each step
//   target [T, n_act + n_held]   PD targets (policy joints, then the held joints)
//   torque [T, n_act + n_held]   applied (clamped) torques at the last simulation step
//   contact_force [T, n_bodies]  summed ground normal force per RobotModel body, N
//   dt, decimation (int64), status (int64: index of sim::EpisodeStatus)
#pragma once

#include <string>

#include "sim/env/policy_episode.h"

namespace rfb::tracker {

void WritePolicyRollout(const std::string& path, const sim::PolicyRollout& rollout);
void WritePolicySummary(const std::string& path, const std::string& summary_json);

}  // namespace rfb::tracker
