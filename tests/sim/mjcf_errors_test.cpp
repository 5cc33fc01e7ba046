// Bad MJCF input: each case is an InputError whose one-line message names the file and line.
// The fixtures are in tests/data/mjcf/bad_*.xml.
#include <gtest/gtest.h>

#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::sim {
namespace {

struct BadCase {
  const char* file;      // under tests/data/mjcf
  const char* location;  // "file:line" the message must contain
  const char* words;     // and this
};

class MjcfBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(MjcfBadInput, IsAOneLineInputErrorNamingFileAndLine) {
  const BadCase& c = GetParam();
  const std::string path = test::SourcePath(std::string("tests/data/mjcf/") + c.file);
  try {
    LoadMjcf(path);
    FAIL() << c.file << ": expected InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(c.location), std::string::npos) << message;
    EXPECT_NE(message.find(c.words), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, MjcfBadInput,
    ::testing::Values(BadCase{"bad_malformed.xml", "bad_malformed.xml:4:", "malformed XML"},
                      BadCase{"bad_missing_include.xml", "bad_missing_include.xml:3:", "no_such_part.xml"},
                      BadCase{"bad_missing_mesh.xml", "bad_missing_mesh.xml:4:", "mesh file not found"},
                      BadCase{"bad_unknown_class.xml", "bad_unknown_class.xml:7:", "unknown default class 'arm'"},
                      BadCase{"bad_include_cycle_a.xml", "bad_include_cycle_b.xml:5:", "include cycle"},
                      BadCase{"bad_non_numeric.xml", "bad_non_numeric.xml:3:", "attribute 'pos'"},
                      BadCase{"bad_nan.xml", "bad_nan.xml:5:", "expected finite numbers"},
                      BadCase{"bad_wrong_count.xml", "bad_wrong_count.xml:4:", "expected 3 numbers, got 2"},
                      BadCase{"bad_zero_axis.xml", "bad_zero_axis.xml:5:", "zero-length axis"},
                      BadCase{"bad_massless_body.xml", "bad_massless_body.xml:5:", "no mass"}),
    [](const ::testing::TestParamInfo<BadCase>& info) {
      std::string name = info.param.file;
      name = name.substr(4, name.size() - 8);  // bad_<name>.xml
      return name;
    });

TEST(MjcfBadInput, MissingMainFileAndEmptyText) {
  EXPECT_THROW(LoadMjcf(test::SourcePath("tests/data/mjcf/does_not_exist.xml")), InputError);
  EXPECT_THROW(ParseMjcfString("", "empty.xml"), InputError);
  EXPECT_THROW(ParseMjcfString("<robot/>", "urdf.xml"), InputError);
}

TEST(MjcfBadInput, IncludingAFileTwiceIsAnError) {
  const std::string dir = test::TempDir();
  const std::string part = test::SourcePath("tests/data/mjcf/include_defaults.xml");
  try {
    ParseMjcfString("<mujoco>\n<include file=\"" + part + "\"/>\n<include file=\"" + part + "\"/>\n</mujoco>",
                    dir + "/twice.xml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("twice.xml:3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfb::sim
