#include "sim/env/tracking_env.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <set>

#include "sim/control/pd_control.h"
#include "sim/util/error.h"
#include "sim/util/thread_pool.h"

namespace rfb::sim {
namespace {

constexpr double kTimeEpsilon = 1e-9;

struct ResolvedReward {
  const RewardTermDefinition* definition;
  TermParameters parameters;
  double weight;
};
struct ResolvedTermination {
  const TerminationTermDefinition* definition;
  TermParameters parameters;
  TermParameters configured;  // before any curriculum scale
};
struct ResolvedEvent {
  const EventTermDefinition* definition;
  TermParameters parameters;
  EventTermConfig config;
};

// How one clip's fields map onto the environment's bodies and joints.
struct ClipBinding {
  std::vector<int> bodies;             // clip body per tracked body, then the root body last
  std::vector<int> joints;             // clip joint per policy joint
};

// Plain little-endian bytes of numbers and vectors (SaveState / RestoreState).
class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutVector(const VecX& v) {
    Put<std::int64_t>(v.size());
    bytes_.append(reinterpret_cast<const char*>(v.data()), sizeof(double) * static_cast<size_t>(v.size()));
  }
  void PutDoubles(const std::vector<double>& v) { PutVector(Eigen::Map<const VecX>(v.data(), static_cast<Eigen::Index>(v.size()))); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    T value;
    Take(&value, sizeof(T));
    return value;
  }
  VecX GetVector() {
    const auto n = Get<std::int64_t>();
    if (n < 0 || static_cast<size_t>(n) * sizeof(double) > bytes_.size() - at_) Fail();
    VecX v(n);
    Take(v.data(), sizeof(double) * static_cast<size_t>(n));
    return v;
  }
  std::vector<double> GetDoubles() {
    const VecX v = GetVector();
    return std::vector<double>(v.data(), v.data() + v.size());
  }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] static void Fail() { throw InputError("tracking environment state: truncated or from another environment"); }

 private:
  void Take(void* out, size_t n) {
    if (n > bytes_.size() - at_) Fail();
    std::memcpy(out, bytes_.data() + at_, n);
    at_ += n;
  }
  const std::string& bytes_;
  size_t at_ = 0;
};

constexpr std::uint64_t kStateMagic = 0x52464254524b3031ull;  // "RFBTRK01"

TermParameters WithDefaults(const TermParameters& defaults, const TermParameters& given) {
  TermParameters p = defaults;
  for (const auto& [k, v] : given) p[k] = v;
  return p;
}

}  // namespace

struct TrackingEnv::Impl {
  struct World {
    std::unique_ptr<Simulator> sim;
    std::unique_ptr<PdController> pd;
    WorldRandomization randomization;
    SplitMix64Stream rng{0};
    TrackingFrame frame;
    ReferenceSample sample;
    ReferenceFrame reference;          // policy-order joint values for the reference_* terms
    ObservationContext context;
    std::deque<VecX> delayed;          // actions waiting out the world's action delay
    std::vector<double> next_interval; // episode time at which each interval event falls due
    int clip = 0;
    double start_time = 0.0, clip_time = 0.0, episode_time = 0.0;
    int steps = 0;
    double reward_sum = 0.0;
    std::vector<double> reward_term_sums;
    bool active = false;
    bool done = false, failed = false;
    std::string reason;
    VecX target;
  };

  TrackingEnvConfig config;
  RobotModel model;
  std::vector<ReferenceClip> clips;
  std::vector<ClipBinding> bindings;
  TrackingEnvOptions options;
  std::vector<int> tracked_model_bodies;  // model body per tracked body
  struct Foot {
    int body = -1;                     // model body
    std::vector<Vec3> sites;           // sole sites in the body frame
  };
  std::vector<Foot> feet;
  int anchor = 0;
  std::vector<int> end_effectors;
  std::vector<char> contact_allowed;
  int root_body = -1, root_qpos = -1, root_dof = -1;
  std::vector<int> policy_joints, joint_qpos, joint_dof;
  std::vector<std::string> joint_names, reward_names;
  PdGains nominal_gains;
  VecX action_scale, default_joint_pos, soft_lower, soft_upper;
  ObservationBuilder policy_builder, critic_builder;
  std::vector<ResolvedReward> rewards;
  std::vector<ResolvedTermination> terminations;
  std::vector<ResolvedEvent> startup_events, reset_events, interval_events;
  std::vector<World> worlds;
  std::unique_ptr<StartSampler> sampler;
  SplitMix64Stream start_rng{0};
  std::unique_ptr<ThreadPool> pool;
  double control_dt = 0.0;

