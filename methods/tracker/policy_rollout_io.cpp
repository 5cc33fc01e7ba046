#include "methods/tracker/policy_rollout_io.h"

#include "methods/motion/npy.h"
#include "sim/util/atomic_file.h"

namespace rfb::tracker {
namespace {

using motion::NpyArray;
using motion::NpyDType;

// Rows of equal length as a [T, width] float64 array (width given for T = 0).
NpyArray Rows(const std::vector<sim::VecX>& rows, Eigen::Index width) {
  NpyArray a;
  a.dtype = NpyDType::kFloat64;
  if (!rows.empty()) width = rows.front().size();
  a.shape = {static_cast<std::int64_t>(rows.size()), static_cast<std::int64_t>(width)};
  a.floats.reserve(rows.size() * static_cast<size_t>(width));
  for (const sim::VecX& r : rows) a.floats.insert(a.floats.end(), r.data(), r.data() + r.size());
  return a;
}

NpyArray Vector(const sim::VecX& v) { return motion::NpyFromVector(v, NpyDType::kFloat64); }

NpyArray Scalar(double value) {
  NpyArray a;
  a.dtype = NpyDType::kFloat64;
  a.floats = {value};
  return a;
}

NpyArray Integer(std::int64_t value) {
  NpyArray a;
  a.dtype = NpyDType::kInt64;
  a.ints = {value};
  return a;
}

}  // namespace

void WritePolicyRollout(const std::string& path, const sim::PolicyRollout& r) {
  std::map<std::string, NpyArray> arrays;
  NpyArray time;
  time.dtype = NpyDType::kFloat64;
  time.shape = {static_cast<std::int64_t>(r.time.size())};
  time.floats = r.time;
  arrays["time"] = time;
  arrays["qpos"] = Rows(r.qpos, r.qpos0.size());
  arrays["qvel"] = Rows(r.qvel, r.qvel0.size());
  arrays["qpos0"] = Vector(r.qpos0);
  arrays["qvel0"] = Vector(r.qvel0);
  arrays["observation"] = Rows(r.observation, 0);
  arrays["action"] = Rows(r.action, 0);
  arrays["target"] = Rows(r.target, 0);
  arrays["torque"] = Rows(r.torque, 0);
  arrays["contact_force"] = Rows(r.contact_force, 0);
  arrays["dt"] = Scalar(r.dt);
  arrays["decimation"] = Integer(r.decimation);
  arrays["status"] = Integer(static_cast<std::int64_t>(r.status));
  motion::WriteNpz(path, arrays);
}

void WritePolicySummary(const std::string& path, const std::string& summary_json) { WriteFileAtomically(path, summary_json); }

}  // namespace rfb::tracker
