// Generation metrics (R-Precision, MM-Dist, FID, Diversity, MultiModality, the CI wrapper) on sets
// with known answers.
#include "bench/metrics/generation_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <complex>
#include <limits>
#include <map>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace rfb::metrics {
namespace {

// N x D standard normal samples (Box-Muller on the generator's raw draws, reproducible).
Embeddings Gaussian(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };
  Embeddings m(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) m(i, j) = std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * M_PI * uniform());
  return m;
}

// A random orthogonal matrix (Q of a Gaussian matrix).
Eigen::MatrixXd RandomRotation(int d, std::uint64_t seed) {
  return Eigen::HouseholderQR<Eigen::MatrixXd>(Gaussian(d, d, seed)).householderQ();
}

template <typename F>
std::string InvalidArgumentMessage(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

// --- Random draws --------------------------------------------------------------------------

TEST(GenerationMetricsRandom, UniformIndexFollowsTheFixedRejectionDraw) {
  // The first value of mt19937_64 seeded with the standard default is fixed by the C++ standard
  // (the 10000th is 9981545732273789042); UniformIndex(n) of a single accepted draw is x % n.
  std::mt19937_64 reference(5489u);
  const std::uint64_t first = reference();
  std::mt19937_64 rng(5489u);
  EXPECT_EQ(UniformIndex(rng, 1000), first % 1000);
  EXPECT_THROW(UniformIndex(rng, 0), std::invalid_argument);
}

TEST(GenerationMetricsRandom, PermutationIsAPermutationAndDependsOnlyOnTheSeed) {
  std::mt19937_64 a(42), b(42), c(43);
  const std::vector<int> pa = RandomPermutation(1000, a), pb = RandomPermutation(1000, b), pc = RandomPermutation(1000, c);
  EXPECT_EQ(pa, pb);
  EXPECT_NE(pa, pc);
  EXPECT_EQ(std::set<int>(pa.begin(), pa.end()).size(), 1000u);
  EXPECT_EQ(*std::min_element(pa.begin(), pa.end()), 0);
  EXPECT_EQ(*std::max_element(pa.begin(), pa.end()), 999);
}

TEST(GenerationMetricsRandom, ShuffleIsUniformOverThreeElements) {
  // 6 orders, 60000 shuffles: each about 10000 (sd ~ 91).
  std::mt19937_64 rng(7);
  std::map<std::vector<int>, int> counts;
  for (int i = 0; i < 60000; ++i) {
    std::vector<int> v = {0, 1, 2};
    Shuffle(v, rng);
    ++counts[v];
  }
  ASSERT_EQ(counts.size(), 6u);
  for (const auto& [order, count] : counts) EXPECT_NEAR(count, 10000, 500);
}

TEST(GenerationMetricsRandom, ReplicationSeedsDiffer) {
  std::set<std::uint64_t> seeds;
  for (int r = 0; r < 20; ++r) seeds.insert(ReplicationSeed(0, r));
  EXPECT_EQ(seeds.size(), 20u);
  EXPECT_NE(ReplicationSeed(0, 0), ReplicationSeed(1, 0));
}

// --- R-Precision and MM-Dist ------------------------------------------------------------------

TEST(GenerationMetricsRPrecision, PerfectlyMatchedEmbeddingsScoreOneAndZeroDistance) {
  const Embeddings text = Gaussian(100, 16, 1);
  std::mt19937_64 rng(0);
  const RPrecisionResult r = RPrecisionAndMMDist(text, text, rng);
  ASSERT_EQ(r.top_k.size(), 3u);
  EXPECT_EQ(r.top_k[0], 1.0);
  EXPECT_EQ(r.top_k[1], 1.0);
  EXPECT_EQ(r.top_k[2], 1.0);
  EXPECT_EQ(r.mm_dist, 0.0);
  EXPECT_EQ(r.pairs_used, 96);  // 3 batches of 32, 4 pairs dropped
}

TEST(GenerationMetricsRPrecision, RandomEmbeddingsScoreKOver32) {
  // Unrelated text and motion: a text's own motion is equally likely at each of the 32 ranks,
  // so top-k = k/32. 6400 pairs: sd of top-1 ~ sqrt(p(1-p)/6400) = 0.0022; tolerance 5 sd of top-k.
  const Embeddings text = Gaussian(6400, 32, 2), motion = Gaussian(6400, 32, 3);
  std::mt19937_64 rng(0);
  const RPrecisionResult r = RPrecisionAndMMDist(text, motion, rng);
  for (int k = 1; k <= 3; ++k) {
    const double p = k / 32.0;
    EXPECT_NEAR(r.top_k[k - 1], p, 5.0 * std::sqrt(p * (1 - p) / 6400)) << "top-" << k;
  }
  // Two independent standard normals in 32-d: E|x - y| = 2 Gamma(16.5)/Gamma(16) ~ sqrt(63.5).
  EXPECT_NEAR(r.mm_dist, 2.0 * std::exp(std::lgamma(16.5) - std::lgamma(16.0)), 0.05);
}

TEST(GenerationMetricsRPrecision, KnownRanksInOneBatch) {
  // 16 clusters 100 apart, two pairs in each, laid out in the plane of dims 16, 17 (u, v):
  //   text a = (0, 0), motion a = (2, 0); text b = (0, 1.1), motion b = (0, 1).
  // Text a has motion b nearer (1) than its own (2): rank 2; text b has its own nearest (0.1).
  // So top-1 = 0.5, top-2 = top-3 = 1 and MM-Dist = (2 + 0.1) / 2, whatever the shuffle.
  const int n = 32;
  Embeddings text = Embeddings::Zero(n, 18), motion = Embeddings::Zero(n, 18);
  for (int p = 0; p < 16; ++p) {
    const int a = 2 * p, b = 2 * p + 1;
    text(a, p) = text(b, p) = motion(a, p) = motion(b, p) = 100.0;
    motion(a, 16) = 2.0;
    text(b, 17) = 1.1;
    motion(b, 17) = 1.0;
  }
  std::mt19937_64 rng(0);
  const RPrecisionResult r = RPrecisionAndMMDist(text, motion, rng);
  EXPECT_DOUBLE_EQ(r.top_k[0], 0.5);
  EXPECT_DOUBLE_EQ(r.top_k[1], 1.0);
  EXPECT_DOUBLE_EQ(r.top_k[2], 1.0);
  EXPECT_NEAR(r.mm_dist, 1.05, 1e-12);
}

TEST(GenerationMetricsRPrecision, IdenticalMotionsScoreChanceNotOne) {
  // A generator that emits one motion for every text: every motion of a batch is at the same
  // distance from a text, so the match's rank is decided by the tie rule alone. Ties are not
  // hits in the match's favour (index tie-break of a stable sort in the shuffled batch): top-k
  // = k/32 on average, within 5 sd over 6400 pairs.
  const Embeddings text = Gaussian(6400, 16, 7);
  const Embeddings motion = Gaussian(1, 16, 8).replicate(6400, 1);
  std::mt19937_64 rng(0);
  const RPrecisionResult r = RPrecisionAndMMDist(text, motion, rng);
  for (int k = 1; k <= 3; ++k) {
    const double p = k / 32.0;
    EXPECT_NEAR(r.top_k[k - 1], p, 5.0 * std::sqrt(p * (1 - p) / 6400)) << "top-" << k;
  }
}

TEST(GenerationMetricsRPrecision, SameSeedSameResultAndClearErrors) {
  const Embeddings text = Gaussian(320, 8, 4), motion = Gaussian(320, 8, 5);
  std::mt19937_64 a(9), b(9);
  const RPrecisionResult ra = RPrecisionAndMMDist(text, motion, a), rb = RPrecisionAndMMDist(text, motion, b);
  EXPECT_EQ(ra.top_k, rb.top_k);
  EXPECT_EQ(ra.mm_dist, rb.mm_dist);
  std::mt19937_64 rng(0);
  EXPECT_NE(InvalidArgumentMessage([&] { RPrecisionAndMMDist(text.topRows(31), motion.topRows(31), rng); })
                .find("at least one batch of 32"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentMessage([&] { RPrecisionAndMMDist(text, motion.topRows(100), rng); }).find("row by row"),
            std::string::npos);
}

TEST(GenerationMetricsRPrecision, DistanceMatrixIsEuclidean) {
  Embeddings a(2, 2), b(3, 2);
  a << 0, 0, 1, 1;
  b << 3, 4, 0, 0, 1, 2;
  const Eigen::MatrixXd d = EuclideanDistanceMatrix(a, b);
  EXPECT_DOUBLE_EQ(d(0, 0), 5.0);
  EXPECT_DOUBLE_EQ(d(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(d(1, 2), 1.0);
  EXPECT_DOUBLE_EQ(d(1, 0), std::sqrt(13.0));
}

// --- FID --------------------------------------------------------------------------------------

TEST(GenerationMetricsFid, SetAgainstItselfIsZero) {
  const Embeddings x = Gaussian(2000, 64, 6) * 3.0;
  EXPECT_NEAR(Fid(x, x), 0.0, 1e-9);
  // Fewer samples than dimensions: a singular covariance, the eigendecomposition path.
  const Embeddings few = Gaussian(40, 64, 7);
  EXPECT_NEAR(Fid(few, few), 0.0, 1e-9);
}

TEST(GenerationMetricsFid, DiagonalGaussiansMatchTheClosedForm) {
  // S1 = diag(a), S2 = diag(b): tr (S1 S2)^(1/2) = sum sqrt(a_i b_i), so
  // FID = |mu1 - mu2|^2 + sum (sqrt a_i - sqrt b_i)^2.
  const int d = 32;
  GaussianFit g1, g2;
  g1.mean = Eigen::VectorXd::LinSpaced(d, -1.0, 1.0);
  g2.mean = Eigen::VectorXd::Constant(d, 0.5);
  Eigen::VectorXd a(d), b(d);
  for (int i = 0; i < d; ++i) {
    a(i) = 0.1 + 0.2 * i;
    b(i) = 4.0 / (1.0 + i);
  }
  g1.covariance = a.asDiagonal();
  g2.covariance = b.asDiagonal();
  const double expected = (g1.mean - g2.mean).squaredNorm() + (a.cwiseSqrt() - b.cwiseSqrt()).squaredNorm();
  EXPECT_NEAR(FrechetDistance(g1, g2), expected, 1e-10 * expected);
  // The same pair in a rotated basis (the covariances still commute): the distance is unchanged.
  const Eigen::MatrixXd q = RandomRotation(d, 8);
  GaussianFit r1 = g1, r2 = g2;
  r1.covariance = q * g1.covariance * q.transpose();
  r2.covariance = q * g2.covariance * q.transpose();
  r1.mean = q * g1.mean;
  r2.mean = q * g2.mean;
  EXPECT_NEAR(FrechetDistance(r1, r2), expected, 1e-9 * expected);
}

TEST(GenerationMetricsFid, NonCommutingCovariancesMatchTheTwoByTwoFormula) {
  // For 2 x 2 M = S1 S2 (non-negative eigenvalues), tr M^(1/2) = sqrt(tr M + 2 sqrt(det M)).
  GaussianFit g1, g2;
  g1.mean = Eigen::Vector2d(0.0, 0.0);
  g2.mean = Eigen::Vector2d(1.0, 2.0);
  g1.covariance = (Eigen::Matrix2d() << 2.0, 0.7, 0.7, 1.0).finished();
  g2.covariance = (Eigen::Matrix2d() << 0.5, -0.2, -0.2, 3.0).finished();
  const Eigen::Matrix2d m = g1.covariance * g2.covariance;
  const double trace_sqrt = std::sqrt(m.trace() + 2.0 * std::sqrt(m.determinant()));
  const double expected = 5.0 + g1.covariance.trace() + g2.covariance.trace() - 2.0 * trace_sqrt;
  EXPECT_NEAR(FrechetDistance(g1, g2), expected, 1e-12);
}

TEST(GenerationMetricsFid, AgreesWithMatrixFunctionsSqrtOnGeneralCovariances) {
  // Independent check of the symmetric-form route: Eigen's unsupported matrix square root of the
  // non-symmetric product S1 S2 (the scipy sqrtm route).
  const Embeddings x = Gaussian(300, 12, 9), y = Gaussian(300, 12, 10) * 1.7 + Embeddings::Constant(300, 12, 0.3);
  const GaussianFit a = FitGaussian(x), b = FitGaussian(y * RandomRotation(12, 11));
  const Eigen::MatrixXd product = a.covariance * b.covariance;
  const Eigen::MatrixXcd root = product.cast<std::complex<double>>().sqrt();
  const double expected = (a.mean - b.mean).squaredNorm() + a.covariance.trace() + b.covariance.trace() -
                          2.0 * root.trace().real();
  EXPECT_NEAR(FrechetDistance(a, b), expected, 1e-9 * expected);
}

TEST(GenerationMetricsFid, SampledGaussiansApproachTheClosedForm) {
  // N(0, I) against N(mu, diag(s^2)) in 8-d from 100000 samples each. The sampling error is
  // dominated by the cross term 2 mu.(mean error), sd 2 sqrt(sum mu_i^2 (1 + s_i^2) / N) ~ 0.016,
  // and the covariance terms, of the same order: tolerance 0.08 (about 4 sd of the two).
  const int d = 8, n = 100000;
  Eigen::VectorXd mu(d), s(d);
  for (int i = 0; i < d; ++i) {
    mu(i) = 0.1 * i;
    s(i) = 0.5 + 0.25 * i;
  }
  const Embeddings x = Gaussian(n, d, 12);
  const Embeddings y = (Gaussian(n, d, 13) * s.asDiagonal()).rowwise() + mu.transpose();
  const double expected = mu.squaredNorm() + (Eigen::VectorXd::Ones(d) - s).squaredNorm();
  EXPECT_NEAR(Fid(x, y), expected, 0.08);
}

TEST(GenerationMetricsFid, CovarianceUsesNMinusOne) {
  Embeddings x(3, 1);
  x << 1.0, 2.0, 6.0;  // mean 3, squared deviations 4 + 1 + 9 = 14
  const GaussianFit fit = FitGaussian(x);
  EXPECT_DOUBLE_EQ(fit.mean(0), 3.0);
  EXPECT_DOUBLE_EQ(fit.covariance(0, 0), 7.0);
  EXPECT_THROW(FitGaussian(x.topRows(1)), std::invalid_argument);
  EXPECT_THROW(Fid(Gaussian(10, 3, 1), Gaussian(10, 4, 2)), std::invalid_argument);
}

TEST(GenerationMetricsRandom, NonFiniteEmbeddingsAreRejected) {
  Embeddings x = Gaussian(640, 4, 1);
  x(17, 2) = std::numeric_limits<double>::quiet_NaN();
  std::mt19937_64 rng(0);
  EXPECT_NE(InvalidArgumentMessage([&] { Fid(x, x); }).find("FID: non-finite"), std::string::npos);
  EXPECT_NE(InvalidArgumentMessage([&] { RPrecisionAndMMDist(x, x, rng); }).find("non-finite"), std::string::npos);
  EXPECT_NE(InvalidArgumentMessage([&] { Diversity(x, rng); }).find("non-finite"), std::string::npos);
}

// --- Diversity and MultiModality -----------------------------------------------------------------

// The paired draws Diversity and MultiModality make, replayed with the documented algorithm
// (the first `count` of a RandomPermutation, twice, independently): how many of the `count`
// pairs pair an index with itself.
int SelfPairs(int n, int count, std::mt19937_64& rng) {
  std::vector<int> first = RandomPermutation(n, rng), second = RandomPermutation(n, rng);
  int same = 0;
  for (int i = 0; i < count; ++i) same += first[static_cast<std::size_t>(i)] == second[static_cast<std::size_t>(i)] ? 1 : 0;
  return same;
}

TEST(GenerationMetricsDiversity, EquidistantSetGivesItsDistanceExceptForSelfPairs) {
  // Rows 2 e_i: two distinct rows are 2 sqrt 2 apart. The two draws are independent (REFERENCES
  // §7), so a pair may hold the same row twice (distance 0): Diversity = 2 sqrt 2 (300 - s) / 300
  // with s the self-pairs of the draws, replayed here.
  const Embeddings x = 2.0 * Eigen::MatrixXd::Identity(301, 301);
  int total_self = 0;
  for (int seed = 0; seed < 20; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed)), replay(static_cast<std::uint64_t>(seed));
    const int self = SelfPairs(301, 300, replay);
    total_self += self;
    EXPECT_NEAR(Diversity(x, rng), 2.0 * std::sqrt(2.0) * (300 - self) / 300.0, 1e-12) << "seed " << seed;
  }
  // Disjoint draws (the old rule) would never pair a row with itself; independent ones do,
  // about once per draw here (300 pairs, 1/301 each).
  EXPECT_GT(total_self, 0);
}

TEST(GenerationMetricsDiversity, TwoPointSetGivesTheFractionOfMixedPairs) {
  // 1000 rows at 0 and 1000 at e_1: a pair is 1 apart when mixed, else 0; for independent draws
  // the probability of a mixed pair is 2 (1/2)(1/2) = 1/2. 300 pairs: sd 0.029; 4 sd tolerance.
  Embeddings x = Embeddings::Zero(2000, 4);
  x.col(0).tail(1000).setOnes();
  double sum = 0.0;
  for (int r = 0; r < 10; ++r) {
    std::mt19937_64 rng(ReplicationSeed(3, r));
    sum += Diversity(x, rng);
  }
  EXPECT_NEAR(sum / 10, 0.5, 4 * 0.029 / std::sqrt(10.0));
}

TEST(GenerationMetricsDiversity, NeedsMoreSamplesThanPairs) {
  std::mt19937_64 rng(1);
  const std::string message = InvalidArgumentMessage([&] { Diversity(Gaussian(300, 4, 1), rng); });
  EXPECT_NE(message.find("need more than 300 motion embeddings, got 300"), std::string::npos) << message;
  EXPECT_GT(Diversity(Gaussian(301, 4, 1), rng), 0.0);
  DiversityOptions small;
  small.pairs = 10;
  EXPECT_GT(Diversity(Gaussian(11, 4, 1), rng, small), 0.0);
}

std::vector<Embeddings> SimplexGroups(int texts, int samples, const std::vector<double>& scales) {
  std::vector<Embeddings> groups;
  for (int t = 0; t < texts; ++t)
    groups.push_back(scales[static_cast<std::size_t>(t) % scales.size()] * Eigen::MatrixXd::Identity(samples, samples));
  return groups;
}

TEST(GenerationMetricsMultiModality, KnownGroupsGiveTheirMeanSpreadExceptForSelfPairs) {
  // Group t: 30 rows e_i, pairwise sqrt 2 apart; 100 texts, all used, each with 10 pairs from two
  // independent draws: MultiModality = sqrt 2 (1000 - s) / 1000 with s the self-pairs, replayed
  // (the texts' order is drawn first, then each text's two draws).
  const std::vector<Embeddings> groups = SimplexGroups(100, 30, {1.0});
  std::mt19937_64 rng(2), replay(2);
  RandomPermutation(100, replay);
  int self = 0;
  for (int t = 0; t < 100; ++t) self += SelfPairs(30, 10, replay);
  EXPECT_GT(self, 0);
  EXPECT_NEAR(MultiModality(groups, rng), std::sqrt(2.0) * (1000 - self) / 1000.0, 1e-12);
}

TEST(GenerationMetricsMultiModality, ChoosesTextsAtRandomWhenGivenMore) {
  // 400 texts with s = 1 (first 200) or 5 (last 200); 100 are drawn: the mean over the drawn
  // texts sits between, near 3 sqrt 2 (hypergeometric sd of the mean scale ~ 0.17).
  std::vector<Embeddings> groups = SimplexGroups(200, 30, {1.0});
  const std::vector<Embeddings> big = SimplexGroups(200, 30, {5.0});
  groups.insert(groups.end(), big.begin(), big.end());
  std::mt19937_64 rng(3);
  EXPECT_NEAR(MultiModality(groups, rng) / std::sqrt(2.0), 3.0, 0.7);
}

TEST(GenerationMetricsMultiModality, ShapesAreConfigurableAndValidated) {
  std::mt19937_64 rng(4);
  MultiModalityOptions options;
  options.texts = 5;
  options.samples_per_text = 4;
  options.pairs_per_text = 2;
  const double spread = MultiModality(SimplexGroups(5, 4, {2.0}), rng, options);
  EXPECT_GT(spread, 0.0);
  EXPECT_LE(spread, 2.0 * std::sqrt(2.0) + 1e-12);

  std::string message = InvalidArgumentMessage([&] { MultiModality(SimplexGroups(99, 30, {1.0}), rng); });
  EXPECT_NE(message.find("needs 100 texts with 30 generations each, got 99"), std::string::npos) << message;
  message = InvalidArgumentMessage([&] { MultiModality(SimplexGroups(100, 29, {1.0}), rng); });
  EXPECT_NE(message.find("text 0 has 29 x 29 embeddings, expected 30"), std::string::npos) << message;
  options.pairs_per_text = 4;
  message = InvalidArgumentMessage([&] { MultiModality(SimplexGroups(5, 4, {1.0}), rng, options); });
  EXPECT_NE(message.find("need more than 4 samples per text"), std::string::npos) << message;
}

// --- Replications and the confidence interval ---------------------------------------------------

TEST(GenerationMetricsCI, KnownValues) {
  // 1, 2, 3, 4: mean 2.5, np.std = sqrt(1.25), CI = 1.96 sqrt(1.25) / 2.
  const MeanCI ci = MeanWithCI({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(ci.mean, 2.5);
  EXPECT_NEAR(ci.ci95, 1.96 * std::sqrt(1.25) / 2.0, 1e-15);
  // Twenty values, ten 0 and ten 2: mean 1, std 1, CI 1.96 / sqrt(20) = 0.43827...
  std::vector<double> twenty(20, 0.0);
  for (int i = 0; i < 10; ++i) twenty[static_cast<std::size_t>(i)] = 2.0;
  EXPECT_NEAR(MeanWithCI(twenty).ci95, 0.438269, 1e-6);
  EXPECT_EQ(MeanWithCI({7.0}).ci95, 0.0);
  EXPECT_THROW(MeanWithCI({}), std::invalid_argument);
}

TEST(GenerationMetricsCI, ReplicateSummarisesEachValueAndIsReproducible) {
  // The metric returns {r-th draw, constant}: each replication sees its own seeded stream.
  std::vector<std::uint64_t> seen;
  auto metric = [&](std::mt19937_64& rng) {
    const double draw = static_cast<double>(UniformIndex(rng, 1000));
    seen.push_back(static_cast<std::uint64_t>(draw));
    return std::vector<double>{draw, 4.0};
  };
  const std::vector<MeanCI> a = Replicate(kDefaultReplications, 11, metric);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(seen.size(), 20u);
  std::vector<double> draws(seen.begin(), seen.end());
  EXPECT_DOUBLE_EQ(a[0].mean, MeanWithCI(draws).mean);
  EXPECT_DOUBLE_EQ(a[0].ci95, MeanWithCI(draws).ci95);
  EXPECT_EQ(a[1].mean, 4.0);
  EXPECT_EQ(a[1].ci95, 0.0);
  // Replication r's stream is ReplicationSeed(seed, r).
  std::mt19937_64 r5(ReplicationSeed(11, 5));
  EXPECT_EQ(seen[5], UniformIndex(r5, 1000));
  const std::vector<MeanCI> b = Replicate(kDefaultReplications, 11, metric);
  EXPECT_EQ(a[0].mean, b[0].mean);
  EXPECT_GT(a[0].ci95, 0.0);

  int calls = 0;
  auto ragged = [&](std::mt19937_64&) { return std::vector<double>(static_cast<std::size_t>(1 + calls++), 0.0); };
  EXPECT_THROW(Replicate(3, 0, ragged), std::invalid_argument);
  EXPECT_THROW(Replicate(0, 0, metric), std::invalid_argument);
}

}  // namespace
}  // namespace rfb::metrics
