// Compositing: warping at full resolution, gain compensation, seams, multi-band blending.
#pragma once

#include <string>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/io/image.h"
#include "convexstitch/stitching/camera.h"

namespace convexstitch {

enum class BlendMode {
  kMultiband,  // Burt & Adelson Laplacian pyramids of the seam-masked images (OpenCV's default).
  kFeather,    // Weighted mean, weights = distance to each image's border (ignores seams).
  kNone,       // Hard seams: each pixel from one image.
};
enum class SeamMode {
  kDistance,  // Each canvas pixel goes to the covering image for which it is farthest from
              // that image's border (distance transforms at seam resolution, bilinearly
              // upsampled); ties go to the lower image index.
  kGraphCut,  // Colour-difference graph cut at seam resolution. NOT IMPLEMENTED YET: falls
              // back to kDistance.
};

// Compositing of already aligned images. Memory: the warped images of all inputs are held at
// once (about (4 C + 1) bytes per ROI pixel, C = colour channels), plus 2 bytes per canvas
// pixel for the seam labels, plus for kMultiband 4/3 * 4 (C + 1) bytes per canvas pixel for the
// blending pyramids, plus the output, 4 (C + 1) bytes per canvas pixel.
struct ComposeOptions {
  BlendMode blend = BlendMode::kMultiband;
  SeamMode seam = SeamMode::kDistance;
  // Per-image, per-channel gains estimated on the overlaps before seams (Brown & Lowe 2007,
  // Sec. 6), from the mean intensities of the pairwise overlaps at seam resolution.
  bool gain_compensation = true;
  // The gain model's priors, in [0, 1] intensity units and in gain units: the standard
  // deviation of the normalized intensity error (B&L: 10 grey levels of 255) and of the gains
  // around 1 (B&L: 0.1). The gain prior leaves a fraction of about
  // 1 / (1 + 4 I^2 sigma_gain^2 / sigma_noise^2) of an exposure mismatch uncorrected (I = mean
  // overlap intensity) between two images: ~13 % at I = 0.5, ~20 % at I = 0.4 with these
  // defaults (a 25 % exposure step is corrected to ~4-6 %), and chains of images accumulate
  // it. OpenCV's GainCompensator uses the same prior. Raise sigma_gain to trust the data more
  // (1.0 leaves < 0.5 %).
  double gain_sigma_noise = 10.0 / 255.0;
  double gain_sigma_gain = 0.1;
  // kMultiband: 0 = derived like OpenCV's blend strength 5: blend_width = 5 % of
  // sqrt(canvas area), bands = max(1, ceil(log2(blend_width)) - 1); else the number of bands
  // (pyramid levels below full resolution), in [0, 24]. Either way it is reduced so that the
  // coarsest level keeps >= 8 px on the canvas's shorter side (0 bands = hard seams).
  int num_bands = 0;
  // Resolution at which gains and seams are computed, megapixels of the canvas (never upscaled).
  double seam_megapixels = 0.1;
  // Crop the output to the largest axis-aligned rectangle fully covered by images.
  bool crop = false;
  int num_threads = 1;  // >= 1. Results are bit-identical for every value.
  bool Validate(std::string* why) const;
};

// The axis-aligned canvas in surface coordinates that covers every image. Canvas pixel (u, v)
// is centred at surface point (x0 + u, y0 + v).
struct CanvasBounds {
  double x0 = 0.0, y0 = 0.0;  // Surface coordinate of canvas pixel (0, 0).
  int width_px = 0, height_px = 0;
};
// Bounds of the mapped image borders (the outer edges of the border pixels, sampled at least
// once per pixel): the canvas holds the pixel centres inside them (an identity mapping of a
// w x h image gives x0 = y0 = 0 and w x h). kImplausibleWarp when a border point has no surface
// point or the bounds are unbounded or larger than 2^30 px per side; kInvalidInput for an
// empty or malformed mapping. The caller applies its own megapixel budget.
struct CanvasResult {
  Status status = Status::kInvalidInput;
  std::string message;
  CanvasBounds bounds;
  bool ok() const { return status == Status::kOk; }
};
CanvasResult ComputeCanvas(const PanoramaMapping& mapping);

struct ComposeResult {
  Status status = Status::kInvalidInput;
  std::string message = "Compose() was not called.";
  // The panorama: the images' colour channels (alpha dropped; gray mixed with RGB becomes RGB)
  // plus one alpha/coverage channel: 1 where a source pixel's area covers the canvas pixel's
  // centre, else 0, with all channels 0 there. source_format is the highest of the inputs'
  // (uint8 < uint16 < float32); integer formats are clamped to [0, 1], float is not.
  Image panorama;
  CanvasBounds canvas;                     // After cropping.
  std::vector<std::vector<double>> gains;  // Per image, per channel (all 1 when disabled).
  int num_bands = 0;                       // Multiband levels actually used (0 for other modes).
  double seam_scale = 0.0;                 // Seam-resolution pixels per canvas pixel (<= 1).
  bool ok() const { return status == Status::kOk; }
};

// Renders the panorama of `images` (same order as mapping.cameras) on `canvas`: warps each
// image at full resolution (cv::remap bilinear, in tiles below remap's 32767 px limit),
// estimates and applies gains, finds seams, blends. Throws PreconditionError when the images
// do not match the mapping (count, size, null, inconsistent); kInvalidOptions, or
// kInvalidInput for an invalid canvas, incompatible channel counts, or no coverage at all.
ComposeResult Compose(const std::vector<const Image*>& images,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options = {});

}  // namespace convexstitch