  void Build();
  void BuildWorld(int index);
  void StartWorld(World& w, int clip, double time, bool with_events);
  void UpdateFrame(World& w);
  // A training start: the sampler's clip and time, or that clip's first frame for the config's
  // clip_start_share of the starts (an extra draw only when that share is set).
  StartSampler::Start DrawStart() {
    StartSampler::Start start = sampler->Draw(start_rng);
    const double share = options.adaptive_sampling ? config.sampling_clip_start_share : 0.0;
    if (share > 0.0 && start_rng.Uniform() < share) start.time = 0.0;
    return start;
  }
  void StepWorld(World& w, const Eigen::Ref<const VecX>& action, TrackingStep* out, int row);
  void Observe(World& w, TrackingStep* out, int row, bool critic_into_final = false);
  // A reset or interval event on a state (qpos, qvel).
  void ApplyStateEvent(const ResolvedEvent& e, EventMode mode, VecX* qpos, VecX* qvel, SplitMix64Stream& rng) const {
    EventContext context;
    context.mode = mode;
    context.qpos = qpos;
    context.qvel = qvel;
    context.root_qpos = root_qpos;
    context.root_dof = root_dof;
    context.joint_qpos = &joint_qpos;
    e.definition->apply(context, e.parameters, rng);
  }
};

