#include "sim/env/tracking_config.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/env/toml_reader.h"

namespace rfb::sim {
namespace {

namespace fs = std::filesystem;

std::string Joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The tables of an array of tables [[key]] (none when absent).
std::vector<const toml::table*> TablesOf(TomlTableReader& reader, const std::string& key) {
  std::vector<const toml::table*> tables;
  const toml::node* node = reader.Get(key);
  if (!node) return tables;
  const auto* array = node->as_array();
  if (!array || !array->is_array_of_tables())
    reader.Fail(*node, key, "expected an array of tables [[" + reader.Key(key) + "]], each with term = \"...\"");
  for (size_t i = 0; i < array->size(); ++i) tables.push_back(array->get(i)->as_table());
  return tables;
}

// Reads `term` and, as parameters, every number not in `fixed`; checks the parameters against
// the definition's when one is given.
std::string ReadTerm(TomlTableReader& r, const toml::table& t, const std::vector<std::string>& fixed, const TermParameters* accepted,
                     const std::vector<std::string>& known_terms, bool found, TermParameters* parameters, std::string* where) {
  *where = r.WhereOf(t, "term");
  std::string term;
  if (!r.String("term", &term)) throw InputError(*where + ": expected the term's name, e.g. term = \"" + known_terms.front() + "\"");
  if (!found) r.Fail(*t.get("term"), "term", "unknown term '" + term + "' (known: " + Joined(known_terms) + ")");
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (key == "term" || std::find(fixed.begin(), fixed.end(), key) != fixed.end()) continue;
    if (accepted && !accepted->count(key)) {
      std::vector<std::string> names;
      for (const auto& [name, value] : *accepted) names.push_back(name);
      r.Fail(v, key, "term '" + term + "' has no parameter '" + key + "' (it takes: " + (names.empty() ? "none" : Joined(names)) + ")");
    }
    (*parameters)[key] = r.NumberOf(v, key);
    r.Get(key);
  }
  return term;
}

void ReadObservationGroup(TomlTableReader& group_reader, const std::string& file, const std::string& group, bool allow_noise,
                          ObservationGroupConfig* out, std::map<std::string, std::string>* where) {
  const std::vector<const toml::table*> tables = TablesOf(group_reader, group);
  for (size_t i = 0; i < tables.size(); ++i) {
    const toml::table& t = *tables[i];
    TomlTableReader r(t, file, "observation." + group + "[" + std::to_string(i) + "]", where);
    ObservationTermConfig term;
    term.where = r.WhereOf(t, "term");
    if (!r.String("term", &term.term)) throw InputError(term.where + ": expected the term's name, e.g. term = \"joint_pos_rel\"");
    r.Numbers("scale", &term.scale, true);
    double noise = 0.0;
    if (allow_noise) {
      r.Positive("noise", &noise, true);
    } else if (t.get("noise")) {
      r.Fail(*t.get("noise"), "noise", "the critic sees the true state: noise is for the policy group only");
    }
    for (const auto& [k, v] : t) {
      const std::string key(k.str());
      if (key == "term" || key == "scale" || key == "noise") continue;
      term.parameters[key] = r.NumberOf(v, key);
      r.Get(key);
    }
    out->terms.push_back(std::move(term));
    out->noise.push_back(noise);
  }
}

// The [[reward]] tables of `top`.
std::vector<RewardTermConfig> ReadRewardTerms(TomlTableReader& top, const std::string& path, std::map<std::string, std::string>* where) {
  std::vector<RewardTermConfig> terms;
  const std::vector<const toml::table*> rewards = TablesOf(top, "reward");
  for (size_t i = 0; i < rewards.size(); ++i) {
    TomlTableReader r(*rewards[i], path, "reward[" + std::to_string(i) + "]", where);
    RewardTermConfig term;
    std::string name;
    r.String("term", &name);
    const RewardTermDefinition* d = FindRewardTerm(name);
    term.term = ReadTerm(r, *rewards[i], {"weight"}, d ? &d->parameters : nullptr, RewardTermNames(), d != nullptr, &term.parameters, &term.where);
    if (!r.Number("weight", &term.weight)) throw InputError(term.where + ": expected weight = <number> for reward '" + term.term + "'");
    terms.push_back(std::move(term));
  }
  return terms;
}

// The [[termination]] tables of `top`.
std::vector<TerminationTermConfig> ReadTerminationTerms(TomlTableReader& top, const std::string& path,
                                                        std::map<std::string, std::string>* where) {
  std::vector<TerminationTermConfig> terms;
  const std::vector<const toml::table*> terminations = TablesOf(top, "termination");
  for (size_t i = 0; i < terminations.size(); ++i) {
    TomlTableReader r(*terminations[i], path, "termination[" + std::to_string(i) + "]", where);
    TerminationTermConfig term;
    std::string name;
    r.String("term", &name);
    const TerminationTermDefinition* d = FindTerminationTerm(name);
    term.term = ReadTerm(r, *terminations[i], {}, d ? &d->parameters : nullptr, TerminationTermNames(), d != nullptr, &term.parameters, &term.where);
    terms.push_back(std::move(term));
  }
  return terms;
}

// [sampling]; in a training config its keys replace the environment's.
void ReadSampling(TomlTableReader& top, const std::string& path, TrackingEnvConfig* c) {
  const toml::table* sampling = top.Table("sampling");
  if (!sampling) return;
  TomlTableReader r(*sampling, path, "sampling", &c->where);
  r.Positive("bin_seconds", &c->bin_seconds);
  if (r.Positive("alpha", &c->sampling_alpha) && c->sampling_alpha > 1.0)
    r.Fail(*sampling->get("alpha"), "alpha", "expected a number in (0, 1]");
  r.Positive("uniform_ratio", &c->sampling_uniform_ratio, true);
  if (const toml::table* shares = r.Table("category_share")) {
    c->sampling_category_share.clear();
    double total = 0.0;
    for (const auto& [k, v] : *shares) {
      const std::string key = "category_share." + std::string(k.str());
      const double share = r.NumberOf(v, key);
      if (!(share > 0.0 && share <= 1.0)) r.Fail(v, key, "expected a share in (0, 1]");
      c->sampling_category_share[std::string(k.str())] = share;
      total += share;
    }
    if (c->sampling_category_share.empty()) r.Fail(*shares, "category_share", "expected category = share entries, e.g. { walk = 0.2 }");
    if (total > 1.0 + 1e-12) r.Fail(*shares, "category_share", "the shares sum to " + std::to_string(total) + ", expected at most 1");
  }
  if (r.Positive("clip_start_share", &c->sampling_clip_start_share, true) && c->sampling_clip_start_share > 1.0)
    r.Fail(*sampling->get("clip_start_share"), "clip_start_share", "expected a share in [0, 1]");
  if (r.String("failure_weight", &c->sampling_failure_weight) && c->sampling_failure_weight != "count" &&
      c->sampling_failure_weight != "rate")
    r.Fail(*sampling->get("failure_weight"), "failure_weight",
           "expected \"count\" (a bin's failures) or \"rate\" (its failures per step spent in it)");
  r.RejectUnknown({"bin_seconds", "alpha", "uniform_ratio", "category_share", "clip_start_share", "failure_weight"});
}

}  // namespace

