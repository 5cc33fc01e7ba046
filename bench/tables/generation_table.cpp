#include "bench/tables/generation_table.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace rfb::tables {
namespace {

using metrics::MeanCI;

// The values one replication contributes, in this order.
enum Value { kTop1, kTop2, kTop3, kFid, kMmDist, kDiversity, kMultiModality, kValues };

void CheckOptions(const GenerationMetricOptions& options) {
  if (options.replications < 1)
    throw std::invalid_argument("EvaluateGeneration: replications must be at least 1, got " +
                                std::to_string(options.replications));
  if (options.r_precision.top_k < 3)
    throw std::invalid_argument("EvaluateGeneration: the table needs R-Precision up to top-3, top_k is " +
                                std::to_string(options.r_precision.top_k));
}

// One replication's values; `fid` is used when given (fixed embeddings), else computed.
std::vector<double> Replication(const GenerationEmbeddings& e, const GenerationMetricOptions& options,
                                std::optional<double> fid, std::mt19937_64& rng) {
  const metrics::RPrecisionResult r = metrics::RPrecisionAndMMDist(e.text, e.generated, rng, options.r_precision);
  std::vector<double> values(kValues, 0.0);
  values[kTop1] = r.top_k[0];
  values[kTop2] = r.top_k[1];
  values[kTop3] = r.top_k[2];
  values[kMmDist] = r.mm_dist;
  values[kFid] = fid ? *fid : metrics::Fid(e.generated, e.real);
  values[kDiversity] = metrics::Diversity(e.generated, rng, options.diversity);
  if (!e.multimodality.empty()) values[kMultiModality] = metrics::MultiModality(e.multimodality, rng, options.multimodality);
  return values;
}

GenerationMetrics Summarise(const std::vector<MeanCI>& s, bool multimodality, int replications, int samples) {
  GenerationMetrics m;
  m.top1 = s[kTop1];
  m.top2 = s[kTop2];
  m.top3 = s[kTop3];
  m.fid = s[kFid];
  m.mm_dist = s[kMmDist];
  m.diversity = s[kDiversity];
  if (multimodality) m.multimodality = s[kMultiModality];
  m.replications = replications;
  m.samples = samples;
  return m;
}

}  // namespace

GenerationMetrics EvaluateGeneration(const GenerationEmbeddings& embeddings, const GenerationMetricOptions& options) {
  CheckOptions(options);
  const double fid = metrics::Fid(embeddings.generated, embeddings.real);
  const std::vector<MeanCI> summary = metrics::Replicate(
      options.replications, options.seed, [&](std::mt19937_64& rng) { return Replication(embeddings, options, fid, rng); });
  return Summarise(summary, !embeddings.multimodality.empty(), options.replications,
                   static_cast<int>(embeddings.text.rows()));
}

GenerationMetrics EvaluateGeneration(const std::function<GenerationEmbeddings(int replication)>& embeddings_for,
                                     const GenerationMetricOptions& options) {
  CheckOptions(options);
  int replication = 0;
  int samples = -1;
  bool multimodality = false;
  const std::vector<MeanCI> summary = metrics::Replicate(options.replications, options.seed, [&](std::mt19937_64& rng) {
    const GenerationEmbeddings e = embeddings_for(replication);
    if (replication == 0) {
      samples = static_cast<int>(e.text.rows());
      multimodality = !e.multimodality.empty();
    } else if (multimodality != !e.multimodality.empty()) {
      throw std::invalid_argument("EvaluateGeneration: replication " + std::to_string(replication) +
                                  (multimodality ? " lacks" : " adds") + " the multimodality groups of replication 0");
    }
    ++replication;
    return Replication(e, options, std::nullopt, rng);
  });
  return Summarise(summary, multimodality, options.replications, samples);
}

// --- Markdown --------------------------------------------------------------------------------

namespace {

std::string Cell(const MeanCI& v) { return fmt::format("{:.3f} ± {:.3f}", v.mean, v.ci95); }
std::string Cell(const std::optional<MeanCI>& v) { return v ? Cell(*v) : "--"; }
std::string Cell(const std::optional<metrics::PhysicsArtifacts>& p, double metrics::PhysicsArtifacts::*field) {
  return p ? fmt::format("{:.3f}", (*p).*field) : "--";
}

const std::vector<std::string>& ColumnNames() {
  static const std::vector<std::string> names = {
      "Method", "R-Precision Top1 ↑", "Top2 ↑", "Top3 ↑", "FID ↓", "MM-Dist ↓", "Div →", "MModality ↑",
      "Penetrate (mm) ↓", "Float (mm) ↓", "Skate (mm/frame) ↓"};
  return names;
}

std::string PipeRow(const std::vector<std::string>& cells) {
  std::string line = "|";
  for (const auto& c : cells) line += " " + c + " |";
  return line + "\n";
}

}  // namespace

std::string GenerationTableMarkdown(const GenerationTable& table) {
  std::string out;
  if (!table.title.empty()) out += "### " + table.title + "\n\n";
  out += PipeRow(ColumnNames());
  std::vector<std::string> rule = {"---"};
  for (std::size_t c = 1; c < ColumnNames().size(); ++c) rule.push_back("---:");
  out += PipeRow(rule);
  std::string replications;
  for (const auto& row : table.rows) {
    const GenerationMetrics& m = row.metrics;
    out += PipeRow({row.method, Cell(m.top1), Cell(m.top2), Cell(m.top3), Cell(m.fid), Cell(m.mm_dist), Cell(m.diversity),
                    Cell(m.multimodality), Cell(row.physics, &metrics::PhysicsArtifacts::penetrate_mm),
                    Cell(row.physics, &metrics::PhysicsArtifacts::float_mm),
                    Cell(row.physics, &metrics::PhysicsArtifacts::skate_mm)});
    replications += fmt::format("{}{} {}", replications.empty() ? "" : ", ", row.method, m.replications);
  }
  out += "\nmean ± 1.96·std/√n over n replications (" + replications +
         "); Penetrate and Float: mean over frames, mm; Skate: foot sliding in contact, mm per frame; "
         "-- = not measured.\n";
  if (!table.note.empty()) out += "\nNote: " + table.note + "\n";
  return out;
}

