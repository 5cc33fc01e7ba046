// The tracking table (bench/tables/tracking_table.h): Student-t intervals over seeds, the SPEC
// file with eval.json results, and the Markdown's cells.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include "bench/tables/tracking_table.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::tables {
namespace {

void WriteEval(const std::string& path, double success, double mpkpe) {
  std::ofstream(path) << R"({"summary": {"episodes": 10, "success_rate": )" << success
                      << R"(, "all": {"e_mpjpe_rad": 0.1, "e_mpkpe_m": )" << mpkpe
                      << R"(}}, "feet": {"penetrate_mm": 0.5, "float_mm": 2.0, "skate_mm_per_step": 1.0}})";
}

TEST(TrackingTable, StudentIntervalOverThreeSeeds) {
  const MeanInterval m = StudentInterval({0.8, 0.9, 1.0});
  EXPECT_NEAR(m.mean, 0.9, 1e-12);
  EXPECT_NEAR(m.half_width, 4.303 * 0.1 / std::sqrt(3.0), 1e-9);  // sample std 0.1, t(0.975, 2)
  EXPECT_EQ(StudentInterval({0.7}).half_width, 0.0);
}

TEST(TrackingTable, SpecRowsBecomeMeansWithIntervalsPerEngine) {
  const std::string dir = test::TempDir();
  WriteEval(dir + "/a0.json", 0.8, 0.10);
  WriteEval(dir + "/a1.json", 0.9, 0.08);
  WriteEval(dir + "/a2.json", 1.0, 0.06);
  WriteEval(dir + "/b0.json", 0.5, 0.20);
  std::ofstream(dir + "/spec.toml") << "title = \"T2\"\n[[row]]\nname = \"tracker\"\nbullet = [\"a0.json\", \"a1.json\", \"a2.json\"]\n"
                                       "[[row]]\nname = \"tracker + J\"\nbullet = [\"b0.json\"]\nmujoco = [\"b0.json\"]\n";
  const TrackingTable table = LoadTrackingTableSpec(dir + "/spec.toml");
  ASSERT_EQ(table.rows.size(), 2u);
  const std::string md = TrackingTableMarkdown(table);
  EXPECT_NE(md.find("| tracker | 3 | 0.900 ± 0.248 | 0.1000 ± 0.0000 | 0.0800 ± 0.0497 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| tracker + J | 1 | 0.500 ±-- |"), std::string::npos) << md;
  EXPECT_NE(md.find("## MuJoCo (sim-to-sim)"), std::string::npos);
  EXPECT_NE(TrackingTableJson(table).find("\"seeds\": 3"), std::string::npos);

  std::ofstream(dir + "/bad.json") << R"({"summary": {}})";
  std::ofstream(dir + "/bad.toml") << "[[row]]\nname = \"x\"\nbullet = [\"bad.json\"]\n";
  EXPECT_THROW(LoadTrackingTableSpec(dir + "/bad.toml"), InputError);

  // The same table from the command line, an --eval per row, engine and seed.
  const test::CliResult cli = test::RunCli("table track --title T2 --eval tracker bullet " + dir + "/a0.json --eval tracker bullet " + dir +
                                           "/a1.json --eval tracker bullet " + dir + "/a2.json --eval 'tracker + J' bullet " + dir +
                                           "/b0.json --eval 'tracker + J' mujoco " + dir + "/b0.json --out " + dir + "/cli");
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  std::ifstream in(dir + "/cli/tracking_table.md");
  const std::string cli_md((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(cli_md, md);
  const test::CliResult engine = test::RunCli("table track --eval tracker physx " + dir + "/a0.json --out " + dir + "/bad_engine");
  EXPECT_EQ(engine.exit_code, 2) << engine.output;
  EXPECT_NE(engine.output.find("expected the engine bullet or mujoco"), std::string::npos) << engine.output;
}

}  // namespace
}  // namespace rfb::tables