void TrackingEnv::Impl::Build() {
  const std::string& file = config.file;
  if (clips.empty()) throw InputError(file + ": the tracking environment needs at least one reference clip");
  for (const ReferenceClip& c : clips) ValidateReferenceClip(c);
  for (const Joint& j : model.joints)
    if (j.type == JointType::kFree) {
      root_body = j.body;
      root_qpos = j.qpos_address;
      root_dof = j.dof_address;
      break;
    }
  if (root_body < 0) throw InputError(config.model_file + ": the tracking environment needs a floating base (a free joint)");

  auto model_body = [&](const std::string& name, const std::string& key) {
    const int b = model.FindBody(name);
    if (b <= 0) throw InputError(config.where.count(key) ? config.where.at(key) + "key '" + key + "': the model has no body '" + name + "'"
                                                         : file + ": key '" + key + "': the model has no body '" + name + "'");
    return b;
  };
  for (const std::string& name : config.tracked_bodies) tracked_model_bodies.push_back(model_body(name, "bodies.tracked"));
  const auto anchor_it = std::find(config.tracked_bodies.begin(), config.tracked_bodies.end(), config.anchor_body);
  if (anchor_it == config.tracked_bodies.end())
    throw InputError(file + ": key 'env.anchor_body': '" + config.anchor_body + "' must be one of bodies.tracked");
  anchor = static_cast<int>(anchor_it - config.tracked_bodies.begin());
  for (const std::string& name : config.end_effectors) {
    const auto it = std::find(config.tracked_bodies.begin(), config.tracked_bodies.end(), name);
    if (it == config.tracked_bodies.end())
      throw InputError(file + ": key 'bodies.end_effectors': '" + name + "' must be one of bodies.tracked");
    end_effectors.push_back(static_cast<int>(it - config.tracked_bodies.begin()));
  }
  for (const std::string& name : config.sole_sites) {
    const auto site = std::find_if(model.sites.begin(), model.sites.end(), [&](const Site& x) { return x.name == name; });
    if (site == model.sites.end()) throw InputError(file + ": key 'bodies.sole_sites': the model has no site '" + name + "'");
    auto foot = std::find_if(feet.begin(), feet.end(), [&](const Foot& f) { return f.body == site->body; });
    if (foot == feet.end()) foot = feet.insert(feet.end(), Foot{site->body, {}});
    foot->sites.push_back(site->pos);
  }
  contact_allowed.assign(model.bodies.size(), 0);
  for (const std::string& name : config.allowed_contacts) contact_allowed[model_body(name, "bodies.allowed_contacts")] = 1;

  nominal_gains = PdGainsFromArmature(model, config.natural_frequency_hz, config.damping_ratio);
  const int n = static_cast<int>(nominal_gains.joints.size());
  action_scale.resize(n);
  default_joint_pos.resize(n);
  soft_lower.resize(n);
  soft_upper.resize(n);
  // The default pose (action offset "default", joint_pos_rel): the "stand" keyframe when the
  // model has one, else the reference configuration.
  VecX q0 = model.ReferenceQpos();
  for (const Keyframe& k : model.keyframes)
    if (k.name == "stand" && k.qpos.size() == q0.size()) q0 = k.qpos;
  for (int i = 0; i < n; ++i) {
    const PdJointGains& g = nominal_gains.joints[i];
    const Joint& j = model.joints[g.joint];
    policy_joints.push_back(g.joint);
    joint_qpos.push_back(j.qpos_address);
    joint_dof.push_back(j.dof_address);
    joint_names.push_back(j.name);
    const double effort = std::min(std::abs(g.effort_min), std::abs(g.effort_max));
    if (!std::isfinite(effort)) throw InputError(config.model_file + ": joint '" + j.name + "' has no effort limit: the action scale needs one");
    action_scale[i] = config.action_scale_factor * effort / g.kp;
    default_joint_pos[i] = q0[j.qpos_address];
    if (j.limited) {
      const double mid = 0.5 * (j.range[0] + j.range[1]), half = 0.5 * (j.range[1] - j.range[0]);
      soft_lower[i] = mid - config.soft_limit_factor * half;
      soft_upper[i] = mid + config.soft_limit_factor * half;
    } else {
      soft_lower[i] = -std::numeric_limits<double>::infinity();
      soft_upper[i] = std::numeric_limits<double>::infinity();
    }
  }

  // Clips onto bodies and joints by name.
  for (const ReferenceClip& c : clips) {
    ClipBinding b;
    for (int body : tracked_model_bodies) {
      const int k = c.FindBody(model.bodies[body].name);
      if (k < 0) throw InputError(c.source + ": the reference has no body '" + model.bodies[body].name + "' (bodies.tracked)");
      b.bodies.push_back(k);
    }
    const int root = c.FindBody(model.bodies[root_body].name);
    if (root < 0) throw InputError(c.source + ": the reference has no root body '" + model.bodies[root_body].name + "'");
    b.bodies.push_back(root);
    for (const Foot& foot : feet) {
      const int k = c.FindBody(model.bodies[foot.body].name);
      if (k < 0) throw InputError(c.source + ": the reference has no foot body '" + model.bodies[foot.body].name + "'");
      b.bodies.push_back(k);
    }
    for (const std::string& name : joint_names) {
      const int k = c.FindJoint(name);
      if (k < 0) throw InputError(c.source + ": the reference has no joint '" + name + "'");
      b.joints.push_back(k);
    }
    bindings.push_back(std::move(b));
  }

  const int bodies = static_cast<int>(tracked_model_bodies.size());
  policy_builder = ObservationBuilder(config.policy_observation.terms, n, true, true, config.observation_clip, bodies);
  critic_builder = ObservationBuilder(config.critic_observation.terms, n, true, true, config.observation_clip, bodies);

  for (const RewardTermConfig& r : config.rewards) {
    const RewardTermDefinition* d = FindRewardTerm(r.term);
    if (!d) throw InputError(r.where + ": unknown reward term '" + r.term + "'");
    rewards.push_back({d, WithDefaults(d->parameters, r.parameters), r.weight});
    reward_names.push_back(r.term);
  }
  for (const TerminationTermConfig& t : config.terminations) {
    const TerminationTermDefinition* d = FindTerminationTerm(t.term);
    if (!d) throw InputError(t.where + ": unknown termination term '" + t.term + "'");
    terminations.push_back({d, WithDefaults(d->parameters, t.parameters), WithDefaults(d->parameters, t.parameters)});
  }
  for (const EventTermConfig& e : config.events) {
    const EventTermDefinition* d = FindEventTerm(e.term);
    if (!d) throw InputError(e.where + ": unknown event term '" + e.term + "'");
    ResolvedEvent resolved{d, WithDefaults(d->parameters, e.parameters), e};
    if (e.mode == EventMode::kStartup) startup_events.push_back(std::move(resolved));
    else if (e.mode == EventMode::kReset) reset_events.push_back(std::move(resolved));
    else interval_events.push_back(std::move(resolved));
  }

  control_dt = config.sim_dt * config.decimation;
  std::vector<double> durations;
  std::vector<std::string> categories;
  for (const ReferenceClip& c : clips) {
    durations.push_back(c.duration());
    categories.push_back(c.category);
  }
  // The category shares steer adaptive sampling only (evaluation and deployment start where they choose).
  const std::map<std::string, double> shares =
      options.adaptive_sampling ? config.sampling_category_share : std::map<std::string, double>{};
  for (const auto& [category, share] : shares) {
    if (std::find(categories.begin(), categories.end(), category) != categories.end()) continue;
    std::set<std::string> present(categories.begin(), categories.end());
    std::string list;
    for (const std::string& p : present) list += (list.empty() ? "" : ", ") + (p.empty() ? std::string("(none)") : p);
    const std::string key = "sampling.category_share";
    throw InputError((config.where.count(key) ? config.where.at(key) : file + ": ") + "key '" + key + "." + category +
                     "': no reference clip has this category (the clips' categories: " + list + ")");
  }
  sampler = std::make_unique<StartSampler>(durations, config.bin_seconds, config.sampling_alpha, config.sampling_uniform_ratio,
                                           categories, shares,
                                           config.sampling_failure_weight == "rate" ? FailureWeight::kRate : FailureWeight::kCount);
  start_rng = SplitMix64Stream(SplitMix64(options.seed ^ 0x5354415254ull));
  if (options.num_envs < 1) throw InputError("the tracking environment needs at least one world (num_envs >= 1)");
  if (options.threads < 1) throw InputError("threads must be >= 1");
  pool = std::make_unique<ThreadPool>(std::min(options.threads, options.num_envs));
  worlds.resize(options.num_envs);
  pool->ParallelFor(options.num_envs, [&](int i) { BuildWorld(i); });
}