TrackingEnvConfig ParseTrackingEnvConfig(const std::string& text, const std::string& path, const std::vector<std::string>& other_tables) {
  const toml::table root = ParseTomlText(text, path);
  TrackingEnvConfig c;
  c.file = path;
  TomlTableReader top(root, path, "", &c.where);
  std::string model;
  if (!top.String("model", &model))
    throw InputError(path + ": key 'model': expected the robot model file (MJCF), e.g. model = \"../robots/g1/g1_29dof.xml\"");
  c.model_file = fs::path(model).is_absolute() ? model : (fs::path(path).parent_path() / model).lexically_normal().string();

  if (const toml::table* env = top.Table("env")) {
    TomlTableReader r(*env, path, "env", &c.where);
    r.Positive("sim_dt", &c.sim_dt);
    long long decimation = c.decimation;
    if (r.Integer("decimation", &decimation) && decimation < 1)
      r.Fail(*env->get("decimation"), "decimation", "expected an integer >= 1, found " + std::to_string(decimation));
    c.decimation = static_cast<int>(decimation);
    r.Positive("episode_seconds", &c.episode_seconds);
    r.String("anchor_body", &c.anchor_body);
    if (r.Positive("soft_limit_factor", &c.soft_limit_factor) && c.soft_limit_factor > 1.0)
      r.Fail(*env->get("soft_limit_factor"), "soft_limit_factor", "expected a number in (0, 1]");
    r.RejectUnknown({"sim_dt", "decimation", "episode_seconds", "anchor_body", "soft_limit_factor"});
  }
  const toml::table* bodies = top.Table("bodies");
  if (!bodies) throw InputError(path + ": table [bodies]: expected (tracked = [...] names the bodies the rewards compare)");
  {
    TomlTableReader r(*bodies, path, "bodies", &c.where);
    if (!r.Strings("tracked", &c.tracked_bodies)) throw InputError(path + ": key 'bodies.tracked': expected an array of body names");
    r.Strings("end_effectors", &c.end_effectors);
    r.Strings("allowed_contacts", &c.allowed_contacts);
    r.Strings("sole_sites", &c.sole_sites);
    r.RejectUnknown({"tracked", "end_effectors", "allowed_contacts", "sole_sites"});
  }
  if (const toml::table* action = top.Table("action")) {
    TomlTableReader r(*action, path, "action", &c.where);
    if (r.String("offset", &c.action_offset) && c.action_offset != "reference" && c.action_offset != "default")
      r.Fail(*action->get("offset"), "offset", "expected \"reference\" (target = reference + scale a) or \"default\" (default pose + scale a)");
    r.Positive("scale_factor", &c.action_scale_factor);
    r.Positive("clip", &c.action_clip);
    r.RejectUnknown({"offset", "scale_factor", "clip"});
  }
  if (const toml::table* pd = top.Table("pd")) {
    TomlTableReader r(*pd, path, "pd", &c.where);
    r.Positive("natural_frequency_hz", &c.natural_frequency_hz);
    r.Positive("damping_ratio", &c.damping_ratio, true);
    r.RejectUnknown({"natural_frequency_hz", "damping_ratio"});
  }
  ReadSampling(top, path, &c);

  const toml::table* observation = top.Table("observation");
  if (!observation) throw InputError(path + ": key 'observation': expected [[observation.policy]] and [[observation.critic]] terms");
  {
    TomlTableReader r(*observation, path, "observation", &c.where);
    ReadObservationGroup(r, path, "policy", true, &c.policy_observation, &c.where);
    ReadObservationGroup(r, path, "critic", false, &c.critic_observation, &c.where);
    r.RejectUnknown({"policy", "critic"});
    if (c.policy_observation.terms.empty()) throw InputError(path + ": key 'observation.policy': expected at least one term");
    if (c.critic_observation.terms.empty()) throw InputError(path + ": key 'observation.critic': expected at least one term");
  }
  if (const toml::table* options = top.Table("observation_options")) {
    TomlTableReader r(*options, path, "observation_options", &c.where);
    r.Positive("clip", &c.observation_clip);
    r.RejectUnknown({"clip"});
  }

  c.rewards = ReadRewardTerms(top, path, &c.where);
  if (c.rewards.empty()) throw InputError(path + ": key 'reward': expected at least one [[reward]] term");

  c.terminations = ReadTerminationTerms(top, path, &c.where);

  const std::vector<const toml::table*> events = TablesOf(top, "event");
  for (size_t i = 0; i < events.size(); ++i) {
    const toml::table& t = *events[i];
    TomlTableReader r(t, path, "event[" + std::to_string(i) + "]", &c.where);
    EventTermConfig term;
    std::string name, mode;
    r.String("term", &name);
    const EventTermDefinition* d = FindEventTerm(name);
    term.term = ReadTerm(r, t, {"mode", "interval_s"}, d ? &d->parameters : nullptr, EventTermNames(), d != nullptr, &term.parameters, &term.where);
    if (!r.String("mode", &mode)) throw InputError(term.where + ": expected mode = \"startup\", \"reset\" or \"interval\"");
    bool allowed = false;
    std::vector<std::string> modes;
    for (EventMode m : d->modes) {
      modes.push_back(ToString(m));
      if (mode == ToString(m)) {
        term.mode = m;
        allowed = true;
      }
    }
    if (!allowed) r.Fail(*t.get("mode"), "mode", "event '" + term.term + "' runs in mode " + Joined(modes) + ", not \"" + mode + "\"");
    std::vector<double> interval;
    if (r.Numbers("interval_s", &interval, false)) {
      if (term.mode != EventMode::kInterval) r.Fail(*t.get("interval_s"), "interval_s", "only interval events take interval_s");
      if (interval.size() != 2 || !(interval[0] > 0.0) || interval[1] < interval[0])
        r.Fail(*t.get("interval_s"), "interval_s", "expected [min, max] seconds with 0 < min <= max");
      term.interval_min_s = interval[0];
      term.interval_max_s = interval[1];
    }
    c.events.push_back(std::move(term));
  }

  std::vector<std::string> known = {"model", "env", "bodies", "action", "pd", "sampling", "observation", "observation_options",
                                    "reward", "termination", "event"};
  for (const std::string& other : other_tables) {
    known.push_back(other);
    top.Get(other);
  }
  top.RejectUnknown(known);
  return c;
}

