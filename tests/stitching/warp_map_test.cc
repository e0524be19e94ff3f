// The canvas -> image maps of compositing (lib/src/stitching/warp_map.h): the knot-interpolated
// map against the exact one, on a strongly curved spherical mapping and across the horizon of
// a strongly tilted plane, and its independence of the rectangle it is evaluated on.
#include "stitching/warp_map.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"

namespace convexstitch::internal {
namespace {

// The mapper interpolates a cell only where its error estimate is below 0.005 px (and maps
// it exactly otherwise); twice that bounds the true error, far below cv::remap's own 1/32 px
// position quantization. Uncontrolled, interpolation errs by ~0.1 px on the spherical map at
// f = 400 px below and by ~1 px next to the tilted plane's horizon.
constexpr double kKnotInterpolationTolerancePx = 0.01;

PanoramaMapping SphericalMapping(double focal_px) {
  PanoramaMapping mapping;
  mapping.model = MotionModel::kRotation;
  mapping.projection = ProjectionKind::kSpherical;
  mapping.scale = focal_px;
  ImageCamera camera;
  camera.focal_px = focal_px;
  camera.principal_point_px = Point2(399.5, 299.5);
  camera.R_camera_from_ref = (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
  mapping.cameras = {camera};
  mapping.image_sizes = {{800, 600}};
  return mapping;
}

struct Comparison {
  double max_error_px = 0.0;  // Over pixels mapped inside the image by the exact map.
  long long compared = 0;
  long long nan_mismatches = 0;  // Exact and interpolated disagree on having an image point.
  long long knots_off = 0;       // Knot pixels whose value is not the exact one bit for bit.
};

Comparison CompareWithExact(const PanoramaMapping& mapping,
                            const CanvasBounds& canvas,
                            const cv::Rect& rect) {
  const InverseMap inverse(mapping, 0);
  const RowMapper mapper(inverse, canvas, rect);
  InverseMap::Columns columns;
  inverse.PrepareColumns(canvas, rect.x, rect.width, &columns);
  std::vector<double> x(rect.width), y(rect.width), ex(rect.width), ey(rect.width);
  const ImageSize size = mapping.image_sizes[0];
  Comparison result;
  for (int v = rect.y; v < rect.y + rect.height; ++v) {
    mapper.MapRow(v, x.data(), y.data());
    inverse.MapRow(canvas, columns, v, rect.width, ex.data(), ey.data());
    for (int c = 0; c < rect.width; ++c) {
      const bool exact_mapped = std::isfinite(ex[c]) && std::isfinite(ey[c]);
      const bool mapped = std::isfinite(x[c]) && std::isfinite(y[c]);
      if (exact_mapped != mapped) ++result.nan_mismatches;
      const int u = rect.x + c;
      if (u % kMapKnotPx == 0 && v % kMapKnotPx == 0 && exact_mapped &&
          (x[c] != ex[c] || y[c] != ey[c])) {
        ++result.knots_off;
      }
      if (!exact_mapped || ex[c] < -1.0 || ey[c] < -1.0 || ex[c] > size.width_px ||
          ey[c] > size.height_px) {
        continue;
      }
      ++result.compared;
      result.max_error_px =
          std::max({result.max_error_px, std::abs(x[c] - ex[c]), std::abs(y[c] - ey[c])});
    }
  }
  return result;
}

TEST(RowMapper, InterpolatedSphericalMapIsWithinAHundredthOfAPixel) {
  const PanoramaMapping mapping = SphericalMapping(400.0);
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  const cv::Rect rect(3, 5, canvas.bounds.width_px - 6, canvas.bounds.height_px - 10);
  const Comparison c = CompareWithExact(mapping, canvas.bounds, rect);
  std::printf("compared %lld px, max |interpolated - exact| = %.2e px\n", c.compared,
              c.max_error_px);
  EXPECT_GT(c.compared, 300000);
  EXPECT_LE(c.max_error_px, kKnotInterpolationTolerancePx);
  EXPECT_GT(c.max_error_px, 0.0);  // It does interpolate.
  EXPECT_EQ(c.nan_mismatches, 0);
  EXPECT_EQ(c.knots_off, 0);
}

TEST(RowMapper, ValuesDependOnTheCanvasPixelNotOnTheRectangle) {
  const PanoramaMapping mapping = SphericalMapping(400.0);
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  const InverseMap inverse(mapping, 0);
  const cv::Rect a(10, 20, 301, 157), b(133, 61, 250, 190);  // Overlap 178 x 116, unaligned.
  const RowMapper ma(inverse, canvas.bounds, a), mb(inverse, canvas.bounds, b);
  const cv::Rect both = a & b;
  ASSERT_FALSE(both.empty());
  std::vector<double> xa(a.width), ya(a.width), xb(b.width), yb(b.width);
  for (int v = both.y; v < both.y + both.height; ++v) {
    ma.MapRow(v, xa.data(), ya.data());
    mb.MapRow(v, xb.data(), yb.data());
    for (int u = both.x; u < both.x + both.width; ++u) {
      ASSERT_EQ(xa[u - a.x], xb[u - b.x]) << u << ", " << v;
      ASSERT_EQ(ya[u - a.x], yb[u - b.x]) << u << ", " << v;
    }
  }
}

// A plane seen at a grazing angle: canvas -> image has a horizon (depth 0) inside the
// rectangle. Knot cells that touch it are mapped exactly, so the interpolated map has image
// points exactly where the exact map has them, and is as accurate as elsewhere.
TEST(RowMapper, CellsAtAHorizonAreMappedExactly) {
  PanoramaMapping mapping;
  mapping.model = MotionModel::kPlanar;
  mapping.projection = ProjectionKind::kPlane;
  mapping.scale = 1.0;
  ImageCamera camera;
  // x_image ~ M s with M = H^-1; H = [[1, 0, 0], [0, 1, 0], [0.004, 0, 1]]: the image's own
  // quadrilateral lies where 1 - 0.004 x_s > 0, the horizon at x_s = 250.
  camera.H_ref_from_image << 1, 0, 0, 0, 1, 0, 0.004, 0, 1;
  mapping.cameras = {camera};
  mapping.image_sizes = {{400, 300}};
  CanvasBounds canvas;
  canvas.x0 = -20.0;
  canvas.y0 = -20.0;
  canvas.width_px = 400;
  canvas.height_px = 300;
  const cv::Rect rect(0, 0, 400, 300);  // Surface x in [-20, 380): across the horizon.
  const Comparison c = CompareWithExact(mapping, canvas, rect);
  std::printf("compared %lld px, max |interpolated - exact| = %.2e px\n", c.compared,
              c.max_error_px);
  EXPECT_GT(c.compared, 10000);
  EXPECT_EQ(c.nan_mismatches, 0);
  EXPECT_LE(c.max_error_px, kKnotInterpolationTolerancePx);
  EXPECT_EQ(c.knots_off, 0);
}

}  // namespace
}  // namespace convexstitch::internal
