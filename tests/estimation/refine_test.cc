// Levenberg-Marquardt refinement of the transfer error (Eq. 4).
#include "convexstitch/estimation/refine.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "convexstitch/core/rng.h"
#include "convexstitch/estimation/metrics.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/homography.h"
#include "estimation/refine_internal.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

// Central differences with step 1e-6 on |h| = 1 have truncation error ~1e-12 and rounding
// error ~1e-10 relative to |J|; 1e-7 separates that from any real Jacobian mistake.
constexpr double kFiniteDifferenceStep = 1e-6;
constexpr double kJacobianRelativeTolerance = 1e-7;
// Noise-free refinement must land on the truth (the brief's 1e-6 px over the image frame).
constexpr double kNoiseFreeTolerancePx = 1e-6;
// Relative agreement between the reported cost and the cost recomputed in pixels from the
// returned H through the public metrics (only rounding separates them).
constexpr double kCostRelativeTolerance = 1e-8;
// Corner displacement of the perturbed starting models, in destination pixels.
constexpr double kStartPerturbationPx = 10.0;

Eigen::Matrix3d FromVector(const internal::Vector9d& h) {
  Eigen::Matrix3d H;
  H << h.segment<3>(0).transpose(), h.segment<3>(3).transpose(), h.segment<3>(6).transpose();
  return H;
}

internal::Vector9d ToVector(const Eigen::Matrix3d& H) {
  internal::Vector9d h;
  h << H.row(0).transpose(), H.row(1).transpose(), H.row(2).transpose();
  return h;
}

// A model whose image-frame corners (frame origin at (offset, offset)) are displaced by
// ~kStartPerturbationPx from the truth.
Eigen::Matrix3d PerturbedStart(const test::Scene& scene, double offset, std::uint64_t seed) {
  Rng rng(seed);
  const double x0 = offset, y0 = offset;
  const double x1 = offset + scene.image_width_px, y1 = offset + scene.image_height_px;
  const Points2 corners = {Point2(x0, y0), Point2(x1, y0), Point2(x1, y1), Point2(x0, y1)};
  Points2 moved;
  for (const Point2& c : corners) {
    const Point2 image = *ApplyHomography(scene.H_dst_from_src, c);
    moved.push_back(image + kStartPerturbationPx * Point2(rng.Normal(), rng.Normal()));
  }
  const HomographySolverResult start = SolveHomography4Point(corners, moved);
  EXPECT_TRUE(start.ok()) << start.message;
  return start.H_dst_from_src;
}

// Sum of squared forward (and backward) transfer errors in pixels, via the public metrics.
double PixelCost(const Eigen::Matrix3d& H, const test::Scene& scene, bool symmetric) {
  double cost = 0.0;
  for (double e : ForwardTransferErrors(H, scene.src, scene.dst)) cost += e * e;
  if (symmetric) {
    for (double e : ForwardTransferErrors(H.inverse(), scene.dst, scene.src)) cost += e * e;
  }
  return cost;
}

// Jacobians of normalized-coordinate residuals at a realistic model: the truth of a random
// scene, conditioned as RefineHomography does (points of order 1, |h| = 1).
class RefineJacobian : public ::testing::TestWithParam<bool> {};

TEST_P(RefineJacobian, MatchesCentralDifferences) {
  const bool backward = GetParam();
  for (int trial = 0; trial < 10; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7001, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    Rng rng(seed);
    test::RandomSceneOptions opt;
    opt.num_points = 10;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    // Condition both images to ~[-1.4, 1.4]^2 so that the step size is meaningful for all h.
    Eigen::Matrix3d T_src = Eigen::Matrix3d::Identity(), T_dst = Eigen::Matrix3d::Identity();
    T_src.topLeftCorner<2, 2>() *= 2.0 / scene.image_width_px;
    T_src.topRightCorner<2, 1>().setConstant(-1.0);
    T_dst = T_src;
    const Eigen::Matrix3d H = (T_dst * scene.H_dst_from_src * T_src.inverse()).normalized();
    const internal::Vector9d h = ToVector(H);
    for (int i = 0; i < opt.num_points; ++i) {
      const Point2 src = (T_src * scene.src[i].homogeneous()).hnormalized();
      // An arbitrary (noisy) match, so that the residual is not zero.
      const Point2 dst = (T_dst * scene.dst[i].homogeneous()).hnormalized() +
                         0.05 * Point2(rng.Normal(), rng.Normal());
      const auto linearize = [&](const Eigen::Matrix3d& Hx, internal::TransferLinearization* lin) {
        return backward ? internal::LinearizeBackward(Hx.inverse(), src, dst, lin)
                        : internal::LinearizeForward(Hx, src, dst, lin);
      };
      internal::TransferLinearization lin;
      ASSERT_TRUE(linearize(H, &lin));
      const Eigen::Matrix<double, 2, 9> J = lin.Jacobian();
      Eigen::Matrix<double, 2, 9> J_fd;
      for (int k = 0; k < 9; ++k) {
        internal::Vector9d dh = internal::Vector9d::Zero();
        dh[k] = kFiniteDifferenceStep;
        internal::TransferLinearization plus, minus;
        ASSERT_TRUE(linearize(FromVector(h + dh), &plus));
        ASSERT_TRUE(linearize(FromVector(h - dh), &minus));
        J_fd.col(k) = (plus.residual - minus.residual) / (2.0 * kFiniteDifferenceStep);
      }
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), kJacobianRelativeTolerance * J.norm())
          << "point " << i << "\nanalytic\n"
          << J << "\nfinite differences\n"
          << J_fd;
      // The residual does not depend on the scale of h: J h = 0 (used by the LM step).
      EXPECT_LT((J * h).norm(), 1e-12 * J.norm());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Residuals,
                         RefineJacobian,
                         ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& param_info) {
                           return param_info.param ? std::string("Backward")
                                                   : std::string("Forward");
                         });

