// Plausibility checks of homographies and 4-point samples.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>
#include <string>

#include "convexstitch/geometry/homography.h"

namespace convexstitch {

// Signed-area test of Marquez-Neila et al. (Eq. 9 of Nakano, CVPR 2023): for the four
// correspondences, every triangle (i, j, k) must have the same orientation in both images:
// sign(x_i^T (x_j x x_k)) == sign(x'_i^T (x'_j x x'_k)). Also rejects samples in which any
// three points are (near-)collinear in either image. Spans must have exactly 4 entries.
bool SignedAreaSampleTest(std::span<const Point2> src, std::span<const Point2> dst);

// Cheirality over a region (Eq. 7): (h31 x + h32 y + h33) / det(H) > 0 for every vertex of
// `region` (a convex polygon in the source image). Since h3^T x is affine in x, its sign is then
// constant over the whole convex region: no point of the region maps to or through infinity
// and orientation is preserved.
bool IsCheiralOverRegion(const Eigen::Matrix3d& H_dst_from_src, std::span<const Point2> region);

// True iff H maps the convex polygon `polygon` (source image, >= 3 vertices, either order) to a
// convex polygon with the same orientation: the cheirality test above passes and the images
// of the vertices form a strictly convex polygon turning the same way.
bool MapsConvexPolygonToConvex(const Eigen::Matrix3d& H_dst_from_src,
                               std::span<const Point2> polygon);

// True iff the points form a strictly convex polygon in the given order (all turns have the
// same, non-zero sign). `orientation` receives +1 (counter-clockwise) or -1.
bool IsStrictlyConvexPolygon(std::span<const Point2> polygon, int* orientation = nullptr);

// The four corners (0,0), (w,0), (w,h), (0,h) of a w x h image, counter-clockwise in a
// y-down pixel frame viewed as a standard math frame.
std::array<Point2, 4> ImageCorners(double width_px, double height_px);

}  // namespace convexstitch
