// A picture of a robot following a reference clip, for a person to look at (SVG, plain C++):
// what `rfb policy run` writes beside executed.npz, so that how and where a tracker fails can be
// seen rather than read from a number.
//
// Three views of the reference (grey) and the executed motion (colour: left links blue, right
// links red, the rest dark), both G1 reference clips of one model (sim/env/reference_clip.h):
//   - a side-view filmstrip: the model's bones (each body's origin joined to its parent's) in
//     `panels` frames evenly spaced over the executed frames, projected on the reference's line
//     of travel (horizontal) and world z (vertical), each panel centred on the reference root,
//     with the ground and ticks every 0.5 m of travel (so drift shows as the figures parting);
//   - a top view of the root and foot paths (framed on the executed span; the executed end
//     marked x), equal axes with a 1 m scale bar;
//   - the mean global position error over `error_bodies` per frame (m), with the failure line
//     (PHC's 0.5 m) and the executed end, labelled `end_label`.
// Frames are matched by time (the nearest reference frame to each executed frame's time).
#pragma once

#include <string>
#include <vector>

#include "sim/env/reference_clip.h"
#include "sim/model/robot_model.h"

namespace rfb::retarget {

struct ReferencePreviewOptions {
  int panels = 6;                        // filmstrip frames (at most the executed frames)
  double panel_px = 170.0;               // each filmstrip panel's width and height, pixels
  double metres_visible = 2.0;           // a panel's height in metres
  std::string title;                     // drawn above (XML-escaped)
  std::vector<std::string> error_bodies; // the bodies of the error curve (empty: every body)
  double failure_distance_m = 0.5;       // the dashed line of the error curve
  std::string end_label;                 // what ended the executed motion (e.g. "phc_error")
  std::string foot_bodies[2] = {"left_ankle_roll_link", "right_ankle_roll_link"};  // top view's feet
};

// Throws InputError naming the clip's source when the two clips do not hold the same bodies, a
// body is not in `model`, or a clip has no frame.
std::string ReferencePreviewSvg(const sim::RobotModel& model, const sim::ReferenceClip& reference,
                                const sim::ReferenceClip& executed, const ReferencePreviewOptions& options = {});

}  // namespace rfb::retarget
