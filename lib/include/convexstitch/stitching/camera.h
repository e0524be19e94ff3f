// Per-image camera models of a panorama and the projections that map them to the output.
//
// Pixel frame (as everywhere, see io/image.h): x right, y down, the centre of the top-left
// pixel at (0, 0).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string_view>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

enum class MotionModel {
  kPlanar,    // A planar scene (scans, documents, facades, aerial mosaics): homographies to a
              // reference image's plane.
  kRotation,  // A camera turning about its centre: focal length + rotation per image.
  kAffine,    // Planar with affine maps (H_ref_from_image's last row 0 0 1): nadir aerial
              // mosaics over relief, scans (cv::Stitcher's SCANS mode). Rendered as planar:
              // PlanPanorama gives it a PanoramaMapping of kPlanar.
};
std::string_view MotionModelToString(MotionModel model);  // "planar", "rotation", "affine"
// Parses the names above; returns false for anything else (also for "auto", which is not a
// model but AlignmentOptions::auto_model).
bool MotionModelFromString(std::string_view name, MotionModel* model);

enum class ProjectionKind {
  kPlane,        // Rectilinear (the only one for the planar model).
  kCylindrical,  // Rotation model only.
  kSpherical,    // Rotation model only (equirectangular).
};
std::string_view ProjectionKindToString(ProjectionKind kind);  // "plane", "cylindrical", ...
// Parses the names above; returns false for anything else.
bool ProjectionKindFromString(std::string_view name, ProjectionKind* kind);

struct ImageCamera {
  // kPlanar: x_ref ~ H_ref_from_image x_image, in the reference image's pixel frame. The sign
  // matters: pixels with h3^T [x; 1] <= 0 lie beyond the reference plane's horizon and have no
  // surface point (AlignImages scales H so that the image centre has depth +1; the reference
  // image's H is the identity).
  // kRotation (filled by AlignImages for convenience, not used by PanoramaMapping): the
  // induced homography K_ref R_ref_from_image K^-1 into the reference image's pixels.
  Eigen::Matrix3d H_ref_from_image = Eigen::Matrix3d::Identity();
  // kRotation: a ray d (reference camera frame, z forward, y down) is seen at
  // x_image ~ K R_camera_from_ref d, K = [f 0 cx; 0 f cy; 0 0 1]. After wave correction the
  // "reference frame" is the straightened world frame (see AlignmentOptions::wave_correction).
  // AlignImages puts the principal point at the image centre ((w - 1) / 2, (h - 1) / 2) for
  // both models; focal_px stays 0 and R the identity for kPlanar.
  double focal_px = 0.0;
  Point2 principal_point_px = Point2::Zero();
  Eigen::Matrix3d R_camera_from_ref = Eigen::Matrix3d::Identity();

  Eigen::Matrix3d K() const;
};

// Maps image pixels to the panorama surface and back, for all images of one panorama. The
// surface is in output pixels up to a translation (the canvas origin):
//   kPlane:       s = scale * pi(H_ref_from_image x) for kPlanar; for kRotation the reference
//                 camera's image plane at focal `scale`: s = scale * (d_x / d_z, d_y / d_z).
//   kCylindrical: s = scale * (atan2(d_x, d_z), d_y / hypot(d_x, d_z)).
//   kSpherical:   s = scale * (atan2(d_x, d_z), asin(d_y / |d|)).
// A value type: cheap to copy, no references.
struct PanoramaMapping {
  MotionModel model = MotionModel::kPlanar;
  ProjectionKind projection = ProjectionKind::kPlane;
  double scale = 1.0;  // Output pixels per surface unit (kRotation: usually the median focal).
  std::vector<ImageCamera> cameras;
  std::vector<ImageSize> image_sizes;

  // std::nullopt where the point has no image (behind the camera, outside the projection's
  // domain -- longitude beyond +-pi, latitude beyond +-pi/2 -- or mapped to infinity or
  // beyond the horizon). Throws PreconditionError for an image index out of range, a
  // non-positive scale, kPlanar with a projection other than kPlane, or kRotation with a
  // non-positive focal length. `image_sizes` is not used by these two functions.
  std::optional<Point2> ImageToSurface(int image, const Point2& pixel) const;
  std::optional<Point2> SurfaceToImage(int image, const Point2& surface) const;
};

}  // namespace convexstitch
