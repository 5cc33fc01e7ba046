#include "bench/tables/regression_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::tables {
namespace {

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

}  // namespace

std::vector<MetricCheck> CheckAgainstBaseline(const std::map<std::string, double>& metrics, const std::string& baseline_path) {
  nlohmann::json baseline;
  try {
    baseline = nlohmann::json::parse(ReadFileToString(baseline_path));
  } catch (const nlohmann::json::parse_error& e) {
    ThrowInputError(baseline_path, 0, std::string("not valid JSON: ") + e.what());
  }
  if (!baseline.is_object() || !baseline.contains("metrics") || !baseline["metrics"].is_object() || baseline["metrics"].empty()) {
    ThrowInputError(baseline_path, 0, "expected an object with a non-empty \"metrics\" object");
  }
  std::vector<MetricCheck> checks;
  for (const auto& item : baseline["metrics"].items()) {
    const std::string name = item.key();
    const nlohmann::json& entry = item.value();
    const auto number = [&](const char* field) {
      if (!entry.is_object() || !entry.contains(field) || !entry[field].is_number()) {
        ThrowInputError(baseline_path, 0, "metrics." + name + ": expected {\"value\": number, \"tolerance\": number >= 0}");
      }
      return entry[field].get<double>();
    };
    MetricCheck check;
    check.name = name;
    check.baseline = number("value");
    check.tolerance = number("tolerance");
    if (!(check.tolerance >= 0.0)) ThrowInputError(baseline_path, 0, "metrics." + name + ".tolerance: expected a number >= 0");
    const auto found = metrics.find(name);
    check.present = found != metrics.end();
    if (check.present) {
      check.value = found->second;
      check.pass = std::abs(check.value - check.baseline) <= check.tolerance;
    }
    checks.push_back(check);
  }
  return checks;
}

int CountFailed(const std::vector<MetricCheck>& checks) {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(), [](const MetricCheck& check) { return !check.pass; }));
}

std::string MetricChecksMarkdown(const std::vector<MetricCheck>& checks) {
  std::ostringstream md;
  md << "| metric | baseline | tolerance | value | difference | result |\n|---|---:|---:|---:|---:|---|\n";
  for (const MetricCheck& check : checks) {
    md << "| " << check.name << " | " << Number(check.baseline) << " | " << Number(check.tolerance) << " | ";
    if (check.present) {
      md << Number(check.value) << " | " << Number(check.value - check.baseline) << " | " << (check.pass ? "PASS" : "FAIL") << " |\n";
    } else {
      md << "missing | | FAIL |\n";
    }
  }
  return md.str();
}

void WriteBaseline(const std::string& path, const std::string& profile, const std::string& made_with,
                   const std::map<std::string, double>& metrics, double relative, double absolute) {
  nlohmann::json entries = nlohmann::json::object();
  for (const auto& [name, value] : metrics) {
    entries[name] = {{"value", value}, {"tolerance", std::max(relative * std::abs(value), absolute)}};
  }
  WriteFileAtomically(path, nlohmann::json{{"profile", profile}, {"made_with", made_with}, {"metrics", entries}}.dump(2) + "\n");
}

}  // namespace rfb::tables