void TrackingEnv::Impl::BuildWorld(int index) {
  World& w = worlds[index];
  w.rng = SplitMix64Stream(SplitMix64(SplitMix64(options.seed) ^ (static_cast<std::uint64_t>(index) + 1) * 0x9e3779b97f4a7c15ull));
  const int n = static_cast<int>(policy_joints.size());
  w.randomization.kp_scale = VecX::Ones(n);
  w.randomization.kd_scale = VecX::Ones(n);
  w.randomization.joint_offset = VecX::Zero(n);
  if (options.randomize)
    for (const ResolvedEvent& e : startup_events) {
      EventContext context;
      context.mode = EventMode::kStartup;
      context.world = &w.randomization;
      e.definition->apply(context, e.parameters, w.rng);
    }
  RobotModel world_model = model;
  SimulatorOptions sim_options;
  sim_options.timestep = config.sim_dt;
  AdoptSceneFloor(&world_model, &sim_options);
  const bool friction_randomized = std::any_of(startup_events.begin(), startup_events.end(),
                                               [](const ResolvedEvent& e) { return e.definition->name == "ground_friction"; });
  if (options.randomize && friction_randomized) sim_options.ground_friction = w.randomization.ground_friction;
  world_model.bodies[tracked_model_bodies[anchor]].inertial.com += w.randomization.anchor_com_offset;
  w.sim = MakeSimulator(options.engine, world_model, sim_options);
  PdGains gains = nominal_gains;
  for (int i = 0; i < n; ++i) {
    gains.joints[i].kp *= w.randomization.kp_scale[i];
    gains.joints[i].kd *= w.randomization.kd_scale[i];
  }
  w.pd = std::make_unique<PdController>(world_model, gains);

  w.frame.anchor = anchor;
  w.frame.end_effectors = end_effectors;
  w.frame.soft_lower = soft_lower;
  w.frame.soft_upper = soft_upper;
  w.frame.contact_allowed = contact_allowed;
  w.frame.action = VecX::Zero(n);
  w.frame.last_action = VecX::Zero(n);
  w.context.model = &model;
  w.context.sim = w.sim.get();
  w.context.root_qpos = root_qpos;
  w.context.root_dof = root_dof;
  w.context.joint_qpos = joint_qpos;
  w.context.joint_dof = joint_dof;
  w.context.default_joint_pos = default_joint_pos;
  w.context.reference = &w.reference;
  w.context.tracking = &w.frame;
  w.reward_term_sums.assign(rewards.size(), 0.0);
  w.target = VecX::Zero(n);
}

void TrackingEnv::Impl::UpdateFrame(World& w) {
  TrackingFrame& f = w.frame;
  const ClipBinding& binding = bindings[w.clip];
  SampleReferenceClip(clips[w.clip], w.clip_time, binding.bodies, &w.sample);
  const size_t nb = tracked_model_bodies.size();
  f.episode_time = w.episode_time;
  f.reference_time = w.clip_time;
  f.clip = &clips[w.clip];
  f.clip_joints = &binding.joints;
  f.robot_pos.resize(nb);
  f.robot_quat.resize(nb);
  f.robot_lin_vel.resize(nb);
  f.robot_ang_vel.resize(nb);
  for (size_t b = 0; b < nb; ++b) {
    const BodyState s = w.sim->body_state(tracked_model_bodies[b]);
    f.robot_pos[b] = s.pos;
    f.robot_quat[b] = s.quat;
    f.robot_lin_vel[b] = s.lin_vel;
    f.robot_ang_vel[b] = s.ang_vel;
  }
  f.ref_pos.assign(w.sample.body_pos.begin(), w.sample.body_pos.begin() + static_cast<long>(nb));
  f.ref_quat.assign(w.sample.body_quat.begin(), w.sample.body_quat.begin() + static_cast<long>(nb));
  f.ref_lin_vel.assign(w.sample.body_lin_vel.begin(), w.sample.body_lin_vel.begin() + static_cast<long>(nb));
  f.ref_ang_vel.assign(w.sample.body_ang_vel.begin(), w.sample.body_ang_vel.begin() + static_cast<long>(nb));
  ReanchorReference(&f);
  const int n = static_cast<int>(policy_joints.size());
  const VecX qpos = w.sim->qpos(), qvel = w.sim->qvel();
  f.joint_pos.resize(n);
  f.joint_vel.resize(n);
  f.ref_joint_pos.resize(n);
  f.ref_joint_vel.resize(n);
  for (int i = 0; i < n; ++i) {
    f.joint_pos[i] = qpos[joint_qpos[i]];
    f.joint_vel[i] = qvel[joint_dof[i]];
    f.ref_joint_pos[i] = w.sample.joint_pos[binding.joints[i]];
    f.ref_joint_vel[i] = w.sample.joint_vel[binding.joints[i]];
  }
  f.contact_force = VecX::Zero(static_cast<Eigen::Index>(model.bodies.size()));
  for (const GroundContact& c : w.sim->ground_contacts())
    if (c.body >= 0 && c.body < f.contact_force.size()) f.contact_force[c.body] += c.normal_force;
  // Feet: the lowest sole site of each, robot and reference.
  f.previous_foot_pos = f.foot_pos;
  f.previous_foot_contact = f.foot_contact;
  f.foot_pos.resize(feet.size());
  f.foot_contact.resize(feet.size());
  f.ref_foot_contact.resize(feet.size());
  for (size_t k = 0; k < feet.size(); ++k) {
    const BodyState s = w.sim->body_state(feet[k].body);
    const Vec3& ref_pos = w.sample.body_pos[nb + 1 + k];
    const Quat& ref_quat = w.sample.body_quat[nb + 1 + k];
    double ref_lowest = std::numeric_limits<double>::infinity();
    // Horizontally the sites' centre (a point fixed on the foot, so that rocking from heel to
    // toe is no slide), vertically the lowest site.
    Vec3 point(0.0, 0.0, std::numeric_limits<double>::infinity());
    for (const Vec3& site : feet[k].sites) {
      const Vec3 p = s.pos + s.quat * site;
      point.head<2>() += p.head<2>() / static_cast<double>(feet[k].sites.size());
      point.z() = std::min(point.z(), p.z());
      ref_lowest = std::min(ref_lowest, (ref_pos + ref_quat * site).z());
    }
    f.foot_pos[k] = point;
    f.foot_contact[k] = f.contact_force[feet[k].body] > 1.0;
    f.ref_foot_contact[k] = ref_lowest < 0.02;
  }
  w.reference.joint_pos = f.ref_joint_pos;
  w.reference.joint_vel = f.ref_joint_vel;
  w.context.qpos = qpos;
  w.context.qvel = qvel;
  w.context.time = w.episode_time;
  w.context.last_action = f.action;  // the action that led here is "last" for the next observation
}

