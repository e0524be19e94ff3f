// LO-RANSAC (Chum et al. 2003) with the settings of Nakano, CVPR 2023, Sec. 6.2: the stopping
// rule, accuracy and inlier recovery against synthetic ground truth, determinism, the mask
// contract and the failure statuses.
#include "convexstitch/estimation/lo_ransac.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "convexstitch/estimation/metrics.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

constexpr std::uint64_t kSuiteSeed = 0x10BA5AC0ull;
constexpr int kScenePoints = 300;
constexpr double kThresholdPx = 5.0;  // Sec. 6.2 and the LoRansacOptions default.

// Accuracy bound. A least-squares fit of the 8 homography parameters to N correspondences
// with i.i.d. noise sigma on both images leaves an RMS error at the true points of about
// sqrt(8 / N) s, where s^2 = 2 sigma^2 is the per-coordinate variance of the residual at unit
// local scale: sigma * sqrt(16 / N). The final fit only sees points within t = 5 px of the
// model, i.e. it is a truncated-L2 M-estimator, whose asymptotic variance for a 2-D Gaussian
// residual is s^2 / g instead of s^2 with g = E[u_x^2 1(|u| < t)] / s^2 = 1 - e^-a (1 + a),
// a = t^2 / (2 s^2): g = 1.000 at sigma = 0.5 px, 0.998 at 1 px but 0.154 at 3 px (a 2.5x
// larger error: the threshold is only 1.2 s). We allow kRmsFactor times sigma sqrt(16 / (N g))
// for the algebraic (not geometric) cost of DLT/ConvexDLT, local scales other than 1 and a
// model selected by inlier count (measured worst over 25 seeds per cell: 0.94 of the bound at
// 50% outliers and 3 px, <= 0.65 elsewhere). A wrong model is off by >> t, so it still bites.
constexpr double kRmsFactor = 3.0;
double TruncationEfficiency(double noise_px) {
  const double a = kThresholdPx * kThresholdPx / (4.0 * noise_px * noise_px);
  return 1.0 - std::exp(-a) * (1.0 + a);
}
double RmsBoundPx(double noise_px, int num_true_inliers) {
  return kRmsFactor * noise_px *
         std::sqrt(16.0 / (std::max(1, num_true_inliers) * TruncationEfficiency(noise_px)));
}

// Inlier F1 against the scene's true inlier flags. True inliers are perturbed by noise, so
// even H_gt misses some of them under a 5 px threshold: the forward error of a true inlier is
// n_dst - J n_src with per-coordinate variance sigma^2 (1 + s^2) (s = local scale of H), so
// P(error <= t) = 1 - exp(-t^2 / (2 sigma^2 (1 + s^2))): 1.0 at sigma = 0.5, 0.998 at 1 px and
// only 0.50 at 3 px for s = 1. Outliers are >= 20 px off (MakeRandomScene), so precision is
// ~1. Two bounds: (1) the per-scene oracle, the F1 of the mask of H_gt itself, minus a slack;
// (2) an absolute floor from the formula at a generous local scale s = 1.5, minus 0.05.
// The slack: for sigma <= 1 px the threshold lies >= 3.5 residual sigmas out and the mask
// hardly depends on a sub-pixel model error: 0.05. At 3 px it lies at 1.2 residual sigmas,
// where recall is steep in the model error: a 2-D offset of 3 / 4 px lowers
// P(|r + offset| <= t) from 0.50 to 0.42 / 0.37 (Monte Carlo), i.e. F1 by 0.07 / 0.13, and
// model errors of that size are what the RMS bound allows there (measured worst gap 0.13 over
// 25 seeds per cell): 0.15.
double F1Slack(double noise_px) { return noise_px <= 1.0 ? 0.05 : 0.15; }
constexpr double kF1FloorSlack = 0.05;
constexpr double kMaxLocalScale = 1.5;
double F1Floor(double noise_px) {
  const double variance = noise_px * noise_px * (1.0 + kMaxLocalScale * kMaxLocalScale);
  const double recall = 1.0 - std::exp(-kThresholdPx * kThresholdPx / (2.0 * variance));
  return 2.0 * recall / (1.0 + recall) - kF1FloorSlack;  // F1 at precision 1.
}

