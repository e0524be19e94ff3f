// Canvas -> image maps for warping (not installed): the inverse of a PanoramaMapping for one
// image, evaluated row by row, exactly or interpolated between knots.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>
#include <vector>

#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"

namespace convexstitch::internal {

inline int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
inline int CeilDiv(int a, int b) { return -FloorDiv(-a, b); }

// Surface -> image pixel for one image, with the matrices of PanoramaMapping::SurfaceToImage
// precomputed (that function factorizes H per call) and the projection's trigonometry shared
// along rows and columns. Agrees with SurfaceToImage up to float rounding.
class InverseMap {
 public:
  InverseMap(const PanoramaMapping& mapping, int image)
      : model_(mapping.model), projection_(mapping.projection), inv_scale_(1.0 / mapping.scale) {
    const ImageCamera& camera = mapping.cameras[static_cast<std::size_t>(image)];
    if (model_ == MotionModel::kPlanar) {
      const Eigen::FullPivLU<Eigen::Matrix3d> lu(camera.H_ref_from_image);
      invertible_ = lu.isInvertible();
      if (invertible_) M_ = lu.inverse();
    } else {
      R_ = camera.R_camera_from_ref;
      f_ = camera.focal_px;
      cx_ = camera.principal_point_px.x();
      cy_ = camera.principal_point_px.y();
    }
  }

  // The longitude terms of canvas columns u0 .. u0 + count - 1, shared by all rows
  // (cylindrical/spherical: sin and cos of the longitude; NaN beyond +-pi).
  struct Columns {
    std::vector<double> ux, sin_ux, cos_ux;
  };
  // Columns u0, u0 + step, ..., u0 + (count - 1) step.
  void PrepareColumns(
      const CanvasBounds& canvas, int u0, int count, Columns* columns, int step = 1) const {
    constexpr double kPi = std::numbers::pi;
    columns->ux.resize(static_cast<std::size_t>(count));
    columns->sin_ux.resize(static_cast<std::size_t>(count));
    columns->cos_ux.resize(static_cast<std::size_t>(count));
    const bool curved = model_ == MotionModel::kRotation && projection_ != ProjectionKind::kPlane;
    for (int c = 0; c < count; ++c) {
      const double ux = (canvas.x0 + (u0 + c * step)) * inv_scale_;
      columns->ux[static_cast<std::size_t>(c)] = ux;
      if (!curved) continue;
      const bool ok = std::abs(ux) <= kPi;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      columns->sin_ux[static_cast<std::size_t>(c)] = ok ? std::sin(ux) : nan;
      columns->cos_ux[static_cast<std::size_t>(c)] = ok ? std::cos(ux) : nan;
    }
  }

  // Maps the canvas pixels (u0 + c, v), c in [0, count), of `canvas` (`columns` prepared for
  // the same u0 and count); x/y get the image pixel (or NaN where there is none).
  void MapRow(const CanvasBounds& canvas,
              const Columns& columns,
              int v,
              int count,
              double* x,
              double* y) const {
    MapRow(canvas, columns, v, 0, count, x, y);
  }
  // The same for the columns first .. first + count - 1 of `columns` only (x[first] ..): each
  // pixel's value depends on its own column and row alone, so a part of a row is bit for bit
  // the same as in the whole row.
  void MapRow(const CanvasBounds& canvas,
              const Columns& columns,
              int v,
              int first,
              int count,
              double* x,
              double* y) const {
    constexpr double kPi = std::numbers::pi;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double uy = (canvas.y0 + v) * inv_scale_;
    if (model_ == MotionModel::kPlanar) {
      for (int c = first; c < first + count; ++c) {
        const double ux = columns.ux[static_cast<std::size_t>(c)];
        const double hx = M_(0, 0) * ux + M_(0, 1) * uy + M_(0, 2);
        const double hy = M_(1, 0) * ux + M_(1, 1) * uy + M_(1, 2);
        const double hz = M_(2, 0) * ux + M_(2, 1) * uy + M_(2, 2);
        const bool ok = invertible_ && hz > kMinDepth;
        x[c] = ok ? hx / hz : nan;
        y[c] = ok ? hy / hz : nan;
      }
      return;
    }
    // Row terms of the ray d(ux, uy) = (a(ux) b(uy), e(uy), g(ux) b(uy)).
    double b = 1.0, e = uy;
    bool row_ok = std::isfinite(uy);
    if (projection_ == ProjectionKind::kCylindrical) {
      b = 1.0;
      e = uy;
    } else if (projection_ == ProjectionKind::kSpherical) {
      row_ok = row_ok && std::abs(uy) <= kPi / 2;
      b = std::cos(uy);
      e = std::sin(uy);
    }
    for (int c = first; c < first + count; ++c) {
      double dx = columns.ux[static_cast<std::size_t>(c)], dz = 1.0;
      bool ok = row_ok;
      if (projection_ != ProjectionKind::kPlane) {
        const double sin_ux = columns.sin_ux[static_cast<std::size_t>(c)];
        ok = ok && std::isfinite(sin_ux);
        dx = sin_ux * b;
        dz = columns.cos_ux[static_cast<std::size_t>(c)] * b;
      }
      const double rx = R_(0, 0) * dx + R_(0, 1) * e + R_(0, 2) * dz;
      const double ry = R_(1, 0) * dx + R_(1, 1) * e + R_(1, 2) * dz;
      const double rz = R_(2, 0) * dx + R_(2, 1) * e + R_(2, 2) * dz;
      ok = ok && rz > kMinDepth;
      x[c] = ok ? f_ * rx / rz + cx_ : nan;
      y[c] = ok ? f_ * ry / rz + cy_ : nan;
    }
  }

