// The tracking preview picture (methods/retarget/reference_preview_svg.h): a reference walking
// along x at 0.8 m/s and an "executed" copy that stops after 0.5 s and ends at 1.5 s; the error
// curve, the filmstrip's figures and the labels follow them, and mismatched clips are errors.
#include <gtest/gtest.h>

#include "methods/retarget/reference_preview_svg.h"
#include "sim/mjcf/mjcf_importer.h"
#include "sim/util/error.h"
#include "tests/test_support.h"

namespace rfb::retarget {
namespace {

const sim::RobotModel& G1() {
  static const sim::RobotModel model = sim::LoadMjcf(test::SourcePath("data/robots/g1/g1_29dof.xml"));
  return model;
}

// `frames` at 50 fps of the stand pose, the root moving along x at `speed` until `stop_s`.
sim::ReferenceClip Walker(int frames, double speed, double stop_s, const std::string& name) {
  sim::VecX q = G1().ReferenceQpos();
  for (const sim::Keyframe& k : G1().keyframes)
    if (k.name == "stand") q = k.qpos;
  sim::RowMatrix qpos(frames, q.size());
  for (int t = 0; t < frames; ++t) {
    qpos.row(t) = q.transpose();
    qpos(t, 0) += speed * std::min(t / 50.0, stop_s);
  }
  return sim::ReferenceClipFromQpos(G1(), qpos, 50.0, name);
}

TEST(ReferencePreview, DrawsTheFilmstripTopViewAndErrorCurveOfBothMotions) {
  const sim::ReferenceClip reference = Walker(101, 0.8, 10.0, "walk");
  const sim::ReferenceClip executed = Walker(76, 0.8, 0.5, "walk");  // falls behind after 0.5 s
  ReferencePreviewOptions options;
  options.panels = 4;
  options.title = "walk <test> & co";
  options.end_label = "phc_error";
  options.error_bodies = {"pelvis", "torso_link"};
  const std::string svg = ReferencePreviewSvg(G1(), reference, executed, options);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("walk &lt;test&gt; &amp; co"), std::string::npos);
  // Every body but the root is a bone, drawn once per motion in each of the 4 panels.
  const int bones = static_cast<int>(reference.body_names.size()) - 1;
  EXPECT_EQ(test::CountOccurrences(svg, "stroke=\"#b8b8b8\""), 4 * bones);
  EXPECT_EQ(test::CountOccurrences(svg, "stroke-linecap"), 2 * 4 * bones);
  EXPECT_NE(svg.find("t = 1.50 s"), std::string::npos);  // the last panel: the executed end
  EXPECT_NE(svg.find("ended 1.50 s: phc_error"), std::string::npos);
  EXPECT_NE(svg.find("failure 0.50 m"), std::string::npos);
  EXPECT_NE(svg.find("2.0 s (reference end)"), std::string::npos);
  // The error curve: 0 until 0.5 s, then the lag grows to 0.8 m/s x 1 s = 0.8 m at 1.5 s, the
  // axis' top (1.05 x the largest error).
  EXPECT_NE(svg.find(">0.84<"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

TEST(ReferencePreview, RejectsClipsOfOtherBodiesOrWithoutFrames) {
  const sim::ReferenceClip reference = Walker(20, 0.5, 10.0, "a");
  sim::ReferenceClip other = reference;
  other.body_names.pop_back();
  EXPECT_THROW(ReferencePreviewSvg(G1(), reference, other), InputError);
  ReferencePreviewOptions options;
  options.error_bodies = {"no_such_link"};
  EXPECT_THROW(ReferencePreviewSvg(G1(), reference, reference, options), InputError);
}

}  // namespace
}  // namespace rfb::retarget
