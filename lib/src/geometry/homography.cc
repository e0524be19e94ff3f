#include "convexstitch/geometry/homography.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace convexstitch {
namespace {
// Below this |w| a mapped point is treated as lying at infinity.
constexpr double kMinHomogeneousDepth = 1e-300;
}  // namespace

std::optional<Point2> ApplyHomography(const Eigen::Matrix3d& H_dst_from_src, const Point2& src) {
  const Eigen::Vector3d x = H_dst_from_src * src.homogeneous();
  if (!(std::abs(x.z()) > kMinHomogeneousDepth)) return std::nullopt;
  return Point2(x.x() / x.z(), x.y() / x.z());
}

double HomogeneousDepth(const Eigen::Matrix3d& H_dst_from_src, const Point2& src) {
  return H_dst_from_src.row(2).dot(src.homogeneous());
}

double ForwardTransferError(const Eigen::Matrix3d& H_dst_from_src,
                            const Point2& src,
                            const Point2& dst) {
  const std::optional<Point2> mapped = ApplyHomography(H_dst_from_src, src);
  if (!mapped) return std::numeric_limits<double>::infinity();
  return (*mapped - dst).norm();
}

double SymmetricTransferError(const Eigen::Matrix3d& H_dst_from_src,
                              const Eigen::Matrix3d& H_src_from_dst,
                              const Point2& src,
                              const Point2& dst) {
  return ForwardTransferError(H_dst_from_src, src, dst) +
         ForwardTransferError(H_src_from_dst, dst, src);
}

Eigen::Matrix3d NormalizeHomographyScale(const Eigen::Matrix3d& H) {
  const double norm = H.norm();
  if (!(norm > 0.0)) return H;
  Eigen::Matrix3d out = H / norm;
  if (out(2, 2) < 0.0) out = -out;
  return out;
}

Eigen::Matrix3d FixHomographySign(const Eigen::Matrix3d& H, const Point2& point) {
  return HomogeneousDepth(H, point) < 0.0 ? Eigen::Matrix3d(-H) : H;
}

}  // namespace convexstitch