 private:
  static constexpr double kMinDepth = 1e-300;  // As camera.cc.
  MotionModel model_;
  ProjectionKind projection_;
  double inv_scale_;
  bool invertible_ = true;
  Eigen::Matrix3d M_ = Eigen::Matrix3d::Identity();  // kPlanar: H_image_from_ref.
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  double f_ = 1.0, cx_ = 0.0, cy_ = 0.0;
};

// Canvas pixels between exactly mapped knots, per side. The exact map (two divisions and a
// 3 x 3 product per pixel) was the largest single cost of warping; over 8 px the map of a
// rotation or homography bends by a few 1e-3 px at the focal lengths of typical panoramas
// (f ~ 3000 px) and by ~0.1 px at f = 400 px, so cells are checked (below).
inline constexpr int kMapKnotPx = 8;
// Largest summed source displacement along a knot cell's edges that is interpolated: 16
// source px per canvas px (a strong minification); steeper cells are mapped exactly.
inline constexpr double kMaxKnotStepPx = 8.0 * 16.0 * kMapKnotPx;
// Largest estimated error of an interpolated cell, px: a sixth of cv::remap's own 1/32 px
// position quantization, so that interpolation does not show; cells beyond it are exact.
inline constexpr double kMapInterpolationTolerancePx = 0.005;

// Surface -> image coordinates of the canvas pixels of `rect`, row by row: exact at the knots
// (canvas pixels whose u and v are multiples of kMapKnotPx), bilinear in between, and exact in
// a knot cell with a corner that has no image point (behind the camera, beyond +-pi) or whose
// estimated interpolation error exceeds kMapInterpolationTolerancePx (see CellOk). A
// pixel's value depends on its canvas position only, not on `rect`, so the overlapping warps
// of neighbouring tiles agree bit for bit.
class RowMapper {
 public:
  RowMapper(const InverseMap& inverse, const CanvasBounds& canvas, const cv::Rect& rect)
      : inverse_(inverse), canvas_(canvas), rect_(rect) {
    constexpr int g = kMapKnotPx;
    // The knots around rect, plus one more on every side for the curvature estimate.
    kc0_ = FloorDiv(rect.x, g) - 1;
    kr0_ = FloorDiv(rect.y, g) - 1;
    num_kc_ = FloorDiv(rect.x + rect.width - 1, g) + 3 - kc0_;
    const int num_kr = FloorDiv(rect.y + rect.height - 1, g) + 3 - kr0_;
    InverseMap::Columns knot_columns;
    inverse.PrepareColumns(canvas, kc0_ * g, num_kc_, &knot_columns, g);
    knot_x_.resize(static_cast<std::size_t>(num_kc_) * num_kr);
    knot_y_.resize(knot_x_.size());
    for (int kr = 0; kr < num_kr; ++kr) {
      const std::size_t at = static_cast<std::size_t>(kr) * num_kc_;
      inverse.MapRow(canvas, knot_columns, (kr0_ + kr) * g, num_kc_, &knot_x_[at], &knot_y_[at]);
    }
    // Cells with their four corners inside the grid's border knots.
    cell_ok_.assign(knot_x_.size(), 0);
    for (int kr = 1; kr + 2 < num_kr; ++kr) {
      for (int k = 1; k + 2 < num_kc_; ++k) {
        cell_ok_[static_cast<std::size_t>(kr) * num_kc_ + k] = CellOk(kr, k) ? 1 : 0;
      }
    }
    row_x_.resize(static_cast<std::size_t>(num_kc_));
    row_y_.resize(static_cast<std::size_t>(num_kc_));
  }

