// Per image of a panorama, the transform from its pixels into the OUTPUT file's pixels: what a
// report or an embedding application needs to place image points on the written panorama.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"

namespace convexstitch {

struct ImageToPanoramaTransform {
  // True for the planar model on the plane projection: the whole mapping is one homography,
  // x_pano ~ H_pano_from_image x_image (output pixels, centre of the top-left pixel at (0, 0)).
  // Otherwise the mapping is not projective and is given by the camera and the surface:
  // output pixel = surface_scale * projection(R_camera_from_ref^T K^-1 x_image) - surface_origin
  // (see PanoramaMapping), and H_pano_from_image is the identity.
  bool is_homography = false;
  Eigen::Matrix3d H_pano_from_image = Eigen::Matrix3d::Identity();
  // The camera (kRotation; for kPlanar K has focal 0 and R is the identity) and the surface.
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_camera_from_ref = Eigen::Matrix3d::Identity();
  double surface_scale = 1.0;  // Output pixels per surface unit.
  Eigen::Vector2d surface_origin =
      Eigen::Vector2d::Zero();  // Surface point of output pixel (0, 0).
};

// One transform per camera of `mapping`, in its order, for the panorama rendered on
// `output_canvas` (ComposeResult::canvas: after --crop it is the cropped canvas). The planar
// homography is T_pano_from_surface * diag(scale, scale, 1) * H_ref_from_image.
std::vector<ImageToPanoramaTransform> PanoramaTransforms(const PanoramaMapping& mapping,
                                                         const CanvasBounds& output_canvas);

}  // namespace convexstitch