struct NoiseFreeCase {
  bool symmetric;
  double offset;
};

class RefineNoiseFree : public ::testing::TestWithParam<NoiseFreeCase> {};

TEST_P(RefineNoiseFree, ConvergesToGroundTruthFromPerturbedStart) {
  const NoiseFreeCase param = GetParam();
  for (int trial = 0; trial < 10; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7002 + (param.offset > 0 ? 10 : 0), trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 50;
    opt.coordinate_offset = param.offset;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    const Eigen::Matrix3d start = PerturbedStart(scene, param.offset, DeriveSeed(seed, 1));
    RefineOptions options;
    options.symmetric = param.symmetric;
    const RefineResult result = RefineHomography(scene.src, scene.dst, {}, start, options);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_GT(result.initial_cost, 1.0);  // The start is really off by pixels.
    EXPECT_LE(result.final_cost, result.initial_cost);
    EXPECT_NEAR(result.H_dst_from_src.norm(), 1.0, 1e-12);
    EXPECT_GE(result.H_dst_from_src(2, 2), 0.0);
    EXPECT_LT(test::RmsGridTransferDifference(result.H_dst_from_src, scene.H_dst_from_src, 1000,
                                              800, param.offset, param.offset),
              kNoiseFreeTolerancePx)
        << result.message << " after " << result.iterations << " iterations";
  }
}

INSTANTIATE_TEST_SUITE_P(Modes,
                         RefineNoiseFree,
                         ::testing::Values(NoiseFreeCase{false, 0.0},
                                           NoiseFreeCase{true, 0.0},
                                           NoiseFreeCase{false, 1e5},
                                           NoiseFreeCase{true, 1e5}));

TEST(Refine, NoisyRefinementLowersCostAndStaysAsAccurateAsDlt) {
  // 1 px noise on both images of 100 points. The one-sided transfer error (Eq. 4) is not the
  // likelihood of this noise model (the source noise is ignored), so LM does not beat the
  // normalized DLT here: over 300 trials the mean RMS at the clean points was 0.3812 px (LM)
  // vs 0.3809 px (DLT). What must hold: the cost decreases, the reported costs are the pixel
  // costs, and the accuracy stays within kRmsSlack of the DLT's (on the mean over the trials).
  constexpr int kTrials = 30;
  constexpr double kRmsSlack = 1.02;
  double sum_rms_dlt = 0.0, sum_rms_lm = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7003, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 100;
    opt.noise_px = 1.0;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
    ASSERT_TRUE(dlt.ok()) << dlt.message;
    const RefineResult result = RefineHomography(scene.src, scene.dst, {}, dlt.H_dst_from_src);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_LT(result.final_cost, result.initial_cost);
    EXPECT_NEAR(result.initial_cost, PixelCost(dlt.H_dst_from_src, scene, false),
                kCostRelativeTolerance * result.initial_cost);
    EXPECT_NEAR(result.final_cost, PixelCost(result.H_dst_from_src, scene, false),
                kCostRelativeTolerance * result.final_cost);
    sum_rms_dlt +=
        test::RmsTransferDifferenceAt(dlt.H_dst_from_src, scene.H_dst_from_src, scene.src_clean);
    sum_rms_lm +=
        test::RmsTransferDifferenceAt(result.H_dst_from_src, scene.H_dst_from_src, scene.src_clean);
  }
  EXPECT_LT(sum_rms_lm, kRmsSlack * sum_rms_dlt)
      << "mean RMS at the clean points: LM " << sum_rms_lm / kTrials << " px, DLT "
      << sum_rms_dlt / kTrials << " px";
}

