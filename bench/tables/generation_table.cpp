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

// One replication's values.
std::vector<double> Replication(const GenerationDraw& d, const metrics::GaussianFit& reference, const GenerationMetricOptions& options,
                                std::mt19937_64& rng, int* pairs_used) {
  const metrics::RPrecisionResult r = metrics::RPrecisionAndMMDist(d.text, d.generated, rng, options.r_precision);
  *pairs_used = r.pairs_used;
  std::vector<double> values(kValues, 0.0);
  values[kTop1] = r.top_k[0];
  values[kTop2] = r.top_k[1];
  values[kTop3] = r.top_k[2];
  values[kMmDist] = r.mm_dist;
  values[kFid] = metrics::FrechetDistance(metrics::FitGaussian(d.generated), reference);
  values[kDiversity] = metrics::Diversity(d.generated, rng, options.diversity);
  if (!d.multimodality.empty()) values[kMultiModality] = metrics::MultiModality(d.multimodality, rng, options.multimodality);
  return values;
}

}  // namespace

std::vector<std::string> ProtocolShortfalls(const GenerationProtocol& p) {
  const metrics::MultiModalityOptions mm;  // the reference's 100 x 30, 10 pairs
  std::vector<std::string> out;
  if (p.replications < metrics::kDefaultReplications)
    out.push_back(fmt::format("{} replications (protocol: {})", p.replications, metrics::kDefaultReplications));
  if (p.redrawn.empty()) out.push_back("nothing redrawn between replications (FID has no spread)");
  if (p.generation_draws > 0 && p.generation_draws < p.replications)
    out.push_back(fmt::format("{} generation{} per caption for {} replications: replication r scores draw r mod {} (protocol: generated "
                              "afresh every replication)",
                              p.generation_draws, p.generation_draws == 1 ? "" : "s", p.replications, p.generation_draws));
  if (p.r_precision_batch != metrics::RPrecisionOptions{}.batch_size)
    out.push_back(fmt::format("R-Precision in batches of {} (protocol: 32)", p.r_precision_batch));
  if (p.diversity_pairs < metrics::DiversityOptions{}.pairs)
    out.push_back(fmt::format("Diversity over {} pairs (protocol: {})", p.diversity_pairs, metrics::DiversityOptions{}.pairs));
  // Not measured (no repeated generations, e.g. the Ground-Truth row) shows as "--" in its cell.
  if (p.multimodality_texts > 0 && (p.multimodality_texts < mm.texts || p.multimodality_samples < mm.samples_per_text || p.multimodality_pairs < mm.pairs_per_text)) {
    out.push_back(fmt::format("MultiModality over {} texts x {} generations, {} pairs (protocol: {} x {}, {})", p.multimodality_texts,
                              p.multimodality_samples, p.multimodality_pairs, mm.texts, mm.samples_per_text, mm.pairs_per_text));
  }
  return out;
}

