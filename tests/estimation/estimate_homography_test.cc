// The product's pairwise estimator: seeded GNC + ConvexDLT, polish, guard.
#include "convexstitch/estimation/estimate_homography.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "convexstitch/core/rng.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

double InlierF1(const RobustHomographyResult& r, const test::Scene& scene) {
  int tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < scene.src.size(); ++i) {
    tp += r.inlier_mask[i] && scene.is_inlier[i];
    fp += r.inlier_mask[i] && !scene.is_inlier[i];
    fn += !r.inlier_mask[i] && scene.is_inlier[i];
  }
  return 2.0 * tp / std::max(1.0, 2.0 * tp + fp + fn);
}

// The oracle: the DLT on exactly the true inliers. With noise in both images and strongly
// perspective scenes its RMS at the clean points ranges from 0.2 to over 1 px at sigma = 1, so
// bounds are stated relative to it.
double OracleRms(const test::Scene& scene) {
  std::vector<double> w(scene.src.size());
  for (size_t i = 0; i < w.size(); ++i) w[i] = scene.is_inlier[i] ? 1.0 : 0.0;
  const HomographySolverResult oracle = SolveHomographyDlt(scene.src, scene.dst, w);
  return test::RmsTransferDifferenceAt(oracle.H_dst_from_src, scene.H_dst_from_src,
                                       scene.src_clean);
}

struct Case {
  double outlier_ratio;
  double noise_px;
};

class EstimateHomographyDefault : public ::testing::TestWithParam<Case> {};