TEST(Refine, BeatsDltWhenTheTransferErrorIsTheLikelihood) {
  // Noise in the destination image only: then Eq. (4) is the maximum-likelihood cost and LM
  // must beat the algebraic DLT. The Fig. 5 scene at phi = 80 deg (strong foreshortening,
  // 2 px noise, the two outlier corners removed) makes the DLT's algebraic weighting matter:
  // over 300 trials, 0.545 px (LM) vs 0.569 px (DLT) mean RMS, LM better in 66% of trials.
  constexpr int kTrials = 100;
  double sum_rms_dlt = 0.0, sum_rms_lm = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7008, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::Scene scene = test::MakeFig5Scene(80.0, 100, 2.0, seed);
    scene.src.resize(100);  // Drop the two outliers (appended last) and the source noise.
    scene.dst.resize(100);
    scene.src_clean.resize(100);
    scene.src = scene.src_clean;
    const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
    ASSERT_TRUE(dlt.ok()) << dlt.message;
    const RefineResult result = RefineHomography(scene.src, scene.dst, {}, dlt.H_dst_from_src);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_LT(result.final_cost, result.initial_cost);
    sum_rms_dlt +=
        test::RmsTransferDifferenceAt(dlt.H_dst_from_src, scene.H_dst_from_src, scene.src_clean);
    sum_rms_lm +=
        test::RmsTransferDifferenceAt(result.H_dst_from_src, scene.H_dst_from_src, scene.src_clean);
  }
  EXPECT_LT(sum_rms_lm, sum_rms_dlt) << "mean RMS at the clean points: LM " << sum_rms_lm / kTrials
                                     << " px, DLT " << sum_rms_dlt / kTrials << " px";
}

TEST(Refine, SymmetricModeMinimizesTheSymmetricCost) {
  for (int trial = 0; trial < 10; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7004, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 80;
    opt.noise_px = 1.0;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
    ASSERT_TRUE(dlt.ok()) << dlt.message;
    const RefineResult one_sided = RefineHomography(scene.src, scene.dst, {}, dlt.H_dst_from_src);
    ASSERT_TRUE(one_sided.ok()) << one_sided.message;
    RefineOptions options;
    options.symmetric = true;
    // Started at the one-sided optimum, the symmetric refinement can only lower its own cost.
    const RefineResult symmetric =
        RefineHomography(scene.src, scene.dst, {}, one_sided.H_dst_from_src, options);
    ASSERT_TRUE(symmetric.ok()) << symmetric.message;
    EXPECT_LE(symmetric.final_cost, symmetric.initial_cost);
    EXPECT_NEAR(symmetric.initial_cost, PixelCost(one_sided.H_dst_from_src, scene, true),
                kCostRelativeTolerance * symmetric.initial_cost);
    EXPECT_NEAR(symmetric.final_cost, PixelCost(symmetric.H_dst_from_src, scene, true),
                kCostRelativeTolerance * symmetric.final_cost);
    // And the symmetric optimum from the DLT start is the same local minimum.
    const RefineResult from_dlt =
        RefineHomography(scene.src, scene.dst, {}, dlt.H_dst_from_src, options);
    ASSERT_TRUE(from_dlt.ok()) << from_dlt.message;
    EXPECT_NEAR(from_dlt.final_cost, symmetric.final_cost, 1e-6 * symmetric.final_cost);
  }
}

