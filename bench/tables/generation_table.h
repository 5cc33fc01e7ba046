// The generation-metrics table (the column layout of the paper's Table 1, "MG with/without
// PP-Opt"): one row per method with R-Precision top-1/2/3, FID, MM-Dist, Diversity and
// MultiModality (each mean ± 95% CI over the replications) beside the physics artifact metrics
// Penetrate, Float, Skate (bench/metrics/physics_artifacts.h; "--" for a row without them, as the
// paper's Ground-Truth row). The paper prints Top1 Top2 Top3 FID Div | Penetrate Float Skate;
// MM-Dist and MultiModality are the other two columns of the same protocol (as MLD's tables
// print them) and sit next to their neighbours: Top1 Top2 Top3 FID MM-Dist Div MModality |
// Penetrate Float Skate.
//
// Use (e.g. `rfb eval gen`):
//   rfb::tables::GenerationEmbeddings e;   // from the frozen evaluator
//   e.text = ...;        // N x 512, caption i
//   e.generated = ...;   // N x 512, the motion generated for caption i (or the real motion i
//                        //          for the Ground-Truth row)
//   e.real = ...;        // M x 512, real motions: the FID reference
//   e.multimodality = ...;  // optional: 100 groups of 30 generations for one caption each
//   rfb::tables::GenerationTableRow row;
//   row.method = "MLD";
//   row.metrics = rfb::tables::EvaluateGeneration(e);  // 20 replications, seed 0
//   row.physics = rfb::metrics::PoolArtifacts(clips);  // optional
//   table.rows.push_back(row);
//   WriteFileAtomically(json_path, rfb::tables::GenerationTableJsonText(table));
//   WriteFileAtomically(md_path, rfb::tables::GenerationTableMarkdown(table));
//
// Sizes: R-Precision needs N >= 32 (pairs beyond a multiple of 32 are dropped per shuffle),
// FID N, M >= 2 (a full-rank covariance wants more than 512), Diversity N >= 600 (300 disjoint
// pairs), MultiModality 100 groups of exactly 30; a smaller set gives std::invalid_argument
// naming the metric (shrink the options for small sets).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bench/metrics/generation_metrics.h"
#include "bench/metrics/physics_artifacts.h"

namespace rfb::tables {

struct GenerationEmbeddings {
  metrics::Embeddings text;       // N x D, row i = caption i
  metrics::Embeddings generated;  // N x D, row i = the motion for caption i
  metrics::Embeddings real;       // M x D, real motions (the FID reference)
  std::vector<metrics::Embeddings> multimodality;  // empty = no MultiModality
};

struct GenerationMetricOptions {
  int replications = metrics::kDefaultReplications;  // 20
  std::uint64_t seed = 0;
  metrics::RPrecisionOptions r_precision;      // batches of 32, top-3
  metrics::DiversityOptions diversity;         // 300 pairs
  metrics::MultiModalityOptions multimodality; // 100 texts x 30, 10 pairs
};

struct GenerationMetrics {
  metrics::MeanCI top1, top2, top3;  // R-Precision
  metrics::MeanCI fid;
  metrics::MeanCI mm_dist;
  metrics::MeanCI diversity;
  std::optional<metrics::MeanCI> multimodality;  // absent without multimodality groups
  int replications = 0;
  int samples = 0;  // N, text-motion pairs
};

// All generation metrics over one set of embeddings, replicated `options.replications` times.
// Replication r draws from std::mt19937_64(ReplicationSeed(seed, r)) in this order: the
// R-Precision shuffle, the Diversity sets, the MultiModality choices. FID has no randomness: with
// one fixed set of embeddings it is computed once and its CI is 0 (use the overload below to
// vary the generated motions per replication, as the reference protocol does).
GenerationMetrics EvaluateGeneration(const GenerationEmbeddings& embeddings, const GenerationMetricOptions& options = {});

// The same with fresh embeddings per replication: `embeddings_for(r)` is called once for each
// r = 0..replications-1, in order (e.g. motions generated again with seed r); FID is computed
// every replication.
GenerationMetrics EvaluateGeneration(const std::function<GenerationEmbeddings(int replication)>& embeddings_for,
                                     const GenerationMetricOptions& options = {});

// --- The table -------------------------------------------------------------------------------

struct GenerationTableRow {
  std::string method;  // "Ground-Truth", "MLD", "MLD&PP-Opt", ...
  GenerationMetrics metrics;
  std::optional<metrics::PhysicsArtifacts> physics;  // mm, Skate in mm per frame; absent = "--"
};

struct GenerationTable {
  std::string title;  // e.g. "Generation metrics on <dataset> test split"
  std::vector<GenerationTableRow> rows;
  std::string note;   // a caveat on the whole table (e.g. scored with --allow-overlap); "" = none
};

// A Markdown table (GitHub pipe syntax) headed by "### <title>" when the title is set, one row
// per method, each value "mean ± ci" with 3 decimals (as the paper prints them), then a line with
// the replications and the physics units, and "Note: <note>" when the note is set.
std::string GenerationTableMarkdown(const GenerationTable& table);

// JSON: {"table": "generation", "title": ..., "columns": [...], "rows": [{"method": ...,
// "replications": 20, "samples": N, "r_precision": {"top1": {"mean": m, "ci95": c}, "top2": ...,
// "top3": ...}, "fid": {...}, "mm_dist": {...}, "diversity": {...}, "multimodality": {...} | null,
// "physics": {"penetrate_mm": ..., "float_mm": ..., "skate_mm_per_frame": ...} | null}]}, and
// "note": "..." when the note is set (read back as "" when absent).
// Doubles are written so that they read back exactly.
nlohmann::json GenerationTableJson(const GenerationTable& table);
std::string GenerationTableJsonText(const GenerationTable& table);  // dump(2) and a newline
// Reads what GenerationTableJson writes; throws std::invalid_argument naming the missing or
// mistyped field.
GenerationTable GenerationTableFromJson(const nlohmann::json& json);
GenerationTable GenerationTableFromJsonText(const std::string& text);

}  // namespace rfb::tables
