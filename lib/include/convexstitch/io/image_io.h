// Reading and writing image files (OpenImageIO inside; not exposed here).
//
// Supported: every format of the installed OpenImageIO; tested are JPEG, PNG and TIFF at 8 and
// 16 bits, float TIFF and OpenEXR. Errors are reported as Status::kIoError with a message that
// names the file and the reason (OpenImageIO's own error text is appended). The functions never
// print, never abort and do not touch OpenImageIO's process-global attributes; they are safe to
// call from several threads at once (OpenImageIO errors are per thread and are collected on the
// calling thread immediately).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/io/exif_focal.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_attribute.h"
#include "convexstitch/io/image_stream.h"

namespace convexstitch {

// Default of LoadImageOptions::max_input_megapixels: a gigapixel. Far above any camera (a 400 MP
// scan passes) but below what decompression bombs declare: a 7 KB PNG or a 5 KB JPEG can declare
// 60000 x 60000 px (3600 MP), which would take ~10 GB and ~30-50 s to decode. Pillow's anchor is
// ~179 MP; ours may be higher because registration decodes in bounded strips
// (max_decode_megabytes).
inline constexpr double kDefaultMaxInputMegapixels = 1000.0;

struct LoadImageOptions {
  // Rotate/flip the pixels so that the image appears upright, according to the EXIF
  // orientation tag (OpenImageIO attribute "Orientation", 1..8, with the EXIF / TIFF 6
  // meanings: stored (x, y) of a W x H file is displayed at 2: (W-1-x, y), 3: (W-1-x, H-1-y),
  // 4: (x, H-1-y), 5 (transpose): (y, x), 6 (90 degrees clockwise): (H-1-y, x), 7 (transverse):
  // (H-1-y, W-1-x), 8 (90 degrees counter-clockwise): (y, W-1-x); 5..8 swap width and height).
  // When false the pixels are returned in file order.
  bool apply_orientation = true;
  // > 0: return a copy downscaled to SizeForMegapixels(upright size, max_megapixels) (area
  // averaging, cv::INTER_AREA). Integer files are decoded and averaged in their own sample type
  // (the averages rounded to whole codes), so the full-resolution image never exists as float:
  // an 8-bit RGB file needs 3 bytes per pixel instead of 12 (twice that with an orientation).
  // 0 = full resolution.
  double max_megapixels = 0.0;
  // With max_megapixels > 0, for 8- and 16-bit files: also keep the full-resolution codes
  // (upright) in LoadImageResult::full_resolution, e.g. to compose from them without decoding
  // the file again (3 bytes per pixel for 8-bit RGB).
  bool keep_full_resolution = false;
  // Files whose header declares more than this many pixels (width x height / 1e6) are refused
  // before any pixel is decoded (kInvalidInput; the message names the declared size and this
  // option). 0 = no limit.
  double max_input_megapixels = kDefaultMaxInputMegapixels;
  // > 0 with max_megapixels > 0: when decoding the whole file at once would take more than
  // this many megabytes (its codes, twice with an EXIF rotation), the file is decoded in strips
  // of rows (or rows of tiles) that are area-averaged into the result as they arrive, so memory
  // stays within about this bound plus the result whatever the file's size, and truncated data
  // fail at the first missing strip. keep_full_resolution takes precedence (the caller asked
  // for the whole image). 0 = always decode the whole file at once.
  double max_decode_megabytes = 0.0;

  // max_megapixels, max_input_megapixels and max_decode_megabytes must be finite and >= 0.
  bool Validate(std::string* why) const;
};

struct LoadImageResult {
  Status status = Status::kIoError;
  std::string message = "LoadImage() was not called.";
  // The decoded image (meaningful only if ok()); upright when apply_orientation was set.
  Image image;
  // EXIF orientation found in the file (1 = upright, also when the tag is absent).
  int file_orientation = 1;
  // Size as stored in the file, before reorientation.
  int file_width_px = 0;
  int file_height_px = 0;
  // Full-resolution size after reorientation (image's size unless max_megapixels downscaled it).
  ImageSize full_size;
  // keep_full_resolution: the full-resolution codes (null for float files or when not asked).
  std::shared_ptr<const CodedImageSource> full_resolution;
  // OpenImageIO format name of the reader, e.g. "png", "jpeg", "tiff", "openexr".
  std::string format_name;
  // True if the file was decoded in strips (max_decode_megabytes) rather than whole.
  bool decoded_in_strips = false;
  // Problems that did not stop the load, one sentence each (e.g. an out-of-range EXIF
  // orientation treated as 1).
  std::vector<std::string> warnings;
  // Basic descriptive metadata found in the file, as {OpenImageIO attribute name, value as
  // text}, in the order of kCopiedMetadataNames (absent attributes are left out; numbers are
  // written in their shortest round-trip form, e.g. "2.8" for FNumber).
  std::vector<std::pair<std::string, std::string>> metadata;
  // All the file's metadata that still hold for the returned image, typed, in the file's order
  // (the order OpenImageIO lists them; deterministic): EXIF, GPS, IPTC, the XMP fields
  // OpenImageIO decodes, the ICC profile ("ICCProfile"). Left out: how the file is encoded
  // ("oiio:*", "jpeg:*", "png:*", "tiff:*", compression, ...), its pixel size, resolution and
  // thumbnails, what OpenImageIO derives from the ICC profile ("ICCProfile:*"), pixel
  // coordinates (Exif:SubjectArea/SubjectLocation), the identity and history of the input
  // document (Exif:ImageUniqueID, IPTC:DocumentID/InstanceID/OriginalDocumentID, stEvt:*,
  // stRef:*), raw development and crop settings (crs:*) and photo-sphere geometry (GPano:*).
  // "Orientation" is 1 when apply_orientation turned the pixels upright. An ICC profile that
  // is malformed, or whose colour space is not that of the returned channels (1-2 grey, 3-4
  // RGB; e.g. the CMYK profile of a CMYK JPEG), is left out with a warning. String arrays are
  // left out. Write them with SaveImageOptions::attributes.
  std::vector<ImageAttribute> attributes;
  // The focal length that the file's EXIF tags imply (io/exif_focal.h: FocalFromExif, with
  // PixelX/YDimension read from the file), in pixels of the full-resolution returned image
  // (full_size); none for views and files without the tags.
  ExifFocal exif_focal;

