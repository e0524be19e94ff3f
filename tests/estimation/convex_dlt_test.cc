// ConvexDLT (Nakano, CVPR 2023, Sec. 5).
#include "convexstitch/estimation/solvers/convex_dlt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "convexstitch/estimation/metrics.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

// As for the DLT (see dlt_test.cc): 1e-7 px plus 1e-11 of the coordinate magnitude.
double NoiseFreeTolerancePx(double offset) { return 1e-7 + 1e-11 * offset; }
constexpr EllipseFitMethod kFits[] = {EllipseFitMethod::kBoundingBox, EllipseFitMethod::kMinRect,
                                      EllipseFitMethod::kMinQuad};

ConvexDltOptions WithFit(EllipseFitMethod fit) {
  ConvexDltOptions options;
  options.fit = fit;
  return options;
}

// True iff the fitted ellipse maps to an ellipse under H (checked through the conic itself,
// independently of the solver's own bookkeeping).
bool MapsEllipseToEllipse(const Eigen::Matrix3d& H, const Ellipse& ellipse) {
  return EllipseDiscriminant(TransferConic(H, ConicFromEllipse(ellipse))) > 0.0;
}

struct NoiseFreeCase {
  int num_points;
  double offset;
};

class ConvexDltNoiseFree : public ::testing::TestWithParam<NoiseFreeCase> {};

