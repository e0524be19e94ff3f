// M-estimator with adaptive graduated non-convexity (GNC) for planar homographies, after
// Nakano & Shibata, "Fast and robust homography estimation by adaptive graduated
// non-convexity", ICIP 2019, with the weighted ConvexDLT (Nakano, CVPR 2023) as the IRLS solver.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "convexstitch/estimation/lo_ransac.h"
#include "convexstitch/estimation/robust_result.h"
#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

enum class GncWeightFunction {
  // Tukey's biweight: rho(r) = lambda^2/6 (1 - (1 - (r/lambda)^2)^3) for r < lambda, else
  // lambda^2 / 6; weight w(r) = rho'(r) / r = (1 - (r/lambda)^2)^2 for r < lambda, else 0.
  kTukeyBiweight,
  // Truncated L2: rho(r) = min(r^2, lambda^2) / 2; w(r) = 1 for r < lambda, else 0.
  kTruncatedL2,
};

enum class ResidualType {
  kForward,    // |x_dst - pi(H x_src)|.
  kSymmetric,  // (|x_dst - pi(H x_src)| + |x_src - pi(H^-1 x_dst)|) / 2.
};

// rho(r; lambda) of the weight function (r, lambda in pixels).
double GncRho(GncWeightFunction function, double residual_px, double lambda_px);
// IRLS weight w(r; lambda) = rho'(r) / r.
double GncWeight(GncWeightFunction function, double residual_px, double lambda_px);

struct GncOptions {
  // Control parameter (the weight function's cut-off), pixels: starts at lambda_max_px (or
  // from the prior, see EstimateHomographyGnc) and shrinks to lambda_min_px.
  double lambda_max_px = 1000.0;
  double lambda_min_px = 2.0;
  // Adaptive schedule: lambda <- max(lambda_min, min(rho * lambda, mean + 2 std of the current
  // inliers' residuals)), and by at least min_lambda_step_px per step.
  double rho = 0.95;
  double min_lambda_step_px = 0.5;
  GncWeightFunction weight_function = GncWeightFunction::kTukeyBiweight;
  ResidualType residual = ResidualType::kSymmetric;
  LinearSolver solver = LinearSolver::kConvexDlt;
  ConvexDltOptions convex_dlt;  // fit_to_weighted_inliers selects the ellipse's point set.
  // Output selection: among steps with lambda_min < lambda < select_max_lambda_px, return the
  // model whose inlier ratio changed least from the previous step; else the last.
  bool select_least_inlier_change = true;
  double select_max_lambda_px = 30.0;
  // Points with weight > 0.5 are the inliers during the iteration. The returned mask uses
  // the forward transfer error of the final H against this threshold (pixels).
  double final_inlier_threshold_px = 5.0;
  // 0 = 2 * round(ln(lambda_min / lambda_max) / ln(rho)) (242 with the defaults).
  int max_iterations = 0;

  bool Validate(std::string* why) const;
};

// The M-estimator. Without `prior_weights`, H0 is the solver on all points with unit weights
// and lambda0 = lambda_max. With `prior_weights` (one value in [0, 1] per correspondence,
// e.g. a RANSAC inlier mask), H0 is the weighted solve on them and lambda0 = mean + 2 std of
// the residuals of points with prior weight > 0.5, clamped to [lambda_min, lambda_max]
// (the ICIP paper's prior-weight initialization). Deterministic: no randomness at all.
RobustHomographyResult EstimateHomographyGnc(std::span<const Point2> src,
                                             std::span<const Point2> dst,
                                             const GncOptions& options = {},
                                             std::span<const double> prior_weights = {});

}  // namespace convexstitch
