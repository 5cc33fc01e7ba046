#include "sim/kin/model_check.h"

#include <algorithm>
#include <cmath>

#include "sim/kin/configuration_sampler.h"
#include "sim/kin/kinematics.h"

namespace rfb::sim {

bool CheckReport::passed() const {
  for (const CheckRow& row : rows)
    if (!row.pass) return false;
  return !rows.empty();
}

CheckRow& CheckReport::Add(const std::string& quantity, const std::string& unit, double max_difference,
                           double tolerance, const std::string& worst) {
  CheckRow row;
  row.quantity = quantity;
  row.unit = unit;
  row.max_difference = max_difference;
  row.tolerance = tolerance;
  row.pass = max_difference <= tolerance;  // false for NaN
  row.worst = worst;
  rows.push_back(row);
  return rows.back();
}

CheckReport CompareWithReference(const RobotModel& file_model, const RobotModel& reference,
                                 const ReferenceComparisonOptions& options) {
  CheckReport report;
  report.file = file_model.source_file;
  report.reference = reference.source_file;

  // Joint names in qpos order (joints sorted by their qpos address).
  auto joint_names = [](const RobotModel& m) {
    std::vector<std::pair<int, std::string>> ordered;
    for (const Joint& j : m.joints) ordered.push_back({j.qpos_address, j.name + ":" + ToString(j.type)});
    std::sort(ordered.begin(), ordered.end());
    std::vector<std::string> names;
    for (auto& entry : ordered) names.push_back(entry.second);
    return names;
  };
  const auto ours = joint_names(file_model), theirs = joint_names(reference);
  int mismatches = 0;
  std::string first_mismatch;
  for (size_t i = 0; i < std::max(ours.size(), theirs.size()); ++i) {
    const std::string a = i < ours.size() ? ours[i] : "(none)";
    const std::string b = i < theirs.size() ? theirs[i] : "(none)";
    if (a != b) {
      if (mismatches == 0) first_mismatch = "#" + std::to_string(i) + " " + a + " vs " + b;
      ++mismatches;
    }
  }
  report.Add("joint names, types and order", "count", mismatches, 0, first_mismatch);
  report.Add("nq", "count", std::abs(file_model.nq() - reference.nq()), 0,
             std::to_string(file_model.nq()) + " vs " + std::to_string(reference.nq()));

  const double mass = file_model.TotalMass(), reference_mass = reference.TotalMass();
  report.Add("total mass", "relative", std::abs(mass - reference_mass) / std::max(reference_mass, 1e-12),
             options.total_mass_tolerance,
             std::to_string(mass) + " kg vs " + std::to_string(reference_mass) + " kg");

  // Bodies of the reference, matched by name.
  std::vector<std::pair<int, int>> matched;  // (file body, reference body)
  int missing = 0;
  std::string first_missing;
  for (size_t b = 1; b < reference.bodies.size(); ++b) {
    const int ours_index = file_model.FindBody(reference.bodies[b].name);
    if (ours_index < 0) {
      if (missing++ == 0) first_missing = reference.bodies[b].name;
    } else {
      matched.push_back({ours_index, static_cast<int>(b)});
    }
  }
  report.Add("reference bodies missing", "count", missing, 0, first_missing);

  if (mismatches == 0 && file_model.nq() == reference.nq()) {
    Kinematics ours_kin(file_model), reference_kin(reference);
    ConfigurationSampler sampler(file_model, options.seed);
    MaxTracker worst;
    VecX q(file_model.nq());
    for (int c = 0; c < options.configurations; ++c) {
      sampler.Sample(&q);
      ours_kin.ComputeForward(q);
      reference_kin.ComputeForward(q);
      for (const auto& [a, b] : matched)
        worst.Update((ours_kin.body_position(a) - reference_kin.body_position(b)).norm(),
                     reference.bodies[b].name + " @ config " + std::to_string(c));
    }
    report.Add("body positions, " + std::to_string(options.configurations) + " random configurations", "m",
               worst.value, options.position_tolerance_m, worst.where);
  } else {
    report.Add("body positions (needs the same joints)", "m", NAN, options.position_tolerance_m, "not comparable");
  }
  report.notes.push_back(std::to_string(matched.size()) + " bodies compared by name; configurations drawn in " +
                         file_model.source_file + "'s joint ranges (seed " + std::to_string(options.seed) + ")");
  return report;
}

}  // namespace rfb::sim
