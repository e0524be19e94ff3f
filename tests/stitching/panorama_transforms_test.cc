// PanoramaTransforms against the mapping the compositor uses: an image point mapped by
// H_pano_from_image lands where PanoramaMapping::ImageToSurface, shifted by the output canvas'
// origin, puts it.
#include "convexstitch/stitching/panorama_transforms.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"

namespace convexstitch {
namespace {

// Two 200 x 100 images on a planar scene: the second shifted, slightly rotated and in
// perspective with respect to the reference, at a surface scale of 0.75.
PanoramaMapping PlanarMapping() {
  PanoramaMapping mapping;
  mapping.model = MotionModel::kPlanar;
  mapping.projection = ProjectionKind::kPlane;
  mapping.scale = 0.75;
  ImageCamera reference;
  ImageCamera second;
  second.H_ref_from_image << 0.98, -0.05, 150.0, 0.04, 1.01, 12.0, 1e-4, -2e-4, 1.0;
  mapping.cameras = {reference, second};
  mapping.image_sizes = {ImageSize{200, 100}, ImageSize{200, 100}};
  return mapping;
}

TEST(PanoramaTransforms, PlanarHomographyMapsImagePointsOntoTheOutputCanvas) {
  const PanoramaMapping mapping = PlanarMapping();
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  // The full canvas and a cropped one (origin moved inside it), as the report sees them.
  CanvasBounds cropped = canvas.bounds;
  cropped.x0 += 7.0;
  cropped.y0 += 3.0;
  cropped.width_px -= 20;
  cropped.height_px -= 10;
  for (const CanvasBounds& output : {canvas.bounds, cropped}) {
    const std::vector<ImageToPanoramaTransform> transforms = PanoramaTransforms(mapping, output);
    ASSERT_EQ(transforms.size(), 2u);
    for (int i = 0; i < 2; ++i) {
      const ImageToPanoramaTransform& t = transforms[static_cast<size_t>(i)];
      EXPECT_TRUE(t.is_homography);
      EXPECT_EQ(t.surface_scale, 0.75);
      EXPECT_EQ(t.surface_origin, Eigen::Vector2d(output.x0, output.y0));
      for (const Point2& p : {Point2(0, 0), Point2(199, 0), Point2(37.5, 81.25), Point2(199, 99)}) {
        const std::optional<Point2> surface = mapping.ImageToSurface(i, p);
        ASSERT_TRUE(surface.has_value());
        const Point2 expected = *surface - Point2(output.x0, output.y0);
        const Eigen::Vector3d x = t.H_pano_from_image * p.homogeneous();
        const Point2 mapped = x.hnormalized();
        EXPECT_NEAR(mapped.x(), expected.x(), 1e-9) << "image " << i << " at " << p.transpose();
        EXPECT_NEAR(mapped.y(), expected.y(), 1e-9) << "image " << i << " at " << p.transpose();
      }
    }
  }
  // The reference image's pixel (0, 0) is at surface (0, 0): output pixel -origin.
  const auto transforms = PanoramaTransforms(mapping, canvas.bounds);
  EXPECT_EQ(transforms[0].H_pano_from_image(0, 2), -canvas.bounds.x0);
  EXPECT_EQ(transforms[0].H_pano_from_image(1, 2), -canvas.bounds.y0);
}

TEST(PanoramaTransforms, RotationModelGivesCameraAndSurface) {
  PanoramaMapping mapping;
  mapping.model = MotionModel::kRotation;
  mapping.projection = ProjectionKind::kSpherical;
  mapping.scale = 400.0;
  ImageCamera camera;
  camera.focal_px = 400.0;
  camera.principal_point_px = Point2(99.5, 49.5);
  camera.R_camera_from_ref = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  mapping.cameras = {ImageCamera{.focal_px = 400.0, .principal_point_px = Point2(99.5, 49.5)},
                     camera};
  mapping.image_sizes = {ImageSize{200, 100}, ImageSize{200, 100}};
  const CanvasBounds output{.x0 = -120.0, .y0 = -60.0, .width_px = 300, .height_px = 120};
  const std::vector<ImageToPanoramaTransform> transforms = PanoramaTransforms(mapping, output);
  ASSERT_EQ(transforms.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const ImageToPanoramaTransform& t = transforms[static_cast<size_t>(i)];
    const ImageCamera& cam = mapping.cameras[static_cast<size_t>(i)];
    EXPECT_FALSE(t.is_homography);
    EXPECT_EQ(t.K, cam.K());
    EXPECT_EQ(t.R_camera_from_ref, cam.R_camera_from_ref);
    EXPECT_EQ(t.surface_scale, 400.0);
    EXPECT_EQ(t.surface_origin, Eigen::Vector2d(-120.0, -60.0));
    // The documented formula reproduces the mapping: scale * sphere(R^T K^-1 x) - origin.
    const Point2 p(150.0, 20.0);
    const Eigen::Vector3d d = t.R_camera_from_ref.transpose() * t.K.inverse() * p.homogeneous();
    const Point2 s =
        t.surface_scale * Point2(std::atan2(d.x(), d.z()), std::asin(d.y() / d.norm()));
    const std::optional<Point2> surface = mapping.ImageToSurface(i, p);
    ASSERT_TRUE(surface.has_value());
    EXPECT_NEAR((s - t.surface_origin).x(), (*surface - t.surface_origin).x(), 1e-9);
    EXPECT_NEAR((s - t.surface_origin).y(), (*surface - t.surface_origin).y(), 1e-9);
  }
}

TEST(PanoramaTransforms, EmptyMappingGivesNoTransforms) {
  EXPECT_TRUE(PanoramaTransforms(PanoramaMapping{}, CanvasBounds{}).empty());
}

}  // namespace
}  // namespace convexstitch