double F1Score(const std::vector<char>& predicted, const std::vector<char>& truth) {
  int tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (predicted[i] && truth[i]) ++tp;
    if (predicted[i] && !truth[i]) ++fp;
    if (!predicted[i] && truth[i]) ++fn;
  }
  return tp == 0 ? 0.0 : 2.0 * tp / (2.0 * tp + fp + fn);
}

std::vector<char> MaskOf(const Eigen::Matrix3d& H, const test::Scene& scene, double threshold) {
  const std::vector<double> errors = ForwardTransferErrors(H, scene.src, scene.dst);
  std::vector<char> mask(errors.size());
  for (size_t i = 0; i < errors.size(); ++i) mask[i] = errors[i] <= threshold ? 1 : 0;
  return mask;
}

int Count(const std::vector<char>& mask) {
  return static_cast<int>(std::count(mask.begin(), mask.end(), char{1}));
}

// RMS transfer difference to H_gt at the noise-free source points of the true inliers.
double RmsAtTrueInliers(const Eigen::Matrix3d& H, const test::Scene& scene) {
  Points2 clean;
  for (size_t i = 0; i < scene.src.size(); ++i) {
    if (scene.is_inlier[i]) clean.push_back(scene.src_clean[i]);
  }
  return test::RmsTransferDifferenceAt(H, scene.H_dst_from_src, clean);
}

// The properties every successful result must have, whatever the data.
void ExpectResultContract(const RobustHomographyResult& result,
                          const test::Scene& scene,
                          const LoRansacOptions& options) {
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_NEAR(result.H_dst_from_src.norm(), 1.0, 1e-12);
  EXPECT_GE(result.H_dst_from_src(2, 2), 0.0);
  EXPECT_EQ(result.num_points, static_cast<int>(scene.src.size()));
  EXPECT_EQ(result.seed, options.seed);
  EXPECT_GE(result.iterations, 1);
  EXPECT_LE(result.iterations, options.max_iterations);
  EXPECT_GE(result.time_ms, 0.0);
  // The mask is exactly the forward-error test of the returned H (OpenCV #25546).
  ASSERT_EQ(result.inlier_mask.size(), scene.src.size());
  EXPECT_EQ(result.inlier_mask, MaskOf(result.H_dst_from_src, scene, options.max_error_px));
  EXPECT_EQ(result.num_inliers, Count(result.inlier_mask));
  EXPECT_GE(result.num_inliers, 4);
}

// ---------------------------------------------------------------------------------------------
// Stopping rule.

TEST(LoRansacRequiredIterations, PinnedValues) {
  LoRansacOptions options;  // p = 0.995, [0, 2500].
  // ceil(log(0.005) / log(1 - 0.5^4)) = ceil(-5.29832 / -0.0645385) = ceil(82.095) = 83.
  EXPECT_EQ(LoRansacRequiredIterations(0.5, options), 83);
  // ceil(log(0.005) / log(1 - 0.3^4)) = ceil(651.46) = 652.
  EXPECT_EQ(LoRansacRequiredIterations(0.3, options), 652);
  // ceil(log(0.005) / log(1 - 0.8^4)) = ceil(10.055) = 11; 0.9: ceil(4.964) = 5.
  EXPECT_EQ(LoRansacRequiredIterations(0.8, options), 11);
  EXPECT_EQ(LoRansacRequiredIterations(0.9, options), 5);
  options.confidence = 0.99;  // ceil(log(0.01) / log(0.9375)) = ceil(71.355) = 72.
  EXPECT_EQ(LoRansacRequiredIterations(0.5, options), 72);
  options = {};
  options.max_iterations = 100000;  // ceil(log(0.005) / log(1 - 1e-4)) = ceil(52980.5).
  EXPECT_EQ(LoRansacRequiredIterations(0.1, options), 52981);
}

