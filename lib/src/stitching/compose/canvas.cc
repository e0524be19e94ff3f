#include "stitching/compose/canvas.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace convexstitch {
namespace internal::compose {
namespace {

// Border samples per image edge: at least this many, and at least one per source pixel.
constexpr int kMinBorderSamplesPerEdge = 64;

// Bounding box on the surface of an image's mapped border.
struct SurfaceBox {
  double x_min = std::numeric_limits<double>::infinity();
  double y_min = std::numeric_limits<double>::infinity();
  double x_max = -std::numeric_limits<double>::infinity();
  double y_max = -std::numeric_limits<double>::infinity();
};

// Maps the border of image `image`'s pixel AREA, [-0.5, w - 0.5] x [-0.5, h - 0.5] (the
// outer edges of the border pixels, not their centres), densely to the surface. The interior
// of a region maps inside the image of its border for the continuous, injective projections
// of camera.h, so the border's bounding box bounds the whole image. Returns nullopt and sets
// *why if a border point has no surface point.
std::optional<SurfaceBox> MappedBorderBox(const PanoramaMapping& mapping,
                                          int image,
                                          std::string* why) {
  const ImageSize size = mapping.image_sizes[static_cast<std::size_t>(image)];
  const double w = size.width_px, h = size.height_px;
  const Point2 corners[4] = {{-0.5, -0.5}, {w - 0.5, -0.5}, {w - 0.5, h - 0.5}, {-0.5, h - 0.5}};
  SurfaceBox box;
  for (int e = 0; e < 4; ++e) {
    const Point2& a = corners[e];
    const Point2& b = corners[(e + 1) % 4];
    const double length = (b - a).norm();
    const int samples = std::max(kMinBorderSamplesPerEdge, static_cast<int>(std::ceil(length)));
    for (int k = 0; k < samples; ++k) {  // The next edge starts with this edge's end point.
      const Point2 p = a + (b - a) * (static_cast<double>(k) / samples);
      const std::optional<Point2> s = mapping.ImageToSurface(image, p);
      if (!s || !s->allFinite()) {
        if (why != nullptr) {
          *why = "image " + std::to_string(image) + ": border point (" + std::to_string(p.x()) +
                 ", " + std::to_string(p.y()) + ") has no point on the panorama surface";
        }
        return std::nullopt;
      }
      box.x_min = std::min(box.x_min, s->x());
      box.y_min = std::min(box.y_min, s->y());
      box.x_max = std::max(box.x_max, s->x());
      box.y_max = std::max(box.y_max, s->y());
    }
  }
  return box;
}

}  // namespace

cv::Rect ImageRoi(const PanoramaMapping& mapping, const CanvasBounds& canvas, int index) {
  int u0 = 0, v0 = 0, u1 = canvas.width_px - 1, v1 = canvas.height_px - 1;
  if (const std::optional<SurfaceBox> box = MappedBorderBox(mapping, index, nullptr)) {
    const auto to_px = [](double value, double lo, double hi) {
      return static_cast<int>(std::clamp(value, lo, hi));
    };
    const double lo = -2.0, hi_u = canvas.width_px + 1.0, hi_v = canvas.height_px + 1.0;
    u0 = std::max(u0, to_px(std::ceil(box->x_min - canvas.x0 - kBoundsEpsPx) - 1, lo, hi_u));
    v0 = std::max(v0, to_px(std::ceil(box->y_min - canvas.y0 - kBoundsEpsPx) - 1, lo, hi_v));
    u1 = std::min(u1, to_px(std::floor(box->x_max - canvas.x0 + kBoundsEpsPx) + 1, lo, hi_u));
    v1 = std::min(v1, to_px(std::floor(box->y_max - canvas.y0 + kBoundsEpsPx) + 1, lo, hi_v));
  }
  if (u1 < u0 || v1 < v0) return cv::Rect();
  return cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
}

void LargestRectangle::AddRow(int v, const std::vector<std::uint8_t>& bits) {
  const int width = static_cast<int>(height_.size()) - 1;
  for (int u = 0; u < width; ++u) {
    const bool covered = (bits[static_cast<std::size_t>(u >> 3)] >> (u & 7)) & 1;
    height_[static_cast<std::size_t>(u)] = covered ? height_[static_cast<std::size_t>(u)] + 1 : 0;
  }
  stack_.clear();
  for (int u = 0; u <= width; ++u) {
    const int h = height_[static_cast<std::size_t>(u)];
    while (!stack_.empty() && height_[static_cast<std::size_t>(stack_.back())] >= h) {
      const int top_h = height_[static_cast<std::size_t>(stack_.back())];
      stack_.pop_back();
      const int left = stack_.empty() ? 0 : stack_.back() + 1;
      const long long area = static_cast<long long>(top_h) * (u - left);
      if (area > best_area_) {
        best_area_ = area;
        best_ = cv::Rect(left, v - top_h + 1, u - left, top_h);
      }
    }
    stack_.push_back(u);
  }
}

Coverage::Coverage(const CanvasBounds& canvas)
    : width_(canvas.width_px),
      height_(canvas.height_px),
      row_bytes_(static_cast<std::size_t>(canvas.width_px + 7) / 8),
      bits_(row_bytes_ * static_cast<std::size_t>(canvas.height_px), 0) {}

void Coverage::Mark(const TileInputs& tile, const cv::Rect& core) {
  const cv::Rect visible = core & cv::Rect(0, 0, width_, height_);
  for (int v = visible.y; v < visible.y + visible.height; ++v) {
    const Label* label = tile.labels.ptr<Label>(v - tile.context.y);
    std::uint8_t* bits = bits_.data() + static_cast<std::size_t>(v) * row_bytes_;
    for (int u = visible.x; u < visible.x + visible.width; ++u) {
      if (label[u - tile.context.x] != kNoImage) {
        bits[static_cast<std::size_t>(u >> 3)] |= static_cast<std::uint8_t>(1u << (u & 7));
      }
    }
  }
}

bool Coverage::any() const {
  bool any = false;
  for (std::uint8_t b : bits_) any = any || b != 0;
  return any;
}

cv::Rect Coverage::Output(bool crop) const {
  if (!crop) return cv::Rect(0, 0, width_, height_);
  LargestRectangle largest(width_);
  std::vector<std::uint8_t> bits(row_bytes_);
  for (int v = 0; v < height_; ++v) {
    std::copy_n(bits_.begin() + static_cast<std::ptrdiff_t>(row_bytes_) * v, row_bytes_,
                bits.begin());
    largest.AddRow(v, bits);
  }
  return largest.best();
}

}  // namespace internal::compose