TEST(Refine, CauchyLossResistsOutliers) {
  // 20% random outliers (>= 20 px off), 1 px noise. Start: the minimal solve through four noisy
  // inliers, as a RANSAC hypothesis would be. Plain least squares is dragged by the outliers;
  // the Cauchy loss with c = 3 px gives them weights < 1/50 and stays near the truth.
  constexpr double kCauchyScalePx = 3.0;
  for (int trial = 0; trial < 10; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7005, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 200;
    opt.noise_px = 1.0;
    opt.outlier_ratio = 0.2;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    // Four spread-out inliers: the ones closest to the corners of the image.
    Points2 sample_src, sample_dst;
    const double w = scene.image_width_px, h = scene.image_height_px;
    for (const Point2& corner : {Point2(0, 0), Point2(w, 0), Point2(w, h), Point2(0, h)}) {
      size_t best = 0;
      double best_distance = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < scene.src.size(); ++i) {
        if (!scene.is_inlier[i]) continue;
        const double d = (scene.src[i] - corner).norm();
        if (d < best_distance) best_distance = d, best = i;
      }
      sample_src.push_back(scene.src[best]);
      sample_dst.push_back(scene.dst[best]);
    }
    const HomographySolverResult start = SolveHomography4Point(sample_src, sample_dst);
    ASSERT_TRUE(start.ok()) << start.message;
    const RefineResult ls = RefineHomography(scene.src, scene.dst, {}, start.H_dst_from_src);
    RefineOptions robust_options;
    robust_options.cauchy_scale_px = kCauchyScalePx;
    const RefineResult robust =
        RefineHomography(scene.src, scene.dst, {}, start.H_dst_from_src, robust_options);
    ASSERT_TRUE(ls.ok()) << ls.message;
    ASSERT_TRUE(robust.ok()) << robust.message;
    EXPECT_LE(robust.final_cost, robust.initial_cost);
    const double rms_ls =
        test::RmsGridTransferDifference(ls.H_dst_from_src, scene.H_dst_from_src, w, h);
    const double rms_robust =
        test::RmsGridTransferDifference(robust.H_dst_from_src, scene.H_dst_from_src, w, h);
    EXPECT_LT(rms_robust, rms_ls);
    EXPECT_LT(rms_robust, 1.0) << "Cauchy RMS " << rms_robust << " px, LS " << rms_ls << " px";
  }
}

TEST(Refine, ZeroWeightsRemovePoints) {
  const std::uint64_t seed = test::CaseSeed(7006, 0);
  SCOPED_TRACE(test::SeedTrace(seed));
  test::RandomSceneOptions opt;
  opt.num_points = 60;
  opt.noise_px = 1.0;
  opt.outlier_ratio = 0.3;
  const test::Scene scene = test::MakeRandomScene(opt, seed);
  std::vector<double> weights;
  Points2 inlier_src, inlier_dst;
  for (size_t i = 0; i < scene.src.size(); ++i) {
    weights.push_back(scene.is_inlier[i] ? 1.0 : 0.0);
    if (scene.is_inlier[i]) inlier_src.push_back(scene.src[i]), inlier_dst.push_back(scene.dst[i]);
  }
  const HomographySolverResult dlt = SolveHomographyDlt(inlier_src, inlier_dst);
  ASSERT_TRUE(dlt.ok()) << dlt.message;
  const RefineResult weighted = RefineHomography(scene.src, scene.dst, weights, dlt.H_dst_from_src);
  const RefineResult subset = RefineHomography(inlier_src, inlier_dst, {}, dlt.H_dst_from_src);
  ASSERT_TRUE(weighted.ok()) << weighted.message;
  ASSERT_TRUE(subset.ok()) << subset.message;
  EXPECT_NEAR(weighted.final_cost, subset.final_cost, 1e-9 * subset.final_cost);
  EXPECT_LT(
      test::RmsGridTransferDifference(weighted.H_dst_from_src, subset.H_dst_from_src, 1000, 800),
      1e-6);
}

TEST(Refine, NeverIncreasesCostAndKeepsOutputConvention) {
  const std::uint64_t seed = test::CaseSeed(7007, 0);
  SCOPED_TRACE(test::SeedTrace(seed));
  test::RandomSceneOptions opt;
  opt.num_points = 40;
  opt.noise_px = 2.0;
  const test::Scene scene = test::MakeRandomScene(opt, seed);
  const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
  ASSERT_TRUE(dlt.ok()) << dlt.message;
  // Any scale and sign of the start give the same answer in the output convention.
  const RefineResult a = RefineHomography(scene.src, scene.dst, {}, dlt.H_dst_from_src);
  const RefineResult b = RefineHomography(scene.src, scene.dst, {}, -7.0 * dlt.H_dst_from_src);
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << " / " << b.message;
  EXPECT_LT((a.H_dst_from_src - b.H_dst_from_src).norm(), 1e-9);
  EXPECT_GE(a.H_dst_from_src(2, 2), 0.0);
  // Restarting at the optimum cannot make it worse.
  const RefineResult again = RefineHomography(scene.src, scene.dst, {}, a.H_dst_from_src);
  ASSERT_TRUE(again.ok()) << again.message;
  EXPECT_LE(again.final_cost, again.initial_cost);
  EXPECT_NEAR(again.initial_cost, a.final_cost, 1e-9 * a.final_cost);
  // No iterations: the input comes back, normalized.
  RefineOptions none;
  none.max_iterations = 0;
  const RefineResult zero =
      RefineHomography(scene.src, scene.dst, {}, -3.0 * dlt.H_dst_from_src, none);
  ASSERT_TRUE(zero.ok()) << zero.message;
  EXPECT_EQ(zero.iterations, 0);
  EXPECT_EQ(zero.final_cost, zero.initial_cost);
  EXPECT_LT((zero.H_dst_from_src - NormalizeHomographyScale(dlt.H_dst_from_src)).norm(), 1e-15);
}