TEST(LoRansacRequiredIterations, Clamps) {
  LoRansacOptions options;
  // w = 1: nothing to gain from more samples, but one sample is needed to have a model.
  EXPECT_EQ(LoRansacRequiredIterations(1.0, options), 1);
  EXPECT_EQ(LoRansacRequiredIterations(1.5, options), 1);
  // w = 0 (no model yet), negative or NaN: the cap.
  EXPECT_EQ(LoRansacRequiredIterations(0.0, options), 2500);
  EXPECT_EQ(LoRansacRequiredIterations(-0.1, options), 2500);
  EXPECT_EQ(LoRansacRequiredIterations(std::numeric_limits<double>::quiet_NaN(), options), 2500);
  // Tiny w: the bound (5.3e12 for w = 1e-3) exceeds int; w^4 underflows for w = 1e-90.
  EXPECT_EQ(LoRansacRequiredIterations(1e-3, options), 2500);
  EXPECT_EQ(LoRansacRequiredIterations(1e-90, options), 2500);
  EXPECT_EQ(LoRansacRequiredIterations(0.1, options), 2500);  // 52981 > 2500.
  // min_iterations raises small bounds.
  options.min_iterations = 20;
  EXPECT_EQ(LoRansacRequiredIterations(0.9, options), 20);
  EXPECT_EQ(LoRansacRequiredIterations(1.0, options), 20);
  EXPECT_EQ(LoRansacRequiredIterations(0.5, options), 83);
}

TEST(LoRansacRequiredIterations, Sec62InlierRatioOf2500Iterations) {
  // Sec. 6.2: 2500 iterations at p = 0.995 "assumes that the inlier ratio ... is higher than
  // 21.45%". Solving log(0.005) / log(1 - w^4) = 2500 for w:
  const double w_star = std::pow(1.0 - std::pow(0.005, 1.0 / 2500.0), 0.25);
  EXPECT_NEAR(w_star, 0.2145, 5e-5);
  LoRansacOptions options;
  options.max_iterations = 1000000;  // Unclamped.
  EXPECT_LE(LoRansacRequiredIterations(0.2146, options), 2500);
  EXPECT_GT(LoRansacRequiredIterations(0.2144, options), 2500);
  EXPECT_EQ(LoRansacRequiredIterations(0.2146, options), 2496);  // ceil(2495.50).
  EXPECT_EQ(LoRansacRequiredIterations(0.2144, options), 2505);  // ceil(2504.84).
}

// ---------------------------------------------------------------------------------------------
// Accuracy and inlier recovery across outlier ratios, noise, LO solvers and the sample test.

using SweepParam = std::
    tuple<double /*outlier_ratio*/, double /*noise_px*/, LinearSolver, bool /*signed_area_test*/>;

class LoRansacSweep : public ::testing::TestWithParam<SweepParam> {};

TEST_P(LoRansacSweep, AccurateModelAndInliers) {
  const auto [outlier_ratio, noise_px, solver, signed_area] = GetParam();
  constexpr int kTrials = 3;
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::uint64_t seed = test::CaseSeed(
        kSuiteSeed, static_cast<int>(1000 * outlier_ratio + 10 * noise_px) * 10 + trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions scene_options;
    scene_options.num_points = kScenePoints;
    scene_options.outlier_ratio = outlier_ratio;
    scene_options.noise_px = noise_px;
    const test::Scene scene = test::MakeRandomScene(scene_options, seed);

    // The oracle: what H_gt itself accepts under the threshold. At 3 px noise only about half
    // of the true inliers do, so the effective inlier ratio is (1 - outlier_ratio) / 2.
    const std::vector<char> oracle = MaskOf(scene.H_dst_from_src, scene, kThresholdPx);
    const int num_true = Count(scene.is_inlier);
    const double effective_ratio = static_cast<double>(Count(oracle)) / kScenePoints;

    LoRansacOptions options;
    options.lo_solver = solver;
    options.signed_area_test = signed_area;
    options.seed = test::CaseSeed(seed, 1);
    // The cap of Sec. 6.2 (2500) covers effective inlier ratios >= 21.45%. Below that (80%
    // outliers, or 70% at 3 px: 10-15%) we raise it to what the stopping rule asks for at the
    // effective ratio, so that the test checks the estimator rather than the luck of a too
    // small cap; the adaptive rule still stops early once a good model is found.
    LoRansacOptions unclamped;
    unclamped.max_iterations = 1000000;
    options.max_iterations =
        std::max(options.max_iterations, LoRansacRequiredIterations(effective_ratio, unclamped));
    const RobustHomographyResult result = EstimateHomographyLoRansac(scene.src, scene.dst, options);
    ExpectResultContract(result, scene, options);
    if (!result.ok()) continue;

    const double rms = RmsAtTrueInliers(result.H_dst_from_src, scene);
    EXPECT_LT(rms, RmsBoundPx(noise_px, num_true))
        << num_true << " true inliers, effective inlier ratio " << effective_ratio;
    const double f1 = F1Score(result.inlier_mask, scene.is_inlier);
    EXPECT_GE(f1, F1Score(oracle, scene.is_inlier) - F1Slack(noise_px));
    EXPECT_GE(f1, F1Floor(noise_px));
    // Every new best triggers LO; the first model already does unless it has only 4 inliers.
    EXPECT_GE(result.num_lo_runs, 1);
  }
}

