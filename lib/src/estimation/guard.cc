#include "convexstitch/estimation/guard.h"

#include <Eigen/Dense>
#include <cmath>

#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "convexstitch/geometry/normalization.h"

namespace convexstitch {
namespace {

void Fail(WarpGuardResult* result, const char* check, const std::string& why) {
  result->checks_failed.emplace_back(check);
  if (!result->reason.empty()) result->reason += "; ";
  result->reason += why;
}

// Cheirality (Eq. 7) and convexity of the image of one convex region.
void CheckRegion(const Eigen::Matrix3d& H,
                 std::span<const Point2> region,
                 const char* cheir_name,
                 const char* convex_name,
                 const std::string& region_name,
                 WarpGuardResult* result) {
  result->checks_run.emplace_back(cheir_name);
  const bool cheiral = IsCheiralOverRegion(H, region);
  if (!cheiral) {
    Fail(result, cheir_name,
         region_name +
             " crosses the pre-image of the line at infinity or is mirrored "
             "(h3^T x / det(H) <= 0 at a vertex, Eq. 7)");
  }
  result->checks_run.emplace_back(convex_name);
  if (!MapsConvexPolygonToConvex(H, region)) {
    Fail(result, convex_name, region_name + " maps to a non-convex or flipped polygon");
  }
}

}  // namespace

bool WarpGuardOptions::Validate(std::string* why) const {
  if (!(min_normalized_abs_det >= 0.0) || !std::isfinite(min_normalized_abs_det)) {
    if (why != nullptr) *why = "WarpGuardOptions::min_normalized_abs_det must be finite and >= 0";
    return false;
  }
  return true;
}

WarpGuardResult CheckPlausibleWarp(const Eigen::Matrix3d& H_dst_from_src,
                                   std::span<const Point2> inlier_src,
                                   std::optional<ImageSize> image1,
                                   const WarpGuardOptions& options) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  WarpGuardResult result;
  result.checks_run.emplace_back(kGuardCheckFinite);
  if (!H_dst_from_src.allFinite() || !(H_dst_from_src.norm() > 0.0)) {
    Fail(&result, kGuardCheckFinite, "H is zero or not finite");
    return result;
  }

  // The region whose images define the determinant's conditioning: the inliers' hull, else
  // the frame. Conditioning makes the threshold independent of pixel units.
  const Points2 hull = inlier_src.size() >= 3 ? ConvexHull(inlier_src) : Points2{};
  Points2 frame;
  if (image1) {
    const auto corners = ImageCorners(image1->width_px, image1->height_px);
    frame.assign(corners.begin(), corners.end());
  }
  const Points2& reference = hull.size() >= 3 ? hull : frame;
  result.checks_run.emplace_back(kGuardCheckDeterminant);
  if (reference.size() >= 3) {
    Points2 mapped;
    for (const Point2& p : reference) {
      if (const std::optional<Point2> q = ApplyHomography(H_dst_from_src, p)) mapped.push_back(*q);
    }
    const std::optional<Eigen::Matrix3d> T_src = HartleyNormalization(reference);
    const std::optional<Eigen::Matrix3d> T_dst = HartleyNormalization(mapped);
    double abs_det = 0.0;
    if (T_src && T_dst) {
      const Eigen::Matrix3d H_n = *T_dst * H_dst_from_src * T_src->inverse();
      abs_det = std::abs((H_n / H_n.norm()).determinant());
    }
    if (!(abs_det >= options.min_normalized_abs_det)) {
      Fail(&result, kGuardCheckDeterminant,
           "H is near-singular (normalized |det| " + std::to_string(abs_det) + " < " +
               std::to_string(options.min_normalized_abs_det) + ")");
    }
  } else if (!(std::abs((H_dst_from_src / H_dst_from_src.norm()).determinant()) >=
               options.min_normalized_abs_det)) {
    Fail(&result, kGuardCheckDeterminant, "H is near-singular");
  }

  if (hull.size() >= 3) {
    CheckRegion(H_dst_from_src, hull, kGuardCheckHullCheirality, kGuardCheckHullConvexity,
                "the inliers' convex hull", &result);
  }
  if (image1) {
    CheckRegion(H_dst_from_src, frame, kGuardCheckFrameCheirality, kGuardCheckFrameConvexity,
                "the image-1 frame", &result);
  }
  result.accepted = result.checks_failed.empty();
  return result;
}

}  // namespace convexstitch