TEST(Refine, DegenerateInputsGiveStatuses) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Points2 square = {Point2(0, 0), Point2(10, 0), Point2(10, 10), Point2(0, 10), Point2(5, 3)};
  // Too few (weighted) points.
  const Points2 three(square.begin(), square.begin() + 3);
  EXPECT_EQ(RefineHomography(three, three, {}, I).status, Status::kTooFewPoints);
  const std::vector<double> two_zero = {1, 1, 0, 1, 0};
  EXPECT_EQ(RefineHomography(square, square, two_zero, I).status, Status::kTooFewPoints);
  // Non-finite data or start.
  Points2 bad = square;
  bad[2].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(RefineHomography(bad, square, {}, I).status, Status::kInvalidInput);
  Eigen::Matrix3d nan_H = I;
  nan_H(0, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(RefineHomography(square, square, {}, nan_H).status, Status::kInvalidInput);
  EXPECT_EQ(RefineHomography(square, square, {}, Eigen::Matrix3d::Zero()).status,
            Status::kInvalidInput);
  // A start whose horizon passes through a point (h3^T x = 0 at (10, 10) up to rounding in
  // the normalization) has a huge cost; LM must still only go downhill from it.
  Eigen::Matrix3d to_infinity = I;
  to_infinity.row(2) << 0.1, 0.0, -1.0;
  const RefineResult from_horizon = RefineHomography(square, square, {}, to_infinity);
  if (from_horizon.ok()) {
    EXPECT_LE(from_horizon.final_cost, from_horizon.initial_cost);
  } else {
    EXPECT_EQ(from_horizon.status, Status::kInvalidInput) << from_horizon.message;
  }
  // A singular start is fine one-sided but has no backward residual.
  Eigen::Matrix3d singular = I;
  singular.row(1) = singular.row(0);
  RefineOptions symmetric;
  symmetric.symmetric = true;
  EXPECT_EQ(RefineHomography(square, square, {}, singular, symmetric).status,
            Status::kInvalidInput);
  // Collinear or coincident points.
  const Points2 line = {Point2(0, 0), Point2(1, 1), Point2(2, 2), Point2(3, 3), Point2(4, 4)};
  EXPECT_EQ(RefineHomography(line, square, {}, I).status, Status::kDegenerateConfiguration);
  EXPECT_EQ(RefineHomography(square, line, {}, I).status, Status::kDegenerateConfiguration);
  const Points2 same(5, Point2(3, 4));
  EXPECT_EQ(RefineHomography(same, square, {}, I).status, Status::kDegenerateConfiguration);
  // A NaN in a zero-weight correspondence is ignored, like in the solvers.
  const std::vector<double> skip_bad = {1, 1, 0, 1, 1};
  const RefineResult skipped = RefineHomography(bad, square, skip_bad, I);
  EXPECT_TRUE(skipped.ok()) << skipped.message;
}

TEST(Refine, InvalidOptionsAndMismatchedSizesThrow) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Points2 square = {Point2(0, 0), Point2(10, 0), Point2(10, 10), Point2(0, 10)};
  std::string why;
  EXPECT_TRUE(RefineOptions{}.Validate(&why));
  const auto expect_invalid = [&](const RefineOptions& options) {
    EXPECT_FALSE(options.Validate(&why));
    EXPECT_FALSE(why.empty());
    EXPECT_THROW(RefineHomography(square, square, {}, I, options), PreconditionError);
  };
  RefineOptions options;
  options.max_iterations = -1;
  expect_invalid(options);
  options = {};
  options.function_tolerance = -1.0;
  expect_invalid(options);
  options = {};
  options.parameter_tolerance = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(options);
  options = {};
  options.cauchy_scale_px = -2.0;
  expect_invalid(options);
  options = {};
  options.cauchy_scale_px = std::numeric_limits<double>::infinity();
  expect_invalid(options);
  const Points2 three(square.begin(), square.begin() + 3);
  EXPECT_THROW(RefineHomography(square, three, {}, I), PreconditionError);
  const std::vector<double> short_weights = {1, 1};
  EXPECT_THROW(RefineHomography(square, square, short_weights, I), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
