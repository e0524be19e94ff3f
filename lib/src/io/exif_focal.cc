#include "convexstitch/io/exif_focal.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "convexstitch/core/status.h"

namespace convexstitch {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

template <typename T>
double Load(const unsigned char* bytes) {
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return static_cast<double>(value);
}

// The first number of a numeric attribute, or nullopt (a string, an unknown type, too few
// bytes). Rationals are {numerator, denominator} pairs of 32-bit integers.
std::optional<double> FirstNumber(const ImageAttribute& a) {
  std::string_view type = a.type;
  if (const std::size_t bracket = type.find('['); bracket != std::string_view::npos) {
    type = type.substr(0, bracket);
  }
  const unsigned char* v = a.value.data();
  const std::size_t n = a.value.size();
  const auto need = [n](std::size_t bytes) { return n >= bytes; };
  if (type == "rational" || type == "urational") {
    if (!need(8)) return std::nullopt;
    const bool is_signed = type == "rational";
    const double num = is_signed ? Load<std::int32_t>(v) : Load<std::uint32_t>(v);
    const double den = is_signed ? Load<std::int32_t>(v + 4) : Load<std::uint32_t>(v + 4);
    return num / den;  // A zero denominator gives inf or NaN, rejected by the caller.
  }
  if (type == "float" && need(4)) return Load<float>(v);
  if (type == "double" && need(8)) return Load<double>(v);
  if (type == "int" && need(4)) return Load<std::int32_t>(v);
  if (type == "uint" && need(4)) return Load<std::uint32_t>(v);
  if (type == "int16" && need(2)) return Load<std::int16_t>(v);
  if (type == "uint16" && need(2)) return Load<std::uint16_t>(v);
  if (type == "int8" && need(1)) return Load<std::int8_t>(v);
  if (type == "uint8" && need(1)) return Load<std::uint8_t>(v);
  return std::nullopt;
}

double NumberOr(const std::vector<ImageAttribute>& attributes, std::string_view name, double none) {
  const ImageAttribute* a = FindAttribute(attributes, name);
  if (a == nullptr) return none;
  return FirstNumber(*a).value_or(none);
}

std::string Number(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.4g", v);
  return buffer;
}

bool Present(double v) { return !std::isnan(v); }
bool Usable(double v) { return std::isfinite(v) && v > 0.0; }

// Millimetres per FocalPlaneResolutionUnit, 0 for a unit without a length.
double UnitMm(int unit) {
  switch (unit) {
    case 0:  // Absent: the EXIF default.
    case 2:
      return 25.4;
    case 3:
      return 10.0;
    case 4:
      return 1.0;
    case 5:
      return 0.001;
    default:
      return 0.0;
  }
}

// Why focal_px is implausible for `size`, or "" (and *equivalent_35mm set) if it is not.
std::string Implausibility(double focal_px, const ImageSize& size, double* equivalent_35mm) {
  const double diagonal_px = std::hypot(size.width_px, size.height_px);
  const double f35 = focal_px * kFullFrameDiagonalMm / diagonal_px;
  if (!(f35 >= kMinExifFocal35mm && f35 <= kMaxExifFocal35mm)) {
    return "a 35 mm equivalent of " + Number(f35) + " mm is outside [" + Number(kMinExifFocal35mm) +
           ", " + Number(kMaxExifFocal35mm) + "] mm";
  }
  const double fov_deg = 2.0 * std::atan(0.5 * size.width_px / focal_px) * kRadToDeg;
  if (!(fov_deg >= kMinExifFovDeg && fov_deg <= kMaxExifFovDeg)) {
    return "a horizontal field of view of " + Number(fov_deg) + " deg is outside [" +
           Number(kMinExifFovDeg) + ", " + Number(kMaxExifFovDeg) + "] deg";
  }
  *equivalent_35mm = f35;
  return "";
}

}  // namespace

ExifFocalTags ExifFocalTagsOf(const std::vector<ImageAttribute>& attributes) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  ExifFocalTags tags;
  tags.focal_length_mm = NumberOr(attributes, "Exif:FocalLength", kNaN);
  tags.focal_length_35mm = NumberOr(attributes, "Exif:FocalLengthIn35mmFilm", kNaN);
  tags.focal_plane_x_resolution = NumberOr(attributes, "Exif:FocalPlaneXResolution", kNaN);
  const double unit = NumberOr(attributes, "Exif:FocalPlaneResolutionUnit", 0.0);
  // Out-of-range or fractional values become -1: present but unusable.
  tags.focal_plane_resolution_unit =
      unit >= 0.0 && unit <= 1000.0 && unit == std::floor(unit) ? static_cast<int>(unit) : -1;
  const auto dimension = [&attributes](std::string_view name) {
    const double v = NumberOr(attributes, name, 0.0);
    return v >= 1.0 && v <= 1e9 ? static_cast<int>(v) : 0;
  };
  tags.pixel_x_dimension = dimension("Exif:PixelXDimension");
  tags.pixel_y_dimension = dimension("Exif:PixelYDimension");
  return tags;
}

