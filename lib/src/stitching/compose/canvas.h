// The canvas and the crop (not installed): canvas bounds of a mapping (ComputeCanvas, public),
// the canvas pixels each image may cover, and the output rectangle from the coverage.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

// The canvas pixel centres inside the mapped border box of image `index`, plus one pixel
// against border samples that miss a curved extreme (the per-pixel masks are exact). An image
// whose border does not map completely (partly behind the camera) is searched on the whole
// canvas.
cv::Rect ImageRoi(const PanoramaMapping& mapping, const CanvasBounds& canvas, int index);

// Largest axis-aligned rectangle of covered pixels, streamed row by row (row-wise histograms
// + a monotonic stack, O(width * height), O(width) memory). Ties keep the first rectangle
// found in row-major order.
class LargestRectangle {
 public:
  explicit LargestRectangle(int width) : height_(static_cast<std::size_t>(width) + 1, 0) {}
  // Row v (rows in order from 0), one bit per pixel (pixel u: bit u & 7 of byte u >> 3).
  void AddRow(int v, const std::vector<std::uint8_t>& bits);
  cv::Rect best() const { return best_; }

 private:
  std::vector<int> height_;  // Sentinel 0 at the end.
  std::vector<int> stack_;
  long long best_area_ = 0;
  cv::Rect best_;
};

// One bit per canvas pixel: covered by some image (pass 1 marks it from the tiles' labels).
class Coverage {
 public:
  explicit Coverage(const CanvasBounds& canvas);
  // The covered pixels of `core` (canvas pixels, tile columns at multiples of 8 so that each
  // byte belongs to one tile: tiles of a row may mark concurrently) from `tile`'s labels.
  void Mark(const TileInputs& tile, const cv::Rect& core);
  bool any() const;
  // The output rectangle: the canvas, or with `crop` the largest fully covered rectangle.
  cv::Rect Output(bool crop) const;

 private:
  int width_ = 0, height_ = 0;
  std::size_t row_bytes_ = 0;
  std::vector<std::uint8_t> bits_;
};

}  // namespace convexstitch::internal::compose