GenerationMetrics EvaluateGeneration(const std::function<GenerationDraw(int replication)>& draw, const metrics::Embeddings& fid_reference,
                                     const GenerationMetricOptions& options) {
  CheckOptions(options);
  const metrics::GaussianFit reference = metrics::FitGaussian(fid_reference);
  GenerationProtocol protocol;
  protocol.replications = options.replications;
  protocol.redrawn = options.redrawn;
  protocol.r_precision_batch = options.r_precision.batch_size;
  protocol.fid_reference_samples = static_cast<int>(fid_reference.rows());
  protocol.diversity_pairs = options.diversity.pairs;
  protocol.generation_draws = options.generation_draws;
  int replication = 0;
  bool multimodality = false;
  const std::vector<MeanCI> s = metrics::Replicate(options.replications, options.seed, [&](std::mt19937_64& rng) {
    const GenerationDraw d = draw(replication);
    if (replication == 0) {
      protocol.samples = static_cast<int>(d.text.rows());
      multimodality = !d.multimodality.empty();
    } else if (multimodality != !d.multimodality.empty()) {
      throw std::invalid_argument("EvaluateGeneration: replication " + std::to_string(replication) +
                                  (multimodality ? " lacks" : " adds") + " the multimodality groups of replication 0");
    } else if (protocol.samples != d.text.rows()) {
      throw std::invalid_argument("EvaluateGeneration: replication " + std::to_string(replication) + " draws " +
                                  std::to_string(d.text.rows()) + " pairs, replication 0 drew " + std::to_string(protocol.samples));
    }
    ++replication;
    return Replication(d, reference, options, rng, &protocol.r_precision_pairs);
  });
  if (multimodality) {
    protocol.multimodality_texts = options.multimodality.texts;
    protocol.multimodality_samples = options.multimodality.samples_per_text;
    protocol.multimodality_pairs = options.multimodality.pairs_per_text;
  }
  GenerationMetrics m;
  m.top1 = s[kTop1];
  m.top2 = s[kTop2];
  m.top3 = s[kTop3];
  m.fid = s[kFid];
  m.mm_dist = s[kMmDist];
  m.diversity = s[kDiversity];
  if (multimodality) m.multimodality = s[kMultiModality];
  m.protocol = protocol;
  return m;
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
  std::string protocols;
  for (const auto& row : table.rows) {
    const GenerationMetrics& m = row.metrics;
    const GenerationProtocol& p = m.protocol;
    const std::vector<std::string> shortfalls = ProtocolShortfalls(p);
    out += PipeRow({row.method + (shortfalls.empty() ? "" : " †"), Cell(m.top1), Cell(m.top2), Cell(m.top3), Cell(m.fid), Cell(m.mm_dist),
                    Cell(m.diversity), Cell(m.multimodality), Cell(row.physics, &metrics::PhysicsArtifacts::penetrate_mm),
                    Cell(row.physics, &metrics::PhysicsArtifacts::float_mm),
                    Cell(row.physics, &metrics::PhysicsArtifacts::skate_mm)});
    protocols += fmt::format("- {}: {} replications redrawing {}; R-Precision over {} of {} pairs (batches of {}); FID {} vs {} reference motions; "
                             "Diversity {} pairs",
                             row.method, p.replications, p.redrawn.empty() ? "nothing" : p.redrawn, p.r_precision_pairs, p.samples,
                             p.r_precision_batch, p.samples, p.fid_reference_samples, p.diversity_pairs);
    if (p.generation_draws > 0) protocols += fmt::format("; {} generation{} per caption", p.generation_draws, p.generation_draws == 1 ? "" : "s");
    if (p.multimodality_texts > 0)
      protocols += fmt::format("; MultiModality {} texts x {} generations, {} pairs", p.multimodality_texts, p.multimodality_samples,
                               p.multimodality_pairs);
    if (!shortfalls.empty()) {
      protocols += ". † Below the reference protocol: ";
      for (std::size_t i = 0; i < shortfalls.size(); ++i) protocols += (i ? "; " : "") + shortfalls[i];
    }
    protocols += ".\n";
  }
  out += "\nmean ± 1.96·std/√n over n replications; Penetrate and Float: mean over frames, mm; Skate: foot sliding in contact, mm per "
         "frame; -- = not measured. Protocol per row:\n\n" +
         protocols;
  for (const std::string& note : table.notes) out += "\nNote: " + note + "\n";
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
    const GenerationProtocol& p = m.protocol;
    json r = {{"method", row.method},
              {"protocol",
               {{"replications", p.replications},
                {"redrawn", p.redrawn},
                {"samples", p.samples},
                {"r_precision_batch", p.r_precision_batch},
                {"r_precision_pairs", p.r_precision_pairs},
                {"fid_reference_samples", p.fid_reference_samples},
                {"diversity_pairs", p.diversity_pairs},
                {"multimodality_texts", p.multimodality_texts},
                {"multimodality_samples", p.multimodality_samples},
                {"multimodality_pairs", p.multimodality_pairs},
                {"generation_draws", p.generation_draws},
                {"shortfalls", ProtocolShortfalls(p)}}},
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
  return {{"table", "generation"}, {"title", table.title}, {"columns", ColumnNames()}, {"notes", table.notes}, {"rows", std::move(rows)}};
}

std::string GenerationTableJsonText(const GenerationTable& table) { return GenerationTableJson(table).dump(2) + "\n"; }

GenerationTable GenerationTableFromJson(const nlohmann::json& j) {
  const json& kind = Field(j, "table", "top level");
  if (kind != "generation") throw std::invalid_argument("generation table JSON: \"table\" is not \"generation\"");
  GenerationTable table;
  const json& title = Field(j, "title", "top level");
  if (!title.is_string()) throw std::invalid_argument("generation table JSON: title is not a string");
  table.title = title.get<std::string>();
  const json& notes = Field(j, "notes", "top level");
  if (!notes.is_array()) throw std::invalid_argument("generation table JSON: notes is not an array");
  for (const json& note : notes) {
    if (!note.is_string()) throw std::invalid_argument("generation table JSON: a note is not a string");
    table.notes.push_back(note.get<std::string>());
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
    const json& protocol = Field(r, "protocol", where);
    const std::string in_protocol = where + ".protocol";
    GenerationProtocol& p = m.protocol;
    p.replications = static_cast<int>(Number(protocol, "replications", in_protocol));
    const json& redrawn = Field(protocol, "redrawn", in_protocol);
    if (!redrawn.is_string()) throw std::invalid_argument("generation table JSON: " + in_protocol + ".redrawn is not a string");
    p.redrawn = redrawn.get<std::string>();
    p.samples = static_cast<int>(Number(protocol, "samples", in_protocol));
    p.r_precision_batch = static_cast<int>(Number(protocol, "r_precision_batch", in_protocol));
    p.r_precision_pairs = static_cast<int>(Number(protocol, "r_precision_pairs", in_protocol));
    p.fid_reference_samples = static_cast<int>(Number(protocol, "fid_reference_samples", in_protocol));
    p.diversity_pairs = static_cast<int>(Number(protocol, "diversity_pairs", in_protocol));
    p.multimodality_texts = static_cast<int>(Number(protocol, "multimodality_texts", in_protocol));
    p.multimodality_samples = static_cast<int>(Number(protocol, "multimodality_samples", in_protocol));
    p.multimodality_pairs = static_cast<int>(Number(protocol, "multimodality_pairs", in_protocol));
    if (protocol.contains("generation_draws")) p.generation_draws = static_cast<int>(Number(protocol, "generation_draws", in_protocol));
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
