// The generation table: the replicated metrics over embeddings, the Markdown layout and the JSON
// round trip.
#include "bench/tables/generation_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rfb::tables {
namespace {

using metrics::Embeddings;
using metrics::MeanCI;

Embeddings Uniform(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Embeddings m(n, d);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return m;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = line.find('|');
  while (start != std::string::npos) {
    const std::size_t end = line.find('|', start + 1);
    if (end == std::string::npos) break;
    std::string cell = line.substr(start + 1, end - start - 1);
    cells.push_back(cell.substr(1, cell.size() - 2));  // one space each side
    start = end;
  }
  return cells;
}

// The same embeddings for every replication.
std::function<GenerationDraw(int)> Fixed(const GenerationDraw& d) {
  return [d](int) { return d; };
}

TEST(GenerationTableEvaluate, MatchedSetsGiveKnownValues) {
  // Text = generated = reference: R-Precision 1, MM-Dist 0, FID 0, all with CI 0. Rows 3 e_i:
  // Diversity 3 sqrt 2 (300 - s) / 300, s self-pairs of the two independent draws (a few).
  GenerationDraw d;
  d.generated = 3.0 * Eigen::MatrixXd::Identity(640, 640);
  d.text = d.generated;
  for (int t = 0; t < 100; ++t) d.multimodality.push_back(2.0 * Eigen::MatrixXd::Identity(30, 30));
  const GenerationMetrics m = EvaluateGeneration(Fixed(d), d.generated);
  EXPECT_EQ(m.protocol.replications, 20);
  EXPECT_EQ(m.protocol.samples, 640);
  EXPECT_EQ(m.protocol.r_precision_pairs, 640);
  EXPECT_EQ(m.protocol.fid_reference_samples, 640);
  EXPECT_EQ(m.protocol.diversity_pairs, 300);
  EXPECT_EQ(m.protocol.multimodality_texts, 100);
  for (const MeanCI& top : {m.top1, m.top2, m.top3}) {
    EXPECT_EQ(top.mean, 1.0);
    EXPECT_EQ(top.ci95, 0.0);
  }
  EXPECT_EQ(m.mm_dist.mean, 0.0);
  EXPECT_NEAR(m.fid.mean, 0.0, 1e-9);
  EXPECT_EQ(m.fid.ci95, 0.0);
  EXPECT_LE(m.diversity.mean, 3.0 * std::sqrt(2.0));
  EXPECT_GT(m.diversity.mean, 3.0 * std::sqrt(2.0) * 0.98);
  ASSERT_TRUE(m.multimodality.has_value());
  EXPECT_GT(m.multimodality->mean, 2.0 * std::sqrt(2.0) * 0.9);
  // Nothing is redrawn: the protocol says so (FID without spread).
  const std::vector<std::string> shortfalls = ProtocolShortfalls(m.protocol);
  ASSERT_EQ(shortfalls.size(), 1u);
  EXPECT_NE(shortfalls[0].find("nothing redrawn"), std::string::npos) << shortfalls[0];
}

TEST(GenerationTableEvaluate, UnrelatedSetsScoreChanceWithinTheirInterval) {
  // Text and motion unrelated: R-Precision top-k ~ k/32 per replication (1280 pairs: sd of top-1
  // 0.0049); the mean of 20 replications of the same pairs differs from k/32 by the pairs'
  // own luck, sd <= 0.0049, and the CI reflects the reshuffles.
  GenerationDraw d;
  d.text = Uniform(1280, 16, 1);
  d.generated = Uniform(1280, 16, 2);
  const GenerationMetrics m = EvaluateGeneration(Fixed(d), Uniform(1280, 16, 3));
  const MeanCI tops[3] = {m.top1, m.top2, m.top3};
  for (int k = 1; k <= 3; ++k) {
    const double p = k / 32.0;
    EXPECT_NEAR(tops[k - 1].mean, p, 4.0 * std::sqrt(p * (1 - p) / 1280)) << "top-" << k;
    EXPECT_GT(tops[k - 1].ci95, 0.0);
  }
  EXPECT_FALSE(m.multimodality.has_value());
  // Two samples of the same distribution (uniform, variance s2 = 1/12, kurtosis 1.8) give the
  // estimator's bias: mean term 2 d s2 / N = 0.0021, covariance term (s2 / 4) |E1 - E2|_F^2 with
  // E the relative covariance errors, 2 (0.8 d + d (d - 1)) / N in expectation: 0.0082.
  EXPECT_NEAR(m.fid.mean, 0.0103, 0.003);
  // Uniform [0,1]^16: E|x - y|^2 = 16/6; Diversity close to sqrt(16/6) = 1.63.
  EXPECT_NEAR(m.diversity.mean, std::sqrt(16.0 / 6.0), 0.05);
}

TEST(GenerationTableEvaluate, SameSeedSameNumbersOtherSeedOtherNumbers) {
  GenerationDraw d;
  d.text = Uniform(640, 8, 4);
  d.generated = Uniform(640, 8, 5);
  const Embeddings reference = Uniform(700, 8, 6);
  GenerationMetricOptions options;
  const GenerationMetrics a = EvaluateGeneration(Fixed(d), reference, options), b = EvaluateGeneration(Fixed(d), reference, options);
  EXPECT_EQ(a.top1.mean, b.top1.mean);
  EXPECT_EQ(a.diversity.mean, b.diversity.mean);
  EXPECT_EQ(a.diversity.ci95, b.diversity.ci95);
  options.seed = 1;
  const GenerationMetrics c = EvaluateGeneration(Fixed(d), reference, options);
  EXPECT_NE(a.diversity.mean, c.diversity.mean);
  EXPECT_EQ(a.fid.mean, c.fid.mean);  // the same embeddings: FID has no randomness of its own
}

TEST(GenerationTableEvaluate, RedrawnGenerationsGiveFidARealSpread) {
  // Generated motions drawn afresh per replication: FID differs between replications, so its CI
  // is positive, and equals the mean ± CI of the per-replication FIDs against the one reference.
  std::vector<int> calls;
  std::vector<double> fids;
  const Embeddings reference = Uniform(640, 4, 7);
  auto draw = [&](int r) {
    calls.push_back(r);
    GenerationDraw d;
    d.text = Uniform(640, 4, 100 + static_cast<std::uint64_t>(r));
    d.generated = Uniform(640, 4, 200 + static_cast<std::uint64_t>(r)) * (1.0 + 0.05 * r);
    fids.push_back(metrics::Fid(d.generated, reference));
    return d;
  };
  GenerationMetricOptions options;
  options.replications = 5;
  options.redrawn = "generations";
  const GenerationMetrics m = EvaluateGeneration(draw, reference, options);
  EXPECT_EQ(calls, (std::vector<int>{0, 1, 2, 3, 4}));
  const MeanCI expected = metrics::MeanWithCI(fids);
  EXPECT_NEAR(m.fid.mean, expected.mean, 1e-12 * expected.mean);
  EXPECT_NEAR(m.fid.ci95, expected.ci95, 1e-9 * expected.ci95);
  EXPECT_GT(m.fid.ci95, 0.0);
  EXPECT_EQ(m.protocol.replications, 5);
  EXPECT_EQ(m.protocol.redrawn, "generations");
}

TEST(GenerationTableEvaluate, TooSmallSetsNameTheMetricAndShrunkOptionsAreRecorded) {
  GenerationDraw d;
  d.text = Uniform(300, 4, 1);
  d.generated = Uniform(300, 4, 2);
  const Embeddings reference = Uniform(300, 4, 3);
  try {
    EvaluateGeneration(Fixed(d), reference);
    FAIL() << "300 samples cannot give two draws of 300 Diversity pairs without replacement";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("Diversity"), std::string::npos) << error.what();
  }
  GenerationMetricOptions small;
  small.diversity.pairs = 100;
  small.redrawn = "crops";
  const GenerationMetrics m = EvaluateGeneration(Fixed(d), reference, small);
  EXPECT_EQ(m.protocol.diversity_pairs, 100);
  EXPECT_EQ(m.protocol.r_precision_pairs, 288);  // 9 whole batches of 32
  const std::vector<std::string> shortfalls = ProtocolShortfalls(m.protocol);
  ASSERT_EQ(shortfalls.size(), 1u);
  EXPECT_EQ(shortfalls[0], "Diversity over 100 pairs (protocol: 300)");
}

