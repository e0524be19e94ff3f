// Normalized direct linear transform (DLT) for planar homographies (Hartley & Zisserman,
// Alg. 4.2; Eq. 3 of Nakano, CVPR 2023): minimize |A h|^2 subject to |h| = 1 on Hartley-
// normalized points, h = the eigenvector of B = A^T A with the smallest eigenvalue.
#pragma once

#include <array>
#include <span>

#include "convexstitch/estimation/solvers/solver_result.h"
#include "convexstitch/estimation/solvers/solver_workspace.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

// Exact homography through 4 correspondences (minimal solver). Conditions both point sets,
// then composes the two maps from the canonical projective basis. Returns
// kDegenerateConfiguration when three of the points are collinear in either image.
HomographySolverResult SolveHomography4Point(std::span<const Point2> src,
                                             std::span<const Point2> dst);

// Weighted N-point DLT (n >= 4 points with weight > 0). `weights` is empty (all 1) or has one
// non-negative entry per correspondence; point i contributes w_i |A_i h|^2. Returns
// kTooFewPoints, kDegenerateConfiguration (collinear or coincident points) or kInvalidInput
// (NaN/Inf) instead of a model when the data cannot define one.
HomographySolverResult SolveHomographyDlt(std::span<const Point2> src,
                                          std::span<const Point2> dst,
                                          std::span<const double> weights = {});

// The same solve with caller-owned scratch buffers (see HomographySolverWorkspace): the result
// is bit-identical to the overload above; only the allocations differ. `workspace` must not be
// null and must not be used by another thread during the call.
HomographySolverResult SolveHomographyDlt(std::span<const Point2> src,
                                          std::span<const Point2> dst,
                                          std::span<const double> weights,
                                          HomographySolverWorkspace* workspace);

}  // namespace convexstitch
