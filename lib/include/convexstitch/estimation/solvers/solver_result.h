// Result type shared by the linear homography solvers.
#pragma once

#include <Eigen/Core>
#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/geometry/conic.h"

namespace convexstitch {

struct HomographySolverResult {
  Status status = Status::kInvalidInput;
  std::string message = "The solver was not called.";
  // x_dst ~ H_dst_from_src x_src, unit Frobenius norm, H(2,2) >= 0. Valid only if ok().
  Eigen::Matrix3d H_dst_from_src = Eigen::Matrix3d::Zero();

  // Diagnostics.
  int num_points = 0;                // Points with weight > 0 that entered the solve.
  double algebraic_cost = 0.0;       // h^T B h in normalized coordinates (unit-norm h for DLT,
                                     // h^T S h = 1 for ConvexDLT): the minimized objective.
  bool constraint_enforced = false;  // ConvexDLT only: false for n = 4 (Sec. 5.2).
  double constraint_value = 0.0;     // ConvexDLT: h^T S h of the normalized solution (Eq. 18).
  Ellipse ellipse;                   // ConvexDLT: the fitted ellipse, in source pixels.

  bool ok() const { return status == Status::kOk; }
};

}  // namespace convexstitch
