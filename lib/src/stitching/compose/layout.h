// Tile layout and scheduling (not installed): the multiband split, the tile side and margins,
// the tiles over an area, and how many tiles fit the memory budget at once.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

// Smallest tile the memory budget may shrink tiles to (the margins then dominate the work).
constexpr int kMinAutoTilePx = 128;
// Most multiband levels (ComposeOptions::num_bands).
constexpr int kMaxBands = 24;

// OpenCV's default band count for `canvas` (`requested` = 0) or `requested`, reduced so that
// the coarsest level keeps >= kMinCoarsestLevelPx px on the shorter side.
int DeriveNumBands(const CanvasBounds& canvas, int requested);

// Whole-canvas buffers at level `fine` (multiband): BlendCoarse's sums and weights over the
// levels above (4/3) plus the images' stored Gaussians (about 2 canvases' worth with the
// overlaps).
double CoarseLevelMegabytes(const Layout& layout, int channels, int fine);

// The layout of a canvas before any pixel is read: multiband levels, the per-tile reach of the
// fine levels, the padded domain and the tile side (before the budget may shrink it in pass 2).
Layout PlanLayout(const CanvasBounds& canvas,
                  int channels,
                  const ComposeOptions& options,
                  double memory_budget_mb);

// kMultiband: an image's fine domain. The reach of the most fine levels whatever K is: the
// coarse levels then see the same extension of each image (and reflection beyond it) for every
// K the budget may pick.
cv::Rect FineDomain(const cv::Rect& roi, const Layout& layout);
// The canvas pixels of each image that the tiles warp (multiband: the fine domains, else the
// ROIs), from the images' ROIs.
std::vector<cv::Rect> WarpDomains(const std::vector<cv::Rect>& rois, const Layout& layout);

// The context of a tile core in pass 1 (multiband): only the Gaussian chain to level `fine`,
// whose reach is 2 (2^fine - 1) px.
cv::Rect Pass1Context(const cv::Rect& core, const Layout& layout);
// The context of a tile core in pass 2: the reach of the fine levels.
cv::Rect RenderContext(const cv::Rect& core, const Layout& layout);
// The tile cores over `area`, row by row.
std::vector<std::vector<cv::Rect>> TilesOver(const cv::Rect& area, int tile);

// How many tiles are rendered at once, and the working set that takes.
struct Schedule {
  int workers = 1;
  double peak_mb = 0.0;
};

// The memory model of a composition: the tiles' working set from the layout and the warped
// domains, and the whole-canvas buffers of the passes.
class TileScheduler {
 public:
  // `domains`: WarpDomains of the images; `max_threads` >= 1 bounds the workers.
  TileScheduler(const Layout& layout,
                const std::vector<cv::Rect>& domains,
                int channels,
                double memory_budget_mb,
                int max_threads);
  // Pass 1: the coverage bits and the coarse levels besides the tiles.
  Schedule Pass1(const CanvasBounds& canvas) const;
  // Pass 2 over an output `output_width_px` wide, a row of finished tiles buffered in
  // `band_sample_bytes` per sample: shrinks layout->tile (down to kMinAutoTilePx) while that
  // row alone takes more than half the budget, and says whether the sink may write one row
  // while the next renders (more than one thread and two rows fit half the budget).
  Schedule Pass2(int output_width_px,
                 std::size_t band_sample_bytes,
                 Layout* layout,
                 bool* overlap_writes) const;

 private:
  Schedule Fit(int tile, double fixed_mb) const;
  double BandMegabytes(int output_width_px, std::size_t band_sample_bytes, int tile) const;

  Layout layout_;
  int channels_ = 0;
  double budget_mb_ = 0.0;
  int max_threads_ = 1;
  int max_overlap_ = 1;  // Most images whose domain meets one render context.
  double level_mb_ = 0.0;
};

}  // namespace convexstitch::internal::compose
