#include "sim/env/policy_episode.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "sim/util/error.h"

namespace rfb::sim {
namespace {

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

const char* ToString(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kCompleted: return "completed";
    case EpisodeStatus::kFell: return "fell";
    case EpisodeStatus::kNonFinite: return "non_finite";
    case EpisodeStatus::kDiverged: return "diverged";
    case EpisodeStatus::kPolicyNonFinite: return "policy_non_finite";
  }
  return "?";
}

PolicyRollout RunPolicyEpisode(const DeployPlan& plan, const RobotModel& model, Engine engine, Policy& policy,
                               const PolicyRunOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  PolicyRollout out;
  out.engine = engine;
  out.decimation = plan.decimation;

  auto sim = MakeSimulator(engine, model, plan.simulator);
  out.dt = sim->timestep();
  sim->Reset(plan.initial_qpos, VecX());
  out.qpos0 = sim->qpos();
  out.qvel0 = sim->qvel();
  PdController pd(model, plan.gains);
  policy.Reset();

  const int n = static_cast<int>(plan.policy_joints.size());
  const int held = static_cast<int>(plan.held_joints.size());
  ObservationContext context;
  context.model = &model;
  context.sim = sim.get();
  context.root_qpos = plan.root_qpos;
  context.root_dof = plan.root_dof;
  for (int j : plan.policy_joints) {
    context.joint_qpos.push_back(model.joints[j].qpos_address);
    context.joint_dof.push_back(model.joints[j].dof_address);
  }
  context.default_joint_pos = plan.default_joint_pos;
  context.last_action = VecX::Zero(n);
  context.velocity_command = plan.velocity_command;
  ReferenceFrame reference;
  if (options.reference) context.reference = &reference;

  const double seconds = options.seconds > 0.0 ? options.seconds : plan.seconds;
  const int total = std::max(1, static_cast<int>(std::lround(seconds / (out.dt * plan.decimation))));
  const bool floating = plan.root_qpos >= 0;
  const Vec3 start_pos = floating ? Vec3(out.qpos0.segment<3>(plan.root_qpos)) : Vec3::Zero();
  context.qpos = out.qpos0;
  const double start_yaw = Yaw(RootOrientation(context));
  out.min_pelvis_height = floating ? start_pos.z() : 0.0;

  VecX observation, action, target(n + held);
  target.tail(held) = plan.held_target;
  std::vector<int> actuated;
  for (const PdJointGains& g : plan.gains.joints) actuated.push_back(g.joint);
  AppliedEffortMonitor applied(model, actuated);  // what the engine applied, every simulation step
  Vec3 previous = start_pos;
  for (int k = 0; k < total; ++k) {
    context.qpos = sim->qpos();
    context.qvel = sim->qvel();
    context.time = sim->time();
    if (options.reference) options.reference(context.time, &reference);
    plan.observation.Compute(context, &observation);

    policy.Act(observation, &action);
    if (action.size() != n)
      throw InputError(policy.Describe() + ": the policy outputs " + std::to_string(action.size()) +
                       " values; the deploy file names " + std::to_string(n) + " joints (control.joints)");
    if (!action.allFinite()) {
      out.status = EpisodeStatus::kPolicyNonFinite;
      out.status_detail = "the policy output a non-finite action at control step " + std::to_string(k);
      break;
    }
    if (std::isfinite(plan.action_clip)) action = action.cwiseMax(-plan.action_clip).cwiseMin(plan.action_clip);
    target.head(n) = plan.default_joint_pos + plan.action_scale.cwiseProduct(action);

    // StepWithPd, with the torques of the last simulation step kept for the record.
    StepStatus status = plan.decimation > 1 ? StepWithPd(*sim, pd, target, plan.decimation - 1, &applied) : StepStatus::kOk;
    VecX tau = VecX::Zero(n + held);
    if (status == StepStatus::kOk) {
      const VecX& all = pd.ComputeTorques(sim->qpos(), sim->qvel(), target);
      for (int i = 0; i < n + held; ++i) tau[i] = all[model.joints[plan.gains.joints[i].joint].dof_address];
      sim->SetJointTorques(all);
      status = sim->Step(1);
      if (status == StepStatus::kOk) applied.Record(sim->applied_joint_forces());
    }

    const VecX qpos = sim->qpos(), qvel = sim->qvel();
    out.time.push_back(sim->time());
    out.qpos.push_back(qpos);
    out.qvel.push_back(qvel);
    out.observation.push_back(observation);
    out.action.push_back(action);
    out.target.push_back(target);
    out.torque.push_back(tau);
    VecX forces = VecX::Zero(static_cast<Eigen::Index>(model.bodies.size()));
    if (status == StepStatus::kOk)
      for (const GroundContact& c : sim->ground_contacts())
        if (c.body >= 0 && c.body < forces.size()) forces[c.body] += c.normal_force;
    out.contact_force.push_back(forces);
    context.last_action = action;

    if (status != StepStatus::kOk) {
      out.status = status == StepStatus::kNonFinite ? EpisodeStatus::kNonFinite : EpisodeStatus::kDiverged;
      out.status_detail = std::string(ToString(engine)) + ": " + ToString(status) + " at control step " + std::to_string(k);
      break;
    }
    if (floating) {
      const Vec3 p = qpos.segment<3>(plan.root_qpos);
      out.path_length += (p - previous).head<2>().norm();
      previous = p;
      out.min_pelvis_height = std::min(out.min_pelvis_height, p.z());
      if (p.z() < plan.fall_height && !out.fell) {
        out.fell = true;
        if (plan.stop_on_fall) {
          out.status = EpisodeStatus::kFell;
          char detail[160];
          std::snprintf(detail, sizeof(detail), "root height %.3f m below fall_height %.3f m at t = %.3f s", p.z(),
                        plan.fall_height, sim->time());
          out.status_detail = detail;
          if (options.progress) options.progress(k + 1, total);
          break;
        }
      }
    }
    if (options.progress) options.progress(k + 1, total);
  }
  out.pd = pd.statistics();
  out.applied = applied.statistics();
  out.sim_steps = static_cast<int>(out.pd.steps);  // one torque computation per simulation step

  if (floating && !out.qpos.empty() && out.qpos.back().allFinite()) {
    const VecX& last = out.qpos.back();
    const Vec3 end = last.segment<3>(plan.root_qpos);
    out.distance_travelled = (end - start_pos).head<2>().norm();
    const double t = out.simulated_seconds();
    if (t > 0.0) {
      out.mean_velocity = out.distance_travelled / t;
      const Eigen::Rotation2Dd heading(-start_yaw);
      const Eigen::Vector2d local = heading * Eigen::Vector2d((end - start_pos).head<2>());
      ObservationContext end_context = context;
      end_context.qpos = last;
      double yaw_change = 0.0, prev_yaw = start_yaw;  // unwrapped over the control steps
      for (const VecX& q : out.qpos) {
        end_context.qpos = q;
        const double y = Yaw(RootOrientation(end_context));
        yaw_change += WrapAngle(y - prev_yaw);
        prev_yaw = y;
      }
      out.mean_velocity_xy_yaw = Vec3(local.x() / t, local.y() / t, yaw_change / t);
    }
  }
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return out;
}

std::string PolicySummaryJson(const PolicyRollout& r, const DeployPlan& plan, const RobotModel& model,
                              const DeployConfig& config, const std::string& policy_description) {
  using nlohmann::json;
  json j;
  j["engine"] = ToString(r.engine);
  j["status"] = ToString(r.status);
  j["status_detail"] = r.status_detail;
  j["fell"] = r.fell;
  j["deploy_file"] = config.file;
  j["model"] = config.model_file;
  j["policy"] = policy_description;
  j["dt"] = r.dt;
  j["decimation"] = r.decimation;
  j["steps"] = r.control_steps();
  j["sim_steps"] = r.sim_steps;
  j["simulated_seconds"] = r.simulated_seconds();
  j["wall_seconds"] = r.wall_seconds;
  j["realtime_factor"] = r.wall_seconds > 0.0 ? r.simulated_seconds() / r.wall_seconds : 0.0;
  j["distance_travelled"] = r.distance_travelled;
  j["path_length"] = r.path_length;
  j["mean_velocity"] = r.mean_velocity;
  j["mean_velocity_xy_yaw"] = {r.mean_velocity_xy_yaw.x(), r.mean_velocity_xy_yaw.y(), r.mean_velocity_xy_yaw.z()};
  j["min_pelvis_height"] = r.min_pelvis_height;
  j["fall_height"] = plan.fall_height;
  j["pelvis_body"] = plan.root_body >= 0 ? model.bodies[plan.root_body].name : "";
  j["velocity_command"] = {plan.velocity_command.x(), plan.velocity_command.y(), plan.velocity_command.z()};
  j["pd"] = {{"gains", plan.gains.source},
             {"torque_computations", r.pd.steps},
             {"saturated_steps", r.pd.saturated_steps},
             {"max_requested_over_limit", r.pd.max_requested_ratio},
             {"max_applied_over_limit", r.pd.max_applied_ratio},
             {"engine_applied", {{"steps", r.applied.steps},
                                 {"limit_violations", r.applied.violations},
                                 {"unactuated_force_steps", r.applied.unactuated_nonzero},
                                 {"max_over_limit", r.applied.max_over_limit},
                                 {"max_torque", r.applied.max_abs},
                                 {"worst_joint", r.applied.worst_joint >= 0 ? model.joints[r.applied.worst_joint].name : ""}}}};
  json joints = json::array(), held = json::array();
  for (int jnt : plan.policy_joints) joints.push_back(model.joints[jnt].name);
  for (int jnt : plan.held_joints) held.push_back(model.joints[jnt].name);
  j["policy_joints"] = joints;
  j["held_joints"] = held;
  json layout = json::array();
  for (const ObservationSlice& s : plan.observation.layout()) layout.push_back({{"term", s.term}, {"offset", s.offset}, {"size", s.size}});
  j["observation"] = {{"size", plan.observation.size()}, {"terms", layout}};
  j["initial_pose"] = plan.initial_pose;
  json bodies = json::array();
  for (const Body& b : model.bodies) bodies.push_back(b.name);
  j["contact_force_bodies"] = bodies;
  return j.dump(2) + "\n";
}

}  // namespace rfb::sim
