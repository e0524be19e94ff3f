// The single implementation of the weighted DLT and ConvexDLT solves (not installed). The
// public solvers (dlt.h, convex_dlt.h) validate their input and call these; the GNC
// M-estimator calls them directly on its pre-validated input, once per IRLS step, so that it
// can reuse one workspace and keep its ConvexDLT ellipse across steps (gnc.cc).
#pragma once

#include <span>

#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/solver_result.h"
#include "convexstitch/estimation/solvers/solver_workspace.h"
#include "convexstitch/geometry/conic.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch::internal {

// The wording of failure messages. The public solvers name the points plainly ("the source
// points are collinear"); a GNC step names them as the weighted points of that step ("the
// weighted source points are collinear"), since there only part of the input takes part.
enum class MessageStyle { kSolver, kIrlsStep };

// Weighted DLT (Eq. 3) on validated input: equal sizes, finite coordinates of the weighted
// points, finite weights >= 0, and num_points >= 4 of them with weight > 0.
HomographySolverResult SolveDltValidated(std::span<const Point2> src,
                                         std::span<const Point2> dst,
                                         std::span<const double> weights,
                                         int num_points,
                                         HomographySolverWorkspace* workspace,
                                         MessageStyle style);

// ConvexDLT with n = 4 weighted points (Sec. 5.2): the minimal solver on them, with
// constraint_enforced = false. Same preconditions as SolveDltValidated with num_points == 4.
HomographySolverResult SolveConvexDltFourPoints(std::span<const Point2> src,
                                                std::span<const Point2> dst,
                                                std::span<const double> weights);

// The ellipse of the constraint (Sec. 4.2) fitted to src (fit_weights: empty for all points,
// else 0/1 per point), with options.fallback_to_minrect applied.
EllipseFitResult FitConvexDltEllipse(std::span<const Point2> src,
                                     std::span<const double> fit_weights,
                                     const ConvexDltOptions& options);

// Weighted ConvexDLT (Eqs. 21-24) given the fitted ellipse (in source pixels), on validated
// input with num_points > 4.
HomographySolverResult SolveConvexDltWithEllipse(std::span<const Point2> src,
                                                 std::span<const Point2> dst,
                                                 std::span<const double> weights,
                                                 const Ellipse& ellipse,
                                                 int num_points,
                                                 HomographySolverWorkspace* workspace,
                                                 MessageStyle style);

}  // namespace convexstitch::internal
