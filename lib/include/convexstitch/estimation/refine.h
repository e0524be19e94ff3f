// Non-linear refinement of a homography on the transfer error (Eq. 4 of Nakano, CVPR 2023)
// by Levenberg-Marquardt, for the final polish of robust estimators and for the "DLT + LM"
// baseline of the paper's Fig. 6.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

struct RefineOptions {
  // Maximum Levenberg-Marquardt iterations (accepted or rejected steps).
  int max_iterations = 50;
  // Stop when the relative decrease of the cost falls below this.
  double function_tolerance = 1e-12;
  // Stop when the relative step |dh| / |h| falls below this.
  double parameter_tolerance = 1e-12;
  // Residual: false = one-sided |x_dst - pi(H x_src)| (Eq. 4); true = symmetric transfer
  // (forward plus backward residuals through H^-1).
  bool symmetric = false;
  // Robust loss scale in pixels: 0 = plain least squares; > 0 = Cauchy loss
  // rho(s) = c^2 log(1 + s / c^2) on the squared residual s, applied by IRLS inside LM.
  double cauchy_scale_px = 0.0;

  // False, with the reason in *why, for max_iterations < 0 or a negative or non-finite
  // tolerance or Cauchy scale.
  bool Validate(std::string* why) const;
};

struct RefineResult {
  Status status = Status::kInvalidInput;
  std::string message = "RefineHomography() was not called.";
  Eigen::Matrix3d H_dst_from_src = Eigen::Matrix3d::Zero();  // Unit Frobenius, H(2,2) >= 0.
  double initial_cost = 0.0;  // Sum of w_i rho(r_i^2), in squared pixels.
  double final_cost = 0.0;
  int iterations = 0;  // LM steps attempted (accepted or rejected).
  bool ok() const { return status == Status::kOk; }
};

// Minimizes sum_i w_i rho(|r_i|^2) over H starting from `H_initial`, with the residual of
// `options`. `weights` empty means all 1; points with w_i = 0 are ignored entirely (their
// coordinates may even be non-finite).
//
// Method: Levenberg-Marquardt with analytic Jacobians on the 9 entries of H in Hartley-
// normalized coordinates, with h on the unit sphere (no h33 = 1 parameterization, which fails
// when h33 ~ 0); the scale direction is removed from the damped normal equations and h is
// renormalized after every step. Residuals are evaluated in pixels of the de-normalized model
// (normalized distances divided by the similarity's scale), so `cauchy_scale_px` and the
// reported costs are in pixels; in symmetric mode the forward residual is in destination pixels
// and the backward one in source pixels, and the Cauchy loss is applied to each of the two
// separately. The Cauchy loss is handled by IRLS weights rho'(s) inside each LM step.
//
// Never returns a model with a higher cost than the initial one: a step is accepted only if it
// strictly lowers the cost, and without an accepted step the result is H_initial (rescaled).
// Reaching max_iterations is not an error (status kOk; `message` says why it stopped).
// Failures: kTooFewPoints (< 4 points with weight > 0), kInvalidInput (non-finite coordinates
// of a weighted point, H_initial zero or non-finite, H_initial sending a weighted point to
// infinity or, when symmetric, singular), kDegenerateConfiguration (coincident or collinear
// points). Invalid options, mismatched sizes and negative weights throw PreconditionError.
RefineResult RefineHomography(std::span<const Point2> src,
                              std::span<const Point2> dst,
                              std::span<const double> weights,
                              const Eigen::Matrix3d& H_initial,
                              const RefineOptions& options = {});

}  // namespace convexstitch