TEST_P(ConvexDltNoiseFree, EveryFitRecoversGroundTruth) {
  const NoiseFreeCase param = GetParam();
  for (EllipseFitMethod fit : kFits) {
    for (int trial = 0; trial < 20; ++trial) {
      const std::uint64_t seed = test::CaseSeed(200 + param.num_points, trial);
      SCOPED_TRACE(test::SeedTrace(seed) + " fit " + std::string(EllipseFitMethodToString(fit)));
      test::RandomSceneOptions opt;
      opt.num_points = param.num_points;
      opt.coordinate_offset = param.offset;
      const test::Scene scene = test::MakeRandomScene(opt, seed);
      const HomographySolverResult result =
          SolveHomographyConvexDlt(scene.src, scene.dst, {}, WithFit(fit));
      ASSERT_TRUE(result.ok()) << result.message;
      EXPECT_EQ(result.constraint_enforced, param.num_points > 4);
      EXPECT_LT(test::RmsGridTransferDifference(result.H_dst_from_src, scene.H_dst_from_src, 1000,
                                                800, param.offset, param.offset),
                NoiseFreeTolerancePx(param.offset));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes,
                         ConvexDltNoiseFree,
                         ::testing::Values(NoiseFreeCase{4, 0},
                                           NoiseFreeCase{5, 0},
                                           NoiseFreeCase{8, 0},
                                           NoiseFreeCase{64, 0},
                                           NoiseFreeCase{1024, 0},
                                           NoiseFreeCase{4, 1e5},
                                           NoiseFreeCase{5, 1e5},
                                           NoiseFreeCase{8, 1e5},
                                           NoiseFreeCase{64, 1e5},
                                           NoiseFreeCase{1024, 1e5}));

TEST(ConvexDlt, ConstraintHoldsOnArbitraryData) {
  // Eq. (18) must hold for n > 4 whatever the data, including pure outliers and the twisting
  // configuration of Fig. 5, where the unconstrained DLT violates it.
  int dlt_violations = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::uint64_t seed = test::CaseSeed(17, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 5 + trial % 40;
    opt.outlier_ratio = (trial % 3) / 2.0;  // 0, 0.5, 1.
    opt.noise_px = 2.0;
    const test::Scene scene = trial % 2 ? test::MakeRandomScene(opt, seed)
                                        : test::MakeFig5Scene(80, 6 + trial % 10, 2.0, seed);
    for (EllipseFitMethod fit : kFits) {
      const HomographySolverResult r =
          SolveHomographyConvexDlt(scene.src, scene.dst, {}, WithFit(fit));
      ASSERT_TRUE(r.ok()) << r.message;
      ASSERT_TRUE(r.constraint_enforced);
      EXPECT_GT(r.constraint_value, 0.0);
      EXPECT_TRUE(MapsEllipseToEllipse(r.H_dst_from_src, r.ellipse));
    }
    const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
    const EllipseFitResult e = FitEllipse(scene.src, EllipseFitMethod::kMinRect);
    dlt_violations += !MapsEllipseToEllipse(dlt.H_dst_from_src, e.ellipse);
  }
  // Otherwise the data would not test the constraint at all.
  EXPECT_GT(dlt_violations, 30);
}

// Paper Fig. 5 with n = 8 true inliers: DLT maps the points' minimum rectangle to a
// non-convex quadrilateral in most trials, ConvexDLT in (almost) none.
TEST(ConvexDlt, Fig5ConfigurationRates) {
  // Measured with these seeds (300 trials): DLT 65% (phi 30) and 93% (phi 80) non-convex,
  // ConvexDLT 5-8% for every fit. The bounds leave margin both ways. (Prefixes of the trials are
  // not a smaller version of this test: the first 100 give ConvexDLT 14% at phi 80.)
  constexpr int kTrials = 300;
  // 97% of the time goes to Nspt's grid (perf). The sanitizer build, where this test took
  // ~190-290 s, samples every 16th pixel instead of every 4th (62 x 62 instead of 250 x 250
  // points per direction over 1000 x 1000 px): all trials, the same assertions, the mean
  // transfer error estimated from 16x fewer grid points.
  const NsptOptions nspt{.grid_step_px = test::kSanitizerBuild ? 16.0 : 4.0};
  constexpr double kMinDltNonConvexRate = 0.5;
  constexpr double kMaxConvexDltNonConvexRate = 0.12;
  for (double phi : {30.0, 80.0}) {
    int dlt_bad = 0;
    int convex_bad[3] = {0, 0, 0};
    double dlt_nspt = 0.0, convex_nspt[3] = {0, 0, 0};
    for (int trial = 0; trial < kTrials; ++trial) {
      const std::uint64_t seed = test::CaseSeed(static_cast<std::uint64_t>(phi), trial);
      SCOPED_TRACE(test::SeedTrace(seed));
      const test::Scene scene = test::MakeFig5Scene(phi, 8, 2.0, seed);
      const EnclosingQuadResult rect = MinAreaRectangle(scene.src);
      ASSERT_TRUE(rect.ok());
      const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
      ASSERT_TRUE(dlt.ok());
      dlt_bad += !MapsConvexPolygonToConvex(dlt.H_dst_from_src, rect.quad);
      dlt_nspt += Nspt(scene.H_dst_from_src, dlt.H_dst_from_src, {1000, 1000}, {1000, 1000}, nspt);
      for (int k = 0; k < 3; ++k) {
        const HomographySolverResult r =
            SolveHomographyConvexDlt(scene.src, scene.dst, {}, WithFit(kFits[k]));
        ASSERT_TRUE(r.ok()) << r.message;
        convex_bad[k] += !MapsConvexPolygonToConvex(r.H_dst_from_src, rect.quad);
        convex_nspt[k] +=
            Nspt(scene.H_dst_from_src, r.H_dst_from_src, {1000, 1000}, {1000, 1000}, nspt);
      }
    }
    std::printf(
        "[ rates    ] phi %.0f, %d trials: non-convex DLT %d, ConvexDLT %d / %d / %d; mean NSPT "
        "DLT %.4f, ConvexDLT %.4f / %.4f / %.4f\n",
        phi, kTrials, dlt_bad, convex_bad[0], convex_bad[1], convex_bad[2], dlt_nspt / kTrials,
        convex_nspt[0] / kTrials, convex_nspt[1] / kTrials, convex_nspt[2] / kTrials);
    SCOPED_TRACE("phi " + std::to_string(phi));
    EXPECT_GT(dlt_bad, kMinDltNonConvexRate * kTrials);
    for (int k = 0; k < 3; ++k) {
      SCOPED_TRACE(std::string(EllipseFitMethodToString(kFits[k])));
      EXPECT_LE(convex_bad[k], kMaxConvexDltNonConvexRate * kTrials);
      // Sec. 6.1 reports an order of magnitude lower NSPT than DLT at low inlier ratios; we
      // measure a factor of 1.3-2 at n = 8 (docs/benchmarks.md) and assert only "lower".
      EXPECT_LT(convex_nspt[k], dlt_nspt);
    }
  }
}

TEST(ConvexDlt, FourPointsCoincideWithDlt) {
  const test::Scene scene = test::MakeRandomScene({.num_points = 4}, 3);
  const HomographySolverResult convex = SolveHomographyConvexDlt(scene.src, scene.dst);
  const HomographySolverResult minimal = SolveHomography4Point(scene.src, scene.dst);
  ASSERT_TRUE(convex.ok() && minimal.ok());
  EXPECT_FALSE(convex.constraint_enforced);
  EXPECT_LT((convex.H_dst_from_src - minimal.H_dst_from_src).norm(), 1e-12);
}

TEST(ConvexDlt, WeightsAndInlierFit) {
  test::RandomSceneOptions opt;
  opt.num_points = 60;
  opt.noise_px = 1.0;
  opt.outlier_ratio = 0.3;
  const test::Scene scene = test::MakeRandomScene(opt, 21);
  // Ground-truth weights: the solve on inliers only, with the ellipse fitted to the inliers,
  // equals the solve on the inlier subset.
  std::vector<double> w(scene.src.size());
  Points2 src_in, dst_in;
  for (size_t i = 0; i < w.size(); ++i) {
    w[i] = scene.is_inlier[i] ? 1.0 : 0.0;
    if (scene.is_inlier[i]) {
      src_in.push_back(scene.src[i]);
      dst_in.push_back(scene.dst[i]);
    }
  }
  ConvexDltOptions inlier_fit;
  inlier_fit.fit_to_weighted_inliers = true;
  const HomographySolverResult weighted =
      SolveHomographyConvexDlt(scene.src, scene.dst, w, inlier_fit);
  const HomographySolverResult subset = SolveHomographyConvexDlt(src_in, dst_in);
  ASSERT_TRUE(weighted.ok() && subset.ok());
  EXPECT_LT(
      test::RmsGridTransferDifference(weighted.H_dst_from_src, subset.H_dst_from_src, 1000, 800),
      1e-6);
  // With the inliers, the estimate is close to the truth (noise 1 px, ~40 points).
  EXPECT_LT(
      test::RmsGridTransferDifference(weighted.H_dst_from_src, scene.H_dst_from_src, 1000, 800),
      2.0);
}

TEST(ConvexDlt, DegenerateInputsGiveStatus) {
  const Points2 collinear = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  const Points2 spread = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {5, 3}};
  for (EllipseFitMethod fit : kFits) {
    SCOPED_TRACE(std::string(EllipseFitMethodToString(fit)));
    const HomographySolverResult a = SolveHomographyConvexDlt(collinear, spread, {}, WithFit(fit));
    EXPECT_EQ(a.status, Status::kDegenerateConfiguration);
    EXPECT_FALSE(a.message.empty());
    EXPECT_EQ(SolveHomographyConvexDlt(spread, collinear, {}, WithFit(fit)).status,
              Status::kDegenerateConfiguration);
    const Points2 same(7, Point2(4, 4));
    EXPECT_EQ(SolveHomographyConvexDlt(same, Points2(7, Point2(1, 1)), {}, WithFit(fit)).status,
              Status::kDegenerateConfiguration);
    EXPECT_EQ(SolveHomographyConvexDlt(Points2(3), Points2(3), {}, WithFit(fit)).status,
              Status::kTooFewPoints);
  }
  // minquad on a triangle hull: falls back to minrect, or fails cleanly without the fallback.
  const Points2 triangle = {{0, 0}, {10, 0}, {0, 10}, {2, 2}, {3, 1}, {1, 4}};
  const Points2 triangle_dst = {{1, 1}, {12, 1}, {1, 11}, {3, 3}, {4, 2}, {2, 5}};
  ConvexDltOptions quad = WithFit(EllipseFitMethod::kMinQuad);
  EXPECT_TRUE(SolveHomographyConvexDlt(triangle, triangle_dst, {}, quad).ok());
  quad.fallback_to_minrect = false;
  const HomographySolverResult no_fallback =
      SolveHomographyConvexDlt(triangle, triangle_dst, {}, quad);
  EXPECT_EQ(no_fallback.status, Status::kDegenerateConfiguration);
  EXPECT_TRUE(no_fallback.H_dst_from_src.allFinite());
}

}  // namespace
}  // namespace convexstitch
