#include "bench/metrics/generation_metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "sim/util/random.h"

namespace rfb::metrics {
namespace {

[[noreturn]] void Invalid(const std::string& what) { throw std::invalid_argument(what); }

std::string Shape(const Embeddings& m) { return std::to_string(m.rows()) + " x " + std::to_string(m.cols()); }

// NaN distances would compare false and be counted silently: reject them up front.
void RequireFinite(const Embeddings& m, const std::string& what) {
  if (!m.allFinite()) Invalid(what + ": non-finite embedding values (" + Shape(m) + ")");
}

// tr (S1 S2)^(1/2) without the square root of a non-symmetric matrix. For any factor F with
// S1 = F F^T, F^T S2 F = F^{-1} (S1 S2) F is similar to S1 S2 (when F is invertible; by
// continuity otherwise), symmetric and positive semi-definite, so the eigenvalues of S1 S2 are
// its real, non-negative eigenvalues and the trace of the square root is the sum of their
// square roots. F is the Cholesky factor when S1 is positive definite (cheap, and only the
// eigenvalues of the symmetric form are needed), else S1^(1/2) from S1's eigendecomposition
// with round-off negatives clamped (a rank-deficient covariance, e.g. fewer samples than
// dimensions). Returns NaN when an eigensolver fails.
//
// Why not unsupported/MatrixFunctions' sqrt of S1 S2 (scipy's sqrtm route): it takes a complex
// Schur decomposition of a non-symmetric matrix, tens of times slower at 512 dimensions (4.2 s
// against 0.09 s for the same pair of covariances here, agreeing to 1e-13 relative), and
// produces the small imaginary parts that the reference code then has to drop.
double TraceSqrtProduct(const Eigen::MatrixXd& s1, const Eigen::MatrixXd& s2) {
  Eigen::MatrixXd symmetric_form;
  Eigen::LLT<Eigen::MatrixXd> llt(s1);
  if (llt.info() == Eigen::Success) {
    const Eigen::MatrixXd s2_l = s2 * llt.matrixL();
    symmetric_form = llt.matrixU() * s2_l;  // L^T S2 L
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> s1_eigen(s1);
    if (s1_eigen.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
    const Eigen::VectorXd roots = s1_eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const Eigen::MatrixXd sqrt_s1 = s1_eigen.eigenvectors() * roots.asDiagonal() * s1_eigen.eigenvectors().transpose();
    symmetric_form = sqrt_s1 * s2 * sqrt_s1;
  }
  // Exactly symmetric before the solver, which reads one triangle only.
  symmetric_form = 0.5 * (symmetric_form + symmetric_form.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(symmetric_form, Eigen::EigenvaluesOnly);
  if (eigen.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
}

// `count` distinct indices of 0..n-1 drawn without replacement (the first `count` of a
// shuffle). Needs count <= n.
std::vector<int> DrawWithoutReplacement(int n, int count, std::mt19937_64& rng) {
  std::vector<int> order = RandomPermutation(n, rng);
  order.resize(static_cast<std::size_t>(count));
  return order;
}

double MeanPairDistance(const Embeddings& set, const std::vector<int>& first, const std::vector<int>& second) {
  double sum = 0.0;
  for (std::size_t i = 0; i < first.size(); ++i) sum += (set.row(first[i]) - set.row(second[i])).norm();
  return sum / static_cast<double>(first.size());
}

}  // namespace

std::uint64_t UniformIndex(std::mt19937_64& rng, std::uint64_t n) {
  if (n == 0) Invalid("UniformIndex: n must be at least 1");
  // Reject the lowest 2^64 mod n raw values so that every residue is equally likely.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t x = rng();
    if (x >= threshold) return x % n;
  }
}

void Shuffle(std::vector<int>& values, std::mt19937_64& rng) {
  for (std::size_t i = values.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(UniformIndex(rng, i));
    std::swap(values[i - 1], values[j]);
  }
}

std::vector<int> RandomPermutation(int n, std::mt19937_64& rng) {
  if (n < 0) Invalid("RandomPermutation: negative size " + std::to_string(n));
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  Shuffle(order, rng);
  return order;
}

std::uint64_t ReplicationSeed(std::uint64_t seed, int replication) {
  return SplitMix64(SplitMix64(seed) ^ static_cast<std::uint64_t>(replication));
}

Eigen::MatrixXd EuclideanDistanceMatrix(const Embeddings& a, const Embeddings& b) {
  if (a.cols() != b.cols())
    Invalid("EuclideanDistanceMatrix: dimensions differ (" + Shape(a) + " vs " + Shape(b) + ")");
  // Row differences directly rather than |a|^2 + |b|^2 - 2ab, which loses the small distances
  // (a matched pair of equal embeddings would come out at ~1e-7 instead of 0).
  // Samples as contiguous columns (a row of a column-major matrix is strided).
  const Eigen::MatrixXd at = a.transpose(), bt = b.transpose();
  Eigen::MatrixXd d(a.rows(), b.rows());
  for (Eigen::Index j = 0; j < b.rows(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i) d(i, j) = (at.col(i) - bt.col(j)).norm();
  return d;
}

RPrecisionResult RPrecisionAndMMDist(const Embeddings& text, const Embeddings& motion, std::mt19937_64& rng,
                                     const RPrecisionOptions& options) {
  const int batch = options.batch_size;
  if (batch < 1) Invalid("R-Precision: batch_size must be at least 1, got " + std::to_string(batch));
  if (options.top_k < 1 || options.top_k > batch)
    Invalid("R-Precision: top_k must be in 1.." + std::to_string(batch) + ", got " + std::to_string(options.top_k));
  if (text.rows() != motion.rows() || text.cols() != motion.cols())
    Invalid("R-Precision: text embeddings (" + Shape(text) + ") and motion embeddings (" + Shape(motion) +
            ") must be matched row by row with the same dimension");
  if (text.rows() < batch)
    Invalid("R-Precision: needs at least one batch of " + std::to_string(batch) + " text-motion pairs, got " +
            std::to_string(text.rows()));

  RequireFinite(text, "R-Precision: text embeddings");
  RequireFinite(motion, "R-Precision: motion embeddings");
  const std::vector<int> order = RandomPermutation(static_cast<int>(text.rows()), rng);
  const int batches = static_cast<int>(text.rows()) / batch;
  std::vector<long long> hits(static_cast<std::size_t>(options.top_k), 0);
  double matched_sum = 0.0;
  Embeddings batch_text(batch, text.cols()), batch_motion(batch, motion.cols());
  for (int b = 0; b < batches; ++b) {
    for (int i = 0; i < batch; ++i) {
      batch_text.row(i) = text.row(order[b * batch + i]);
      batch_motion.row(i) = motion.row(order[b * batch + i]);
    }
    const Eigen::MatrixXd d = EuclideanDistanceMatrix(batch_text, batch_motion);
    for (int i = 0; i < batch; ++i) {
      const double matched = d(i, i);
      matched_sum += matched;
      // The match's rank in a stable sort of the row: motions strictly nearer, and motions at
      // exactly the same distance that come earlier in the (shuffled) batch. A tie is no hit in
      // the match's favour, so a set of identical motions ranks at chance.
      int ahead = 0;
      for (int j = 0; j < batch; ++j) ahead += (j != i && (d(i, j) < matched || (d(i, j) == matched && j < i))) ? 1 : 0;
      for (int k = ahead; k < options.top_k; ++k) ++hits[static_cast<std::size_t>(k)];
    }
  }
  RPrecisionResult result;
  result.pairs_used = batches * batch;
  for (long long h : hits) result.top_k.push_back(static_cast<double>(h) / result.pairs_used);
  result.mm_dist = matched_sum / result.pairs_used;
  return result;
}

GaussianFit FitGaussian(const Embeddings& samples) {
  if (samples.rows() < 2) Invalid("FID: a Gaussian fit needs at least 2 samples, got " + std::to_string(samples.rows()));
  RequireFinite(samples, "FID");
  GaussianFit fit;
  fit.mean = samples.colwise().mean().transpose();
  const Eigen::MatrixXd centred = samples.rowwise() - fit.mean.transpose();
  // One triangle by a rank update (half the work of centred^T centred), then mirrored.
  fit.covariance = Eigen::MatrixXd::Zero(samples.cols(), samples.cols());
  fit.covariance.selfadjointView<Eigen::Lower>().rankUpdate(centred.transpose(), 1.0 / (samples.rows() - 1.0));
  fit.covariance = fit.covariance.selfadjointView<Eigen::Lower>();
  return fit;
}

double FrechetDistance(const GaussianFit& a, const GaussianFit& b) {
  const Eigen::Index dim = a.mean.size();
  if (b.mean.size() != dim || a.covariance.rows() != dim || a.covariance.cols() != dim ||
      b.covariance.rows() != dim || b.covariance.cols() != dim)
    Invalid("FID: Gaussian fits of different dimensions (" + std::to_string(a.mean.size()) + " vs " +
            std::to_string(b.mean.size()) + ") or covariances of the wrong shape");
  const double mean_term = (a.mean - b.mean).squaredNorm();
  double trace_sqrt = TraceSqrtProduct(a.covariance, b.covariance);
  double trace_sum = a.covariance.trace() + b.covariance.trace();
  if (!std::isfinite(trace_sqrt)) {
    // The reference's remedy when sqrtm fails: offset both covariances by 1e-6 I.
    const Eigen::MatrixXd offset = 1e-6 * Eigen::MatrixXd::Identity(dim, dim);
    trace_sqrt = TraceSqrtProduct(a.covariance + offset, b.covariance + offset);
    trace_sum += 2e-6 * static_cast<double>(dim);
    if (!std::isfinite(trace_sqrt))
      throw std::runtime_error("FID: the eigensolver failed on the covariances even with a 1e-6 I offset "
                               "(non-finite embeddings?)");
  }
  return std::max(0.0, mean_term + trace_sum - 2.0 * trace_sqrt);
}

double Fid(const Embeddings& a, const Embeddings& b) {
  if (a.cols() != b.cols()) Invalid("FID: embedding sets of different dimensions (" + Shape(a) + " vs " + Shape(b) + ")");
  return FrechetDistance(FitGaussian(a), FitGaussian(b));
}

double Diversity(const Embeddings& motion, std::mt19937_64& rng, const DiversityOptions& options) {
  if (options.pairs < 1) Invalid("Diversity: pairs must be at least 1, got " + std::to_string(options.pairs));
  if (motion.rows() <= options.pairs)
    Invalid("Diversity: two draws of " + std::to_string(options.pairs) + " need more than " + std::to_string(options.pairs) +
            " motion embeddings, got " + std::to_string(motion.rows()));
  RequireFinite(motion, "Diversity");
  const int n = static_cast<int>(motion.rows());
  const std::vector<int> first = DrawWithoutReplacement(n, options.pairs, rng);
  const std::vector<int> second = DrawWithoutReplacement(n, options.pairs, rng);
  return MeanPairDistance(motion, first, second);
}

double MultiModality(const std::vector<Embeddings>& groups, std::mt19937_64& rng, const MultiModalityOptions& options) {
  if (options.texts < 1 || options.pairs_per_text < 1)
    Invalid("MultiModality: texts and pairs_per_text must be at least 1");
  if (options.samples_per_text <= options.pairs_per_text)
    Invalid("MultiModality: two draws of " + std::to_string(options.pairs_per_text) + " per text need more than " +
            std::to_string(options.pairs_per_text) + " samples per text, samples_per_text is " +
            std::to_string(options.samples_per_text));
  if (static_cast<int>(groups.size()) < options.texts)
    Invalid("MultiModality: needs " + std::to_string(options.texts) + " texts with " +
            std::to_string(options.samples_per_text) + " generations each, got " + std::to_string(groups.size()) +
            " texts");
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].rows() != options.samples_per_text || groups[g].cols() != groups[0].cols())
      Invalid("MultiModality: text " + std::to_string(g) + " has " + Shape(groups[g]) + " embeddings, expected " +
              std::to_string(options.samples_per_text) + " x " + std::to_string(groups[0].cols()));
    RequireFinite(groups[g], "MultiModality: text " + std::to_string(g));
  }
  std::vector<int> chosen = RandomPermutation(static_cast<int>(groups.size()), rng);
  chosen.resize(static_cast<std::size_t>(options.texts));
  double sum = 0.0;
  for (int g : chosen) {
    const std::vector<int> first = DrawWithoutReplacement(options.samples_per_text, options.pairs_per_text, rng);
    const std::vector<int> second = DrawWithoutReplacement(options.samples_per_text, options.pairs_per_text, rng);
    sum += MeanPairDistance(groups[static_cast<std::size_t>(g)], first, second);
  }
  return sum / options.texts;
}

MeanCI MeanWithCI(const std::vector<double>& values) {
  if (values.empty()) Invalid("MeanWithCI: no values");
  const double n = static_cast<double>(values.size());
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double squares = 0.0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, 1.96 * std::sqrt(squares / n) / std::sqrt(n)};
}

std::vector<MeanCI> Replicate(int replications, std::uint64_t seed,
                              const std::function<std::vector<double>(std::mt19937_64& rng)>& metric) {
  if (replications < 1) Invalid("Replicate: replications must be at least 1, got " + std::to_string(replications));
  std::vector<std::vector<double>> per_value;  // per_value[v][r]
  for (int r = 0; r < replications; ++r) {
    std::mt19937_64 rng(ReplicationSeed(seed, r));
    const std::vector<double> values = metric(rng);
    if (r == 0) per_value.resize(values.size());
    if (values.size() != per_value.size())
      Invalid("Replicate: replication " + std::to_string(r) + " returned " + std::to_string(values.size()) +
              " values, the first returned " + std::to_string(per_value.size()));
    for (std::size_t v = 0; v < values.size(); ++v) per_value[v].push_back(values[v]);
  }
  std::vector<MeanCI> summary;
  for (const auto& values : per_value) summary.push_back(MeanWithCI(values));
  return summary;
}

}  // namespace rfb::metrics
