// Caller-owned scratch memory for the weighted linear homography solvers.
#pragma once

#include <cstddef>
#include <vector>

#include "convexstitch/geometry/homography.h"

namespace convexstitch {

// The buffers that SolveHomographyDlt and SolveHomographyConvexDlt need per call, owned by the
// caller so that a loop of solves on the same (or a smaller) number of points allocates them
// once instead of on every call, after the scratch-buffer solvers of PoseLib's robust
// estimators. Iterative callers (the IRLS steps of the GNC M-estimator, the local optimization
// of LO-RANSAC) keep one workspace for the whole estimation and pass it to every solve; the
// overloads without a workspace use a temporary one. A workspace changes no result: a solve
// computes the same bits with a fresh, a reused or no workspace.
//
// It holds the Hartley- (DLT) or ellipse-normalized (ConvexDLT, Sec. 5.1) source points and the
// Hartley-normalized destination points, and the 0/1 ellipse-fit weights of ConvexDLT with
// fit_to_weighted_inliers. The normal matrix B (Eq. 22) is never formed as a 2n x 9 design
// matrix: its four 3x3 blocks live on the stack, so no buffer for them is needed. The buffers
// grow to the largest input seen and never shrink; their contents between calls are
// unspecified. Not thread-safe: one workspace per thread (a solve writes into it).
struct HomographySolverWorkspace {
  HomographySolverWorkspace() = default;
  // Reserves room for `num_points` correspondences up front.
  explicit HomographySolverWorkspace(std::size_t num_points) { Reserve(num_points); }

  void Reserve(std::size_t num_points) {
    src_normalized.reserve(num_points);
    dst_normalized.reserve(num_points);
    fit_weights.reserve(num_points);
  }

  Points2 src_normalized;
  Points2 dst_normalized;
  std::vector<double> fit_weights;
};

}  // namespace convexstitch
