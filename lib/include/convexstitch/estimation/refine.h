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

  bool Validate(std::string* why) const;
};

struct RefineResult {
  Status status = Status::kInvalidInput;
  std::string message = "RefineHomography() was not called.";
  Eigen::Matrix3d H_dst_from_src = Eigen::Matrix3d::Zero();  // Unit Frobenius, H(2,2) >= 0.
  double initial_cost = 0.0;  // Sum of w_i rho(r_i^2), in squared pixels.
  double final_cost = 0.0;
  int iterations = 0;
  bool ok() const { return status == Status::kOk; }
};

// Minimizes sum_i w_i rho(|r_i|^2) over H starting from `H_initial`, with the residual of
// `options`. Works in Hartley-normalized coordinates with h on the unit sphere (no h33 = 1
// parameterization, which fails when h33 ~ 0). Never returns a model with a higher cost than
// the initial one. `weights` empty means all 1.
RefineResult RefineHomography(std::span<const Point2> src, std::span<const Point2> dst,
                              std::span<const double> weights, const Eigen::Matrix3d& H_initial,
                              const RefineOptions& options = {});

}  // namespace convexstitch
