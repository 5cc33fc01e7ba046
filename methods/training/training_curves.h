// Training curves as one SVG picture: a grid of small line charts, one per named series over a
// shared x axis (iterations or epochs), each with its own y range, min/max labels and the last
// value; over 200 points, the running mean over a fiftieth of them drawn over the faint raw
// values. Plain text output, no plotting library; opened in any browser.
#pragma once

#include <string>
#include <vector>

namespace rfb::training {

struct CurveSeries {
  std::string name;                    // the panel title, e.g. "episode return"
  std::vector<double> values;          // one per x; non-finite values leave a gap
};

// Writes the charts atomically. Throws InputError when a series' length differs from x's.
void WriteTrainingCurvesSvg(const std::string& path, const std::string& title, const std::string& x_label,
                            const std::vector<double>& x, const std::vector<CurveSeries>& series, int columns = 3);

}  // namespace rfb::training
