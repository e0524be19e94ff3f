// Synthetic stitching inputs with known geometry: views cut out of a procedural texture by
// known homographies (planar model), or rendered from a camera turning in place with known
// focal length and rotations (rotation model).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/geometry/homography.h"
#include "convexstitch/io/image.h"
#include "convexstitch/stitching/camera.h"

namespace convexstitch::test {

// A feature-rich RGB texture: multi-octave value noise plus random sharp-edged discs and
// rectangles. Deterministic in `seed`.
Image MakeTexture(int width_px, int height_px, std::uint64_t seed);

// Bilinear sample of channel c at (x, y) in the pixel-centre frame; 0 outside.
float SampleBilinear(const Image& image, double x, double y, int c);

struct PlanarViews {
  Image world;
  std::vector<Image> views;
  // x_world ~ H_world_from_view[i] x_view.
  std::vector<Eigen::Matrix3d> H_world_from_view;
};

// `num_views` views of `width_px` x `height_px` laid out left to right over the texture with
// about `overlap` fractional overlap, each with a mild random perspective (up to ~8% corner
// displacement) and rotation (up to 4 degrees).
PlanarViews MakePlanarViews(
    int num_views, int width_px, int height_px, double overlap, std::uint64_t seed);

struct RotationViews {
  std::vector<Image> views;
  // The equirectangular texture the views were rendered from: texel (u, v) is longitude
  // u / 10 - span_deg / 2 and latitude v / 10 - 45 degrees (10 texels per degree).
  Image texture;
  double span_deg = 0.0;
  double focal_px = 0.0;
  // x_view ~ K R_camera_from_world[i] d_world, K = [f 0 (w-1)/2; 0 f (h-1)/2; 0 0 1].
  std::vector<Eigen::Matrix3d> R_camera_from_world;
};

// A camera turning about the vertical axis in steps of `yaw_step_deg`, alternating pitch of
// +-`pitch_deg`, with horizontal field of view `hfov_deg`, looking at a spherical texture.
// The texture value seen along world ray d (bilinear; channel c).
float SampleTextureAlongRay(const RotationViews& views, const Eigen::Vector3d& d_world, int c);

RotationViews MakeRotationViews(int num_views,
                                int width_px,
                                int height_px,
                                double hfov_deg,
                                double yaw_step_deg,
                                double pitch_deg,
                                std::uint64_t seed);

// A nadir aerial set (issue 16, item 4): a camera at `altitude` over textured ground with
// relief, looking straight down up to a small tilt and yaw, on a grid of positions.
// World frame: X, Y = texel coordinates of `ground` (x right, y down), Z = X x Y points down
// into the ground, so the camera looks along +Z; the ground surface is Z = -Height(X, Y) with
// Height >= 0 towards the camera (mean `mean_height`). A view pixel x sees the world point P
// with x ~ K R_camera_from_world[i] (P - centre[i]), K = [f 0 (w-1)/2; 0 f (h-1)/2; 0 0 1].
struct NadirViews {
  Image ground;  // The texture draped over the height field.
  ImageSize size;
  double focal_px = 0.0;
  double altitude = 0.0;     // Camera height over Z = 0, in texels.
  double relief = 0.0;       // Peak-to-peak height, in texels.
  double mean_height = 0.0;  // Mean of Height over the ground (the best single plane).
  std::vector<Eigen::Matrix3d> R_camera_from_world;
  std::vector<Eigen::Vector3d> centre_world;
  std::vector<Image> views;         // Rendered (empty unless MakeNadirViews was asked to).
  std::vector<double> hill_params;  // Per hill: X and Y wavelengths, X and Y phases.

  double Height(double X, double Y) const;
  // The ground point that view i's pixel sees (the ray intersected with the height field),
  // nullopt outside the ground texture.
  std::optional<Eigen::Vector3d> GroundPoint(int view, const Point2& pixel) const;
  // The pixel of view i that sees world point P (nullopt behind the camera).
  std::optional<Point2> Project(int view, const Eigen::Vector3d& P) const;
  // x_plane ~ H x_view for the plane Z = -mean_height in ground texels: the truth a planar or
  // affine mosaic approximates (exact without relief).
  Eigen::Matrix3d H_plane_from_view(int view) const;
};

// cols x rows views of width_px x height_px (f = 0.9 width_px, altitude = f: about one texel
// per pixel), stepped by (1 - overlap) of the footprint, each tilted by up to `tilt_deg` about
// x and y and turned by up to `yaw_deg`; relief = relief_fraction x altitude peak to peak (a
// smooth field of a few hills). Views are rendered only when `render`.
NadirViews MakeNadirViews(int cols,
                          int rows,
                          int width_px,
                          int height_px,
                          double overlap,
                          double relief_fraction,
                          double tilt_deg,
                          double yaw_deg,
                          bool render,
                          std::uint64_t seed);

// The size of the plane canvas of images of `sizes` mapped by x_world ~ H_world_from_image[i]
// x into the frame of image `reference` (the bounding box of every image's border, sampled
// 32 times per side, as PlanPanorama's planar canvas at scale 1).
Eigen::Vector2d PlaneCanvasSize(const std::vector<Eigen::Matrix3d>& H_world_from_image,
                                const std::vector<ImageSize>& sizes,
                                int reference);

struct TruthPsnr {
  double psnr_db = 0.0;
  long long num_samples = 0;
};

// PSNR (peak 1) of the colour channels of a rendered rotation panorama `out` (with alpha)
// against the texture of `truth`, at every second pixel covered with a 4 px margin: the
// recovered `mapping` (cameras of truth's views `images`, in order) takes output pixel p, at
// surface point p + surface_of_pixel0, to a pixel of a view (2 px inside it), and the TRUE
// camera of that view gives the world ray whose texture value the panorama should show there.
TruthPsnr RotationPanoramaPsnr(const Image& out,
                               const PanoramaMapping& mapping,
                               const std::vector<int>& images,
                               const Eigen::Vector2d& surface_of_pixel0,
                               const RotationViews& truth);

}  // namespace convexstitch::test
