// CI regression checks: the metrics of a run (run_profile.h) against a committed baseline,
// reports/baselines/<profile>.json:
//   {"profile": "quick", "made_with": "...",
//    "metrics": {"ground-truth.top3": {"value": 0.956, "tolerance": 0.03}, ...}}
// A metric passes when |value - baseline| <= tolerance; one the run lacks fails.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace rfb::tables {

struct MetricCheck {
  std::string name;
  double baseline = 0.0;
  double tolerance = 0.0;
  double value = 0.0;
  bool present = false;  // the run has this metric
  bool pass = false;
};

// One check per baseline metric, in name order; InputError naming the file and key for a
// baseline that is not of the form above.
std::vector<MetricCheck> CheckAgainstBaseline(const std::map<std::string, double>& metrics, const std::string& baseline_path);

// How many checks fail (0: the run matches its baseline).
int CountFailed(const std::vector<MetricCheck>& checks);

// | metric | baseline | tolerance | value | difference | result |
std::string MetricChecksMarkdown(const std::vector<MetricCheck>& checks);

// Writes (atomically) a baseline of every metric with tolerance max(relative * |value|,
// absolute); `made_with` records the command.
void WriteBaseline(const std::string& path, const std::string& profile, const std::string& made_with,
                   const std::map<std::string, double>& metrics, double relative, double absolute);

}  // namespace rfb::tables
