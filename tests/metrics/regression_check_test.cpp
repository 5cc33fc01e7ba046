// Regression checks against a baseline (bench/tables/regression_check.h): within tolerance
// passes, outside fails, a metric the run lacks fails, bad baseline files are input errors.
#include "bench/tables/regression_check.h"

#include <gtest/gtest.h>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::tables {
namespace {

std::string Baseline(const std::string& json) {
  const std::string path = test::TempDir() + "/baseline.json";
  WriteFileAtomically(path, json);
  return path;
}

TEST(RegressionCheck, PassesWithinToleranceFailsOutsideAndWhenMissing) {
  const std::string path = Baseline(R"({"profile": "p", "metrics": {
    "a.top3": {"value": 0.95, "tolerance": 0.03},
    "a.fid": {"value": 1.0, "tolerance": 0.1},
    "b.fell": {"value": 0, "tolerance": 0},
    "c.gone": {"value": 2, "tolerance": 1}}})");
  const std::vector<MetricCheck> checks =
      CheckAgainstBaseline({{"a.top3", 0.93}, {"a.fid", 1.2}, {"b.fell", 0.0}, {"extra", 5.0}}, path);
  ASSERT_EQ(checks.size(), 4u);
  EXPECT_EQ(checks[0].name, "a.fid");
  EXPECT_FALSE(checks[0].pass);  // 0.2 off, tolerance 0.1
  EXPECT_TRUE(checks[1].pass);   // 0.02 off, tolerance 0.03
  EXPECT_TRUE(checks[2].pass);   // exactly 0
  EXPECT_FALSE(checks[3].present);
  EXPECT_FALSE(checks[3].pass);
  EXPECT_EQ(CountFailed(checks), 2);
  const std::string md = MetricChecksMarkdown(checks);
  EXPECT_NE(md.find("| a.fid | 1 | 0.1 | 1.2 | 0.2 | FAIL |"), std::string::npos) << md;
  EXPECT_NE(md.find("| c.gone | 2 | 1 | missing | | FAIL |"), std::string::npos) << md;
}

TEST(RegressionCheck, WrittenBaselineOfARunPassesAgainstThatRun) {
  const std::map<std::string, double> metrics = {{"s.x", 2.0}, {"s.zero", 0.0}, {"s.neg", -4.0}};
  const std::string path = test::TempDir() + "/written.json";
  WriteBaseline(path, "p", "test", metrics, 0.05, 1e-9);
  const std::vector<MetricCheck> checks = CheckAgainstBaseline(metrics, path);
  EXPECT_EQ(CountFailed(checks), 0);
  EXPECT_DOUBLE_EQ(checks[0].tolerance, 0.2);  // s.neg: 5% of 4
  EXPECT_DOUBLE_EQ(checks[2].tolerance, 1e-9);  // s.zero: the absolute floor
  EXPECT_EQ(CountFailed(CheckAgainstBaseline({{"s.x", 2.0}, {"s.zero", 1e-6}, {"s.neg", -4.0}}, path)), 1);
}

TEST(RegressionCheck, BadBaselinesAreInputErrors) {
  EXPECT_THROW(CheckAgainstBaseline({}, Baseline("{")), InputError);
  EXPECT_THROW(CheckAgainstBaseline({}, Baseline(R"({"metrics": {}})")), InputError);
  EXPECT_THROW(CheckAgainstBaseline({}, Baseline(R"({"metrics": {"a": {"value": 1}}})")), InputError);
  EXPECT_THROW(CheckAgainstBaseline({}, Baseline(R"({"metrics": {"a": {"value": 1, "tolerance": -1}}})")), InputError);
  EXPECT_THROW(CheckAgainstBaseline({}, test::TempDir() + "/missing.json"), InputError);
  try {
    CheckAgainstBaseline({}, Baseline(R"({"metrics": {"a.b": {"value": "x", "tolerance": 1}}})"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("metrics.a.b: expected {\"value\": number"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfb::tables
