#include "bench/tables/tracking_table.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sim/env/toml_reader.h"
#include "sim/util/error.h"

namespace rfb::tables {
namespace {

namespace fs = std::filesystem;

// Two-sided 95% quantiles of Student's t for 1..30 degrees of freedom; 1.96 beyond.
double StudentT975(int dof) {
  static const double t[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
                             2.120,  2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  return dof >= 1 && dof <= 30 ? t[dof - 1] : 1.96;
}

double Number(const nlohmann::json& j, const char* pointer, const std::string& path) {
  const nlohmann::json::json_pointer p(pointer);
  if (!j.contains(p) || !j.at(p).is_number()) throw InputError(path + ": field " + pointer + " missing (expected an rfb track eval eval.json)");
  return j.at(p).get<double>();
}

struct Column {
  const char* label;
  double TrackingEvalNumbers::*field;
  const char* format;
};
const Column kColumns[] = {{"Succ ↑", &TrackingEvalNumbers::success, "%.3f"},
                           {"E_mpjpe (rad) ↓", &TrackingEvalNumbers::e_mpjpe_rad, "%.4f"},
                           {"E_mpkpe (m) ↓", &TrackingEvalNumbers::e_mpkpe_m, "%.4f"},
                           {"Penetrate (mm) ↓", &TrackingEvalNumbers::penetrate_mm, "%.2f"},
                           {"Float (mm) ↓", &TrackingEvalNumbers::float_mm, "%.2f"},
                           {"Skate (mm/step) ↓", &TrackingEvalNumbers::skate_mm, "%.2f"}};

MeanInterval Of(const std::vector<TrackingEvalNumbers>& seeds, double TrackingEvalNumbers::*field) {
  std::vector<double> v;
  for (const TrackingEvalNumbers& s : seeds) v.push_back(s.*field);
  return StudentInterval(v);
}

}  // namespace

TrackingEvalNumbers LoadTrackingEval(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the evaluation");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not JSON (" + e.what() + ")");
  }
  TrackingEvalNumbers n;
  n.success = Number(j, "/summary/success_rate", path);
  n.e_mpjpe_rad = Number(j, "/summary/all/e_mpjpe_rad", path);
  n.e_mpkpe_m = Number(j, "/summary/all/e_mpkpe_m", path);
  n.penetrate_mm = Number(j, "/feet/penetrate_mm", path);
  n.float_mm = Number(j, "/feet/float_mm", path);
  n.skate_mm = Number(j, "/feet/skate_mm_per_step", path);
  n.clips = static_cast<int>(Number(j, "/summary/episodes", path));
  return n;
}

MeanInterval StudentInterval(const std::vector<double>& values) {
  MeanInterval m;
  m.n = static_cast<int>(values.size());
  if (values.empty()) return m;
  for (double v : values) m.mean += v / m.n;
  if (m.n < 2) return m;
  double ss = 0.0;
  for (double v : values) ss += (v - m.mean) * (v - m.mean);
  m.half_width = StudentT975(m.n - 1) * std::sqrt(ss / (m.n - 1)) / std::sqrt(static_cast<double>(m.n));
  return m;
}

TrackingTable LoadTrackingTableSpec(const std::string& path) {
  const toml::table root = sim::ParseTomlFile(path);
  TrackingTable table;
  sim::TomlTableReader top(root, path, "");
  top.String("title", &table.title);
  const toml::node* rows = top.Get("row");
  if (!rows || !rows->is_array_of_tables()) throw InputError(path + ": key 'row': expected [[row]] tables with name and bullet/mujoco lists");
  const fs::path base = fs::path(path).parent_path();
  const toml::array& array = *rows->as_array();
  for (size_t i = 0; i < array.size(); ++i) {
    const toml::table& t = *array.get(i)->as_table();
    sim::TomlTableReader r(t, path, "row[" + std::to_string(i) + "]");
    TrackingTableRow row;
    if (!r.String("name", &row.name)) throw InputError(r.WhereOf(t, "name") + ": expected the row's name");
    for (const char* engine : {"bullet", "mujoco"}) {
      std::vector<std::string> files;
      if (!r.Strings(engine, &files)) continue;
      for (const std::string& f : files) {
        const std::string file = fs::path(f).is_absolute() ? f : (base / f).lexically_normal().string();
        row.engines[engine].push_back(LoadTrackingEval(file));
        table.sources.push_back(file);
      }
    }
    if (row.engines.empty()) throw InputError(r.WhereOf(t, "name") + ": row '" + row.name + "' lists no bullet or mujoco evaluations");
    r.RejectUnknown({"name", "bullet", "mujoco"});
    table.rows.push_back(std::move(row));
  }
  top.RejectUnknown({"title", "row"});
  return table;
}

std::string TrackingTableJson(const TrackingTable& table) {
  nlohmann::json j;
  j["title"] = table.title;
  j["interval"] = "mean over training seeds ± 95% Student-t half-width";
  nlohmann::json rows = nlohmann::json::array();
  for (const TrackingTableRow& row : table.rows) {
    nlohmann::json r = {{"name", row.name}};
    for (const auto& [engine, seeds] : row.engines) {
      nlohmann::json e = {{"seeds", seeds.size()}, {"clips", seeds.empty() ? 0 : seeds.front().clips}};
      for (const Column& c : kColumns) {
        const MeanInterval m = Of(seeds, c.field);
        e[c.label] = {{"mean", m.mean}, {"ci95", m.half_width}};
      }
      r[engine] = e;
    }
    rows.push_back(r);
  }
  j["rows"] = rows;
  j["sources"] = table.sources;
  return j.dump(2) + "\n";
}

std::string TrackingTableMarkdown(const TrackingTable& table) {
  std::string md = "# " + table.title + "\n\n";
  char cell[96];
  for (const char* engine : {"bullet", "mujoco"}) {
    bool any = false;
    for (const TrackingTableRow& row : table.rows) any = any || row.engines.count(engine);
    if (!any) continue;
    md += std::string("## ") + (std::string(engine) == "bullet" ? "Bullet" : "MuJoCo (sim-to-sim)") + "\n\n| tracker | seeds |";
    for (const Column& c : kColumns) md += std::string(" ") + c.label + " |";
    md += "\n|---|---|";
    for (size_t k = 0; k < std::size(kColumns); ++k) md += "---|";
    md += "\n";
    for (const TrackingTableRow& row : table.rows) {
      const auto it = row.engines.find(engine);
      if (it == row.engines.end()) continue;
      md += "| " + row.name + " | " + std::to_string(it->second.size()) + " |";
      for (const Column& c : kColumns) {
        const MeanInterval m = Of(it->second, c.field);
        std::string format = std::string(" ") + c.format + (m.n > 1 ? " ± " + std::string(c.format) : std::string(" ±--")) + " |";
        std::snprintf(cell, sizeof(cell), format.c_str(), m.mean, m.half_width);
        md += cell;
      }
      md += "\n";
    }
    md += "\n";
  }
  md += "Each value: the mean over training seeds of one evaluation per seed (every test clip once from its first frame, "
        "`rfb track eval`) ± the 95% Student-t half-width of that mean. Succ: PHC rule; E_mpjpe: per-joint mean; E_mpkpe: "
        "14 key bodies, re-anchored; feet: a point per foot (sole sites' centre at the lowest site's height), Skate per 20 ms step.\n";
  return md;
}

}  // namespace rfb::tables