  // x, y of canvas row v (rect's columns); NaN where there is no image point.
  void MapRow(int v, double* x, double* y) const {
    constexpr int g = kMapKnotPx;
    const int kr = FloorDiv(v, g) - kr0_;
    const double fy = static_cast<double>(v - (kr + kr0_) * g) / g;
    const double* x0 = &knot_x_[static_cast<std::size_t>(kr) * num_kc_];
    const double* y0 = &knot_y_[static_cast<std::size_t>(kr) * num_kc_];
    const double* x1 = x0 + num_kc_;
    const double* y1 = y0 + num_kc_;
    for (int k = 0; k < num_kc_; ++k) {
      row_x_[static_cast<std::size_t>(k)] = (1.0 - fy) * x0[k] + fy * x1[k];
      row_y_[static_cast<std::size_t>(k)] = (1.0 - fy) * y0[k] + fy * y1[k];
    }
    const char* cell_ok = &cell_ok_[static_cast<std::size_t>(kr) * num_kc_];
    bool exact_needed = false;
    // Cell by cell: the knot values and the cell's columns once per cell, not per pixel.
    for (int c = 0; c < rect_.width;) {
      const int k = FloorDiv(rect_.x + c, g) - kc0_;
      const int cell_u0 = (k + kc0_) * g;
      const int end = std::min(rect_.width, cell_u0 + g - rect_.x);  // Past the cell's columns.
      if (!cell_ok[k]) {
        exact_needed = true;
        c = end;
        continue;
      }
      const double ax = row_x_[static_cast<std::size_t>(k)];
      const double bx = row_x_[static_cast<std::size_t>(k) + 1];
      const double ay = row_y_[static_cast<std::size_t>(k)];
      const double by = row_y_[static_cast<std::size_t>(k) + 1];
      for (; c < end; ++c) {
        const double fx = static_cast<double>(rect_.x + c - cell_u0) / g;
        x[c] = (1.0 - fx) * ax + fx * bx;
        y[c] = (1.0 - fx) * ay + fx * by;
      }
    }
    if (!exact_needed) return;
    if (!exact_prepared_) {  // The rect's own columns, prepared once for every exact row.
      inverse_.PrepareColumns(canvas_, rect_.x, rect_.width, &exact_columns_);
      exact_prepared_ = true;
    }
    // Only the columns of the cells that are not interpolated, span by span: near an image's
    // edge most rows have some such cells, and mapping those whole rows exactly computed
    // every other pixel of them twice.
    for (int c = 0; c < rect_.width;) {
      const int k = FloorDiv(rect_.x + c, g) - kc0_;
      const int end = std::min(rect_.width, (k + kc0_) * g + g - rect_.x);
      if (cell_ok[k]) {
        c = end;
        continue;
      }
      int span_end = end;  // Merge the following exact cells into one span.
      while (span_end < rect_.width && !cell_ok[FloorDiv(rect_.x + span_end, g) - kc0_]) {
        span_end = std::min(rect_.width, (FloorDiv(rect_.x + span_end, g) + 1) * g - rect_.x);
      }
      inverse_.MapRow(canvas_, exact_columns_, v, c, span_end - c, x, y);
      c = span_end;
    }
  }

 private:
  // Whether the cell with upper-left knot (kr, k) is interpolated: all corners mapped, knot
  // steps within kMaxKnotStepPx (steeper means a near-singular map), and the bilinear error
  // estimated below kMapInterpolationTolerancePx. The estimate is the largest, over the four
  // corners, of (|second difference along u| + |along v|) / 8 of either coordinate: linear
  // interpolation over h errs by h^2 |f''| / 8, and the second difference is h^2 f''. False
  // next to a horizon (NaN, infinities, huge curvature).
  bool CellOk(int kr, int k) const {
    const auto at = [this](const std::vector<double>& m, int r, int c) {
      return m[static_cast<std::size_t>(r) * num_kc_ + c];
    };
    double step = 0.0, error = 0.0;
    for (const std::vector<double>* m : {&knot_x_, &knot_y_}) {
      step += std::abs(at(*m, kr, k + 1) - at(*m, kr, k)) +
              std::abs(at(*m, kr + 1, k) - at(*m, kr, k)) +
              std::abs(at(*m, kr + 1, k + 1) - at(*m, kr + 1, k)) +
              std::abs(at(*m, kr + 1, k + 1) - at(*m, kr, k + 1));
      for (int r = kr; r <= kr + 1; ++r) {
        for (int c = k; c <= k + 1; ++c) {
          const double centre = 2.0 * at(*m, r, c);
          const double second = std::abs(at(*m, r, c - 1) - centre + at(*m, r, c + 1)) +
                                std::abs(at(*m, r - 1, c) - centre + at(*m, r + 1, c));
          error = std::max(error, second / 8.0);
        }
      }
    }
    return step <= kMaxKnotStepPx && error <= kMapInterpolationTolerancePx;  // NaN: false.
  }

  const InverseMap& inverse_;
  const CanvasBounds& canvas_;
  cv::Rect rect_;
  int kc0_ = 0, kr0_ = 0, num_kc_ = 0;
  std::vector<double> knot_x_, knot_y_;  // num_kr x num_kc knots, row-major.
  std::vector<char> cell_ok_;            // Per knot cell (upper-left knot index): interpolated.
  // Per MapRow call (MapRow is const for callers; one mapper per thread).
  mutable std::vector<double> row_x_, row_y_;
  mutable InverseMap::Columns exact_columns_;  // Rows with exact cells: prepared on first use.
  mutable bool exact_prepared_ = false;
};

}  // namespace convexstitch::internal