using internal::compose::kBoundsEpsPx;
using internal::compose::kMaxCanvasSidePx;
using internal::compose::MappedBorderBox;
using internal::compose::SurfaceBox;

CanvasResult ComputeCanvas(const PanoramaMapping& mapping) {
  CanvasResult result;
  if (mapping.cameras.empty()) {
    result.message = "the mapping has no images";
    return result;
  }
  if (mapping.image_sizes.size() != mapping.cameras.size()) {
    result.message = "the mapping has " + std::to_string(mapping.cameras.size()) + " cameras but " +
                     std::to_string(mapping.image_sizes.size()) + " image sizes";
    return result;
  }
  SurfaceBox all;
  for (int i = 0; i < static_cast<int>(mapping.cameras.size()); ++i) {
    const ImageSize size = mapping.image_sizes[static_cast<std::size_t>(i)];
    if (size.width_px < 1 || size.height_px < 1) {
      result.message = "image " + std::to_string(i) + " is empty";
      return result;
    }
    std::string why;
    const std::optional<SurfaceBox> box = MappedBorderBox(mapping, i, &why);
    if (!box) {
      result.status = Status::kImplausibleWarp;
      result.message = why;
      return result;
    }
    all.x_min = std::min(all.x_min, box->x_min);
    all.y_min = std::min(all.y_min, box->y_min);
    all.x_max = std::max(all.x_max, box->x_max);
    all.y_max = std::max(all.y_max, box->y_max);
  }
  // Canvas pixels are the pixel centres inside the covered surface box.
  const double x0 = std::ceil(all.x_min - kBoundsEpsPx);
  const double y0 = std::ceil(all.y_min - kBoundsEpsPx);
  const double width = std::max(x0, std::floor(all.x_max + kBoundsEpsPx)) - x0 + 1.0;
  const double height = std::max(y0, std::floor(all.y_max + kBoundsEpsPx)) - y0 + 1.0;
  if (!(std::isfinite(x0) && std::isfinite(y0) && width <= kMaxCanvasSidePx &&
        height <= kMaxCanvasSidePx)) {
    result.status = Status::kImplausibleWarp;
    result.message = "the images map to an unbounded or huge surface region (x in [" +
                     std::to_string(all.x_min) + ", " + std::to_string(all.x_max) + "], y in [" +
                     std::to_string(all.y_min) + ", " + std::to_string(all.y_max) + "])";
    return result;
  }
  result.bounds.x0 = x0;
  result.bounds.y0 = y0;
  result.bounds.width_px = static_cast<int>(width);
  result.bounds.height_px = static_cast<int>(height);
  result.status = Status::kOk;
  result.message = "ok";
  return result;
}

}  // namespace convexstitch
