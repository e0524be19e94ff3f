#include "convexstitch/stitching/camera.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "convexstitch/core/status.h"
#include "internal/enum_names.h"

namespace convexstitch {
namespace {

// Below this |z| a homogeneous point or a ray is treated as lying at infinity / on the image
// plane's horizon (the same threshold as ApplyHomography).
constexpr double kMinDepth = 1e-300;

// Checks shared by both directions; violations are programmer errors (a malformed mapping).
void CheckCamera(const PanoramaMapping& mapping, int image) {
  CONVEXSTITCH_CHECK(image >= 0 && image < static_cast<int>(mapping.cameras.size()),
                     "image index " + std::to_string(image) + " out of range [0, " +
                         std::to_string(mapping.cameras.size()) + ")");
  CONVEXSTITCH_CHECK(std::isfinite(mapping.scale) && mapping.scale > 0.0,
                     "PanoramaMapping::scale must be positive and finite");
  if (mapping.model == MotionModel::kPlanar) {
    CONVEXSTITCH_CHECK(mapping.projection == ProjectionKind::kPlane,
                       "the planar motion model supports only the plane projection");
  } else {
    const double f = mapping.cameras[image].focal_px;
    CONVEXSTITCH_CHECK(
        std::isfinite(f) && f > 0.0,
        "rotation model: camera " + std::to_string(image) + " needs a positive focal length");
  }
}

// Unit ray (reference camera frame) -> surface point, before the output scale.
std::optional<Point2> ProjectRay(ProjectionKind projection, const Eigen::Vector3d& d) {
  switch (projection) {
    case ProjectionKind::kPlane:
      // Only the half-space in front of the reference camera has an image on its plane.
      if (!(d.z() > kMinDepth)) return std::nullopt;
      return Point2(d.x() / d.z(), d.y() / d.z());
    case ProjectionKind::kCylindrical: {
      const double r = std::hypot(d.x(), d.z());
      if (!(r > kMinDepth)) return std::nullopt;  // The cylinder's axis.
      return Point2(std::atan2(d.x(), d.z()), d.y() / r);
    }
    case ProjectionKind::kSpherical: {
      const double n = d.norm();
      if (!(n > kMinDepth)) return std::nullopt;
      // Clamp against rounding: |d_y| / |d| may exceed 1 by an ulp.
      return Point2(std::atan2(d.x(), d.z()), std::asin(std::clamp(d.y() / n, -1.0, 1.0)));
    }
  }
  return std::nullopt;
}

// Surface point (before the output scale) -> ray in the reference camera frame, or nullopt
// outside the projection's domain (longitude beyond +-pi, latitude beyond +-pi/2).
std::optional<Eigen::Vector3d> UnprojectSurface(ProjectionKind projection, const Point2& u) {
  constexpr double kPi = std::numbers::pi;
  switch (projection) {
    case ProjectionKind::kPlane:
      return Eigen::Vector3d(u.x(), u.y(), 1.0);
    case ProjectionKind::kCylindrical:
      if (!(std::abs(u.x()) <= kPi) || !std::isfinite(u.y())) return std::nullopt;
      return Eigen::Vector3d(std::sin(u.x()), u.y(), std::cos(u.x()));
    case ProjectionKind::kSpherical: {
      if (!(std::abs(u.x()) <= kPi) || !(std::abs(u.y()) <= kPi / 2)) return std::nullopt;
      const double c = std::cos(u.y());
      return Eigen::Vector3d(std::sin(u.x()) * c, std::sin(u.y()), std::cos(u.x()) * c);
    }
  }
  return std::nullopt;
}

}  // namespace

std::string_view MotionModelToString(MotionModel model) {
  switch (model) {
    case MotionModel::kPlanar:
      return "planar";
    case MotionModel::kRotation:
      return "rotation";
    case MotionModel::kAffine:
      return "affine";
  }
  return "unknown";
}

std::string_view ProjectionKindToString(ProjectionKind kind) {
  switch (kind) {
    case ProjectionKind::kPlane:
      return "plane";
    case ProjectionKind::kCylindrical:
      return "cylindrical";
    case ProjectionKind::kSpherical:
      return "spherical";
  }
  return "unknown";
}

bool ProjectionKindFromString(std::string_view name, ProjectionKind* kind) {
  return internal::EnumFromName(
      name, {ProjectionKind::kPlane, ProjectionKind::kCylindrical, ProjectionKind::kSpherical},
      &ProjectionKindToString, kind);
}

Eigen::Matrix3d ImageCamera::K() const {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = focal_px;
  K(1, 1) = focal_px;
  K(0, 2) = principal_point_px.x();
  K(1, 2) = principal_point_px.y();
  return K;
}

std::optional<Point2> PanoramaMapping::ImageToSurface(int image, const Point2& pixel) const {
  CheckCamera(*this, image);
  if (!pixel.allFinite()) return std::nullopt;
  const ImageCamera& camera = cameras[image];
  if (model == MotionModel::kPlanar) {
    // A non-positive depth means the pixel lies beyond the reference plane's horizon; its
    // dehomogenized image would be a mirrored, meaningless point.
    const Eigen::Vector3d q = camera.H_ref_from_image * pixel.homogeneous();
    if (!(q.z() > kMinDepth)) return std::nullopt;
    return Point2(scale * q.hnormalized());
  }
  // The camera ray K^-1 x has z = 1 > 0, so every pixel is in front of its own camera.
  const Eigen::Vector3d ray_camera((pixel.x() - camera.principal_point_px.x()) / camera.focal_px,
                                   (pixel.y() - camera.principal_point_px.y()) / camera.focal_px,
                                   1.0);
  const Eigen::Vector3d d = camera.R_camera_from_ref.transpose() * ray_camera;
  const std::optional<Point2> u = ProjectRay(projection, d);
  if (!u) return std::nullopt;
  return Point2(scale * *u);
}

std::optional<Point2> PanoramaMapping::SurfaceToImage(int image, const Point2& surface) const {
  CheckCamera(*this, image);
  if (!surface.allFinite()) return std::nullopt;
  const ImageCamera& camera = cameras[image];
  const Point2 u = surface / scale;
  if (model == MotionModel::kPlanar) {
    // H is invertible for any accepted alignment; a singular one has no inverse image.
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(camera.H_ref_from_image);
    if (!lu.isInvertible()) return std::nullopt;
    // H (x / x_z) = [u; 1] / x_z, so the forward depth of the result is 1 / x_z: it must be
    // positive for the pixel to be one that ImageToSurface maps to u.
    const Eigen::Vector3d x = lu.solve(u.homogeneous());
    if (!(x.z() > kMinDepth)) return std::nullopt;
    return Point2(x.hnormalized());
  }
  const std::optional<Eigen::Vector3d> d = UnprojectSurface(projection, u);
  if (!d) return std::nullopt;
  const Eigen::Vector3d ray_camera = camera.R_camera_from_ref * *d;
  if (!(ray_camera.z() > kMinDepth)) return std::nullopt;  // Behind the camera.
  const Point2 pixel(
      camera.focal_px * ray_camera.x() / ray_camera.z() + camera.principal_point_px.x(),
      camera.focal_px * ray_camera.y() / ray_camera.z() + camera.principal_point_px.y());
  if (!pixel.allFinite()) return std::nullopt;
  return pixel;
}

bool MotionModelFromString(std::string_view name, MotionModel* model) {
  return internal::EnumFromName(
      name, {MotionModel::kPlanar, MotionModel::kRotation, MotionModel::kAffine},
      &MotionModelToString, model);
}

}  // namespace convexstitch
