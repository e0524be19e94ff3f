// The product's pairwise estimator: seeded GNC + ConvexDLT, polish, guard.
#include "convexstitch/estimation/estimate_homography.h"

#include <gtest/gtest.h>

#include <cstring>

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

struct Case {
  double outlier_ratio;
  double noise_px;
};

class EstimateHomographyDefault : public ::testing::TestWithParam<Case> {};

TEST_P(EstimateHomographyDefault, RecoversTruthAndMask) {
  // Bounds: RMS at the clean inliers well under the noise (hundreds of inliers average it
  // down); F1 accounts for true inliers pushed beyond 5 px by noise at sigma = 3
  // (P(|e| > 5 px) for a 2D Gaussian of sigma 3*sqrt(2) ~ 0.5).
  const Case c = GetParam();
  const double max_rms_px = 0.5 * c.noise_px + 0.1;
  const double min_f1 = c.noise_px >= 3.0 ? 0.6 : 0.95;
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
    const RobustHomographyResult r = EstimateHomography(scene.src, scene.dst, options);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_TRUE(r.guard.accepted);
    EXPECT_LT(test::RmsTransferDifferenceAt(r.H_dst_from_src, scene.H_dst_from_src,
                                            scene.src_clean),
              max_rms_px);
    EXPECT_GT(InlierF1(r, scene), min_f1);
    // The mask is exactly the threshold test of the returned H.
    for (size_t i = 0; i < scene.src.size(); ++i) {
      ASSERT_EQ(r.inlier_mask[i] != 0,
                ForwardTransferError(r.H_dst_from_src, scene.src[i], scene.dst[i]) <=
                    options.inlier_threshold_px);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(OutliersAndNoise, EstimateHomographyDefault,
                         ::testing::Values(Case{0.0, 0.5}, Case{0.3, 1.0}, Case{0.5, 1.0},
                                           Case{0.7, 1.0}, Case{0.8, 0.5}, Case{0.5, 3.0}));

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
    EXPECT_EQ(0, std::memcmp(a.H_dst_from_src.data(), b.H_dst_from_src.data(),
                             9 * sizeof(double)));
    EXPECT_EQ(a.inlier_mask, b.inlier_mask);
    EXPECT_EQ(a.lambda_trace_px, b.lambda_trace_px);
  }
}

TEST(EstimateHomography, SeededGncSurvivesLowInlierRatios) {
  // At 75% outliers GNC from all matches is expected to fail often; the default seeded start
  // must not (the reason it is the default).
  int seeded_ok = 0;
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
    seeded_ok += r.ok() && test::RmsTransferDifferenceAt(r.H_dst_from_src, scene.H_dst_from_src,
                                                         scene.src_clean) < 1.0;
  }
  EXPECT_EQ(seeded_ok, kTrials);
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
    const bool twisted =
        !MapsConvexPolygonToConvex(r.H_dst_from_src, ConvexHull(scene.src));
    EXPECT_EQ(r.status == Status::kImplausibleWarp, twisted);
    if (r.status == Status::kImplausibleWarp) {
      ++rejected;
      EXPECT_FALSE(r.guard.checks_failed.empty());
      EXPECT_NE(r.message.find("implausible"), std::string::npos);
    }
  }
  EXPECT_GT(rejected, 10);
}

TEST(EstimateHomography, InvalidOptionsThrow) {
  HomographyEstimationOptions options;
  options.inlier_threshold_px = -1.0;
  EXPECT_THROW(EstimateHomography(Points2(5), Points2(5), options), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