std::string SweepName(const ::testing::TestParamInfo<SweepParam>& info) {
  const auto [outlier_ratio, noise_px, solver, signed_area] = info.param;
  std::string name = "outliers";
  name += std::to_string(std::lround(100 * outlier_ratio));
  name += "_noise";
  name += std::to_string(std::lround(10 * noise_px));
  name += "dpx_";
  name += solver == LinearSolver::kDlt ? "Dlt" : "ConvexDlt";
  if (signed_area) name += "_Sign";
  return name;
}

INSTANTIATE_TEST_SUITE_P(Grid,
                         LoRansacSweep,
                         ::testing::Combine(::testing::Values(0.0, 0.2, 0.5, 0.7, 0.8),
                                            ::testing::Values(0.5, 1.0, 3.0),
                                            ::testing::Values(LinearSolver::kDlt,
                                                              LinearSolver::kConvexDlt),
                                            ::testing::Bool()),
                         SweepName);

// ---------------------------------------------------------------------------------------------
// Determinism.

test::Scene DeterminismScene(std::uint64_t seed) {
  test::RandomSceneOptions scene_options;
  scene_options.num_points = kScenePoints;
  scene_options.outlier_ratio = 0.5;
  scene_options.noise_px = 3.0;  // Many points near the threshold: support varies by seed.
  return test::MakeRandomScene(scene_options, seed);
}

TEST(LoRansac, SameSeedIsBitIdentical) {
  for (bool signed_area : {false, true}) {
    const std::uint64_t seed = test::CaseSeed(kSuiteSeed, signed_area ? 2 : 1);
    SCOPED_TRACE(test::SeedTrace(seed));
    const test::Scene scene = DeterminismScene(seed);
    LoRansacOptions options;
    options.signed_area_test = signed_area;
    options.seed = seed;
    const RobustHomographyResult a = EstimateHomographyLoRansac(scene.src, scene.dst, options);
    const RobustHomographyResult b = EstimateHomographyLoRansac(scene.src, scene.dst, options);
    ASSERT_TRUE(a.ok()) << a.message;
    ASSERT_TRUE(b.ok()) << b.message;
    EXPECT_EQ(std::memcmp(a.H_dst_from_src.data(), b.H_dst_from_src.data(), 9 * sizeof(double)), 0);
    EXPECT_EQ(a.inlier_mask, b.inlier_mask);
    EXPECT_EQ(a.num_inliers, b.num_inliers);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.num_lo_runs, b.num_lo_runs);
    EXPECT_EQ(a.seed, b.seed);
  }
}

