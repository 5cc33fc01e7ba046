// `rfb model info` and `rfb model check`: output and exit codes (0 pass, 1 check failed, 2 bad input).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "sim/env/simulator.h"
#include "tests/test_support.h"

namespace rfb {
namespace {

// `rfb model check` compares with libmujoco's own compile of the file: nothing to compare in a
// build without MuJoCo.
#define RFB_REQUIRE_MUJOCO() \
  if (!sim::EngineAvailable(sim::Engine::kMuJoCo)) GTEST_SKIP() << "built without MuJoCo (RFB_WITH_MUJOCO=OFF): the model check needs libmujoco"

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string SmallModel(double thigh_density) {
  return R"(<mujoco model="small">
  <compiler angle="radian"/>
  <worldbody>
    <body name="torso" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.15 0.2"/>
      <body name="thigh" pos="0 0.1 -0.2">
        <joint name="hip" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05" density=")" +
         std::to_string(thigh_density) + R"("/>
      </body>
    </body>
  </worldbody>
  <actuator><motor name="hip" joint="hip" ctrlrange="-1 1"/></actuator>
</mujoco>)";
}

TEST(ParityCli, InfoJson) {
  const std::string path = WriteFile(test::TempDir(), "small.xml", SmallModel(1000));
  const test::CliResult r = test::RunCli("model info " + path + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["nq"], 8);
  EXPECT_EQ(j["nv"], 7);
  EXPECT_EQ(j["nu"], 1);
  EXPECT_EQ(j["joints"][1]["name"], "hip");
  EXPECT_EQ(j["joints"][1]["type"], "hinge");
  EXPECT_GT(j["total_mass_kg"].get<double>(), 0.0);
}

TEST(ParityCli, InfoTable) {
  const std::string path = WriteFile(test::TempDir(), "small.xml", SmallModel(1000));
  const test::CliResult r = test::RunCli("model info " + path);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("nq 8  nv 7  nu 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("hip"), std::string::npos);
}

TEST(ParityCli, CheckPassesWithExitCode0) {
  RFB_REQUIRE_MUJOCO();
  const std::string path = WriteFile(test::TempDir(), "small.xml", SmallModel(1000));
  const test::CliResult r = test::RunCli("model check " + path);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("model check: PASS"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("FK body positions"), std::string::npos);
  const test::CliResult j = test::RunCli("model check " + path + " --json --configurations 5");
  ASSERT_EQ(j.exit_code, 0) << j.output;
  const nlohmann::json report = nlohmann::json::parse(j.output);
  EXPECT_TRUE(report["passed"].get<bool>());
  EXPECT_FALSE(report["parity"]["rows"].empty());
}

TEST(ParityCli, FailedComparisonExitsWith1) {
  RFB_REQUIRE_MUJOCO();
  const std::string dir = test::TempDir();
  const std::string light = WriteFile(dir, "light.xml", SmallModel(1000));
  const std::string heavy = WriteFile(dir, "heavy.xml", SmallModel(3000));
  const test::CliResult r = test::RunCli("model check " + light + " --against " + heavy);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("total mass"), std::string::npos);
  EXPECT_NE(r.output.find("FAIL"), std::string::npos);
}

TEST(ParityCli, WritesTheCompatibleFile) {
  RFB_REQUIRE_MUJOCO();
  const std::string dir = test::TempDir();
  const std::string path = WriteFile(dir, "small.xml", SmallModel(1000));
  const test::CliResult r = test::RunCli("model check " + path + " --configurations 3 --write-compat " + dir + "/out.xml");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::ifstream written(dir + "/out.xml");
  std::string text((std::istreambuf_iterator<char>(written)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("autolimits=\"true\""), std::string::npos) << text;
}

TEST(ParityCli, BadInputExitsWith2) {
  const std::string dir = test::TempDir();
  EXPECT_EQ(test::RunCli("model check " + dir + "/missing.xml").exit_code, 2);
  const std::string malformed = WriteFile(dir, "malformed.xml", "<mujoco>\n<worldbody>\n</mujoco>\n");
  const test::CliResult r = test::RunCli("model check " + malformed);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("malformed.xml:"), std::string::npos) << r.output;
  const std::string unknown = WriteFile(dir, "model.obj", "v 0 0 0\n");
  EXPECT_EQ(test::RunCli("model info " + unknown).exit_code, 2);
  const std::string bad_urdf = WriteFile(dir, "bad.urdf", "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"weird\"/>\n</robot>\n");
  const test::CliResult u = test::RunCli("model info " + bad_urdf);
  EXPECT_EQ(u.exit_code, 2) << u.output;
  EXPECT_NE(u.output.find("bad.urdf:3"), std::string::npos) << u.output;
  const std::string good = WriteFile(dir, "small.xml", SmallModel(1000));
  EXPECT_EQ(test::RunCli("model check " + good + " --configurations 0").exit_code, 2);
  EXPECT_EQ(test::RunCli("model check").exit_code, 2);
}

TEST(ParityCli, UnitreeG1UrdfChecks) {
  RFB_REQUIRE_MUJOCO();
  RFB_REQUIRE_EXTERNAL(path, "models/unitree_g1/g1_29dof_rev_1_0.urdf");
  const test::CliResult r = test::RunCli("model check " + path + " --configurations 10");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace
}  // namespace rfb
