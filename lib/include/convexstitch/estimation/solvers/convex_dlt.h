// ConvexDLT (Nakano, "Algebraic Constraint for Preserving Convexity of Planar Homography",
// CVPR 2023, Sec. 5): the DLT with the ellipse constraint h^T S h = 1 (Eq. 21), so that the
// ellipse fitted to the source points is mapped to an ellipse and the region it spans is mapped
// to a convex region (Eq. 18).
#pragma once

#include <span>
#include <string>

#include "convexstitch/estimation/solvers/solver_result.h"
#include "convexstitch/estimation/solvers/solver_workspace.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

struct ConvexDltOptions {
  // Which ellipse defines the constraint (Sec. 4.2). minrect is the paper's best trade-off
  // (Sec. 6.3) and our default.
  EllipseFitMethod fit = EllipseFitMethod::kMinRect;
  // Fit the ellipse to all source points (false, the paper's choice) or only to points with
  // weight > 0.5 (true; used by the M-estimator on its current inliers).
  bool fit_to_weighted_inliers = false;
  // When kMinQuad meets a hull with 3 vertices, fall back to kMinRect instead of failing.
  bool fallback_to_minrect = true;

  bool Validate(std::string* why) const;
};

// Weighted ConvexDLT. Steps: fit the ellipse (Sec. 4.2); normalize the source points so that
// its centre is the origin and r_a = 1, and the destination points by Hartley normalization
// (any affine map of the destination leaves h3, hence the constraint, unchanged); accumulate
// B = sum_i w_i A_i^T A_i in the block form of Eq. (22); h3 is the eigenvector of
// M = S1^-1 (B3 - B2^T B1^-1 B2) (Eq. 24) with the single positive eigenvalue (Lemma 1);
// h12 = -B1^-1 B2 h3 (Eq. 23); de-normalize.
// n = 4 gives rank(B) = 8 and coincides with the DLT (Sec. 5.2): the minimal solver is used and
// constraint_enforced = false. Failures are statuses: kTooFewPoints, kDegenerateConfiguration
// (collinear points, singular B1, degenerate ellipse), kNoPositiveEigenvalue, kInvalidInput.
HomographySolverResult SolveHomographyConvexDlt(std::span<const Point2> src,
                                                std::span<const Point2> dst,
                                                std::span<const double> weights = {},
                                                const ConvexDltOptions& options = {});

// The same solve with caller-owned scratch buffers (see HomographySolverWorkspace): the result
// is bit-identical to the overload above; only the allocations differ (the ellipse fit still
// allocates its convex hull). `workspace` must not be null and must not be used by another
// thread during the call.
HomographySolverResult SolveHomographyConvexDlt(std::span<const Point2> src,
                                                std::span<const Point2> dst,
                                                std::span<const double> weights,
                                                const ConvexDltOptions& options,
                                                HomographySolverWorkspace* workspace);

}  // namespace convexstitch