// --- JSON ------------------------------------------------------------------------------------

namespace {

using nlohmann::json;

json ToJson(const MeanCI& v) { return {{"mean", v.mean}, {"ci95", v.ci95}}; }

const json& Field(const json& object, const std::string& key, const std::string& where) {
  if (!object.is_object()) throw std::invalid_argument("generation table JSON: " + where + " is not an object");
  const auto it = object.find(key);
  if (it == object.end()) throw std::invalid_argument("generation table JSON: " + where + " lacks \"" + key + "\"");
  return *it;
}

double Number(const json& object, const std::string& key, const std::string& where) {
  const json& v = Field(object, key, where);
  if (!v.is_number()) throw std::invalid_argument("generation table JSON: " + where + "." + key + " is not a number");
  return v.get<double>();
}

MeanCI MeanCIFrom(const json& object, const std::string& key, const std::string& where) {
  const json& v = Field(object, key, where);
  const std::string inner = where + "." + key;
  return {Number(v, "mean", inner), Number(v, "ci95", inner)};
}

}  // namespace

nlohmann::json GenerationTableJson(const GenerationTable& table) {
  json rows = json::array();
  for (const auto& row : table.rows) {
    const GenerationMetrics& m = row.metrics;
    json r = {{"method", row.method},
              {"replications", m.replications},
              {"samples", m.samples},
              {"r_precision", {{"top1", ToJson(m.top1)}, {"top2", ToJson(m.top2)}, {"top3", ToJson(m.top3)}}},
              {"fid", ToJson(m.fid)},
              {"mm_dist", ToJson(m.mm_dist)},
              {"diversity", ToJson(m.diversity)},
              {"multimodality", m.multimodality ? ToJson(*m.multimodality) : json(nullptr)},
              {"physics", nullptr}};
    if (row.physics)
      r["physics"] = {{"penetrate_mm", row.physics->penetrate_mm},
                      {"float_mm", row.physics->float_mm},
                      {"skate_mm_per_frame", row.physics->skate_mm}};
    rows.push_back(std::move(r));
  }
  json out = {{"table", "generation"}, {"title", table.title}, {"columns", ColumnNames()}, {"rows", std::move(rows)}};
  if (!table.note.empty()) out["note"] = table.note;
  return out;
}

std::string GenerationTableJsonText(const GenerationTable& table) { return GenerationTableJson(table).dump(2) + "\n"; }

GenerationTable GenerationTableFromJson(const nlohmann::json& j) {
  const json& kind = Field(j, "table", "top level");
  if (kind != "generation") throw std::invalid_argument("generation table JSON: \"table\" is not \"generation\"");
  GenerationTable table;
  const json& title = Field(j, "title", "top level");
  if (!title.is_string()) throw std::invalid_argument("generation table JSON: title is not a string");
  table.title = title.get<std::string>();
  if (const auto note = j.find("note"); note != j.end()) {
    if (!note->is_string()) throw std::invalid_argument("generation table JSON: note is not a string");
    table.note = note->get<std::string>();
  }
  const json& rows = Field(j, "rows", "top level");
  if (!rows.is_array()) throw std::invalid_argument("generation table JSON: rows is not an array");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const json& r = rows[i];
    const std::string where = "rows[" + std::to_string(i) + "]";
    GenerationTableRow row;
    const json& method = Field(r, "method", where);
    if (!method.is_string()) throw std::invalid_argument("generation table JSON: " + where + ".method is not a string");
    row.method = method.get<std::string>();
    GenerationMetrics& m = row.metrics;
    m.replications = static_cast<int>(Number(r, "replications", where));
    m.samples = static_cast<int>(Number(r, "samples", where));
    const json& rp = Field(r, "r_precision", where);
    m.top1 = MeanCIFrom(rp, "top1", where + ".r_precision");
    m.top2 = MeanCIFrom(rp, "top2", where + ".r_precision");
    m.top3 = MeanCIFrom(rp, "top3", where + ".r_precision");
    m.fid = MeanCIFrom(r, "fid", where);
    m.mm_dist = MeanCIFrom(r, "mm_dist", where);
    m.diversity = MeanCIFrom(r, "diversity", where);
    if (!Field(r, "multimodality", where).is_null()) m.multimodality = MeanCIFrom(r, "multimodality", where);
    const json& physics = Field(r, "physics", where);
    if (!physics.is_null()) {
      const std::string inner = where + ".physics";
      row.physics = metrics::PhysicsArtifacts{Number(physics, "penetrate_mm", inner), Number(physics, "float_mm", inner),
                                              Number(physics, "skate_mm_per_frame", inner)};
    }
    table.rows.push_back(std::move(row));
  }
  return table;
}

GenerationTable GenerationTableFromJsonText(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(std::string("generation table JSON: ") + e.what());
  }
  return GenerationTableFromJson(j);
}

}  // namespace rfb::tables
