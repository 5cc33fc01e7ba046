#include "methods/motion/stick_figure_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/util/error.h"
#include "sim/util/xml_text.h"

namespace rfb::motion {
namespace {

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

// A chain's side from its leaf joint's rest-pose x offset sign: HumanML3D's left joints lie at +x.
enum class Side { kLeft, kCentre, kRight };
Side ChainSide(const SkeletonSpec& skeleton, const std::vector<int>& chain) {
  double x = 0.0;
  for (int j : chain) x += skeleton.raw_offsets[static_cast<size_t>(j)].x();
  return x > 0.5 ? Side::kLeft : x < -0.5 ? Side::kRight : Side::kCentre;
}

}  // namespace

std::string StickFigureFilmstripSvg(const JointPositions& joints, const SkeletonSpec& skeleton,
                                    const FilmstripOptions& options, const std::string& name) {
  if (joints.rows() < 1) ThrowInputError(name, 0, "expected at least one frame");
  if (joints.cols() != 3 * skeleton.num_joints) {
    ThrowInputError(
        name, 0,
        "expected " + std::to_string(skeleton.num_joints) + " joints, got " + std::to_string(joints.cols() / 3));
  }
  if (!joints.allFinite()) ThrowInputError(name, 0, "non-finite joint position");
  const int frames = static_cast<int>(joints.rows());
  const int panels = std::clamp(options.panels, 1, frames);
  const double size = options.panel_px, scale = size / options.metres_visible;  // pixels per metre
  const double title_px = options.title.empty() ? 0.0 : 24.0;
  const double width = panels * size, height = size + title_px;
  const double ground_px = title_px + size - 0.2 * scale;

  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Number(width) + "\" height=\"" +
                    Number(height) + "\" viewBox=\"0 0 " + Number(width) + " " + Number(height) +
                    "\" font-family=\"sans-serif\">\n";
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!options.title.empty()) {
    svg += "<text x=\"6\" y=\"17\" font-size=\"14\">" + EscapeXml(options.title) + "</text>\n";
  }
  // Far side first: left chains, then the centre, then the near right chains.
  std::vector<std::pair<int, Side>> chains;
  for (size_t c = 0; c < skeleton.kinematic_chains.size(); ++c)
    chains.push_back({static_cast<int>(c), ChainSide(skeleton, skeleton.kinematic_chains[c])});
  std::stable_sort(chains.begin(), chains.end(), [](const auto& a, const auto& b) {
    return static_cast<int>(a.second) < static_cast<int>(b.second);
  });

  for (int p = 0; p < panels; ++p) {
    const int frame =
        panels == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(p) * (frames - 1) / (panels - 1)));
    const double left = p * size, centre_z = joints(frame, 2);
    // Screen x of world z, screen y of world y.
    auto sx = [&](double z) { return left + size / 2 + (z - centre_z) * scale; };
    auto sy = [&](double y) { return ground_px - y * scale; };
    svg += "<g>\n<clipPath id=\"panel" + std::to_string(p) + "\"><rect x=\"" + Number(left) + "\" y=\"" +
           Number(title_px) + "\" width=\"" + Number(size) + "\" height=\"" + Number(size) + "\"/></clipPath>\n";
    svg += "<g clip-path=\"url(#panel" + std::to_string(p) + ")\">\n";
    svg += "<rect x=\"" + Number(left) + "\" y=\"" + Number(title_px) + "\" width=\"" + Number(size) + "\" height=\"" +
           Number(size) + "\" fill=\"#f7f7f2\" stroke=\"#bbbbbb\"/>\n";
    svg += "<line x1=\"" + Number(left) + "\" y1=\"" + Number(ground_px) + "\" x2=\"" + Number(left + size) +
           "\" y2=\"" + Number(ground_px) + "\" stroke=\"#555555\" stroke-width=\"1.5\"/>\n";
    const double half_span = size / 2 / scale;
    for (double z = std::floor((centre_z - half_span) / 0.5) * 0.5; z <= centre_z + half_span; z += 0.5) {
      svg += "<line x1=\"" + Number(sx(z)) + "\" y1=\"" + Number(ground_px) + "\" x2=\"" + Number(sx(z)) + "\" y2=\"" +
             Number(ground_px + 6) + "\" stroke=\"#555555\"/>\n";
    }
    for (const auto& [c, side] : chains) {
      const std::vector<int>& chain = skeleton.kinematic_chains[static_cast<size_t>(c)];
      const bool leg = chain.front() == 0 && side != Side::kCentre;
      const char* colour = side == Side::kLeft    ? (leg ? "#1f77b4" : "#17a2c8")
                           : side == Side::kRight ? (leg ? "#d62728" : "#ff7f0e")
                                                  : "#333333";
      std::string points;
      for (int j : chain)
        points += Number(sx(joints(frame, 3 * j + 2))) + "," + Number(sy(joints(frame, 3 * j + 1))) + " ";
      svg += "<polyline points=\"" + points + "\" fill=\"none\" stroke=\"" + colour +
             "\" stroke-width=\"3\" stroke-linecap=\"round\" stroke-linejoin=\"round\"" +
             (side == Side::kLeft ? " opacity=\"0.6\"" : "") + "/>\n";
      if (side == Side::kCentre) {  // the head: the spine chain's last joint
        const int j = chain.back();
        svg += "<circle cx=\"" + Number(sx(joints(frame, 3 * j + 2))) + "\" cy=\"" +
               Number(sy(joints(frame, 3 * j + 1))) + "\" r=\"" + Number(0.09 * scale) +
               "\" fill=\"white\" stroke=\"#333333\" stroke-width=\"2.5\"/>\n";
      }
    }
    svg += "<text x=\"" + Number(left + 5) + "\" y=\"" + Number(title_px + 14) +
           "\" font-size=\"11\" fill=\"#444444\">" + Number(frame / skeleton.fps) + " s</text>\n";
    svg += "</g>\n</g>\n";
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace rfb::motion
