#include "methods/training/training_curves.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/xml_text.h"

namespace rfb::training {
namespace {

std::string Number(double v) {
  char buffer[32];
  const double a = std::abs(v);
  std::snprintf(buffer, sizeof(buffer), (a != 0.0 && (a < 1e-3 || a >= 1e5)) ? "%.3g" : "%.4g", v);
  return buffer;
}

}  // namespace

void WriteTrainingCurvesSvg(const std::string& path, const std::string& title, const std::string& x_label,
                            const std::vector<double>& x, const std::vector<CurveSeries>& series, int columns) {
  for (const CurveSeries& s : series)
    if (s.values.size() != x.size())
      throw InputError("training curves: series '" + s.name + "' has " + std::to_string(s.values.size()) + " values for " +
                       std::to_string(x.size()) + " x values");
  columns = std::max(1, columns);
  const int panel_w = 320, panel_h = 210, margin_l = 58, margin_r = 12, margin_t = 38, margin_b = 34, header = 34;
  const int rows = static_cast<int>((series.size() + columns - 1) / columns);
  const int width = columns * panel_w, height = header + std::max(1, rows) * panel_h;
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 " << width
      << " " << height << "\" font-family=\"sans-serif\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg << "<text x=\"10\" y=\"22\" font-size=\"16\" font-weight=\"bold\">" << EscapeXml(title) << "</text>\n";
  double x_min = x.empty() ? 0.0 : *std::min_element(x.begin(), x.end());
  double x_max = x.empty() ? 1.0 : *std::max_element(x.begin(), x.end());
  if (!(x_max > x_min)) x_max = x_min + 1.0;
  for (size_t k = 0; k < series.size(); ++k) {
    const CurveSeries& s = series[k];
    const int ox = static_cast<int>(k % columns) * panel_w, oy = header + static_cast<int>(k / columns) * panel_h;
    const int pw = panel_w - margin_l - margin_r, ph = panel_h - margin_t - margin_b;
    double lo = INFINITY, hi = -INFINITY;
    for (double v : s.values)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    if (!std::isfinite(lo)) lo = 0.0, hi = 1.0;
    if (!(hi > lo)) {
      const double pad = std::max(1e-9, std::abs(lo) * 0.05 + 1e-6);
      lo -= pad;
      hi += pad;
    }
    svg << "<g transform=\"translate(" << ox << "," << oy << ")\">\n";
    svg << "<text x=\"" << margin_l << "\" y=\"18\" font-size=\"13\">" << EscapeXml(s.name) << "</text>\n";
    svg << "<rect x=\"" << margin_l << "\" y=\"" << margin_t << "\" width=\"" << pw << "\" height=\"" << ph
        << "\" fill=\"none\" stroke=\"#999\"/>\n";
    svg << "<text x=\"" << margin_l - 4 << "\" y=\"" << margin_t + 10 << "\" font-size=\"10\" text-anchor=\"end\">" << Number(hi) << "</text>\n";
    svg << "<text x=\"" << margin_l - 4 << "\" y=\"" << margin_t + ph << "\" font-size=\"10\" text-anchor=\"end\">" << Number(lo) << "</text>\n";
    svg << "<text x=\"" << margin_l << "\" y=\"" << margin_t + ph + 14 << "\" font-size=\"10\">" << Number(x_min) << "</text>\n";
    svg << "<text x=\"" << margin_l + pw << "\" y=\"" << margin_t + ph + 14 << "\" font-size=\"10\" text-anchor=\"end\">" << Number(x_max)
        << "</text>\n";
    svg << "<text x=\"" << margin_l + pw / 2 << "\" y=\"" << margin_t + ph + 28 << "\" font-size=\"10\" text-anchor=\"middle\">"
        << EscapeXml(x_label) << "</text>\n";
    // A long noisy series (PPO's per-iteration numbers) reads better as its running mean over
    // the raw values drawn faintly behind it.
    const int window = x.size() > 200 ? static_cast<int>(x.size() / 50) : 1;
    auto draw = [&](const std::vector<double>& values, const char* colour, double stroke_width) {
      std::string points;
      auto flush = [&] {
        if (!points.empty())
          svg << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"" << stroke_width << "\" points=\"" << points
              << "\"/>\n";
        points.clear();
      };
      // Thousands of points on a panel a few hundred pixels wide: one pixel column keeps only
      // its lowest and highest point (the same picture, a fraction of the file).
      int column = -1;
      double column_x = 0.0, low = 0.0, high = 0.0;
      auto emit_column = [&] {
        if (column < 0) return;
        points += Number(column_x) + "," + Number(low) + " ";
        if (high != low) points += Number(column_x) + "," + Number(high) + " ";
        column = -1;
      };
      for (size_t i = 0; i < x.size(); ++i) {
        const double v = values[i];
        if (!std::isfinite(v)) {
          emit_column();
          flush();
          continue;
        }
        const double px = margin_l + pw * (x[i] - x_min) / (x_max - x_min);
        const double py = margin_t + ph * (1.0 - (v - lo) / (hi - lo));
        if (static_cast<int>(px) != column) {
          emit_column();
          column = static_cast<int>(px);
          column_x = px;
          low = high = py;
        } else {
          low = std::min(low, py);
          high = std::max(high, py);
        }
      }
      emit_column();
      flush();
    };
    if (window > 1) {
      std::vector<double> mean(s.values.size(), NAN);
      double sum = 0.0;
      int count = 0;
      for (size_t i = 0; i < s.values.size(); ++i) {
        if (std::isfinite(s.values[i])) sum += s.values[i], ++count;
        if (i >= static_cast<size_t>(window) && std::isfinite(s.values[i - window])) sum -= s.values[i - window], --count;
        if (count > 0) mean[i] = sum / count;
      }
      draw(s.values, "#c6dbef", 1.0);
      draw(mean, "#1f77b4", 1.8);
      svg << "<text x=\"" << margin_l + 2 << "\" y=\"32\" font-size=\"10\" fill=\"#555\">mean of " << window << "</text>\n";
    } else {
      draw(s.values, "#1f77b4", 1.5);
    }
    double last = NAN;
    for (double v : s.values)
      if (std::isfinite(v)) last = v;
    if (std::isfinite(last))
      svg << "<text x=\"" << margin_l + pw << "\" y=\"32\" font-size=\"11\" text-anchor=\"end\" fill=\"#1f77b4\">last " << Number(last)
          << "</text>\n";
    svg << "</g>\n";
  }
  svg << "</svg>\n";
  WriteFileAtomically(path, svg.str());
}

}  // namespace rfb::training