void TrackingEnv::Impl::StartWorld(World& w, int clip, double time, bool with_events) {
  w.clip = clip;
  w.start_time = w.clip_time = std::clamp(time, 0.0, clips[clip].duration());
  w.episode_time = 0.0;
  w.steps = 0;
  w.reward_sum = 0.0;
  std::fill(w.reward_term_sums.begin(), w.reward_term_sums.end(), 0.0);
  w.active = true;
  w.done = w.failed = false;
  w.reason.clear();

  const ClipBinding& binding = bindings[clip];
  SampleReferenceClip(clips[clip], w.clip_time, binding.bodies, &w.sample);
  VecX qpos = model.ReferenceQpos();
  VecX qvel = VecX::Zero(model.nv());
  const size_t root = tracked_model_bodies.size();  // the sample's bodies: tracked, root, feet
  const Quat root_quat = w.sample.body_quat[root].normalized();
  qpos.segment<3>(root_qpos) = w.sample.body_pos[root];
  qpos.segment<4>(root_qpos + 3) << root_quat.w(), root_quat.x(), root_quat.y(), root_quat.z();
  qvel.segment<3>(root_dof) = w.sample.body_lin_vel[root];
  qvel.segment<3>(root_dof + 3) = root_quat.conjugate() * w.sample.body_ang_vel[root];  // body frame
  for (size_t i = 0; i < policy_joints.size(); ++i) {
    qpos[joint_qpos[i]] = w.sample.joint_pos[binding.joints[i]];
    qvel[joint_dof[i]] = w.sample.joint_vel[binding.joints[i]];
  }
  if (with_events)
    for (const ResolvedEvent& e : reset_events) ApplyStateEvent(e, EventMode::kReset, &qpos, &qvel, w.rng);
  for (size_t i = 0; i < policy_joints.size(); ++i) qpos[joint_qpos[i]] = std::clamp(qpos[joint_qpos[i]], soft_lower[i], soft_upper[i]);
  w.sim->Reset(qpos, qvel);

  const int n = static_cast<int>(policy_joints.size());
  w.frame.action.setZero(n);
  w.frame.last_action.setZero(n);
  w.delayed.assign(w.randomization.action_delay, VecX::Zero(n));
  w.next_interval.clear();
  for (const ResolvedEvent& e : interval_events)
    w.next_interval.push_back(w.rng.Uniform(e.config.interval_min_s, e.config.interval_max_s));
  UpdateFrame(w);
  w.frame.previous_foot_pos = w.frame.foot_pos;  // no step before the first
  w.frame.previous_foot_contact = w.frame.foot_contact;
}

void TrackingEnv::Impl::Observe(World& w, TrackingStep* out, int row, bool critic_into_final) {
  VecX obs;
  if (critic_into_final) {
    critic_builder.Compute(w.context, &obs);
    out->final_critic_observation.row(row) = obs.transpose();
    return;
  }
  policy_builder.Compute(w.context, &obs);
  if (options.randomize) {
    const std::vector<ObservationSlice>& layout = policy_builder.layout();
    for (size_t t = 0; t < layout.size(); ++t) {
      const double noise = config.policy_observation.noise[t];
      if (noise > 0.0)
        for (int k = 0; k < layout[t].size; ++k) obs[layout[t].offset + k] += w.rng.Uniform(-noise, noise);
    }
  }
  out->policy_observation.row(row) = obs.transpose();
  critic_builder.Compute(w.context, &obs);
  out->critic_observation.row(row) = obs.transpose();
}

