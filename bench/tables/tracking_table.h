// The tracking table (the tracker's forward-only PP-Opt ablation, paper Table 2's columns):
// rows = trackers (e.g. "tracker" and "tracker + J(xi)"), for each engine Succ, E_mpjpe, E_mpkpe
// and the executed feet's Penetrate, Float, Skate, each the mean over training seeds ± the 95%
// confidence half-width of that mean (Student's t with n - 1 degrees of freedom: with the
// paper's 3 seeds, t = 4.30; a single seed has no interval, printed "±--"). One seed's value is
// its `rfb track eval` result over every test clip (eval.json).
//
// Use: `rfb table track SPEC --out DIR` with SPEC a TOML file
//   title = "..."
//   [[row]]
//   name = "tracker"
//   bullet = ["runs/a/s0/bullet/eval.json", "runs/a/s1/bullet/eval.json", ...]   # one per seed
//   mujoco = ["runs/a/s0/mujoco/eval.json", ...]
// (paths relative to SPEC), writing DIR/tracking_table.json and DIR/tracking_table.md.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace rfb::tables {

// The metrics of one seed's evaluation in one engine (an eval.json).
struct TrackingEvalNumbers {
  double success = 0.0, e_mpjpe_rad = 0.0, e_mpkpe_m = 0.0;
  double penetrate_mm = 0.0, float_mm = 0.0, skate_mm = 0.0;
  int clips = 0;
};
// Reads an eval.json of `rfb track eval`; InputError naming the file and the missing field.
TrackingEvalNumbers LoadTrackingEval(const std::string& path);

struct MeanInterval {
  double mean = 0.0;
  double half_width = 0.0;  // 95%, t-based; 0 with one value
  int n = 0;
};
// Mean and 95% t-interval half-width of the values (sample std, divisor n - 1).
MeanInterval StudentInterval(const std::vector<double>& values);

struct TrackingTableRow {
  std::string name;
  std::map<std::string, std::vector<TrackingEvalNumbers>> engines;  // "bullet" / "mujoco" -> one per seed
};

struct TrackingTable {
  std::string title = "Tracking";
  std::vector<TrackingTableRow> rows;
  std::vector<std::string> sources;  // eval files, for the record
};

// Reads a SPEC (see above). InputError "file:line: key 'row[0].bullet': ..." for bad entries.
TrackingTable LoadTrackingTableSpec(const std::string& path);

std::string TrackingTableJson(const TrackingTable& table);
std::string TrackingTableMarkdown(const TrackingTable& table);

}  // namespace rfb::tables
