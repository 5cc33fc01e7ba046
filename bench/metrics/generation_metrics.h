// Text-to-motion generation metrics on evaluator embeddings (REFERENCES.md §7: the protocol of
// Guo et al. 2022 as MLD and MDM use it). Pure functions on Eigen matrices: no files, no torch.
//
// Conventions
//   * An embedding set is an Embeddings matrix with one sample per ROW (N x D, D = 512 for the
//     T2M evaluator). Text and motion sets passed together are matched row by row: row i of
//     `text` describes row i of `motion`.
//   * Every random choice comes from the std::mt19937_64 passed in (or seeded from `seed`),
//     through UniformIndex / Shuffle below, whose draws are fixed by this file (no
//     std::uniform_int_distribution or std::shuffle, whose algorithms differ between standard
//     libraries): the same inputs and seed give the same numbers everywhere.
//   * Sets too small for a metric's sampling plan, and non-finite values, are rejected with
//     std::invalid_argument, whose message names the metric, the set and the sizes.
//
// Metrics
//   R-Precision top-k, MM-Dist: shuffle the pairs, cut them into batches of 32 (the last partial
//     batch is dropped, as the reference data loader does), per batch the 32 x 32 Euclidean
//     distance matrix text x motion; a text scores a top-k hit when its own motion is among the k
//     nearest motions of the batch, ranked by a stable sort (the reference's argsort with the
//     index as tie-break: a motion at exactly the match's distance that comes earlier in the
//     shuffled batch ranks ahead of it, so 32 identical motions score top-1 = 1/32 on average,
//     never 1). R-Precision = hits /
//     pairs used; MM-Dist = mean distance of the matched pairs (the trace of the distance
//     matrices over the pairs used).
//   FID: Fréchet distance between Gaussian fits (mean, covariance with N-1) of two sets,
//     |mu1 - mu2|^2 + tr(S1 + S2 - 2 (S1 S2)^(1/2)). No randomness.
//   Diversity: mean L2 distance between paired samples of two independent draws of 300
//     indices, each without replacement (the two draws may share indices; needs N > 300).
//   MultiModality: for 100 texts with 30 generations each, mean L2 distance over 10 pairs per
//     text: two independent draws of 10 of the text's 30 samples, each without replacement;
//     more groups than 100 -> 100 chosen at random.
//   Replications: a metric is repeated (20 times) with independent seeds and reported as
//     mean ± 1.96·std/sqrt(n), std over the n values with divisor n (numpy's np.std, as the
//     reference scripts compute it).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

namespace rfb::metrics {

using Embeddings = Eigen::MatrixXd;  // N samples x D dims, one sample per row

// --- Reproducible random draws -------------------------------------------------------------

// A uniform integer in [0, n) by rejection on raw 64-bit draws (n >= 1).
std::uint64_t UniformIndex(std::mt19937_64& rng, std::uint64_t n);
// Fisher-Yates with UniformIndex: i from the back, swap with UniformIndex(i + 1).
void Shuffle(std::vector<int>& values, std::mt19937_64& rng);
// A random permutation of 0..n-1.
std::vector<int> RandomPermutation(int n, std::mt19937_64& rng);
// The seed of replication `replication` derived from `seed` (SplitMix64 of both), so that
// replications are independent streams and replication r does not depend on how many ran before.
std::uint64_t ReplicationSeed(std::uint64_t seed, int replication);

// --- R-Precision and MM-Dist ----------------------------------------------------------------

struct RPrecisionOptions {
  int batch_size = 32;
  int top_k = 3;  // report top-1 .. top-k
};

struct RPrecisionResult {
  std::vector<double> top_k;  // top_k[k-1] = R-Precision top-k, k = 1..options.top_k
  double mm_dist = 0.0;       // mean Euclidean distance of matched text-motion pairs
  int pairs_used = 0;         // batches x batch_size (the rest of the shuffle is dropped)
};

// `text` and `motion`: N x D, matched by row; N >= batch_size, 1 <= top_k <= batch_size.
RPrecisionResult RPrecisionAndMMDist(const Embeddings& text, const Embeddings& motion, std::mt19937_64& rng,
                                     const RPrecisionOptions& options = {});

// Euclidean distances between every row of `a` and every row of `b` (a.rows() x b.rows()).
Eigen::MatrixXd EuclideanDistanceMatrix(const Embeddings& a, const Embeddings& b);

// --- FID --------------------------------------------------------------------------------------

struct GaussianFit {
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;  // divisor N-1
};
// Needs N >= 2 rows.
GaussianFit FitGaussian(const Embeddings& samples);

// The Fréchet distance between two Gaussians (equal dimensions). tr (S1 S2)^(1/2) is computed
// as the sum of square roots of the eigenvalues of a symmetric matrix with the same spectrum as
// S1 S2 (see the .cpp), so it is real by construction; the result is clamped at 0 (the true
// value is never negative; round-off can make it -1e-13).
double FrechetDistance(const GaussianFit& a, const GaussianFit& b);
// FID between two embedding sets (each N >= 2 rows, same D).
double Fid(const Embeddings& a, const Embeddings& b);

// --- Diversity and MultiModality ----------------------------------------------------------------

struct DiversityOptions {
  int pairs = 300;  // needs N > pairs
};
double Diversity(const Embeddings& motion, std::mt19937_64& rng, const DiversityOptions& options = {});

struct MultiModalityOptions {
  int texts = 100;             // groups used (chosen at random when more are given)
  int samples_per_text = 30;   // every group must have exactly this many rows
  int pairs_per_text = 10;     // needs samples_per_text > pairs_per_text
};
// `groups[t]`: the embeddings of the generations for text t (samples_per_text x D).
double MultiModality(const std::vector<Embeddings>& groups, std::mt19937_64& rng,
                     const MultiModalityOptions& options = {});

// --- Replications and the 95% confidence interval ------------------------------------------------

struct MeanCI {
  double mean = 0.0;
  double ci95 = 0.0;  // half-width: 1.96 * std / sqrt(n), std with divisor n
};
// Needs at least one value.
MeanCI MeanWithCI(const std::vector<double>& values);

// Runs `metric` `replications` times, replication r with a fresh std::mt19937_64 seeded by
// ReplicationSeed(seed, r), and summarises each of the values it returns (all calls must return
// the same number of values). One value per metric, e.g. {top1, top2, top3, mm_dist}.
std::vector<MeanCI> Replicate(int replications, std::uint64_t seed,
                              const std::function<std::vector<double>(std::mt19937_64& rng)>& metric);
constexpr int kDefaultReplications = 20;

}  // namespace rfb::metrics
