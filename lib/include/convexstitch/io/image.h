// The convexstitch image type and small image operations (grayscale conversion, resizing).
//
// Pixel frame used by every convexstitch module: x to the right, y down, in pixels, with the
// CENTRE of the top-left pixel at (0, 0) (the OpenCV keypoint convention). Pixel (col, row) thus
// covers [col - 0.5, col + 0.5] x [row - 0.5, row + 0.5].
//
// This header depends on the standard library only; OpenImageIO and OpenCV stay in the .cc
// files of the io module.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "convexstitch/core/image_size.h"

namespace convexstitch {

// Sample type of an image file. Pixels in memory are always float; the format records the
// file's bit depth so that a later SaveImage can write the same depth back.
enum class PixelFormat {
  kUInt8,    // 8-bit unsigned integer samples.
  kUInt16,   // 16-bit unsigned integer samples.
  kFloat32,  // Floating-point samples (half, float or double files; signed integer files,
             // whose codes OpenImageIO maps to [-1, 1]; 32-bit integer files).
};

// Stable lower-case name: "uint8", "uint16", "float32".
std::string_view PixelFormatToString(PixelFormat format);
// Parses the names above; returns false for anything else.
bool PixelFormatFromString(std::string_view name, PixelFormat* format);
// Bytes of one sample of that type in a file or a code buffer: 1, 2 or 4.
std::size_t BytesPerSample(PixelFormat format);
// `count` integer codes of `format` (kUInt8 or kUInt16, native byte order) as the values
// k * (1 / 255) or k * (1 / 65535) in float: the one conversion of codes back to values, so
// that every path from the same codes gets the same bits. Other formats throw.
void CodesToValues(PixelFormat format, const void* codes, std::size_t count, float* values);

// An image in memory: interleaved float samples, row-major, no padding. Sample (x, y, c) is
// pixels[(y * width_px + x) * channels + c]. Integer file formats are scaled to [0, 1]
// (0 -> 0, 255 or 65535 -> 1); floating-point files keep their values (HDR values above 1 and
// negative values are preserved). Values are the file's encoded values: no colour-space or
// gamma conversion is applied.
struct Image {
  int width_px = 0;
  int height_px = 0;
  int channels = 0;  // 1 gray, 2 gray+alpha, 3 RGB, 4 RGBA, or any other count.
  PixelFormat source_format = PixelFormat::kFloat32;
  std::vector<float> pixels;

  // A zero-filled image; throws PreconditionError for negative sizes or channels < 1.
  static Image Zeros(int width_px,
                     int height_px,
                     int channels,
                     PixelFormat source_format = PixelFormat::kFloat32);

  bool empty() const { return width_px <= 0 || height_px <= 0 || channels <= 0; }
  std::size_t num_pixels() const {
    return static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  }
  // Index of sample (x, y, c) in `pixels`; no bounds check.
  std::size_t Index(int x, int y, int c = 0) const {
    return (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) +
            static_cast<std::size_t>(x)) *
               static_cast<std::size_t>(channels) +
           static_cast<std::size_t>(c);
  }
  float& at(int x, int y, int c = 0) { return pixels[Index(x, y, c)]; }
  float at(int x, int y, int c = 0) const { return pixels[Index(x, y, c)]; }
  // True if the dimensions are non-negative and pixels.size() == width * height * channels.
  bool IsConsistent() const;
};

// Pixels in the caller's memory, described, not owned: interleaved samples of `format`
// (integer codes unscaled, or float values), `channels` per pixel (1 grey, 2 grey + alpha,
// 3 RGB, 4 RGBA), rows `row_stride_bytes` apart (0 = packed: width_px * channels * the
// sample's bytes; a positive stride at least that, a multiple of the sample size). width_px
// and height_px are as stored; `orientation` is an EXIF orientation 1..8 (io/image_io.h,
// LoadImageOptions::apply_orientation) that turns the stored pixels upright, as a file's tag
// would. The memory must stay valid and unchanged while anything reads through the view
// (e.g. for the whole of a Stitch call).
struct ImageView {
  const void* data = nullptr;
  int width_px = 0;
  int height_px = 0;
  int channels = 0;
  PixelFormat format = PixelFormat::kUInt8;
  std::ptrdiff_t row_stride_bytes = 0;
  int orientation = 1;

  // The stride in bytes (row_stride_bytes, or the packed stride when it is 0).
  std::size_t stride_bytes() const;
  // A non-null `data`, a positive size, channels in [1, 4], a valid format, a stride as above
  // and orientation in [1, 8].
  bool Validate(std::string* why) const;
};

// Rec. 601 luma Y = 0.299 R + 0.587 G + 0.114 B of the first three channels, applied to the
// stored (gamma-encoded) values as JPEG and most feature detectors do. Images with one or two
// channels (gray, gray+alpha) return channel 0; alpha and extra channels are dropped. The
// result has one channel and keeps source_format. Throws PreconditionError if
// !image.IsConsistent().
Image ToGray(const Image& image);

// Resamples to exactly width_px x height_px (both >= 1). Downscaling averages the source area
// that each output pixel covers (box filter, cv::INTER_AREA); upscaling interpolates
// bilinearly. The two pixel frames are related by x_out + 0.5 = (x_in + 0.5) * width_out /
// width_in (and likewise for y). Throws PreconditionError for an empty/inconsistent image or a
// non-positive target size.
Image ResizeImage(const Image& image, int width_px, int height_px);

// Size that keeps the aspect ratio and has at most `megapixels` * 1e6 pixels, never larger
// than the input (no upscaling) and at least 1 x 1. Returns the input size when megapixels <= 0.
ImageSize SizeForMegapixels(int width_px, int height_px, double megapixels);

// ResizeImage to SizeForMegapixels(...): area-averaged downscaling to at most `megapixels`
// million pixels; returns a copy when the image is already small enough or megapixels <= 0.
Image ResizeToMegapixels(const Image& image, double megapixels);

}  // namespace convexstitch
