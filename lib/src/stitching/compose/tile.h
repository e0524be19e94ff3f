// The compositor's shared types (not installed): what every part of compositing (layout, warp
// sampling, seams, exposure, blenders) sees of an image and of a tile, and the constants more
// than one part depends on. Everything else stays in the part it belongs to.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "convexstitch/core/thread_pool.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/compose.h"
#include "stitching/warp_map.h"

namespace convexstitch::internal::compose {

// Seam labels: the index of a tile entry (TileInputs), kNoImage where no image covers.
using Label = std::uint16_t;
constexpr Label kNoImage = std::numeric_limits<Label>::max();
constexpr int kMaxImages = kNoImage;
// Multiband levels rendered per tile (K, see layout.h): the bounds of the split, and the
// reach of the fine levels per 2^K px of tile margin.
constexpr int kMinFineLevels = 2;
constexpr int kMaxFineLevels = 4;
constexpr int kFineReachFactor = 5;
// Canvas sides beyond this are not a panorama but a degenerate warp (and would overflow int
// pixel indices downstream); the pipeline applies its own, much smaller, megapixel budget.
constexpr double kMaxCanvasSidePx = 1 << 30;
// Rounding slack when converting surface bounds to pixel centres, in surface pixels.
constexpr double kBoundsEpsPx = 1e-6;
// Floor of the summed weights before dividing (OpenCV's WEIGHT_EPS); keeps the division finite
// where the weight pyramids have decayed to zero outside the coverage. A floor rather than
// OpenCV's `weight + eps`, which darkens every pixel by a relative 1e-5 (a 16-bit code value
// at mid-grey).
constexpr float kWeightEps = 1e-5f;

// Colour channels of an input: alpha (the 2nd of gray+alpha, the 4th of RGBA) is dropped.
inline int ColourChannels(int channels) {
  if (channels == 2) return 1;
  if (channels == 4) return 3;
  return channels;
}

// Everything needed to warp one image.
struct WarpSource {
  const ImageSource* source = nullptr;
  ImageSize size;
  InverseMap inverse;
  int src_channels = 0;
  int colour_channels = 0;
  cv::Rect roi;  // Canvas pixels the image may cover (empty if it misses the canvas).
};

// The seam-resolution grid: full-resolution canvas pixel (u, v) belongs to cell
// (col_cell[u], row_cell[v]); the cells are the pixels of the canvas downscaled by `scale`.
struct SeamGrid {
  double scale = 1.0;
  int width = 0, height = 0;
  std::vector<int> col_cell, row_cell;    // Per full-resolution column / row.
  std::vector<int> cell_cols, cell_rows;  // Full-resolution columns / rows per cell.
  // Seam-grid coordinate of each full-resolution column / row centre (pixel-centre convention).
  std::vector<float> col_coord, row_coord;
};

// One image at seam resolution, on the cells its ROI touches.
struct SeamImage {
  cv::Rect cells;            // In seam-grid cells; empty if the image misses the canvas.
  std::vector<double> mean;  // Per cell, per colour channel: the image's colour at the cell.
  std::vector<char> full;    // Cell entirely covered by the image (gain statistics).
  cv::Mat mask;              // CV_8U, 255 where the image covers the cell's centre.
  cv::Mat distance;          // CV_32F: distance (cells) to the mask border, 0 outside.
  cv::Mat score;             // CV_32F: seam preference (SeamFinder); the highest valid image
                             // takes a pixel.
};

// Per-image state of a composition.
struct ImagePlan {
  WarpSource ws;
  SeamImage seam;
  std::vector<float> gain;  // Per colour channel (ExposureCompensator), applied when warping.
};

// Tiling and pyramid geometry shared by both passes (PlanLayout).
struct Layout {
  BlendMode blend = BlendMode::kMultiband;  // The mode used (kNone when no band fits).
  int bands = 0;                            // Multiband levels below full resolution (L).
  int fine = 0;                             // Levels rendered per tile (K).
  int margin = 0;   // Context around a tile core, canvas pixels (multiple of 2^fine).
  int align = 1;    // 2^fine.
  cv::Rect domain;  // Padded canvas: [0, w) x [0, h), multiples of 2^bands.
  int tile = 512;
};

// What one tile sees: the warped images that touch its context rectangle and the seam labels.
// The warped pixels themselves go to the request's consumer (TileRequest).
struct TileInputs {
  cv::Rect context;               // Canvas pixels.
  std::vector<int> images;        // Indices of the images touching the context.
  std::vector<cv::Rect> regions;  // Per entry: warped region (canvas pixels).
  std::vector<cv::Mat> masks;     // Per entry: CV_8U, 255 where the image covers the pixel.
  cv::Mat labels;                 // context.size(), CV_16U: entry index, kNoImage = none.
};

// Takes the warped pixels of tile entry `entry` (CV_32FC(C), gain-corrected, over
// tile.regions[entry]) as soon as they exist, so that a tile holds one image's pixels at a time
// unless the consumer keeps them.
using ConsumePixels =
    std::function<void(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels)>;

// Which images a tile warps.
enum class TileImages {
  kTouchingDomain,  // Every image whose domain meets the context.
  kCovering,        // Only those whose ROI meets it too: the others have a zero seam weight
                    // over the whole context and add nothing to its pixels.
};
// Which images' pixels a tile samples.
enum class TilePixels {
  kNone,    // Masks and labels only.
  kAll,     // Every warped image, as it is warped (before the labels exist).
  kOwners,  // After the labels, only the images that own some pixel of the context: an image
            // without any has a zero seam weight there (hard seams, multiband).
};
// What GatherTile warps for one tile.
struct TileRequest {
  cv::Rect context;  // Canvas pixels.
  // Per image, the canvas pixels warped (their part inside the context); null: the ROIs.
  const std::vector<cv::Rect>* domains = nullptr;
  TileImages images = TileImages::kTouchingDomain;
  TilePixels pixels = TilePixels::kNone;
  ConsumePixels consume;  // Required unless pixels == kNone.
};

// What every tile of a composition reads: the images, the canvas, the seam grid and the
// output's colour channels.
struct ComposeInputs {
  const std::vector<ImagePlan>& plans;
  const CanvasBounds& canvas;
  const SeamGrid& grid;
  int channels = 0;
};

// fn(i) for i in [0, count) on `pool` (at most max_threads at once; <= 0: no limit), or on
// the calling thread without one. Every parallel loop of compositing writes index i's results
// to slot i only (no per-worker scratch), so the results do not depend on the scheduling.
inline void RunParallel(ThreadPool* pool,
                        int count,
                        const std::function<void(int)>& fn,
                        int max_threads = 0) {
  if (pool == nullptr) {
    for (int i = 0; i < count; ++i) fn(i);
    return;
  }
  pool->ParallelFor(count, fn, max_threads);
}

inline cv::Rect AlignOut(const cv::Rect& r, int step) {
  const int x0 = FloorDiv(r.x, step) * step, y0 = FloorDiv(r.y, step) * step;
  const int x1 = CeilDiv(r.x + r.width, step) * step, y1 = CeilDiv(r.y + r.height, step) * step;
  return cv::Rect(x0, y0, x1 - x0, y1 - y0);
}

inline cv::Rect Grow(const cv::Rect& r, int by) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by);
}

inline cv::Rect Shift(const cv::Rect& r, int levels) {  // r >> levels (r aligned to 2^levels).
  return cv::Rect(r.x >> levels, r.y >> levels, r.width >> levels, r.height >> levels);
}

}  // namespace convexstitch::internal::compose
