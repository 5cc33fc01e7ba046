// The generation-metrics table (the column layout of the paper's Table 1, "MG with/without
// PP-Opt"): one row per method with R-Precision top-1/2/3, FID, MM-Dist, Diversity and
// MultiModality (each mean ± 95% CI over the replications) beside the physics artifact metrics
// Penetrate, Float, Skate (bench/metrics/physics_artifacts.h; "--" for a row without them, as the
// paper's Ground-Truth row). The paper prints Top1 Top2 Top3 FID Div | Penetrate Float Skate;
// MM-Dist and MultiModality are the other two columns of the same protocol (as MLD's tables
// print them) and sit next to their neighbours: Top1 Top2 Top3 FID MM-Dist Div MModality |
// Penetrate Float Skate.
//
// Use (the harness of bench/tables/torch/generation_harness.h does this for `rfb eval gen`):
//   auto draw = [&](int replication) {     // what replication r scores, redrawn per replication
//     rfb::tables::GenerationDraw d;
//     d.text = ...;        // N x 512, caption i
//     d.generated = ...;   // N x 512, the motion generated for caption i (or a fresh crop of the
//                          //          real motion i for the Ground-Truth row)
//     d.multimodality = ...;  // optional: 100 groups of 30 generations for one caption each
//     return d;
//   };
//   rfb::tables::GenerationMetricOptions options;  // 20 replications, seed 0
//   options.redrawn = "captions, crops";           // recorded in the protocol
//   rfb::tables::GenerationTableRow row;
//   row.method = "MLD";
//   row.metrics = rfb::tables::EvaluateGeneration(draw, reference, options);  // reference: M x 512
//   row.physics = rfb::metrics::PoolArtifacts(clips);  // optional
//   table.rows.push_back(row);
//   WriteFileAtomically(json_path, rfb::tables::GenerationTableJsonText(table));
//   WriteFileAtomically(md_path, rfb::tables::GenerationTableMarkdown(table));
//
// The FID reference is ONE fixed set for every row of a table: the real test-split motions,
// cropped once (REFERENCES.md §7); the Ground-Truth row is the test split re-cropped and
// re-shuffled against it, so its FID is the sampling floor.
//
// Sizes: R-Precision needs N >= 32 (pairs beyond a multiple of 32 are dropped per shuffle),
// FID N, M >= 2 (a full-rank covariance wants more than 512), Diversity N > 300 (two draws of
// 300), MultiModality 100 groups of exactly 30; a smaller set gives std::invalid_argument
// naming the metric (shrink the options for small sets: the protocol record then says so).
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

// What one replication scores.
struct GenerationDraw {
  metrics::Embeddings text;       // N x D, row i = caption i
  metrics::Embeddings generated;  // N x D, row i = the motion for caption i
  std::vector<metrics::Embeddings> multimodality;  // empty = no MultiModality
};

struct GenerationMetricOptions {
  int replications = metrics::kDefaultReplications;  // 20
  std::uint64_t seed = 0;
  metrics::RPrecisionOptions r_precision;      // batches of 32, top-3
  metrics::DiversityOptions diversity;         // 300 pairs
  metrics::MultiModalityOptions multimodality; // 100 texts x 30, 10 pairs
  // What the draw function redraws each replication, besides the metrics' own shuffles and
  // draws (e.g. "captions, crops"; "" = nothing: the same embeddings every replication, so FID
  // has no spread). Recorded in the protocol.
  std::string redrawn;
  // A method's row: how many generations of each caption there are to draw from (replication r
  // scores draw r mod this); 0 for a row of real motions. Recorded in the protocol.
  int generation_draws = 0;
};

