#include "convexstitch/stitching/panorama_transforms.h"

namespace convexstitch {

std::vector<ImageToPanoramaTransform> PanoramaTransforms(const PanoramaMapping& mapping,
                                                         const CanvasBounds& output_canvas) {
  // Output pixel = surface point - canvas origin.
  Eigen::Matrix3d T_pano_from_surface = Eigen::Matrix3d::Identity();
  T_pano_from_surface(0, 2) = -output_canvas.x0;
  T_pano_from_surface(1, 2) = -output_canvas.y0;
  Eigen::Matrix3d S_surface_from_ref = Eigen::Matrix3d::Identity();
  S_surface_from_ref(0, 0) = S_surface_from_ref(1, 1) = mapping.scale;
  const bool is_homography =
      mapping.projection == ProjectionKind::kPlane && mapping.model == MotionModel::kPlanar;
  std::vector<ImageToPanoramaTransform> transforms;
  transforms.reserve(mapping.cameras.size());
  for (const ImageCamera& camera : mapping.cameras) {
    ImageToPanoramaTransform t;
    t.is_homography = is_homography;
    if (is_homography) {
      // Evaluated left to right as the report always did, so its numbers stay bit-identical.
      t.H_pano_from_image = T_pano_from_surface * S_surface_from_ref * camera.H_ref_from_image;
    }
    t.K = camera.K();
    t.R_camera_from_ref = camera.R_camera_from_ref;
    t.surface_scale = mapping.scale;
    t.surface_origin = Eigen::Vector2d(output_canvas.x0, output_canvas.y0);
    transforms.push_back(t);
  }
  return transforms;
}

}  // namespace convexstitch