ExifFocal FocalFromExif(const ExifFocalTags& tags, const ImageSize& upright_size) {
  CONVEXSTITCH_CHECK(upright_size.width_px > 0 && upright_size.height_px > 0,
                     "FocalFromExif: the image size must be positive");
  ExifFocal result;
  std::vector<std::string> reasons;
  const double diagonal_px = std::hypot(upright_size.width_px, upright_size.height_px);
  const double f = tags.focal_length_mm;
  const bool has_focal = Usable(f);
  if (Present(f) && !has_focal) reasons.push_back("FocalLength " + Number(f) + " mm is unusable");

  // 1. The 35 mm equivalent.
  const double f35 = tags.focal_length_35mm;
  if (Present(f35)) {
    if (!Usable(f35)) {
      reasons.push_back("FocalLengthIn35mmFilm " + Number(f35) + " mm is unusable");
    } else {
      const double focal_px = f35 * diagonal_px / kFullFrameDiagonalMm;
      double equivalent = 0.0;
      const std::string why = Implausibility(focal_px, upright_size, &equivalent);
      if (why.empty()) {
        result.focal_px = focal_px;
        result.equivalent_35mm = equivalent;
        result.note = "EXIF 35 mm equivalent " + Number(f35) + " mm";
        if (has_focal) {
          result.note +=
              " (focal length " + Number(f) + " mm, crop factor " + Number(f35 / f) + ")";
        }
        return result;
      }
      reasons.push_back("FocalLengthIn35mmFilm " + Number(f35) + " mm ignored: " + why);
    }
  }

  // 2. The focal plane resolution.
  const double r = tags.focal_plane_x_resolution;
  if (Present(r)) {
    const double unit_mm = UnitMm(tags.focal_plane_resolution_unit);
    if (!Usable(r)) {
      reasons.push_back("FocalPlaneXResolution " + Number(r) + " is unusable");
    } else if (unit_mm <= 0.0) {
      reasons.push_back("FocalPlaneResolutionUnit " +
                        std::to_string(tags.focal_plane_resolution_unit) + " is not a length");
    } else if (!has_focal) {
      reasons.push_back("FocalPlaneXResolution without a usable FocalLength");
    } else {
      // The long sides of this image and of the image the camera wrote: a resized copy that
      // kept its tags has another pixel pitch. Orientation swaps width and height only.
      const int long_px = std::max(upright_size.width_px, upright_size.height_px);
      const int camera_long_px = tags.pixel_x_dimension > 0 && tags.pixel_y_dimension > 0
                                     ? std::max(tags.pixel_x_dimension, tags.pixel_y_dimension)
                                     : long_px;
      const double focal_px = f * r / unit_mm * long_px / camera_long_px;
      double equivalent = 0.0;
      const std::string why = Implausibility(focal_px, upright_size, &equivalent);
      if (why.empty()) {
        result.focal_px = focal_px;
        result.equivalent_35mm = equivalent;
        result.note = "EXIF focal length " + Number(f) + " mm at " + Number(r / unit_mm) +
                      " px/mm on the focal plane";
        if (camera_long_px != long_px) {
          result.note += " (scaled from " + std::to_string(camera_long_px) + " px)";
        }
        if (!reasons.empty()) result.note += "; " + reasons.front();
        for (std::size_t k = 1; k < reasons.size(); ++k) result.note += "; " + reasons[k];
        return result;
      }
      reasons.push_back("FocalPlaneXResolution gives " + Number(focal_px) + " px, ignored: " + why);
    }
  }
  if (has_focal && reasons.empty()) {
    reasons.push_back("FocalLength " + Number(f) +
                      " mm without FocalLengthIn35mmFilm or FocalPlaneXResolution: the sensor "
                      "size is unknown");
  }
  for (std::size_t k = 0; k < reasons.size(); ++k) {
    result.note += (k == 0 ? "no EXIF focal: " : "; ") + reasons[k];
  }
  return result;
}

}  // namespace convexstitch