  bool ok() const { return status == Status::kOk; }
};

// The attributes LoadImage copies into LoadImageResult::metadata: who made the picture, with
// what and when, and the exposure. Deliberately small: orientation, sizes, colour and
// compression attributes describe the input file's pixels, not a stitched output's.
inline constexpr const char* kCopiedMetadataNames[] = {
    "Make", "Model", "Artist", "Copyright", "Software", "DateTime", "ExposureTime", "FNumber",
    "Exif:FocalLength",
    // The ISO speed: OpenImageIO 2.4 names EXIF tag 0x8827 by its EXIF 2.3 name.
    "Exif:PhotographicSensitivity", "Exif:ISOSpeedRatings", "Exif:DateTimeOriginal",
    "Exif:LensModel"};

// Images with more channels than this are refused (kInvalidInput): nothing that stitches has
// more, and the resampling (OpenCV) takes at most 512.
inline constexpr int kMaxChannels = 64;

// Reads the first subimage of `path` with all its channels (see Image for the value range).
// Missing files, directories, files that are not images, unsupported formats and truncated or
// corrupt files, deep and volume images give kIoError; files over max_input_megapixels or with
// more than kMaxChannels channels give kInvalidInput; invalid options give kInvalidOptions.
// An EXIF orientation outside 1..8 (0 is written by common photo software) is treated as 1
// (upright), as viewers do, with a warning. What OpenImageIO 2.4 converts: palette PNGs to RGB
// (RGBA with transparency), 1-, 2- and 4-bit PNGs to 8 bits, CMYK and YCCK JPEGs to RGB (an
// uncalibrated conversion: LoadImageResult::warnings says so); grey and grey + alpha files
// stay 1 and 2 channels (Y, A), which the stitching pipeline takes as grey.
LoadImageResult LoadImage(const std::string& path, const LoadImageOptions& options = {});

// As LoadImage, for pixels in the caller's memory (io/image.h): the same registration copy
// (max_megapixels: area averaging in the view's sample type, then scaled to [0, 1] as for a
// file of those codes), so a view and a file of the same pixels load identically.
// apply_orientation applies view.orientation. The view is read in place (never copied; with an
// orientation, once into the reoriented copy); keep_full_resolution and max_decode_megabytes
// are ignored (the view is its own full-resolution source: ImageViewSource). There are no
// metadata nor attributes; format_name is "memory". An invalid view (ImageView::Validate)
// gives kInvalidInput; views over max_input_megapixels likewise.
LoadImageResult LoadImageView(const ImageView& view, const LoadImageOptions& options = {});

struct SaveImageOptions {
  // Sample type to write. Unset: image.source_format if the file format can store it, else the
  // nearest one it can (JPEG: uint8; PNG: uint8/uint16; EXR: float; TIFF: all three). A format
  // that the file format cannot store gives kInvalidOptions.
  std::optional<PixelFormat> format;
  // JPEG quality, 1 (smallest) .. 100 (best). Ignored by other formats.
  int jpeg_quality = 95;
  // Deflate effort of TIFF (zip) and PNG files, 1 (fastest) .. 9 (smallest)
  // (ImageWriterOptions::deflate_level). Ignored by other formats.
  int deflate_level = 4;
  // Typed metadata written before `metadata` (ImageWriterOptions::attributes).
  std::vector<ImageAttribute> attributes;
  // Metadata written as string attributes, e.g. {"Make", "Canon"}, {"Software", "..."}
  // (ImageWriterOptions::metadata). Keys must not be empty.
  std::vector<std::pair<std::string, std::string>> metadata;

  bool Validate(std::string* why) const;
};

struct SaveImageResult {
  Status status = Status::kIoError;
  std::string message = "SaveImage() was not called.";
  PixelFormat written_format = PixelFormat::kUInt8;  // Meaningful only if ok().
  bool ok() const { return status == Status::kOk; }
};

// Writes `image` to `path`; the file format follows the extension (.png, .jpg/.jpeg, .tif/.tiff,
// .exr, ...; case-insensitive). Float samples are clamped to [0, 1] and rounded for integer
// formats. The data go to a temporary file in the same directory, which is renamed over `path`
// only after a successful write, so `path` is either the complete new image or untouched (and
// no temporary is left behind). An extension without an image writer and an unwritable
// location give kIoError; invalid options give kInvalidOptions. Throws PreconditionError if
// !image.IsConsistent() or image.empty().
SaveImageResult SaveImage(const std::string& path,
                          const Image& image,
                          const SaveImageOptions& options = {});

}  // namespace convexstitch
