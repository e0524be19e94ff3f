#include "convexstitch/io/image.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "convexstitch/core/status.h"
#include "internal/enum_names.h"

namespace convexstitch {

std::string_view PixelFormatToString(PixelFormat format) {
  switch (format) {
    case PixelFormat::kUInt8:
      return "uint8";
    case PixelFormat::kUInt16:
      return "uint16";
    case PixelFormat::kFloat32:
      return "float32";
  }
  return "unknown";
}

std::size_t BytesPerSample(PixelFormat format) {
  switch (format) {
    case PixelFormat::kUInt8:
      return 1;
    case PixelFormat::kUInt16:
      return 2;
    case PixelFormat::kFloat32:
      return 4;
  }
  return 4;
}

void CodesToValues(PixelFormat format, const void* codes, std::size_t count, float* values) {
  CONVEXSTITCH_CHECK(format == PixelFormat::kUInt8 || format == PixelFormat::kUInt16,
                     "codes are 8- or 16-bit");
  if (format == PixelFormat::kUInt8) {
    const auto* src = static_cast<const std::uint8_t*>(codes);
    constexpr float kScale = 1.0f / 255.0f;
    for (std::size_t k = 0; k < count; ++k) values[k] = static_cast<float>(src[k]) * kScale;
  } else {
    const auto* src = static_cast<const std::uint16_t*>(codes);
    constexpr float kScale = 1.0f / 65535.0f;
    for (std::size_t k = 0; k < count; ++k) values[k] = static_cast<float>(src[k]) * kScale;
  }
}

Image Image::Zeros(int width_px, int height_px, int channels, PixelFormat source_format) {
  CONVEXSTITCH_CHECK(width_px >= 0 && height_px >= 0 && channels >= 1,
                     "bad image shape " + std::to_string(width_px) + "x" +
                         std::to_string(height_px) + "x" + std::to_string(channels));
  Image image;
  image.width_px = width_px;
  image.height_px = height_px;
  image.channels = channels;
  image.source_format = source_format;
  image.pixels.assign(image.num_pixels() * static_cast<std::size_t>(channels), 0.0f);
  return image;
}

bool Image::IsConsistent() const {
  return width_px >= 0 && height_px >= 0 && channels >= 0 &&
         pixels.size() == num_pixels() * static_cast<std::size_t>(channels);
}

std::size_t ImageView::stride_bytes() const {
  if (row_stride_bytes > 0) return static_cast<std::size_t>(row_stride_bytes);
  return static_cast<std::size_t>(std::max(width_px, 0)) *
         static_cast<std::size_t>(std::max(channels, 0)) * BytesPerSample(format);
}

bool ImageView::Validate(std::string* why) const {
  const auto fail = [why](std::string text) {
    if (why != nullptr) *why = std::move(text);
    return false;
  };
  if (format != PixelFormat::kUInt8 && format != PixelFormat::kUInt16 &&
      format != PixelFormat::kFloat32) {
    return fail("ImageView::format is not a PixelFormat value");
  }
  if (data == nullptr) return fail("ImageView::data is null");
  if (width_px < 1 || height_px < 1) {
    return fail("ImageView is " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                " px; both sides must be >= 1");
  }
  if (channels < 1 || channels > 4) {
    return fail("ImageView::channels must be 1, 2, 3 or 4, got " + std::to_string(channels));
  }
  const std::size_t sample = BytesPerSample(format);
  const std::size_t packed = static_cast<std::size_t>(width_px) * channels * sample;
  if (row_stride_bytes < 0 ||
      (row_stride_bytes > 0 && (static_cast<std::size_t>(row_stride_bytes) < packed ||
                                static_cast<std::size_t>(row_stride_bytes) % sample != 0))) {
    return fail("ImageView::row_stride_bytes must be 0 or a multiple of " + std::to_string(sample) +
                " >= " + std::to_string(packed) + ", got " + std::to_string(row_stride_bytes));
  }
  if (orientation < 1 || orientation > 8) {
    return fail("ImageView::orientation must be in [1, 8], got " + std::to_string(orientation));
  }
  return true;
}

Image ToGray(const Image& image) {
  CONVEXSTITCH_CHECK(image.IsConsistent(), "pixel buffer does not match the image shape");
  Image gray = Image::Zeros(image.width_px, image.height_px, 1, image.source_format);
  if (image.channels == 0) return gray;
  const std::size_t n = image.num_pixels();
  const std::size_t stride = static_cast<std::size_t>(image.channels);
  const float* src = image.pixels.data();
  if (image.channels >= 3) {
    // Rec. 601 luma weights (ITU-R BT.601), the weights of JPEG and of cv::COLOR_RGB2GRAY.
    for (std::size_t i = 0; i < n; ++i, src += stride) {
      gray.pixels[i] = 0.299f * src[0] + 0.587f * src[1] + 0.114f * src[2];
    }
  } else {
    for (std::size_t i = 0; i < n; ++i, src += stride) gray.pixels[i] = src[0];
  }
  return gray;
}

Image ResizeImage(const Image& image, int width_px, int height_px) {
  CONVEXSTITCH_CHECK(image.IsConsistent() && !image.empty(),
                     "ResizeImage needs a non-empty, consistent image");
  CONVEXSTITCH_CHECK(width_px >= 1 && height_px >= 1, "target size must be positive");
  CONVEXSTITCH_CHECK(image.channels <= CV_CN_MAX, "too many channels for cv::resize");
  Image out = Image::Zeros(width_px, height_px, image.channels, image.source_format);
  if (width_px == image.width_px && height_px == image.height_px) {
    out.pixels = image.pixels;
    return out;
  }
  // Both Mats wrap our buffers (no copy); cv::resize writes into `dst` in place because the
  // size and type already match.
  const cv::Mat src(image.height_px, image.width_px, CV_32FC(image.channels),
                    const_cast<float*>(image.pixels.data()));
  cv::Mat dst(height_px, width_px, CV_32FC(image.channels), out.pixels.data());
  const bool downscaling = width_px <= image.width_px && height_px <= image.height_px;
  cv::resize(src, dst, dst.size(), 0.0, 0.0, downscaling ? cv::INTER_AREA : cv::INTER_LINEAR);
  CONVEXSTITCH_CHECK(dst.data == reinterpret_cast<uchar*>(out.pixels.data()),
                     "cv::resize reallocated its output");
  return out;
}

ImageSize SizeForMegapixels(int width_px, int height_px, double megapixels) {
  ImageSize size{width_px, height_px};
  const double num_pixels = static_cast<double>(width_px) * static_cast<double>(height_px);
  if (!(megapixels > 0.0) || num_pixels <= megapixels * 1e6) return size;
  const double scale = std::sqrt(megapixels * 1e6 / num_pixels);
  // Floor keeps the result within the budget; the clamp keeps degenerate strips at >= 1 px.
  size.width_px = std::max(1, static_cast<int>(std::floor(width_px * scale)));
  size.height_px = std::max(1, static_cast<int>(std::floor(height_px * scale)));
  return size;
}

Image ResizeToMegapixels(const Image& image, double megapixels) {
  const ImageSize size = SizeForMegapixels(image.width_px, image.height_px, megapixels);
  if (size.width_px == image.width_px && size.height_px == image.height_px) return image;
  return ResizeImage(image, size.width_px, size.height_px);
}

bool PixelFormatFromString(std::string_view name, PixelFormat* format) {
  return internal::EnumFromName(name,
                                {PixelFormat::kUInt8, PixelFormat::kUInt16, PixelFormat::kFloat32},
                                &PixelFormatToString, format);
}

}  // namespace convexstitch