void TrackingEnv::Impl::StepWorld(World& w, const Eigen::Ref<const VecX>& policy_action, TrackingStep* out, int row) {
  const int n = static_cast<int>(policy_joints.size());
  VecX action = policy_action;
  if (std::isfinite(config.action_clip)) action = action.cwiseMax(-config.action_clip).cwiseMin(config.action_clip);
  w.frame.last_action = w.frame.action;
  w.frame.action = action;
  VecX used = action;
  if (!w.delayed.empty()) {
    w.delayed.push_back(action);
    used = w.delayed.front();
    w.delayed.pop_front();
  }

  // The target: the reference at the end of this step (residual) or the default pose.
  const double next_time = std::min(w.clip_time + control_dt, clips[w.clip].duration());
  if (config.action_offset == "reference") {
    SampleReferenceClip(clips[w.clip], next_time, {}, &w.sample);
    for (int i = 0; i < n; ++i) w.target[i] = w.sample.joint_pos[bindings[w.clip].joints[i]];
  } else {
    w.target = default_joint_pos;
  }
  w.target += action_scale.cwiseProduct(used) + w.randomization.joint_offset;
  const StepStatus status = StepWithPd(*w.sim, *w.pd, w.target, config.decimation);
  w.clip_time = next_time;
  w.episode_time += control_dt;
  ++w.steps;

  if (status == StepStatus::kOk && options.randomize)
    for (size_t e = 0; e < interval_events.size(); ++e) {
      if (w.episode_time + kTimeEpsilon < w.next_interval[e]) continue;
      VecX qpos = w.sim->qpos(), qvel = w.sim->qvel();
      ApplyStateEvent(interval_events[e], EventMode::kInterval, &qpos, &qvel, w.rng);
      w.sim->Reset(qpos, qvel);
      w.next_interval[e] = w.episode_time + w.rng.Uniform(interval_events[e].config.interval_min_s, interval_events[e].config.interval_max_s);
    }

  double reward = 0.0;
  if (status != StepStatus::kOk) {
    w.done = w.failed = true;
    w.reason = ToString(status);
  } else {
    UpdateFrame(w);
    for (size_t k = 0; k < rewards.size(); ++k) {
      const double value = rewards[k].weight * rewards[k].definition->compute(w.frame, rewards[k].parameters) * control_dt;
      out->reward_terms(row, static_cast<Eigen::Index>(k)) = value;
      w.reward_term_sums[k] += value;
      reward += value;
    }
    for (const ResolvedTermination& t : terminations)
      if (t.definition->compute(w.frame, t.parameters)) {
        w.done = w.failed = true;
        w.reason = t.definition->name;
        break;
      }
    if (!w.done && w.episode_time >= config.episode_seconds - kTimeEpsilon) {
      w.done = true;
      w.reason = "time_out";
    } else if (!w.done && w.clip_time >= clips[w.clip].duration() - kTimeEpsilon) {
      w.done = true;
      w.reason = "clip_end";
    }
  }
  if (status != StepStatus::kOk) out->reward_terms.row(row).setZero();
  w.reward_sum += reward;
  out->reward[row] = reward;
  out->terminated[row] = w.failed;
  out->truncated[row] = w.done && !w.failed;
  if (w.done && !w.failed) Observe(w, out, row, true);
}

TrackingEnv::TrackingEnv(const TrackingEnvConfig& config, const RobotModel& model, std::vector<ReferenceClip> clips,
                         const TrackingEnvOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->model = model;
  impl_->clips = std::move(clips);
  impl_->options = options;
  impl_->Build();
}

TrackingEnv::~TrackingEnv() = default;

int TrackingEnv::num_envs() const { return static_cast<int>(impl_->worlds.size()); }
int TrackingEnv::action_size() const { return static_cast<int>(impl_->policy_joints.size()); }
int TrackingEnv::policy_observation_size() const { return impl_->policy_builder.size(); }
int TrackingEnv::critic_observation_size() const { return impl_->critic_builder.size(); }
double TrackingEnv::control_dt() const { return impl_->control_dt; }
const std::vector<std::string>& TrackingEnv::reward_names() const { return impl_->reward_names; }
const std::vector<std::string>& TrackingEnv::joint_names() const { return impl_->joint_names; }
const std::vector<ObservationSlice>& TrackingEnv::policy_layout() const { return impl_->policy_builder.layout(); }
const std::vector<ObservationSlice>& TrackingEnv::critic_layout() const { return impl_->critic_builder.layout(); }
const std::vector<ReferenceClip>& TrackingEnv::clips() const { return impl_->clips; }
const StartSampler& TrackingEnv::sampler() const { return *impl_->sampler; }
VecX TrackingEnv::action_scale() const { return impl_->action_scale; }
bool TrackingEnv::active(int env) const { return impl_->worlds.at(env).active; }
const Simulator& TrackingEnv::simulator(int env) const { return *impl_->worlds.at(env).sim; }
const TrackingFrame& TrackingEnv::frame(int env) const { return impl_->worlds.at(env).frame; }
double TrackingEnv::clip_time(int env) const { return impl_->worlds.at(env).clip_time; }
int TrackingEnv::clip(int env) const { return impl_->worlds.at(env).clip; }

