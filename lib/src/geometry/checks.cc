#include "convexstitch/geometry/checks.h"

#include <Eigen/Dense>
#include <cmath>

#include "convexstitch/core/status.h"

namespace convexstitch {
namespace {

double Cross(const Point2& a, const Point2& b, const Point2& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// Twice the signed area of triangle (a, b, c), with a scale-aware "collinear" verdict: the area
// is compared with the product of the two longest edges so that the test is unit-free.
int OrientationSign(const Point2& a, const Point2& b, const Point2& c) {
  constexpr double kRelativeCollinearity = 1e-10;
  const double area2 = Cross(a, b, c);
  const double scale =
      std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()});
  if (!(std::abs(area2) > kRelativeCollinearity * scale)) return 0;
  return area2 > 0.0 ? 1 : -1;
}

}  // namespace

bool SignedAreaSampleTest(std::span<const Point2> src, std::span<const Point2> dst) {
  CONVEXSTITCH_CHECK(src.size() == 4 && dst.size() == 4, "the sample test needs 4 points");
  // The four triangles of Eq. (9): any three of the four points.
  constexpr int kTriangles[4][3] = {{0, 1, 2}, {1, 2, 3}, {0, 2, 3}, {0, 1, 3}};
  for (const auto& t : kTriangles) {
    const int s = OrientationSign(src[t[0]], src[t[1]], src[t[2]]);
    const int d = OrientationSign(dst[t[0]], dst[t[1]], dst[t[2]]);
    if (s == 0 || d == 0 || s != d) return false;
  }
  return true;
}

bool IsCheiralOverRegion(const Eigen::Matrix3d& H_dst_from_src, std::span<const Point2> region) {
  const double det = H_dst_from_src.determinant();
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
  // Eq. (7): (h31 x + h32 y + h33) / det(H) > 0 at every vertex; h3^T x is affine in x, so
  // positivity at the vertices of a convex region implies it over the region.
  for (const Point2& p : region) {
    if (!(HomogeneousDepth(H_dst_from_src, p) / det > 0.0)) return false;
  }
  return true;
}

bool IsStrictlyConvexPolygon(std::span<const Point2> polygon, int* orientation) {
  const size_t n = polygon.size();
  if (n < 3) return false;
  int sign = 0;
  for (size_t i = 0; i < n; ++i) {
    const int s = OrientationSign(polygon[i], polygon[(i + 1) % n], polygon[(i + 2) % n]);
    if (s == 0) return false;
    if (sign == 0) sign = s;
    if (s != sign) return false;
  }
  // Equal turn signs still admit a star-shaped polygon winding twice; a simple convex polygon
  // has total turning 2*pi, i.e. its signed area has the turn sign and the edge angles sweep once.
  double total_turn = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Point2 e0 = polygon[(i + 1) % n] - polygon[i];
    const Point2 e1 = polygon[(i + 2) % n] - polygon[(i + 1) % n];
    total_turn += std::atan2(e0.x() * e1.y() - e0.y() * e1.x(), e0.dot(e1));
  }
  constexpr double kTwoPi = 6.283185307179586;
  if (std::abs(std::abs(total_turn) - kTwoPi) > 1e-6) return false;
  if (orientation != nullptr) *orientation = sign;
  return true;
}

bool MapsConvexPolygonToConvex(const Eigen::Matrix3d& H_dst_from_src,
                               std::span<const Point2> polygon) {
  int src_orientation = 0;
  if (!IsStrictlyConvexPolygon(polygon, &src_orientation)) return false;
  if (!IsCheiralOverRegion(H_dst_from_src, polygon)) return false;
  Points2 mapped;
  mapped.reserve(polygon.size());
  for (const Point2& p : polygon) {
    const std::optional<Point2> q = ApplyHomography(H_dst_from_src, p);
    if (!q) return false;
    mapped.push_back(*q);
  }
  int dst_orientation = 0;
  if (!IsStrictlyConvexPolygon(mapped, &dst_orientation)) return false;
  return dst_orientation == src_orientation;
}

std::array<Point2, 4> ImageCorners(double width_px, double height_px) {
  return {Point2(0.0, 0.0), Point2(width_px, 0.0), Point2(width_px, height_px),
          Point2(0.0, height_px)};
}

}  // namespace convexstitch
