// Tables of model checks (quantity, largest difference, tolerance, pass/fail), and the comparison
// of a model with a reference model of the same robot (e.g. the project's G1 against mjlab's).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/model/robot_model.h"

namespace rfb::sim {

struct CheckRow {
  std::string quantity;        // what is compared, e.g. "body mass"
  std::string unit;            // "m", "rad", "relative", "count", ...
  double max_difference = 0;   // largest difference found (count of mismatches for "count")
  double tolerance = 0;        // pass iff max_difference <= tolerance
  bool pass = true;
  std::string worst;           // where the largest difference is (a body name, a config index)
};

struct CheckReport {
  std::string file;
  std::string reference;       // what it was compared with
  std::vector<CheckRow> rows;
  std::vector<std::string> notes;    // how the reference was made, skipped checks, ... (short)
  std::vector<std::string> details;  // the long form of the notes, one line per item

  bool passed() const;
  // Adds a row; pass is computed from the numbers (NaN fails).
  CheckRow& Add(const std::string& quantity, const std::string& unit, double max_difference,
                double tolerance, const std::string& worst = "");
};

// Tracks a running maximum and where it occurred.
struct MaxTracker {
  double value = 0;
  std::string where;
  void Update(double candidate, const std::string& at) {
    if (candidate > value || candidate != candidate) {  // NaN sticks
      value = candidate;
      where = at;
    }
  }
};

struct ReferenceComparisonOptions {
  int configurations = 100;
  uint64_t seed = 1;
  double position_tolerance_m = 1e-3;
  double total_mass_tolerance = 0.005;  // relative
};

// The checks of `file_model` against `reference` (same robot, another model of it): the same
// joint names in the same qpos order; every body of the reference present (by name) and within
// position_tolerance_m of it at `configurations` random configurations applied to both; total
// mass within total_mass_tolerance. Configurations are drawn within file_model's joint ranges.
CheckReport CompareWithReference(const RobotModel& file_model, const RobotModel& reference,
                                 const ReferenceComparisonOptions& options = {});

}  // namespace rfb::sim