TrackingEnvConfig LoadTrackingEnvConfig(const std::string& path, const std::vector<std::string>& other_tables,
                                        const std::string& environment_file) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the tracking config");
  std::stringstream text;
  text << in.rdbuf();
  // A training config may name its environment file instead of holding its tables.
  const toml::table root = ParseTomlText(text.str(), path);
  if (root.get("environment")) {
    TomlTableReader top(root, path, "");
    std::string environment;
    top.String("environment", &environment);
    for (const std::string& other : other_tables) top.Get(other);
    std::vector<RewardTermConfig> added = ReadRewardTerms(top, path, nullptr);  // each term keeps its own file:line
    std::vector<TerminationTermConfig> added_terminations = ReadTerminationTerms(top, path, nullptr);
    const fs::path file = !environment_file.empty()           ? fs::path(environment_file)
                          : fs::path(environment).is_absolute() ? fs::path(environment)
                                                                : fs::path(path).parent_path() / environment;
    TrackingEnvConfig c = LoadTrackingEnvConfig(file.lexically_normal().string());
    ReadSampling(top, path, &c);  // e.g. a per-category share of the starts for this training's clips
    std::vector<std::string> known = other_tables;
    for (const char* own : {"environment", "reward", "termination", "sampling"}) known.push_back(own);
    top.RejectUnknown(known);
    // Reward terms the training config adds to its environment's (e.g. PP-Opt's plausibility terms).
    for (RewardTermConfig& term : added) {
      for (const RewardTermConfig& existing : c.rewards)
        if (existing.term == term.term)
          throw InputError(term.where + ": reward '" + term.term + "' is already a term of the environment " + c.file);
      c.rewards.push_back(std::move(term));
    }
    // Termination terms it adds (e.g. PHC's body_position_error, the benchmark's failure rule).
    for (TerminationTermConfig& term : added_terminations) {
      for (const TerminationTermConfig& existing : c.terminations)
        if (existing.term == term.term)
          throw InputError(term.where + ": termination '" + term.term + "' is already a term of the environment " + c.file);
      c.terminations.push_back(std::move(term));
    }
    return c;
  }
  if (!environment_file.empty()) return LoadTrackingEnvConfig(environment_file);
  return ParseTrackingEnvConfig(text.str(), path, other_tables);
}

