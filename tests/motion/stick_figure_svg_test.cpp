// The SVG filmstrip of a stick figure: one panel per shown frame, bones drawn where the joints
// are (side view: z to the right, y up), the title escaped, bad input refused.
#include "methods/motion/stick_figure_svg.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <regex>

#include "methods/motion/skeleton.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::motion {
namespace {

// The rest pose walking 1 m along +z over 21 frames.
JointPositions WalkingRestPose() {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  Eigen::Matrix<double, 1, Eigen::Dynamic> rest = RestPose(skeleton);
  double lowest = 0.0;
  for (int j = 0; j < skeleton.num_joints; ++j) lowest = std::min(lowest, rest(3 * j + 1));
  for (int j = 0; j < skeleton.num_joints; ++j) rest(3 * j + 1) -= lowest;  // feet on the ground
  JointPositions joints(21, rest.cols());
  for (int t = 0; t < 21; ++t) {
    joints.row(t) = rest;
    for (int j = 0; j < skeleton.num_joints; ++j) joints(t, 3 * j + 2) += 0.05 * t;
  }
  return joints;
}

TEST(StickFigureSvg, OnePanelPerShownFrameWithEveryChainAndAHead) {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  FilmstripOptions options;
  options.panels = 5;
  options.title = "a person walks <forward> & stops";
  const std::string svg = StickFigureFilmstripSvg(WalkingRestPose(), skeleton, options);
  EXPECT_EQ(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(test::CountOccurrences(svg, "<polyline"), 5 * static_cast<int>(skeleton.kinematic_chains.size()));
  EXPECT_EQ(test::CountOccurrences(svg, "<circle"), 5) << "one head per panel";
  EXPECT_NE(svg.find("a person walks &lt;forward&gt; &amp; stops"), std::string::npos);
  EXPECT_NE(svg.find(">0.0 s<"), std::string::npos);
  EXPECT_NE(svg.find(">1.0 s<"), std::string::npos) << "the last panel shows frame 20 at 20 fps";
  // Panels are centred on the root: the standing figure's head is above its pelvis, at the same
  // screen x in the first panel (side view of a figure facing +z).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("<circle cx=\"([0-9.]+)\" cy=\"([0-9.]+)\"")));
  EXPECT_NEAR(std::stod(m[1]), 75.0, 8.0) << "panel 0 centre (150 px panels)";
  EXPECT_LT(std::stod(m[2]), 24.0 + 150.0 - 0.2 * 150.0 / 2.4 - 1.2 * 150.0 / 2.4)
      << "the head is higher than 1.2 m above the ground";
  EXPECT_EQ(test::CountOccurrences(StickFigureFilmstripSvg(WalkingRestPose().topRows(3), skeleton), "<circle"), 3)
      << "no more panels than frames";
}

TEST(StickFigureSvg, BadJointsAreAnInputError) {
  const SkeletonSpec& skeleton = HumanML3DSkeleton();
  EXPECT_THROW(StickFigureFilmstripSvg(JointPositions(0, 66), skeleton), InputError);
  EXPECT_THROW(StickFigureFilmstripSvg(JointPositions::Zero(4, 63), skeleton), InputError);
  JointPositions bad = WalkingRestPose();
  bad(3, 5) = std::nan("");
  EXPECT_THROW(StickFigureFilmstripSvg(bad, skeleton), InputError);
}

}  // namespace
}  // namespace rfb::motion
