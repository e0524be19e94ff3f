// The implausible-warp guard applied to every homography that convexstitch returns.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "convexstitch/estimation/metrics.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

struct WarpGuardOptions {
  // Reject when |det| of H, conditioned by Hartley normalization of the region and of its
  // image and scaled to unit Frobenius norm, is below this (a near-singular warp that
  // collapses the region). PoseLib and COLMAP use 1e-8 on normalized models.
  double min_normalized_abs_det = 1e-8;
  bool Validate(std::string* why) const;
};

// Names of the checks, as they appear in reports and in the CLI's JSON "guard" object.
inline constexpr const char* kGuardCheckFinite = "finite";
inline constexpr const char* kGuardCheckDeterminant = "determinant";
inline constexpr const char* kGuardCheckHullCheirality = "hull_cheirality";
inline constexpr const char* kGuardCheckHullConvexity = "hull_convexity";
inline constexpr const char* kGuardCheckFrameCheirality = "frame_cheirality";
inline constexpr const char* kGuardCheckFrameConvexity = "frame_convexity";

struct WarpGuardResult {
  bool accepted = false;
  std::string reason;                      // Empty when accepted; else what failed and why.
  std::vector<std::string> checks_run;     // In the order run.
  std::vector<std::string> checks_failed;  // Subset of checks_run.
};

// Checks H_dst_from_src for physical plausibility over (a) the convex hull of `inlier_src`
// (skipped when it has fewer than 3 non-collinear points) and (b) the image-1 frame when
// `image1` is given: H must be finite, not near-singular, satisfy cheirality (Eq. 7: sign of
// h3^T x / det(H) positive at every vertex, hence over the region) and map the region to a
// convex polygon with the same orientation. All checks run; all failures are reported.
WarpGuardResult CheckPlausibleWarp(const Eigen::Matrix3d& H_dst_from_src,
                                   std::span<const Point2> inlier_src,
                                   std::optional<ImageSize> image1,
                                   const WarpGuardOptions& options = {});

}  // namespace convexstitch