namespace {

fs::path Resolve(const std::string& deploy_path, const std::string& file) {
  return (fs::path(file).is_absolute() ? fs::path(file) : fs::path(deploy_path).parent_path() / file).lexically_normal();
}

}  // namespace

bool IsTrackingDeployFile(const std::string& path) {
  const toml::table root = ParseTomlFile(path);
  return root.get("environment") && root.get("policy");
}

TrackingDeployFile LoadTrackingDeployFile(const std::string& path) {
  const toml::table root = ParseTomlFile(path);
  TomlTableReader top(root, path, "");
  TrackingDeployFile d;
  d.file = path;
  std::string environment, policy, reference;
  if (!top.String("environment", &environment)) ThrowInputError(path, 0, "key 'environment': expected the tracking environment file");
  if (!top.String("policy", &policy)) ThrowInputError(path, 0, "key 'policy': expected the TorchScript policy file");
  top.String("reference", &reference);
  top.RejectUnknown({"environment", "policy", "reference"});
  auto existing = [&](const std::string& key, const std::string& file) {
    const fs::path resolved = Resolve(path, file);
    if (!fs::is_regular_file(resolved))
      top.Fail(*root.get(key), key, "no such file '" + resolved.string() + "' (paths are relative to the deploy file)");
    return resolved.string();
  };
  d.environment_file = existing("environment", environment);
  d.policy_file = existing("policy", policy);
  if (!reference.empty()) d.reference_file = existing("reference", reference);
  d.environment = LoadTrackingEnvConfig(d.environment_file, {"ppo", "references"});  // a training config serves too
  return d;
}

std::string TrackingDeployText(const std::string& deploy_path, const std::string& environment_file, const std::string& policy_file,
                               const std::string& reference_file) {
  const fs::path folder = fs::absolute(fs::path(deploy_path)).parent_path();
  auto relative = [&](const std::string& file) { return fs::absolute(file).lexically_normal().lexically_relative(folder).generic_string(); };
  std::string text =
      "# A tracker's deploy file (sim/env/tracking_config.h): the environment it trained in (or its\n"
      "# training config) and its exported policy.\n"
      "#   rfb policy run THIS_FILE --reference CLIP.npz --engine bullet|mujoco [--sim-dt 0.002] --out DIR\n";
  text += "environment = \"" + relative(environment_file) + "\"\n";
  text += "policy = \"" + relative(policy_file) + "\"\n";
  if (!reference_file.empty()) text += "reference = \"" + relative(reference_file) + "\"\n";
  return text;
}

}  // namespace rfb::sim