TEST_P(EstimateHomographyDefault, RecoversTruthAndMask) {
  // Within 1.5x the oracle's error (+0.1 px), and the true inliers found (F1).
  constexpr double kMaxRatioToOracle = 1.5;
  constexpr double kOracleSlackPx = 0.1;
  constexpr double kMinF1 = 0.93;
  const Case c = GetParam();
  for (int trial = 0; trial < 5; ++trial) {
    const std::uint64_t seed = test::CaseSeed(500 + static_cast<int>(100 * c.outlier_ratio), trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 400;
    opt.outlier_ratio = c.outlier_ratio;
    opt.noise_px = c.noise_px;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    HomographyEstimationOptions options;
    options.image1 = ImageSize{1000, 800};
    // The threshold must match the noise: 3 sqrt(2) sigma keeps ~99% of true inliers (the
    // transfer error of noise in both images has sigma ~ sqrt(2) sigma per axis).
    const double threshold_px = std::max(5.0, 3.0 * std::sqrt(2.0) * c.noise_px);
    options.inlier_threshold_px = threshold_px;
    options.lo_ransac.max_error_px = threshold_px;
    options.gnc.final_inlier_threshold_px = threshold_px;
    if (c.outlier_ratio > 0.75) {
      // Below the 21.45% inlier ratio that 2500 samples assume (Sec. 6.2), the cap must grow:
      // p = 0.995 at w = 0.2 needs 3309 samples.
      options.lo_ransac.max_iterations = 10000;
      options.seed_max_iterations = 10000;
    }
    const RobustHomographyResult r = EstimateHomography(scene.src, scene.dst, options);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_TRUE(r.guard.accepted);
    EXPECT_LT(
        test::RmsTransferDifferenceAt(r.H_dst_from_src, scene.H_dst_from_src, scene.src_clean),
        kMaxRatioToOracle * OracleRms(scene) + kOracleSlackPx);
    EXPECT_GT(InlierF1(r, scene), kMinF1);
    // The mask is exactly the threshold test of the returned H.
    for (size_t i = 0; i < scene.src.size(); ++i) {
      ASSERT_EQ(r.inlier_mask[i] != 0,
                ForwardTransferError(r.H_dst_from_src, scene.src[i], scene.dst[i]) <=
                    options.inlier_threshold_px);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(OutliersAndNoise,
                         EstimateHomographyDefault,
                         ::testing::Values(Case{0.0, 0.5},
                                           Case{0.3, 1.0},
                                           Case{0.5, 1.0},
                                           Case{0.7, 1.0},
                                           Case{0.8, 0.5},
                                           Case{0.5, 3.0}));

TEST(EstimateHomography, BitIdenticalOnRepeatedRuns) {
  test::RandomSceneOptions opt;
  opt.num_points = 300;
  opt.outlier_ratio = 0.5;
  opt.noise_px = 1.0;
  const test::Scene scene = test::MakeRandomScene(opt, 77);
  for (RobustMethod method : {RobustMethod::kMEstimator, RobustMethod::kLoRansac}) {
    HomographyEstimationOptions options;
    options.method = method;
    const RobustHomographyResult a = EstimateHomography(scene.src, scene.dst, options);
    const RobustHomographyResult b = EstimateHomography(scene.src, scene.dst, options);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(0, std::memcmp(a.H_dst_from_src.data(), b.H_dst_from_src.data(), 9 * sizeof(double)));
    EXPECT_EQ(a.inlier_mask, b.inlier_mask);
    EXPECT_EQ(a.lambda_trace_px, b.lambda_trace_px);
  }
}

TEST(EstimateHomography, SeededGncSurvivesLowInlierRatios) {
  // At 75% outliers GNC from all matches is expected to fail often; the default seeded start
  // must not (the reason it is the default).
  int seeded_ok = 0, unseeded_ok = 0;
  constexpr int kTrials = 10;
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::uint64_t seed = test::CaseSeed(901, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 400;
    opt.outlier_ratio = 0.75;
    opt.noise_px = 1.0;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    const RobustHomographyResult r = EstimateHomography(scene.src, scene.dst);
    seeded_ok +=
        r.ok() && test::RmsTransferDifferenceAt(r.H_dst_from_src, scene.H_dst_from_src,
                                                scene.src_clean) < 1.5 * OracleRms(scene) + 0.1;
    // GNC alone from all matches, for the record (it is expected to fail on many of these).
    GncOptions plain;
    const RobustHomographyResult unseeded = EstimateHomographyGnc(scene.src, scene.dst, plain);
    unseeded_ok += unseeded.ok() &&
                   test::RmsTransferDifferenceAt(unseeded.H_dst_from_src, scene.H_dst_from_src,
                                                 scene.src_clean) < 1.5 * OracleRms(scene) + 0.1;
  }
  EXPECT_EQ(seeded_ok, kTrials);
  // Measured: GNC from all matches succeeds on about half of such scenes (docs/algorithms.md).
  EXPECT_LT(unseeded_ok, kTrials);
}

TEST(EstimateHomography, GuardRejectsTwistedPlainSolve) {
  // Fig. 5 with 8 inliers: the plain DLT twists the points' hull for most seeds; the guard
  // must turn that into kImplausibleWarp with the failed checks named.
  int rejected = 0;
  for (int seed = 0; seed < 20; ++seed) {
    const test::Scene scene = test::MakeFig5Scene(80, 8, 2.0, seed);
    HomographyEstimationOptions options;
    options.method = RobustMethod::kNone;
    options.gnc.solver = LinearSolver::kDlt;
    options.polish = false;
    options.inlier_threshold_px = 1e9;  // Every point is an "inlier" of a plain solve.
    const RobustHomographyResult r = EstimateHomography(scene.src, scene.dst, options);
    const bool twisted = !MapsConvexPolygonToConvex(r.H_dst_from_src, ConvexHull(scene.src));
    EXPECT_EQ(r.status == Status::kImplausibleWarp, twisted);
    if (r.status == Status::kImplausibleWarp) {
      ++rejected;
      EXPECT_FALSE(r.guard.checks_failed.empty());
      EXPECT_NE(r.message.find("implausible"), std::string::npos);
    }
  }
  EXPECT_GT(rejected, 10);
}

// A low-inlier scene with near-inliers, the failure mode of the Oxford pairs with added
// outliers (docs/benchmarks.md): 400 matches, 110 true inliers with noise_px noise, 50
// near-inliers (true matches whose destination is off by 3.5-5 px in a random direction:
// inside the 5 px consensus, but badly localized), the rest uniform outliers.
test::Scene NearInlierScene(std::uint64_t seed, double noise_px = 1.0) {
  test::RandomSceneOptions opt;
  opt.num_points = 400;
  opt.outlier_ratio = 0.6;
  opt.noise_px = noise_px;
  test::Scene scene = test::MakeRandomScene(opt, seed);
  Rng rng(DeriveSeed(seed, 1));
  int near = 0;
  for (size_t i = 0; i < scene.src.size() && near < 50; ++i) {
    if (!scene.is_inlier[i]) continue;
    const double angle = 2.0 * M_PI * rng.UniformDouble();
    const double offset_px = 3.5 + 1.5 * rng.UniformDouble();
    scene.dst[i] = *ApplyHomography(scene.H_dst_from_src, scene.src_clean[i]) +
                   offset_px * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    scene.is_inlier[i] = 0;  // Not a ground-truth inlier: the fit should not trust it.
    ++near;
  }
  return scene;
}

// The final refit (refit_iterations = 1; `gated`: refit_only_with_excess_tail) against the
// model before it (refit_iterations = 0) over several seeds, by the mean corner error against
// the known H; `unchanged` counts the seeds where the two models are bit-identical.
struct RefitComparison {
  double before_px = 0.0;
  double after_px = 0.0;
  int unchanged = 0;
};
RefitComparison CompareRefit(
    bool near_inliers, bool gated, std::uint64_t suite_seed, int num_seeds, double noise_px = 1.0) {
  RefitComparison c;
  for (int s = 0; s < num_seeds; ++s) {
    const std::uint64_t seed = test::CaseSeed(suite_seed, s);
    test::RandomSceneOptions plain;
    plain.num_points = 400;
    plain.outlier_ratio = 0.6;
    plain.noise_px = noise_px;
    const test::Scene scene =
        near_inliers ? NearInlierScene(seed, noise_px) : test::MakeRandomScene(plain, seed);
    const ImageSize image1{scene.image_width_px, scene.image_height_px};
    HomographyEstimationOptions before;
    before.lo_ransac.seed = seed;
    before.image1 = image1;
    before.refit_iterations = 0;
    HomographyEstimationOptions after = before;
    after.refit_iterations = 1;
    after.refit_only_with_excess_tail = gated;
    const RobustHomographyResult a = EstimateHomography(scene.src, scene.dst, before);
    const RobustHomographyResult b = EstimateHomography(scene.src, scene.dst, after);
    EXPECT_TRUE(a.ok() && b.ok()) << test::SeedTrace(seed) << ": " << a.message << " / "
                                  << b.message;
    c.before_px += MeanCornerError(scene.H_dst_from_src, a.H_dst_from_src, image1) / num_seeds;
    c.after_px += MeanCornerError(scene.H_dst_from_src, b.H_dst_from_src, image1) / num_seeds;
    c.unchanged += a.H_dst_from_src == b.H_dst_from_src ? 1 : 0;
  }
  return c;
}

TEST(EstimateHomography, RefitIsMoreAccurateWithNearInliers) {
  const RefitComparison c = CompareRefit(true, false, 1818, 8);
  EXPECT_LT(c.after_px, c.before_px) << "before " << c.before_px << " px, after " << c.after_px;
}

TEST(EstimateHomography, GatedRefitRunsAndHelpsWhereNearInliersStandOutOfTheNoise) {
  // At 0.5 px of noise (per coordinate of both images: forward errors of ~0.8 px, t = 3 px)
  // the near-inliers at 3.5-5 px lie beyond the refit's threshold, far more of them than the
  // Gaussian tail: the gate must refit every scene, and the refit must be more accurate. (At
  // 1 px, sigma_hat ~ 1.75 px puts t at 5 px, where the gate never refits: near-inliers at
  // 2-3 sigma cannot be told from noise.)
  const RefitComparison c = CompareRefit(true, true, 1818, 8, 0.5);
  EXPECT_EQ(c.unchanged, 0);
  EXPECT_LT(c.after_px, c.before_px) << "before " << c.before_px << " px, after " << c.after_px;
}

TEST(EstimateHomography, GatedRefitLeavesGaussianInliersAsTheyWere) {
  // Pure Gaussian inliers (1 px) and uniform outliers: about 1 % of the inliers lie beyond
  // t = 3 sigma, within the gate's bound, so the default (gated) refit must not run and the
  // model is the polished one, bit for bit (the ungated cost is the test below).
  const RefitComparison c = CompareRefit(false, true, 1819, 8);
  EXPECT_EQ(c.unchanged, 8) << "before " << c.before_px << " px, after " << c.after_px;
}

TEST(EstimateHomography, RefitCostOnPureGaussianNoiseIsBounded) {
  // Plain Gaussian inliers and uniform outliers: the 5 px set is already the right one and
  // least squares on it is the maximum-likelihood fit, so the weights can only cost efficiency
  // (they down-weight inliers at 1-2 sigma; measured 0.97 -> 1.27 px mean at 60-80 % outliers).
  // This states the known cost as a bound, so that a change making it worse is caught; this
  // cost is why the refit is gated by default (docs/benchmarks.md, "final refit").
  constexpr double kMaxRatio = 1.4;  // Allowed after / before of the mean corner error.
  const RefitComparison c = CompareRefit(false, false, 1819, 8);
  EXPECT_LE(c.after_px, kMaxRatio * c.before_px)
      << "before " << c.before_px << " px, after " << c.after_px;
}

TEST(EstimateHomography, RefitIsBitIdenticalForEveryWeighting) {
  const test::Scene scene = NearInlierScene(99);
  for (const RefitWeighting weighting :
       {RefitWeighting::kHard, RefitWeighting::kSigmaConsensus, RefitWeighting::kTukey}) {
    HomographyEstimationOptions options;
    options.refit_weighting = weighting;
    options.refit_iterations = 2;
    const RobustHomographyResult a = EstimateHomography(scene.src, scene.dst, options);
    const RobustHomographyResult b = EstimateHomography(scene.src, scene.dst, options);
    ASSERT_TRUE(a.ok() && b.ok()) << RefitWeightingToString(weighting);
    EXPECT_EQ(0, std::memcmp(a.H_dst_from_src.data(), b.H_dst_from_src.data(), 9 * sizeof(double)))
        << RefitWeightingToString(weighting);
    EXPECT_EQ(a.inlier_mask, b.inlier_mask);
    EXPECT_EQ(a.notes, b.notes);
  }
}

TEST(EstimateHomography, RefitOptionsValidate) {
  HomographyEstimationOptions o;
  EXPECT_TRUE(o.Validate(nullptr));
  EXPECT_EQ(o.refit_iterations, 1);            // One round by default,
  EXPECT_TRUE(o.refit_only_with_excess_tail);  // where the residuals have near-inliers.
  EXPECT_EQ(o.refit_weighting, RefitWeighting::kSigmaConsensus);
  std::string why;
  o.refit_iterations = -1;
  EXPECT_FALSE(o.Validate(&why));
  EXPECT_NE(why.find("refit_iterations"), std::string::npos);
  o = {};
  o.refit_iterations = 0;  // Off is valid.
  EXPECT_TRUE(o.Validate(nullptr));
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()}) {
    o = {};
    o.refit_noise_scale = bad;
    EXPECT_FALSE(o.Validate(&why)) << bad;
    EXPECT_NE(why.find("refit_noise_scale"), std::string::npos);
    o = {};
    o.refit_min_threshold_px = bad;
    EXPECT_FALSE(o.Validate(&why)) << bad;
    EXPECT_NE(why.find("refit_min_threshold_px"), std::string::npos);
  }
  o = {};
  o.refit_min_threshold_px = o.inlier_threshold_px + 1.0;  // Above the mask's threshold.
  EXPECT_FALSE(o.Validate(nullptr));
  o = {};
  o.refit_weighting = static_cast<RefitWeighting>(7);
  EXPECT_FALSE(o.Validate(&why));
  EXPECT_NE(why.find("refit_weighting"), std::string::npos);
}

TEST(EstimateHomography, SeedLocalSolverDoesNotChangeTheAccuracy) {
  // The seeding LO-RANSAC's local solver only shapes GNC's start (its prior inliers): with the
  // DLT (the default, cheaper) or ConvexDLT the result is as close to the truth, relative to
  // the oracle, at a low and a moderate inlier ratio.
  constexpr double kMaxOracleFactor = 1.5;
  constexpr double kAbsoluteSlackPx = 0.1;
  constexpr double kMaxSameSceneDifferencePx = 0.05;
  for (const double outlier_ratio : {0.3, 0.7}) {
    for (int trial = 0; trial < 4; ++trial) {
      const std::uint64_t seed = test::CaseSeed(1701, trial);
      SCOPED_TRACE(test::SeedTrace(seed));
      test::RandomSceneOptions opt;
      opt.num_points = 300;
      opt.outlier_ratio = outlier_ratio;
      opt.noise_px = 1.0;
      const test::Scene scene = test::MakeRandomScene(opt, seed);
      const double bound = kMaxOracleFactor * OracleRms(scene) + kAbsoluteSlackPx;
      double rms[2] = {0.0, 0.0};
      int k = 0;
      for (const LinearSolver solver : {LinearSolver::kDlt, LinearSolver::kConvexDlt}) {
        HomographyEstimationOptions options;
        options.seed_lo_solver = solver;
        const RobustHomographyResult r = EstimateHomography(scene.src, scene.dst, options);
        ASSERT_TRUE(r.ok()) << r.message;
        rms[k] =
            test::RmsTransferDifferenceAt(r.H_dst_from_src, scene.H_dst_from_src, scene.src_clean);
        EXPECT_LT(rms[k], bound) << LinearSolverToString(solver);
        EXPECT_GT(InlierF1(r, scene), 0.9) << LinearSolverToString(solver);
        ++k;
      }
      EXPECT_LT(std::abs(rms[0] - rms[1]), kMaxSameSceneDifferencePx);
    }
  }
  HomographyEstimationOptions invalid;
  invalid.seed_lo_solver = static_cast<LinearSolver>(7);
  std::string why;
  EXPECT_FALSE(invalid.Validate(&why));
  EXPECT_NE(why.find("seed_lo_solver"), std::string::npos) << why;
}

TEST(EstimateHomography, InvalidOptionsThrow) {
  HomographyEstimationOptions options;
  options.inlier_threshold_px = -1.0;
  EXPECT_THROW(EstimateHomography(Points2(5), Points2(5), options), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