GenerationTable ExampleTable() {
  GenerationTable table;
  table.title = "Generation metrics (synthetic corpus, test split)";
  GenerationTableRow gt;
  gt.method = "Ground-Truth";
  gt.metrics.top1 = {0.552, 0.0031};
  gt.metrics.top2 = {0.733, 0.0024};
  gt.metrics.top3 = {0.782, 0.002};
  gt.metrics.fid = {0.008, 0.0004};
  gt.metrics.mm_dist = {2.9744, 0.0081};
  gt.metrics.diversity = {9.553, 0.0712};
  gt.metrics.protocol = {20, "captions, crops", 4384, 32, 4384, 4384, 300, 0, 0, 0};
  GenerationTableRow mld = gt;
  mld.method = "MLD&PP-Opt";
  mld.metrics.top1 = {0.531, 0.0029};
  mld.metrics.fid = {0.4624999, 0.012};
  mld.metrics.multimodality = MeanCI{2.413, 0.079};
  mld.metrics.protocol = {20, "generations (draw r mod 5), crops", 4384, 32, 4384, 4384, 150, 100, 30, 10, 5};
  table.notes = {"Scored with --allow-overlap: 12 of the 4384 test clips are training clips of the evaluator."};
  mld.physics = metrics::PhysicsArtifacts{0.0, 0.713, 0.0614};
  table.rows = {gt, mld};
  return table;
}

