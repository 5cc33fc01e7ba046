// The training-curves picture: one panel per series; a long series gets its running mean drawn
// over the raw values; mismatched lengths are refused.
#include "methods/training/training_curves.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::training {
namespace {

TEST(TrainingCurves, ALongSeriesGetsItsRunningMeanAShortOneOnlyItsLine) {
  const std::string dir = test::TempDir();
  std::vector<double> x, noisy, flat;
  for (int i = 0; i < 1000; ++i) {
    x.push_back(i + 1);
    noisy.push_back(std::sin(0.37 * i) + 0.001 * i);
    flat.push_back(i == 500 ? NAN : 2.0);  // a gap splits the line
  }
  WriteTrainingCurvesSvg(dir + "/long.svg", "t", "iteration", x, {{"noisy", noisy}, {"flat", flat}});
  const std::string long_svg = ReadFileToString(dir + "/long.svg");
  EXPECT_EQ(test::CountOccurrences(long_svg, "mean of 20"), 2);
  // noisy: raw + mean; flat: its raw line split by the gap, its mean not (a window needs only
  // one finite value).
  EXPECT_EQ(test::CountOccurrences(long_svg, "<polyline"), 2 + 3);
  EXPECT_NE(long_svg.find("last 2"), std::string::npos);

  const std::vector<double> short_x = {1, 2, 3};
  WriteTrainingCurvesSvg(dir + "/short.svg", "t", "epoch", short_x, {{"loss", {3.0, 2.0, 1.5}}});
  const std::string short_svg = ReadFileToString(dir + "/short.svg");
  EXPECT_EQ(test::CountOccurrences(short_svg, "<polyline"), 1);
  EXPECT_EQ(short_svg.find("mean of"), std::string::npos);
  EXPECT_NE(short_svg.find("last 1.5"), std::string::npos);

  EXPECT_THROW(WriteTrainingCurvesSvg(dir + "/bad.svg", "t", "epoch", short_x, {{"loss", {1.0}}}), InputError);
}

}  // namespace
}  // namespace rfb::training
