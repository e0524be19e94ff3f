#include "convexstitch/geometry/normalization.h"

#include <Eigen/Dense>
#include <cmath>

#include "convexstitch/core/status.h"

namespace convexstitch {

std::optional<Eigen::Matrix3d> HartleyNormalization(std::span<const Point2> points,
                                                    std::span<const double> weights) {
  CONVEXSTITCH_CHECK(weights.empty() || weights.size() == points.size(),
                     "weights must be empty or have one entry per point");
  Point2 centroid = Point2::Zero();
  int count = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!weights.empty() && !(weights[i] > 0.0)) continue;
    centroid += points[i];
    ++count;
  }
  if (count == 0) return std::nullopt;
  centroid /= count;
  double mean_distance = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!weights.empty() && !(weights[i] > 0.0)) continue;
    mean_distance += (points[i] - centroid).norm();
  }
  mean_distance /= count;
  // Relative to the centroid's magnitude, a spread below ~1e-14 is rounding noise: no scale.
  const double scale_floor = 1e-14 * (1.0 + centroid.norm());
  if (!(mean_distance > scale_floor) || !std::isfinite(mean_distance)) return std::nullopt;
  const double s = std::sqrt(2.0) / mean_distance;
  Eigen::Matrix3d T;
  T << s, 0.0, -s * centroid.x(), 0.0, s, -s * centroid.y(), 0.0, 0.0, 1.0;
  return T;
}

Eigen::Matrix3d DenormalizeHomography(const Eigen::Matrix3d& H_normalized,
                                      const Eigen::Matrix3d& T_src,
                                      const Eigen::Matrix3d& T_dst) {
  return T_dst.inverse() * H_normalized * T_src;
}

Points2 TransformPoints(const Eigen::Matrix3d& T, std::span<const Point2> points) {
  Points2 out;
  out.reserve(points.size());
  const Eigen::Matrix2d A = T.topLeftCorner<2, 2>();
  const Eigen::Vector2d t = T.topRightCorner<2, 1>();
  for (const Point2& p : points) out.emplace_back(A * p + t);
  return out;
}

}  // namespace convexstitch