TEST(GenerationTableMarkdown, LayoutFollowsTheTable1Columns) {
  const std::vector<std::string> lines = Lines(GenerationTableMarkdown(ExampleTable()));
  ASSERT_GE(lines.size(), 7u);
  EXPECT_EQ(lines[0], "### Generation metrics (synthetic corpus, test split)");
  EXPECT_EQ(lines[1], "");
  EXPECT_EQ(lines[2],
            "| Method | R-Precision Top1 ↑ | Top2 ↑ | Top3 ↑ | FID ↓ | MM-Dist ↓ | Div → | MModality ↑ | "
            "Penetrate (mm) ↓ | Float (mm) ↓ | Skate (mm/frame) ↓ |");
  EXPECT_EQ(lines[3], "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
  const std::vector<std::string> gt = Cells(lines[4]);
  const std::vector<std::string> mld = Cells(lines[5]);
  ASSERT_EQ(gt.size(), 11u);
  ASSERT_EQ(mld.size(), 11u);
  EXPECT_EQ(gt[0], "Ground-Truth");  // on the reference protocol: no mark
  EXPECT_EQ(gt[1], "0.552 ± 0.003");
  EXPECT_EQ(gt[5], "2.974 ± 0.008");
  EXPECT_EQ(gt[6], "9.553 ± 0.071");
  EXPECT_EQ(gt[7], "--");  // no MultiModality
  EXPECT_EQ(gt[8], "--");  // no physics: as the paper's Ground-Truth row
  EXPECT_EQ(gt[10], "--");
  EXPECT_EQ(mld[0], "MLD&PP-Opt †");  // below the reference protocol: 150 Diversity pairs
  EXPECT_EQ(mld[4], "0.462 ± 0.012");
  EXPECT_EQ(mld[7], "2.413 ± 0.079");
  EXPECT_EQ(mld[8], "0.000");
  EXPECT_EQ(mld[9], "0.713");
  EXPECT_EQ(mld[10], "0.061");
  const std::string text = GenerationTableMarkdown(ExampleTable());
  // The Ground-Truth row has no MultiModality (as the paper's): "--", not a shortfall.
  EXPECT_NE(text.find("- Ground-Truth: 20 replications redrawing captions, crops; R-Precision over 4384 of 4384 pairs (batches of 32); "
                      "FID 4384 vs 4384 reference motions; Diversity 300 pairs.\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("Diversity 150 pairs; 5 generations per caption; MultiModality 100 texts x 30 generations, 10 pairs. † Below "
                      "the reference protocol: 5 generations per caption for 20 replications: replication r scores draw r mod 5 "
                      "(protocol: generated afresh every replication); Diversity over 150 pairs (protocol: 300)."),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("\nNote: Scored with --allow-overlap: 12 of the 4384"), std::string::npos) << text;
}

TEST(GenerationTableJson, RoundTripKeepsEveryNumberExactly) {
  GenerationTable table = ExampleTable();
  // Awkward doubles: full 17-digit mantissas, tiny and huge magnitudes.
  std::mt19937_64 rng(3);
  auto awkward = [&] { return std::ldexp(static_cast<double>(rng() >> 11) * 0x1.0p-53, static_cast<int>(rng() % 80) - 40); };
  for (auto& row : table.rows) {
    for (MeanCI* v : {&row.metrics.top1, &row.metrics.top2, &row.metrics.top3, &row.metrics.fid, &row.metrics.mm_dist,
                      &row.metrics.diversity})
      *v = {awkward(), awkward()};
  }
  table.rows[1].physics = metrics::PhysicsArtifacts{awkward(), awkward(), 1.0 / 3.0};
  const std::string text = GenerationTableJsonText(table);
  const GenerationTable back = GenerationTableFromJsonText(text);
  ASSERT_EQ(back.rows.size(), table.rows.size());
  EXPECT_EQ(back.title, table.title);
  EXPECT_EQ(back.notes, table.notes);
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const GenerationTableRow &a = table.rows[i], &b = back.rows[i];
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.metrics.protocol.replications, b.metrics.protocol.replications);
    EXPECT_EQ(a.metrics.protocol.redrawn, b.metrics.protocol.redrawn);
    EXPECT_EQ(a.metrics.protocol.samples, b.metrics.protocol.samples);
    EXPECT_EQ(a.metrics.protocol.r_precision_pairs, b.metrics.protocol.r_precision_pairs);
    EXPECT_EQ(a.metrics.protocol.diversity_pairs, b.metrics.protocol.diversity_pairs);
    EXPECT_EQ(a.metrics.protocol.multimodality_samples, b.metrics.protocol.multimodality_samples);
    EXPECT_EQ(a.metrics.protocol.generation_draws, b.metrics.protocol.generation_draws);
    EXPECT_EQ(a.metrics.top1.mean, b.metrics.top1.mean);
    EXPECT_EQ(a.metrics.top1.ci95, b.metrics.top1.ci95);
    EXPECT_EQ(a.metrics.top2.mean, b.metrics.top2.mean);
    EXPECT_EQ(a.metrics.top3.ci95, b.metrics.top3.ci95);
    EXPECT_EQ(a.metrics.fid.mean, b.metrics.fid.mean);
    EXPECT_EQ(a.metrics.fid.ci95, b.metrics.fid.ci95);
    EXPECT_EQ(a.metrics.mm_dist.mean, b.metrics.mm_dist.mean);
    EXPECT_EQ(a.metrics.diversity.ci95, b.metrics.diversity.ci95);
    EXPECT_EQ(a.metrics.multimodality.has_value(), b.metrics.multimodality.has_value());
    if (a.metrics.multimodality) {
      EXPECT_EQ(a.metrics.multimodality->mean, b.metrics.multimodality->mean);
    }
    ASSERT_EQ(a.physics.has_value(), b.physics.has_value());
    if (a.physics) {
      EXPECT_EQ(a.physics->penetrate_mm, b.physics->penetrate_mm);
      EXPECT_EQ(a.physics->float_mm, b.physics->float_mm);
      EXPECT_EQ(a.physics->skate_mm, b.physics->skate_mm);
    }
  }
  // A second trip gives the same text.
  EXPECT_EQ(GenerationTableJsonText(back), text);
}

