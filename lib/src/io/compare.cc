#include "convexstitch/io/compare.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <cmath>
#include <limits>

namespace convexstitch {
namespace {

// Wraps our float buffer without copying (OIIO ImageBuf over caller-owned memory).
OIIO::ImageBuf Wrap(const Image& image) {
  const OIIO::ImageSpec spec(image.width_px, image.height_px, image.channels,
                             OIIO::TypeDesc::FLOAT);
  return OIIO::ImageBuf(spec, const_cast<float*>(image.pixels.data()));
}

// OIIO counts failing pixels; count failing (and warning) samples ourselves for an exact
// percentage.
void CountOverThresholds(const Image& a,
                         const Image& b,
                         const CompareOptions& options,
                         CompareResult* result) {
  long long failing = 0, warning = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const double error = std::abs(double(a.pixels[i]) - double(b.pixels[i]));
    failing += error > options.fail_threshold;
    warning += error > options.warn_threshold;
  }
  result->num_failing = failing;
  result->num_warning = warning;
}

}  // namespace

bool CompareOptions::Validate(std::string* why) const {
  if (!(fail_threshold >= 0.0) || !(fail_percent >= 0.0 && fail_percent <= 100.0) ||
      !(hard_fail >= 0.0) || !(warn_threshold >= 0.0) ||
      !(warn_percent >= 0.0 && warn_percent <= 100.0)) {
    if (why != nullptr) {
      *why =
          "CompareOptions: fail_threshold, hard_fail and warn_threshold must be >= 0, "
          "fail_percent and warn_percent in [0, 100]";
    }
    return false;
  }
  return true;
}

CompareResult CompareImages(const Image& a, const Image& b, const CompareOptions& options) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  CompareResult result;
  if (!a.IsConsistent() || !b.IsConsistent() || a.empty() || b.empty()) {
    result.status = Status::kInvalidInput;
    result.message = "an image is empty or inconsistent";
    return result;
  }
  result.status = Status::kOk;
  result.same_size =
      a.width_px == b.width_px && a.height_px == b.height_px && a.channels == b.channels;
  if (!result.same_size) {
    result.message = "sizes differ: " + std::to_string(a.width_px) + "x" +
                     std::to_string(a.height_px) + "x" + std::to_string(a.channels) + " vs " +
                     std::to_string(b.width_px) + "x" + std::to_string(b.height_px) + "x" +
                     std::to_string(b.channels);
    return result;
  }
  const OIIO::ImageBuf buf_a = Wrap(a), buf_b = Wrap(b);
  const OIIO::ImageBufAlgo::CompareResults cmp =
      OIIO::ImageBufAlgo::compare(buf_a, buf_b, static_cast<float>(options.fail_threshold),
                                  static_cast<float>(options.fail_threshold));
  const double total = double(a.pixels.size());
  result.mean_error = cmp.meanerror;
  result.max_error = cmp.maxerror;
  result.rms_error = cmp.rms_error;
  result.psnr_db = cmp.rms_error > 0.0 ? 20.0 * std::log10(1.0 / cmp.rms_error)
                                       : std::numeric_limits<double>::infinity();
  result.max_error_x = cmp.maxx;
  result.max_error_y = cmp.maxy;
  result.max_error_channel = cmp.maxc;
  CountOverThresholds(a, b, options, &result);
  result.failing_percent = 100.0 * double(result.num_failing) / total;
  result.warning_percent = 100.0 * double(result.num_warning) / total;
  result.agree =
      result.failing_percent <= options.fail_percent && result.max_error <= options.hard_fail;
  result.warn = result.agree && result.warning_percent > options.warn_percent;
  result.message = !result.agree ? "images differ beyond the thresholds"
                   : result.warn ? "images agree within the fail thresholds, past the warn ones"
                                 : "images agree within the thresholds";
  return result;
}

Image AbsoluteDifference(const Image& a, const Image& b) {
  CONVEXSTITCH_CHECK(a.width_px == b.width_px && a.height_px == b.height_px &&
                         a.channels == b.channels && a.IsConsistent() && b.IsConsistent(),
                     "AbsoluteDifference needs images of equal size");
  Image out = Image::Zeros(a.width_px, a.height_px, a.channels, PixelFormat::kFloat32);
  for (size_t i = 0; i < a.pixels.size(); ++i) out.pixels[i] = std::abs(a.pixels[i] - b.pixels[i]);
  return out;
}

}  // namespace convexstitch
