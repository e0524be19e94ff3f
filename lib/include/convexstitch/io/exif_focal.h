// The focal length in pixels that an image's EXIF tags imply, as a prior for the rotation
// model's alignment (stitching/alignment.h). The rules are Hugin's (SrcPanoImage::readEXIF,
// calcHFOV), with the 35 mm equivalent tried first (see FocalFromExif).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/io/image_attribute.h"

namespace convexstitch {

// The EXIF tags that determine the focal length, as numbers (NaN or 0 = absent).
struct ExifFocalTags {
  double focal_length_mm = std::numeric_limits<double>::quiet_NaN();    // Exif:FocalLength
  double focal_length_35mm = std::numeric_limits<double>::quiet_NaN();  // ...In35mmFilm
  // Exif:FocalPlaneXResolution: the sensor's pixels per resolution unit along the stored
  // image's x axis, for the camera's own pixel grid.
  double focal_plane_x_resolution = std::numeric_limits<double>::quiet_NaN();
  // Exif:FocalPlaneResolutionUnit: 2 inch (the EXIF default when absent), 3 cm, 4 mm, 5 um
  // (4 and 5 as in TIFF/EP and Hugin); 1 (no absolute unit) and others are unusable.
  int focal_plane_resolution_unit = 0;
  // Exif:PixelXDimension / PixelYDimension: the size of the image the camera wrote, to which
  // the focal plane resolution refers (0 = absent: the image's own size).
  int pixel_x_dimension = 0;
  int pixel_y_dimension = 0;
};

// The tags above from attributes as LoadImageResult::attributes holds them (any numeric type,
// rationals included; the first element of arrays). The pixel dimensions are not among those
// attributes (they describe the input file): LoadImage fills them from the file itself.
ExifFocalTags ExifFocalTagsOf(const std::vector<ImageAttribute>& attributes);

// Plausibility bounds: a 35 mm equivalent focal length outside [5, 5000] mm, or a horizontal
// field of view of the upright image outside [1, 170] deg, is ignored with the reason noted.
inline constexpr double kMinExifFocal35mm = 5.0;
inline constexpr double kMaxExifFocal35mm = 5000.0;
inline constexpr double kMinExifFovDeg = 1.0;
inline constexpr double kMaxExifFovDeg = 170.0;
// The diagonal of the 36 x 24 mm frame that 35 mm equivalents (and crop factors) refer to.
inline constexpr double kFullFrameDiagonalMm = 43.266615305567875;

struct ExifFocal {
  // The focal length in pixels of the upright image at the size given to FocalFromExif;
  // 0 = none.
  double focal_px = 0.0;
  double equivalent_35mm = 0.0;  // Its 35 mm equivalent, mm (0 = none).
  // How it was derived ("EXIF 35 mm equivalent 50 mm (focal length 33.3 mm, crop factor
  // 1.5)"), or why the tags were ignored (each reason, "; "-separated); "" when the image has
  // none of the focal tags.
  std::string note;
  bool found() const { return focal_px > 0.0; }
};

// The focal length in pixels of an upright image of `upright_size` (its size at full
// resolution after the EXIF orientation), by the first rule that applies:
//  1. FocalLengthIn35mmFilm f35 > 0: the crop factor relates the sensor's diagonal to the
//     43.27 mm diagonal of the 36 x 24 mm frame (as Hugin's calcHFOV), and the image spans
//     the sensor: focal_px = f35 * diagonal_px / 43.27. The diagonal makes the rule
//     independent of the orientation (portrait or landscape) and, for 3:2 images, equal to
//     f35 * long side / 36 mm. FocalLength, if present, only gives the crop factor noted.
//  2. FocalLength f > 0 with FocalPlaneXResolution r > 0 and a usable unit (u mm): the
//     camera's pixel pitch is u / r mm, so focal_px = f r / u for the image the camera wrote,
//     scaled by the ratio of the long sides of this image and PixelX/YDimension (a resized
//     copy that kept its tags).
//  3. Otherwise none (a FocalLength alone gives no sensor size; the note says so).
// A rule whose tags are non-finite or <= 0, or whose result is implausible (the bounds
// above), is skipped with its reason in the note; the next rule is then tried. Throws
// PreconditionError for a non-positive size.
ExifFocal FocalFromExif(const ExifFocalTags& tags, const ImageSize& upright_size);

}  // namespace convexstitch
