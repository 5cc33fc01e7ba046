// A picture of a motion that a person can look at: an SVG filmstrip of the stick figure, written
// with plain C++ (no plotting dependency).
//
// Side view of the Y-up joints: horizontal = world z (HumanML3D clips start facing +z, so walking
// forward goes to the right), vertical = y; the camera sits on the -x side, so the figure's right
// side (HumanML3D: -x) is the near one and is drawn last. One panel per shown frame, the frames
// evenly spaced from the first to the last; each panel is centred on the root's z at its frame,
// with the ground line y = 0 and ticks every 0.5 m of world z on it (so the figure's travel shows
// as the ticks moving left under it) and the time in seconds. Bones are drawn chain by chain
// (SkeletonSpec::kinematic_chains): left limbs blue, right limbs red/orange, spine and head dark,
// with a circle for the head (the last joint of the spine chain).
#pragma once

#include <string>

#include "methods/motion/features.h"
#include "methods/motion/skeleton.h"

namespace rfb::motion {

struct FilmstripOptions {
  int panels = 8;               // frames shown (at most the clip's frames)
  double panel_px = 150.0;      // each panel's width and height, pixels
  double metres_visible = 2.4;  // the panel's height in metres (the ground 0.2 m above its bottom)
  std::string title;            // drawn above the panels (e.g. the caption), XML-escaped
};

// Throws InputError naming `name` for an empty motion, a joint count other than the skeleton's or
// a non-finite position.
std::string StickFigureFilmstripSvg(const JointPositions& joints, const SkeletonSpec& skeleton,
                                    const FilmstripOptions& options = {}, const std::string& name = "joints");

}  // namespace rfb::motion
