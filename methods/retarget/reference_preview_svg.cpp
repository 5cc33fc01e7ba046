#include "methods/retarget/reference_preview_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "sim/util/error.h"
#include "sim/util/xml_text.h"

namespace rfb::retarget {
namespace {

using sim::Vec3;

std::string Px(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

std::string Fixed(double v, int digits) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, v);
  return buffer;
}

Vec3 BodyAt(const sim::ReferenceClip& clip, int frame, int body) { return clip.body_pos_w.row(frame).segment<3>(3 * body).transpose(); }

// The reference frame nearest to the executed frame's time.
int ReferenceFrameOf(const sim::ReferenceClip& reference, const sim::ReferenceClip& executed, int frame) {
  const int k = static_cast<int>(std::lround(frame / executed.fps * reference.fps));
  return std::clamp(k, 0, reference.frames() - 1);
}

const char* BoneColour(const std::string& body) {
  if (body.rfind("left_", 0) == 0) return "#1f5fbf";
  if (body.rfind("right_", 0) == 0) return "#d0352b";
  return "#333333";
}

}  // namespace

std::string ReferencePreviewSvg(const sim::RobotModel& model, const sim::ReferenceClip& reference, const sim::ReferenceClip& executed,
                                const ReferencePreviewOptions& options) {
  if (reference.frames() < 1) ThrowInputError(reference.source, 0, "the reference has no frame");
  if (executed.frames() < 1) ThrowInputError(executed.source, 0, "the executed motion has no frame");
  if (executed.body_names != reference.body_names)
    ThrowInputError(executed.source, 0, "expected the reference's bodies (" + std::to_string(reference.body_names.size()) + ") in its order");
  const int bodies = static_cast<int>(reference.body_names.size());
  // Each clip body's parent clip body (-1 at the root), from the model.
  std::vector<int> parent(bodies, -1);
  int root = -1;
  for (int b = 0; b < bodies; ++b) {
    const int m = model.FindBody(reference.body_names[b]);
    if (m <= 0) ThrowInputError(reference.source, 0, "the model has no body '" + reference.body_names[b] + "'");
    const int p = model.bodies[m].parent;
    parent[b] = p > 0 ? reference.FindBody(model.bodies[p].name) : -1;
    if (p == 0 && root < 0) root = b;
  }
  if (root < 0) root = 0;
  std::vector<int> error_bodies;
  for (const std::string& name : options.error_bodies) {
    const int b = reference.FindBody(name);
    if (b < 0) ThrowInputError(reference.source, 0, "the reference has no body '" + name + "' (error bodies)");
    error_bodies.push_back(b);
  }
  if (error_bodies.empty())
    for (int b = 0; b < bodies; ++b) error_bodies.push_back(b);
  int feet[2];
  for (int s = 0; s < 2; ++s) feet[s] = reference.FindBody(options.foot_bodies[s]);

  const int frames = executed.frames();
  // The line of travel: the reference root's start-to-end direction, else world x.
  const Vec3 travel = BodyAt(reference, reference.frames() - 1, root) - BodyAt(reference, 0, root);
  Eigen::Vector2d along(1.0, 0.0);
  if (travel.head<2>().norm() > 0.3) along = travel.head<2>().normalized();
  auto u_of = [&](const Vec3& p) { return p.head<2>().dot(along); };

  const int panels = std::max(1, std::min(options.panels, frames));
  const double P = options.panel_px, scale = P / options.metres_visible;
  const double width = std::max(panels * P, 760.0);
  const double lower_y = 30.0 + P + 30.0, lower_h = 280.0;
  const double height = lower_y + lower_h + 30.0;
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Px(width) << "\" height=\"" << Px(height) << "\" viewBox=\"0 0 "
      << Px(width) << " " << Px(height) << "\" font-family=\"sans-serif\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg << "<text x=\"6\" y=\"18\" font-size=\"14\">" << EscapeXml(options.title) << "</text>\n";

  // Filmstrip.
  auto figure = [&](const sim::ReferenceClip& clip, int frame, double cu, double ox, double ground_y, bool grey) {
    for (int b = 0; b < bodies; ++b) {
      if (parent[b] < 0) continue;
      const Vec3 a = BodyAt(clip, frame, parent[b]), c = BodyAt(clip, frame, b);
      svg << "<line x1=\"" << Px(ox + P / 2 + (u_of(a) - cu) * scale) << "\" y1=\"" << Px(ground_y - a.z() * scale) << "\" x2=\""
          << Px(ox + P / 2 + (u_of(c) - cu) * scale) << "\" y2=\"" << Px(ground_y - c.z() * scale) << "\" stroke=\""
          << (grey ? "#b8b8b8" : BoneColour(clip.body_names[b])) << "\" stroke-width=\"" << (grey ? 5 : 2)
          << "\" stroke-linecap=\"round\"/>\n";
    }
  };
  for (int k = 0; k < panels; ++k) {
    const int frame = panels == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(k) * (frames - 1) / (panels - 1)));
    const int ref_frame = ReferenceFrameOf(reference, executed, frame);
    const double ox = k * P, oy = 30.0, ground_y = oy + P - 0.12 * P;
    const double cu = u_of(BodyAt(reference, ref_frame, root));
    svg << "<rect x=\"" << Px(ox + 1) << "\" y=\"" << Px(oy) << "\" width=\"" << Px(P - 2) << "\" height=\"" << Px(P)
        << "\" fill=\"none\" stroke=\"#dddddd\"/>\n";
    svg << "<line x1=\"" << Px(ox + 1) << "\" y1=\"" << Px(ground_y) << "\" x2=\"" << Px(ox + P - 1) << "\" y2=\"" << Px(ground_y)
        << "\" stroke=\"#888888\"/>\n";
    const double half = P / 2 / scale;
    for (double tick = std::ceil((cu - half) / 0.5) * 0.5; tick <= cu + half; tick += 0.5)
      svg << "<line x1=\"" << Px(ox + P / 2 + (tick - cu) * scale) << "\" y1=\"" << Px(ground_y) << "\" x2=\""
          << Px(ox + P / 2 + (tick - cu) * scale) << "\" y2=\"" << Px(ground_y + 5) << "\" stroke=\"#888888\"/>\n";
    figure(reference, ref_frame, cu, ox, ground_y, true);
    figure(executed, frame, cu, ox, ground_y, false);
    svg << "<text x=\"" << Px(ox + 5) << "\" y=\"" << Px(oy + 13) << "\" font-size=\"11\">t = " << Fixed(frame / executed.fps, 2)
        << " s</text>\n";
  }

  // Top view: root and feet paths.
  const double top_w = std::min(width * 0.42, 360.0), top_x = 10.0;
  double lo_x = std::numeric_limits<double>::infinity(), hi_x = -lo_x, lo_y = lo_x, hi_y = -lo_x;
  auto extend = [&](const Vec3& p) {
    lo_x = std::min(lo_x, p.x()), hi_x = std::max(hi_x, p.x()), lo_y = std::min(lo_y, p.y()), hi_y = std::max(hi_y, p.y());
  };
  // Framed on the executed span (the reference up to the executed end): the rest of the
  // reference's path is clipped, so that a short failure is not a dot.
  const int reference_end = ReferenceFrameOf(reference, executed, frames - 1);
  for (int t = 0; t <= reference_end; ++t) extend(BodyAt(reference, t, root));
  for (int t = 0; t < frames; ++t) extend(BodyAt(executed, t, root));
  for (int s = 0; s < 2; ++s)
    if (feet[s] >= 0)
      for (int t = 0; t < frames; ++t) extend(BodyAt(executed, t, feet[s]));
  const double span = std::max({hi_x - lo_x, hi_y - lo_y, 1.0}) * 1.1;
  const double top_scale = std::min(top_w, lower_h - 40.0) / span;
  const double cx = 0.5 * (lo_x + hi_x), cy = 0.5 * (lo_y + hi_y);
  const double mid_x = top_x + top_w / 2, mid_y = lower_y + 20 + (lower_h - 40) / 2;
  auto tx = [&](const Vec3& p) { return mid_x + (p.x() - cx) * top_scale; };
  auto ty = [&](const Vec3& p) { return mid_y - (p.y() - cy) * top_scale; };  // world y up on the page
  svg << "<text x=\"" << Px(top_x) << "\" y=\"" << Px(lower_y + 12) << "\" font-size=\"12\">top view: root (thick) and feet</text>\n";
  svg << "<clipPath id=\"top\"><rect x=\"" << Px(top_x) << "\" y=\"" << Px(lower_y + 16) << "\" width=\"" << Px(top_w) << "\" height=\""
      << Px(lower_h - 32) << "\"/></clipPath>\n<g clip-path=\"url(#top)\">\n";
  auto path = [&](const sim::ReferenceClip& clip, int body, int count, bool is_reference, const char* colour, double w) {
    svg << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"" << w << "\"" << (is_reference ? " stroke-dasharray=\"4 3\"" : "")
        << " points=\"";
    for (int t = 0; t < count; ++t) {
      const Vec3 p = BodyAt(clip, t, body);
      svg << Px(tx(p)) << "," << Px(ty(p)) << " ";
    }
    svg << "\"/>\n";
  };
  for (int s = 0; s < 2; ++s)
    if (feet[s] >= 0) path(reference, feet[s], reference.frames(), true, "#c8c8c8", 1.0);
  path(reference, root, reference.frames(), true, "#999999", 2.5);
  for (int s = 0; s < 2; ++s)
    if (feet[s] >= 0) path(executed, feet[s], frames, false, s == 0 ? "#1f5fbf" : "#d0352b", 1.0);
  path(executed, root, frames, false, "#333333", 2.5);
  const Vec3 end = BodyAt(executed, frames - 1, root), start = BodyAt(reference, 0, root);
  svg << "<circle cx=\"" << Px(tx(start)) << "\" cy=\"" << Px(ty(start)) << "\" r=\"4\" fill=\"#333333\"/>\n";
  svg << "<text x=\"" << Px(tx(end) - 5) << "\" y=\"" << Px(ty(end) + 5) << "\" font-size=\"14\" fill=\"#333333\">x</text>\n</g>\n";
  const double bar_y = lower_y + lower_h - 8;
  svg << "<line x1=\"" << Px(top_x) << "\" y1=\"" << Px(bar_y) << "\" x2=\"" << Px(top_x + top_scale) << "\" y2=\"" << Px(bar_y)
      << "\" stroke=\"black\" stroke-width=\"2\"/><text x=\"" << Px(top_x + top_scale + 4) << "\" y=\"" << Px(bar_y + 4)
      << "\" font-size=\"10\">1 m</text>\n";

  // The error curve.
  std::vector<double> error(frames);
  for (int t = 0; t < frames; ++t) {
    const int r = ReferenceFrameOf(reference, executed, t);
    double sum = 0.0;
    for (int b : error_bodies) sum += (BodyAt(executed, t, b) - BodyAt(reference, r, b)).norm();
    error[t] = sum / static_cast<double>(error_bodies.size());
  }
  const double gx = top_x + top_w + 60.0, gw = width - gx - 20.0, gy = lower_y + 20.0, gh = lower_h - 50.0;
  const double y_max = std::max(options.failure_distance_m * 1.2, *std::max_element(error.begin(), error.end()) * 1.05);
  const double t_max = std::max(reference.duration(), (frames - 1) / executed.fps);
  auto ex = [&](double t) { return gx + (t_max > 0 ? t / t_max : 0.0) * gw; };
  auto ey = [&](double e) { return gy + gh - e / y_max * gh; };
  svg << "<text x=\"" << Px(gx) << "\" y=\"" << Px(lower_y + 12) << "\" font-size=\"12\">mean global body position error (m)</text>\n";
  svg << "<rect x=\"" << Px(gx) << "\" y=\"" << Px(gy) << "\" width=\"" << Px(gw) << "\" height=\"" << Px(gh)
      << "\" fill=\"none\" stroke=\"#999999\"/>\n";
  svg << "<text x=\"" << Px(gx - 4) << "\" y=\"" << Px(gy + 10) << "\" font-size=\"10\" text-anchor=\"end\">" << Fixed(y_max, 2)
      << "</text><text x=\"" << Px(gx - 4) << "\" y=\"" << Px(gy + gh) << "\" font-size=\"10\" text-anchor=\"end\">0</text>\n";
  svg << "<text x=\"" << Px(gx) << "\" y=\"" << Px(gy + gh + 14) << "\" font-size=\"10\">0 s</text><text x=\"" << Px(gx + gw) << "\" y=\""
      << Px(gy + gh + 14) << "\" font-size=\"10\" text-anchor=\"end\">" << Fixed(t_max, 1) << " s (reference end)</text>\n";
  svg << "<line x1=\"" << Px(gx) << "\" y1=\"" << Px(ey(options.failure_distance_m)) << "\" x2=\"" << Px(gx + gw) << "\" y2=\""
      << Px(ey(options.failure_distance_m)) << "\" stroke=\"#d0352b\" stroke-dasharray=\"5 4\"/>\n";
  svg << "<text x=\"" << Px(gx + gw - 4) << "\" y=\"" << Px(ey(options.failure_distance_m) - 4)
      << "\" font-size=\"10\" text-anchor=\"end\" fill=\"#d0352b\">failure " << Fixed(options.failure_distance_m, 2) << " m</text>\n";
  svg << "<polyline fill=\"none\" stroke=\"#333333\" stroke-width=\"1.5\" points=\"";
  for (int t = 0; t < frames; ++t) svg << Px(ex(t / executed.fps)) << "," << Px(ey(error[t])) << " ";
  svg << "\"/>\n";
  const double t_end = (frames - 1) / executed.fps;
  svg << "<line x1=\"" << Px(ex(t_end)) << "\" y1=\"" << Px(gy) << "\" x2=\"" << Px(ex(t_end)) << "\" y2=\"" << Px(gy + gh)
      << "\" stroke=\"#1f5fbf\" stroke-dasharray=\"3 3\"/>\n";
  svg << "<text x=\"" << Px(std::min(ex(t_end) + 4, gx + gw - 150)) << "\" y=\"" << Px(gy + 14) << "\" font-size=\"11\" fill=\"#1f5fbf\">ended "
      << Fixed(t_end, 2) << " s" << (options.end_label.empty() ? "" : ": " + EscapeXml(options.end_label)) << "</text>\n";
  svg << "<text x=\"6\" y=\"" << Px(height - 8) << "\" font-size=\"11\" fill=\"#555555\">grey: reference; colour: executed (left blue, right "
         "red); filmstrip on the reference's line of travel, ticks every 0.5 m</text>\n";
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace rfb::retarget