void TrackingEnv::SetTerminationScale(double scale) {
  if (!(scale > 0.0)) throw std::invalid_argument("SetTerminationScale: scale must be > 0");
  for (ResolvedTermination& t : impl_->terminations)
    if (t.configured.count("threshold")) t.parameters["threshold"] = t.configured.at("threshold") * scale;
}

std::string TrackingEnv::SaveState() const {
  const Impl& m = *impl_;
  ByteWriter out;
  out.Put(kStateMagic);
  out.Put<std::int64_t>(static_cast<std::int64_t>(m.worlds.size()));
  for (const Impl::World& w : m.worlds) {
    const SimState s = w.sim->SaveState();
    out.Put(s.time);
    out.PutVector(s.qpos);
    out.PutVector(s.qvel);
    out.PutDoubles(s.engine_data);
    out.Put(w.rng.state());
    out.Put<std::int32_t>(w.clip);
    out.Put(w.start_time);
    out.Put(w.clip_time);
    out.Put(w.episode_time);
    out.Put<std::int32_t>(w.steps);
    out.Put(w.reward_sum);
    out.PutDoubles(w.reward_term_sums);
    out.Put<std::uint8_t>(w.active);
    out.PutVector(w.frame.action);
    out.PutVector(w.frame.last_action);
    for (const Vec3& p : w.frame.foot_pos) out.PutVector(p);
    for (char c : w.frame.foot_contact) out.Put<std::uint8_t>(c);
    out.Put<std::int64_t>(static_cast<std::int64_t>(w.delayed.size()));
    for (const VecX& a : w.delayed) out.PutVector(a);
    out.PutDoubles(w.next_interval);
  }
  const StartSampler::Levels levels = m.sampler->levels();
  out.PutDoubles(levels.level);
  out.PutDoubles(levels.pending);
  if (m.sampler->failure_weight() == FailureWeight::kRate) {  // count-weighted states keep their old layout
    out.PutDoubles(levels.visit_level);
    out.PutDoubles(levels.visit_pending);
  }
  out.Put(m.start_rng.state());
  return std::move(out.bytes());
}

void TrackingEnv::RestoreState(const std::string& bytes) {
  Impl& m = *impl_;
  ByteReader in(bytes);
  if (in.Get<std::uint64_t>() != kStateMagic || in.Get<std::int64_t>() != static_cast<std::int64_t>(m.worlds.size())) ByteReader::Fail();
  for (Impl::World& w : m.worlds) {
    SimState s;
    s.time = in.Get<double>();
    s.qpos = in.GetVector();
    s.qvel = in.GetVector();
    s.engine_data = in.GetDoubles();
    if (s.qpos.size() != m.model.nq() || s.qvel.size() != m.model.nv()) ByteReader::Fail();
    w.rng = SplitMix64Stream(in.Get<std::uint64_t>());
    w.clip = in.Get<std::int32_t>();
    if (w.clip < 0 || w.clip >= static_cast<int>(m.clips.size())) ByteReader::Fail();
    w.start_time = in.Get<double>();
    w.clip_time = in.Get<double>();
    w.episode_time = in.Get<double>();
    w.steps = in.Get<std::int32_t>();
    w.reward_sum = in.Get<double>();
    w.reward_term_sums = in.GetDoubles();
    w.active = in.Get<std::uint8_t>() != 0;
    w.frame.action = in.GetVector();
    w.frame.last_action = in.GetVector();
    std::vector<Vec3> foot_pos(m.feet.size());
    std::vector<char> foot_contact(m.feet.size());
    for (Vec3& p : foot_pos) {
      const VecX v = in.GetVector();
      if (v.size() != 3) ByteReader::Fail();
      p = v;
    }
    for (char& c : foot_contact) c = static_cast<char>(in.Get<std::uint8_t>());
    w.delayed.resize(static_cast<size_t>(in.Get<std::int64_t>()));
    for (VecX& a : w.delayed) a = in.GetVector();
    w.next_interval = in.GetDoubles();
    if (w.reward_term_sums.size() != m.rewards.size() || w.next_interval.size() != m.interval_events.size() ||
        w.frame.action.size() != static_cast<Eigen::Index>(m.policy_joints.size()))
      ByteReader::Fail();
    w.done = w.failed = false;
    w.reason.clear();
    w.sim->RestoreState(s);
    w.frame.foot_pos = foot_pos;  // UpdateFrame moves them to previous_*
    w.frame.foot_contact = foot_contact;
    m.UpdateFrame(w);
  }
  StartSampler::Levels levels;
  levels.level = in.GetDoubles();
  levels.pending = in.GetDoubles();
  if (m.sampler->failure_weight() == FailureWeight::kRate) {
    levels.visit_level = in.GetDoubles();
    levels.visit_pending = in.GetDoubles();
  }
  try {
    m.sampler->set_levels(levels);
  } catch (const std::invalid_argument&) {
    ByteReader::Fail();
  }
  m.start_rng = SplitMix64Stream(in.Get<std::uint64_t>());
  if (!in.done()) ByteReader::Fail();
}