// The protocol that actually ran, recorded beside the numbers.
struct GenerationProtocol {
  int replications = 0;
  std::string redrawn;             // as GenerationMetricOptions::redrawn
  int samples = 0;                 // text-motion pairs per replication (the generated set of FID)
  int r_precision_batch = 0;       // batch size
  int r_precision_pairs = 0;       // pairs scored per replication (whole batches only)
  int fid_reference_samples = 0;   // rows of the fixed FID reference
  int diversity_pairs = 0;
  int multimodality_texts = 0;     // 0 = MultiModality not measured
  int multimodality_samples = 0;   // generations per text
  int multimodality_pairs = 0;     // pairs per text
  int generation_draws = 0;        // as GenerationMetricOptions::generation_draws
};
// Where `protocol` falls short of the reference protocol (20 replications that redraw something,
// a method's generations drawn afresh for every replication, batches of 32, 300 Diversity pairs,
// MultiModality, when measured, over 100 texts x 30 generations with 10 pairs), one phrase each, e.g. "Diversity over 150 pairs (protocol: 300)";
// empty = none.
std::vector<std::string> ProtocolShortfalls(const GenerationProtocol& protocol);

struct GenerationMetrics {
  metrics::MeanCI top1, top2, top3;  // R-Precision
  metrics::MeanCI fid;
  metrics::MeanCI mm_dist;
  metrics::MeanCI diversity;
  std::optional<metrics::MeanCI> multimodality;  // absent without multimodality groups
  GenerationProtocol protocol;
};

// All generation metrics, replicated `options.replications` times: replication r calls
// `draw(r)` (r = 0, 1, ... in order), then draws from std::mt19937_64(ReplicationSeed(seed, r))
// in this order: the R-Precision shuffle, the Diversity sets, the MultiModality choices. FID is
// each replication's generated motions against `fid_reference` (M x D, fitted once).
GenerationMetrics EvaluateGeneration(const std::function<GenerationDraw(int replication)>& draw,
                                     const metrics::Embeddings& fid_reference, const GenerationMetricOptions& options = {});

// --- The table -------------------------------------------------------------------------------

struct GenerationTableRow {
  std::string method;  // "Ground-Truth", "MLD", "MLD&PP-Opt", ...
  GenerationMetrics metrics;
  std::optional<metrics::PhysicsArtifacts> physics;  // mm, Skate in mm per frame; absent = "--"
};

struct GenerationTable {
  std::string title;  // e.g. "Generation metrics on <dataset> test split"
  std::vector<GenerationTableRow> rows;
  std::vector<std::string> notes;  // printed under the table (e.g. a scored set the evaluator trained on)
};

// A Markdown table (GitHub pipe syntax) headed by "### <title>" when the title is set, one row
// per method, each value "mean ± ci" with 3 decimals (as the paper prints them), then the
// protocol of each row (a row short of the reference protocol is marked † in its method cell and
// its shortfalls are listed), the units and each note as "Note: <note>".
std::string GenerationTableMarkdown(const GenerationTable& table);

// JSON: {"table": "generation", "title": ..., "columns": [...], "notes": [...], "rows": [{"method": ...,
// "protocol": {"replications": 20, "redrawn": ..., "samples": N, "r_precision_batch": 32,
// "r_precision_pairs": ..., "fid_reference_samples": M, "diversity_pairs": 300,
// "multimodality_texts": 100, "multimodality_samples": 30, "multimodality_pairs": 10,
// "generation_draws": 20 (0 for real motions; read as 0 when absent), "shortfalls": [...]}, "r_precision": {"top1": {"mean": m, "ci95": c}, "top2": ...,
// "top3": ...}, "fid": {...}, "mm_dist": {...}, "diversity": {...}, "multimodality": {...} | null,
// "physics": {"penetrate_mm": ..., "float_mm": ..., "skate_mm_per_frame": ...} | null}]}.
// Doubles are written so that they read back exactly.
nlohmann::json GenerationTableJson(const GenerationTable& table);
std::string GenerationTableJsonText(const GenerationTable& table);  // dump(2) and a newline
// Reads what GenerationTableJson writes; throws std::invalid_argument naming the missing or
// mistyped field.
GenerationTable GenerationTableFromJson(const nlohmann::json& json);
GenerationTable GenerationTableFromJsonText(const std::string& text);

}  // namespace rfb::tables
