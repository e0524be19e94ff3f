#include "stitching/compose/layout.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <utility>

#include "stitching/compose/canvas.h"
#include "stitching/compose/warp.h"

namespace convexstitch {
namespace internal::compose {
namespace {

// Multiband levels rendered per tile (K); the coarser ones are blended once for the whole
// canvas at 1 / 2^K scale. The tile margin, kFineReachFactor * 2^K px, covers the reach of
// those levels: 2^(K+1) for the Gaussian chain, 2^K for the Laplacian's expand and 2^(K+1) for
// the collapse (4 * 2^K), plus one level of slack. K is the fewest levels in [min, max] whose
// whole-canvas coarse buffers fit kCoarseBudgetFraction of the budget and kMaxCoarseMb: a
// smaller K means a narrower margin (K = 2: 20 px, 1.16x the work of a 512 px core; K = 4:
// 80 px, 1.72x). The cap: beyond it the cheaper split gains little speed for the memory it
// takes; at 20 MP K = 2 would take 68 MB of coarse buffers (K = 3: 17 MB), a stitch at the
// default budget peaked at 334 000 KiB instead of 287 000 KiB at about the same speed
// (docs/benchmarks.md). Canvases up to ~14 MP keep K = 2. A fraction of the budget alone
// (e.g. a sixteenth) would instead push small budgets to K = 4, whose 512 px tiles and
// 80 px margins take more memory than the buffers they save.
constexpr double kCoarseBudgetFraction = 1.0 / 8.0;
constexpr double kMaxCoarseMb = 48.0;
// Tile sides of ComposeOptions::tile_px = 0, smallest first: the first whose margins at most
// kMaxAutoTileWork times its area's work (context area / core area).
constexpr int kAutoTileSizesPx[] = {256, 512};
constexpr double kMaxAutoTileWork = 1.75;
constexpr int kMinCoarsestLevelPx = 8;
// Blend width as a fraction of sqrt(canvas area): OpenCV's default blend strength of 5 %.
constexpr double kBlendWidthFraction = 0.05;

// Rough working-set model of one tile in flight, bytes per context pixel: per overlapping
// image its mask and, multiband, its source coordinates (kept for the deferred warps of pass
// 2); multiband warps and consumes one image at a time (its pixels, their pyramid
// temporaries and its coordinates); feathering and seams-only keep every image's pixels. Then
// the tile's level sums, weights and labels.
double TileBytes(const cv::Rect& context, int overlapping, int channels, bool multiband) {
  const double area = static_cast<double>(context.area());
  const double per_image = multiband ? 1.0 + 8.0 : 4.0 * channels + 5.0;
  const double one_image = multiband ? 4.0 * channels * 3.0 + 8.0 : 0.0;
  const double shared = multiband ? 4.0 * (channels + 1) * 4.0 / 3.0 + 4.0 * channels : 0.0;
  return area * (overlapping * per_image + one_image + shared + 2.0);
}

}  // namespace

int DeriveNumBands(const CanvasBounds& canvas, int requested) {
  int bands = requested;
  if (bands == 0) {
    const double blend_width =
        kBlendWidthFraction *
        std::sqrt(static_cast<double>(canvas.width_px) * static_cast<double>(canvas.height_px));
    bands = blend_width > 1.0 ? std::max(1, static_cast<int>(std::ceil(std::log2(blend_width))) - 1)
                              : 1;
  }
  // The coarsest level keeps at least kMinCoarsestLevelPx pixels on the shorter side.
  const int min_side = std::min(canvas.width_px, canvas.height_px);
  while (bands > 0 && (min_side >> bands) < kMinCoarsestLevelPx) --bands;
  return std::min(bands, kMaxBands);
}

double CoarseLevelMegabytes(const Layout& layout, int channels, int fine) {
  if (layout.blend != BlendMode::kMultiband) return 0.0;
  const double align = static_cast<double>(1 << fine);
  return 4.0 * (channels + 1) * (static_cast<double>(layout.domain.area()) / (align * align)) *
         (4.0 / 3.0 + 2.0) / 1e6;
}

Layout PlanLayout(const CanvasBounds& canvas,
                  int channels,
                  const ComposeOptions& options,
                  double memory_budget_mb) {
  Layout layout;
  layout.blend = options.blend;
  if (layout.blend == BlendMode::kMultiband) {
    layout.bands = DeriveNumBands(canvas, options.num_bands);
    if (layout.bands == 0) layout.blend = BlendMode::kNone;  // Too small for any level.
  }
  const bool multiband = layout.blend == BlendMode::kMultiband;
  const int step = 1 << layout.bands;
  layout.domain = multiband ? cv::Rect(0, 0, CeilDiv(canvas.width_px, step) * step,
                                       CeilDiv(canvas.height_px, step) * step)
                            : cv::Rect(0, 0, canvas.width_px, canvas.height_px);
  layout.fine = std::min(layout.bands, kMinFineLevels);
  while (layout.fine < std::min(layout.bands, kMaxFineLevels) &&
         CoarseLevelMegabytes(layout, channels, layout.fine) >
             std::min(kCoarseBudgetFraction * memory_budget_mb, kMaxCoarseMb)) {
    ++layout.fine;
  }
  layout.align = 1 << layout.fine;
  layout.margin = multiband ? kFineReachFactor * layout.align : 0;
  layout.tile = options.tile_px;
  if (layout.tile == 0) {
    // Auto: the smaller tile unless its margins cost too much work. Measured on the 20 MP
    // benchmark set (docs/benchmarks.md), 256 px tiles render as fast as 512 px ones at
    // K = 2 and 3 (the smaller working set stays in cache; the margins add 34 % / 72 % of
    // work against 16 % / 34 %) with a third of the tile memory and half the row of finished
    // tiles; at K = 4 (80 px margins, 164 % more work) they do not.
    layout.tile = kAutoTileSizesPx[std::size(kAutoTileSizesPx) - 1];
    for (const int t : kAutoTileSizesPx) {
      const double side = static_cast<double>(t + 2 * layout.margin) / t;
      if (side * side <= kMaxAutoTileWork) {
        layout.tile = t;
        break;
      }
    }
  }
  return layout;
}

cv::Rect FineDomain(const cv::Rect& roi, const Layout& layout) {
  return AlignOut(Grow(roi, kFineReachFactor << kMaxFineLevels), 1 << kMaxFineLevels) &
         layout.domain;
}

std::vector<cv::Rect> WarpDomains(const std::vector<cv::Rect>& rois, const Layout& layout) {
  std::vector<cv::Rect> domains;
  domains.reserve(rois.size());
  for (const cv::Rect& roi : rois) {
    const bool multiband = layout.blend == BlendMode::kMultiband && !roi.empty();
    domains.push_back(multiband ? FineDomain(roi, layout) : roi);
  }
  return domains;
}

cv::Rect Pass1Context(const cv::Rect& core, const Layout& layout) {
  return AlignOut(Grow(core, 2 * layout.align), layout.align) & layout.domain;
}
cv::Rect RenderContext(const cv::Rect& core, const Layout& layout) {
  return AlignOut(Grow(core, layout.margin), layout.align) & layout.domain;
}
// The tile cores over `area`, row by row.
std::vector<std::vector<cv::Rect>> TilesOver(const cv::Rect& area, int tile) {
  std::vector<std::vector<cv::Rect>> rows;
  for (int ty = FloorDiv(area.y, tile); ty * tile < area.y + area.height; ++ty) {
    std::vector<cv::Rect> row;
    for (int tx = FloorDiv(area.x, tile); tx * tile < area.x + area.width; ++tx) {
      const cv::Rect core = cv::Rect(tx * tile, ty * tile, tile, tile) & area;
      if (!core.empty()) row.push_back(core);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

TileScheduler::TileScheduler(const Layout& layout,
                             const std::vector<cv::Rect>& domains,
                             int channels,
                             double memory_budget_mb,
                             int max_threads)
    : layout_(layout),
      channels_(channels),
      budget_mb_(memory_budget_mb),
      max_threads_(max_threads),
      level_mb_(CoarseLevelMegabytes(layout, channels, layout.fine)) {
  for (const auto& row : TilesOver(layout.domain, layout.tile)) {
    for (const cv::Rect& core : row) {
      const cv::Rect context = RenderContext(core, layout);
      int count = 0;
      for (const cv::Rect& domain : domains) {
        if (!(domain & context).empty()) ++count;
      }
      max_overlap_ = std::max(max_overlap_, count);
    }
  }
}

Schedule TileScheduler::Fit(int tile, double fixed_mb) const {
  const cv::Rect probe = RenderContext(cv::Rect(0, 0, tile, tile), layout_);
  const bool multiband = layout_.blend == BlendMode::kMultiband;
  const double tile_mb = TileBytes(probe, max_overlap_, channels_, multiband) / 1e6;
  const int fit = static_cast<int>(std::floor((budget_mb_ - fixed_mb) / tile_mb));
  Schedule sched;
  sched.workers = std::clamp(fit, 1, max_threads_);
  sched.peak_mb = fixed_mb + sched.workers * tile_mb;
  return sched;
}

Schedule TileScheduler::Pass1(const CanvasBounds& canvas) const {
  const double coverage_mb = canvas.width_px / 8.0 * canvas.height_px / 1e6;
  return Fit(layout_.tile, coverage_mb + level_mb_);
}

double TileScheduler::BandMegabytes(int output_width_px,
                                    std::size_t band_sample_bytes,
                                    int tile) const {
  return static_cast<double>(band_sample_bytes) * (channels_ + 1) * output_width_px * tile / 1e6;
}

Schedule TileScheduler::Pass2(int output_width_px,
                              std::size_t band_sample_bytes,
                              Layout* layout,
                              bool* overlap_writes) const {
  const auto band_mb = [&](int tile) {
    return BandMegabytes(output_width_px, band_sample_bytes, tile);
  };
  while (layout->tile > kMinAutoTilePx && band_mb(layout->tile) > 0.5 * budget_mb_) {
    layout->tile = std::max(kMinAutoTilePx, layout->tile / 2 / 64 * 64);
  }
  *overlap_writes = max_threads_ > 1 && 2.0 * band_mb(layout->tile) <= 0.5 * budget_mb_;
  return Fit(layout->tile, (*overlap_writes ? 2.0 : 1.0) * band_mb(layout->tile) + level_mb_);
}

}  // namespace internal::compose

double ComposeRowBandMegabytes(const std::vector<const ImageSource*>& sources,
                               const PanoramaMapping& mapping,
                               const CanvasBounds& canvas,
                               const ComposeOptions& options,
                               double memory_budget_mb,
                               int strip_rows) {
  using namespace internal::compose;
  using internal::InverseMap;
  CONVEXSTITCH_CHECK(strip_rows >= 1, "strip_rows must be >= 1");
  std::string why;
  const std::size_t n = sources.size();
  if (!options.Validate(&why) || !(std::isfinite(memory_budget_mb) && memory_budget_mb > 0.0) ||
      n == 0 || mapping.cameras.size() != n || mapping.image_sizes.size() != n ||
      canvas.width_px < 1 || canvas.height_px < 1 || canvas.width_px > kMaxCanvasSidePx ||
      canvas.height_px > kMaxCanvasSidePx) {
    return 0.0;
  }
  int channels = 0;
  for (const ImageSource* source : sources) {
    if (source == nullptr) return 0.0;
    channels = std::max(channels, ColourChannels(source->channels()));
  }
  const Layout layout = PlanLayout(canvas, channels, options, memory_budget_mb);
  const bool multiband = layout.blend == BlendMode::kMultiband;
  struct Footprint {
    WarpSource ws;
    cv::Rect domain;  // Canvas pixels warped (multiband: the fine domain).
    double strip_bytes = 0.0;
  };
  std::vector<Footprint> footprints;
  for (std::size_t i = 0; i < n; ++i) {
    const ImageSize size = mapping.image_sizes[i];
    const cv::Rect roi = ImageRoi(mapping, canvas, static_cast<int>(i));
    if (roi.empty()) continue;
    const ImageSource& source = *sources[i];
    footprints.push_back(
        Footprint{WarpSource{&source, size, InverseMap(mapping, static_cast<int>(i)),
                             source.channels(), ColourChannels(source.channels()), roi},
                  multiband ? FineDomain(roi, layout) : roi,
                  static_cast<double>(BytesPerSample(source.format())) * source.channels() *
                      size.width_px * strip_rows});
  }
  // Bytes of the strips a row band of the canvas reads; `rendering`: pass 2, which warps only
  // the images whose ROI meets the band.
  const auto band_bytes = [&](const cv::Rect& band, bool rendering) {
    double bytes = 0.0;
    for (const Footprint& f : footprints) {
      const cv::Rect region = f.domain & band;
      if (region.empty() || (rendering && (f.ws.roi & band).empty())) continue;
      const auto [first, last] = SourceRowsOf(f.ws, canvas, region);
      bytes += f.strip_bytes * (last / strip_rows - first / strip_rows + 1);
    }
    return bytes;
  };
  double peak_bytes = 0.0;
  for (const std::vector<cv::Rect>& row : TilesOver(layout.domain, layout.tile)) {
    cv::Rect cores;
    for (const cv::Rect& core : row) cores |= core;
    // Pass 1 reads pixels only for multiband (its Gaussians); pass 2 always.
    if (multiband)
      peak_bytes = std::max(peak_bytes, band_bytes(Pass1Context(cores, layout), false));
    peak_bytes = std::max(peak_bytes, band_bytes(RenderContext(cores, layout), true));
  }
  return peak_bytes / 1e6;
}

}  // namespace convexstitch