TEST(LoRansac, DifferentSeedsAreConsistentButNotIdentical) {
  const std::uint64_t scene_seed = test::CaseSeed(kSuiteSeed, 3);
  SCOPED_TRACE(test::SeedTrace(scene_seed));
  const test::Scene scene = DeterminismScene(scene_seed);
  const int num_true = Count(scene.is_inlier);
  constexpr int kSeeds = 20;
  std::set<int> iteration_counts;
  std::set<std::vector<double>> models;
  for (int k = 0; k < kSeeds; ++k) {
    LoRansacOptions options;
    options.seed = test::CaseSeed(scene_seed, 100 + k);
    SCOPED_TRACE("sampler " + test::SeedTrace(options.seed));
    const RobustHomographyResult result = EstimateHomographyLoRansac(scene.src, scene.dst, options);
    ExpectResultContract(result, scene, options);
    if (!result.ok()) continue;
    EXPECT_LT(RmsAtTrueInliers(result.H_dst_from_src, scene), RmsBoundPx(3.0, num_true));
    iteration_counts.insert(result.iterations);
    models.emplace(result.H_dst_from_src.data(), result.H_dst_from_src.data() + 9);
  }
  // The seed really drives the sampler.
  EXPECT_GT(iteration_counts.size(), 1u);
  EXPECT_GT(models.size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Mask contract and small cases.

TEST(LoRansac, MaskIsRecomputedFromReturnedModel) {
  // Also with final_refit off and with LO off: the mask always follows the returned H.
  for (int variant = 0; variant < 4; ++variant) {
    const std::uint64_t seed = test::CaseSeed(kSuiteSeed, 10 + variant);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions scene_options;
    scene_options.num_points = kScenePoints;
    scene_options.outlier_ratio = 0.4;
    scene_options.noise_px = 2.0;
    const test::Scene scene = test::MakeRandomScene(scene_options, seed);
    LoRansacOptions options;
    options.seed = seed;
    options.final_refit = (variant & 1) != 0;
    options.lo_inner_iterations = (variant & 2) != 0 ? 5 : 0;
    options.max_error_px = 3.0;
    const RobustHomographyResult result = EstimateHomographyLoRansac(scene.src, scene.dst, options);
    ExpectResultContract(result, scene, options);
    if (options.lo_inner_iterations == 0) {
      EXPECT_EQ(result.num_lo_runs, 0);
    }
  }
}

TEST(LoRansac, ExactlyFourNoiseFreePoints) {
  const std::uint64_t seed = test::CaseSeed(kSuiteSeed, 20);
  SCOPED_TRACE(test::SeedTrace(seed));
  test::RandomSceneOptions scene_options;
  scene_options.num_points = 4;
  const test::Scene scene = test::MakeRandomScene(scene_options, seed);
  LoRansacOptions options;
  const RobustHomographyResult result = EstimateHomographyLoRansac(scene.src, scene.dst, options);
  ExpectResultContract(result, scene, options);
  EXPECT_EQ(result.num_inliers, 4);
  // w = 1 after the first non-degenerate sample.
  EXPECT_EQ(result.iterations, 1);
  // 1e-6 px: an exact 4-point fit on 1000 px coordinates, extrapolated over the frame.
  constexpr double kExactFitTolerancePx = 1e-6;
  EXPECT_LT(test::RmsGridTransferDifference(result.H_dst_from_src, scene.H_dst_from_src, 1000, 800),
            kExactFitTolerancePx);
}

// ---------------------------------------------------------------------------------------------
// Data without consensus.

TEST(LoRansac, AllOutliersGiveSmallHonestSupport) {
  // Random matches have no dominant plane. Any minimal model fits its own 4 points, so some
  // model always has >= 4 inliers: the result is ok() and honest, and judging that 4-8 points
  // of 300 are no evidence is left to the caller (EstimateHomography's guard). A chance match
  // lands within 5 px of a model's prediction with probability ~ pi 5^2 / (1000 * 800) ~ 1e-4
  // per point for a model spread over the frame; degenerate models that squash the frame do
  // better, hence a generous cap of 5% of the points.
  constexpr double kMaxChanceSupport = 0.05;
  for (bool signed_area : {false, true}) {
    const std::uint64_t seed = test::CaseSeed(kSuiteSeed, signed_area ? 31 : 30);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions scene_options;
    scene_options.num_points = kScenePoints;
    scene_options.outlier_ratio = 1.0;
    const test::Scene scene = test::MakeRandomScene(scene_options, seed);
    ASSERT_EQ(Count(scene.is_inlier), 0);
    LoRansacOptions options;
    options.signed_area_test = signed_area;
    options.seed = seed;
    const RobustHomographyResult result = EstimateHomographyLoRansac(scene.src, scene.dst, options);
    ExpectResultContract(result, scene, options);
    EXPECT_LE(result.num_inliers, kMaxChanceSupport * kScenePoints);
    // The support never justifies stopping early; rejected samples count, so the cap holds.
    EXPECT_EQ(result.iterations, options.max_iterations);
  }
}

TEST(LoRansac, NoNonDegenerateSampleIsNoConsensus) {
  // All points on one line in both images: every sample has three collinear points.
  Points2 src, dst;
  for (int i = 0; i < 50; ++i) {
    src.emplace_back(10.0 * i, 5.0 * i + 3.0);
    dst.emplace_back(7.0 * i + 1.0, -2.0 * i);
  }
  LoRansacOptions options;
  options.max_iterations = 200;
  for (bool signed_area : {false, true}) {
    options.signed_area_test = signed_area;
    const RobustHomographyResult result = EstimateHomographyLoRansac(src, dst, options);
    EXPECT_EQ(result.status, Status::kNoConsensus);
    EXPECT_NE(result.message.find("non-degenerate"), std::string::npos) << result.message;
    EXPECT_EQ(result.iterations, options.max_iterations);
    EXPECT_EQ(result.num_inliers, 0);
    EXPECT_EQ(result.inlier_mask, std::vector<char>(src.size(), 0));
  }
}

// ---------------------------------------------------------------------------------------------
// Input and option errors.

TEST(LoRansac, TooFewPoints) {
  for (int n = 0; n < 4; ++n) {
    Points2 src, dst;
    for (int i = 0; i < n; ++i) {
      src.emplace_back(i, 2.0 * i);
      dst.emplace_back(i + 1.0, i);
    }
    const RobustHomographyResult result = EstimateHomographyLoRansac(src, dst);
    EXPECT_EQ(result.status, Status::kTooFewPoints) << n;
    EXPECT_NE(result.message.find("at least 4"), std::string::npos) << result.message;
    EXPECT_EQ(result.num_points, n);
    EXPECT_EQ(result.inlier_mask.size(), static_cast<size_t>(n));
    EXPECT_EQ(result.iterations, 0);
  }
}

TEST(LoRansac, NonFiniteInputIsInvalidInput) {
  test::RandomSceneOptions scene_options;
  scene_options.num_points = 50;
  const test::Scene scene = test::MakeRandomScene(scene_options, test::CaseSeed(kSuiteSeed, 40));
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (bool in_dst : {false, true}) {
      Points2 src = scene.src, dst = scene.dst;
      (in_dst ? dst : src)[17].y() = bad;
      const RobustHomographyResult result = EstimateHomographyLoRansac(src, dst);
      EXPECT_EQ(result.status, Status::kInvalidInput);
      EXPECT_NE(result.message.find("correspondence 17"), std::string::npos) << result.message;
    }
  }
}

TEST(LoRansac, InvalidOptionsThrow) {
  test::RandomSceneOptions scene_options;
  scene_options.num_points = 20;
  const test::Scene scene = test::MakeRandomScene(scene_options, test::CaseSeed(kSuiteSeed, 50));
  std::vector<LoRansacOptions> invalid;
  const auto add = [&invalid](auto mutate) {
    LoRansacOptions options;
    mutate(options);
    invalid.push_back(options);
  };
  add([](LoRansacOptions& o) { o.max_error_px = 0.0; });
  add([](LoRansacOptions& o) { o.max_error_px = std::numeric_limits<double>::infinity(); });
  add([](LoRansacOptions& o) { o.max_error_px = std::numeric_limits<double>::quiet_NaN(); });
  add([](LoRansacOptions& o) { o.confidence = 0.0; });
  add([](LoRansacOptions& o) { o.confidence = 1.0; });
  add([](LoRansacOptions& o) { o.max_iterations = 0; });
  add([](LoRansacOptions& o) { o.min_iterations = -1; });
  add([](LoRansacOptions& o) { o.min_iterations = o.max_iterations + 1; });
  add([](LoRansacOptions& o) { o.lo_inner_iterations = -1; });
  add([](LoRansacOptions& o) { o.lo_min_sample_size = 3; });
  add([](LoRansacOptions& o) { o.lo_sample_fraction = 0.0; });
  add([](LoRansacOptions& o) { o.lo_sample_fraction = 1.5; });
  add([](LoRansacOptions& o) { o.lo_solver = static_cast<LinearSolver>(42); });
  add([](LoRansacOptions& o) { o.convex_dlt.fit = static_cast<EllipseFitMethod>(42); });
  for (size_t k = 0; k < invalid.size(); ++k) {
    SCOPED_TRACE("invalid option set " + std::to_string(k));
    std::string why;
    EXPECT_FALSE(invalid[k].Validate(&why));
    EXPECT_NE(why.find("LoRansacOptions::"), std::string::npos) << why;
    EXPECT_THROW(EstimateHomographyLoRansac(scene.src, scene.dst, invalid[k]), PreconditionError);
    EXPECT_THROW(LoRansacRequiredIterations(0.5, invalid[k]), PreconditionError);
  }
  std::string why;
  EXPECT_TRUE(LoRansacOptions{}.Validate(&why)) << why;
  // Mismatched sizes are a programmer error too.
  const std::span<const Point2> shorter(scene.dst.data(), scene.dst.size() - 1);
  EXPECT_THROW(EstimateHomographyLoRansac(scene.src, shorter), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