TEST(GenerationTableJson, LayoutAndErrors) {
  const nlohmann::json j = GenerationTableJson(ExampleTable());
  EXPECT_EQ(j["table"], "generation");
  EXPECT_EQ(j["columns"].size(), 11u);
  EXPECT_TRUE(j["rows"][0]["physics"].is_null());
  EXPECT_TRUE(j["rows"][0]["multimodality"].is_null());
  EXPECT_EQ(j["rows"][1]["physics"]["float_mm"], 0.713);
  EXPECT_EQ(j["rows"][1]["r_precision"]["top1"]["mean"], 0.531);
  EXPECT_EQ(j["rows"][1]["protocol"]["diversity_pairs"], 150);
  EXPECT_EQ(j["rows"][1]["protocol"]["generation_draws"], 5);
  EXPECT_EQ(j["rows"][1]["protocol"]["shortfalls"][1], "Diversity over 150 pairs (protocol: 300)");
  // A table written before the draws were recorded reads as a row of real motions (0 draws).
  nlohmann::json older = j;
  older["rows"][1]["protocol"].erase("generation_draws");
  EXPECT_EQ(GenerationTableFromJson(older).rows[1].metrics.protocol.generation_draws, 0);

  nlohmann::json broken = j;
  broken["rows"][1]["r_precision"].erase("top2");
  try {
    GenerationTableFromJson(broken);
    FAIL() << "a missing field must be an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rows[1].r_precision lacks \"top2\""), std::string::npos) << e.what();
  }
  broken = j;
  broken["rows"][0]["fid"]["mean"] = "small";
  EXPECT_THROW(GenerationTableFromJson(broken), std::invalid_argument);
  EXPECT_THROW(GenerationTableFromJsonText("{not json"), std::invalid_argument);
}

}  // namespace
}  // namespace rfb::tables