namespace {

void Shape(TrackingStep* out, int n, int policy, int critic, int rewards) {
  out->policy_observation.setZero(n, policy);
  out->critic_observation.setZero(n, critic);
  out->final_critic_observation.setZero(n, critic);
  out->reward.setZero(n);
  out->terminated.assign(n, 0);
  out->truncated.assign(n, 0);
  out->reward_terms.setZero(n, rewards);
  out->episodes.clear();
}

}  // namespace

void TrackingEnv::Reset(TrackingStep* out) {
  Impl& m = *impl_;
  const int n = num_envs();
  Shape(out, n, policy_observation_size(), critic_observation_size(), static_cast<int>(m.rewards.size()));
  std::vector<StartSampler::Start> starts(n);
  for (int i = 0; i < n; ++i) starts[i] = m.DrawStart();
  m.pool->ParallelFor(n, [&](int i) {
    m.StartWorld(m.worlds[i], starts[i].clip, starts[i].time, true);
    m.Observe(m.worlds[i], out, i);
  });
}

void TrackingEnv::StartEpisode(int env, int clip, double time, bool reset_events, TrackingStep* out) {
  Impl& m = *impl_;
  if (clip < 0 || clip >= static_cast<int>(m.clips.size())) throw std::out_of_range("StartEpisode: no clip " + std::to_string(clip));
  if (out->policy_observation.rows() != num_envs())
    Shape(out, num_envs(), policy_observation_size(), critic_observation_size(), static_cast<int>(m.rewards.size()));
  m.StartWorld(m.worlds.at(env), clip, time, reset_events);
  m.Observe(m.worlds[env], out, env);
}

void TrackingEnv::Step(const RowMatrix& actions, TrackingStep* out) {
  Impl& m = *impl_;
  const int n = num_envs();
  if (actions.rows() != n || actions.cols() != action_size())
    throw std::invalid_argument("TrackingEnv::Step: actions must be " + std::to_string(n) + " x " + std::to_string(action_size()));
  RowMatrix keep_policy = std::move(out->policy_observation), keep_critic = std::move(out->critic_observation);
  Shape(out, n, policy_observation_size(), critic_observation_size(), static_cast<int>(m.rewards.size()));
  if (keep_policy.rows() == n) out->policy_observation = std::move(keep_policy);  // inactive worlds keep theirs
  if (keep_critic.rows() == n) out->critic_observation = std::move(keep_critic);

  m.pool->ParallelFor(n, [&](int i) {
    if (m.worlds[i].active) m.StepWorld(m.worlds[i], actions.row(i).transpose(), out, i);
  });

  // Episode ends, sampler updates and start draws, in world order on this thread.
  std::vector<int> restart;
  std::vector<StartSampler::Start> starts;
  for (int i = 0; i < n; ++i) {
    Impl::World& w = m.worlds[i];
    if (!w.active) continue;
    if (m.options.adaptive_sampling) m.sampler->RecordVisit(w.clip, w.clip_time);
    if (!w.done) continue;
    EpisodeEnd end;
    end.env = i;
    end.clip = w.clip;
    end.start_time = w.start_time;
    end.end_time = w.clip_time;
    end.steps = w.steps;
    end.failed = w.failed;
    end.reason = w.reason;
    end.reward = w.reward_sum;
    end.reward_terms = w.reward_term_sums;
    out->episodes.push_back(std::move(end));
    if (w.failed && m.options.adaptive_sampling) m.sampler->RecordFailure(w.clip, w.clip_time);
    if (m.options.auto_reset) {
      restart.push_back(i);
    } else {
      w.active = false;
    }
  }
  m.sampler->EndStep();
  for (size_t k = 0; k < restart.size(); ++k) starts.push_back(m.DrawStart());

  std::vector<int> restart_of(n, -1);
  for (size_t k = 0; k < restart.size(); ++k) restart_of[restart[k]] = static_cast<int>(k);
  m.pool->ParallelFor(n, [&](int i) {
    Impl::World& w = m.worlds[i];
    if (restart_of[i] >= 0) m.StartWorld(w, starts[restart_of[i]].clip, starts[restart_of[i]].time, true);
    if (w.active) m.Observe(w, out, i);
  });
}

}  // namespace rfb::sim
