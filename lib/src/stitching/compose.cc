#include "convexstitch/stitching/compose.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "internal/enum_names.h"
#include "seam_graphcut.h"
#include "warp_map.h"

namespace convexstitch {
namespace {

// cv::remap asserts dst.cols/rows < SHRT_MAX and src.cols/rows < SHRT_MAX.
constexpr int kMaxRemapSidePx = SHRT_MAX - 1;
// A warp whose source footprint exceeds this many pixels is split (bounds the read buffer).
constexpr double kMaxWarpCropPixels = 16e6;
// Rows of source read at once when downsampling an image for the seam grid.
constexpr int kDownsampleStripPx = 256;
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
constexpr int kMinFineLevels = 2;
constexpr int kMaxFineLevels = 4;
constexpr int kFineReachFactor = 5;
constexpr double kCoarseBudgetFraction = 1.0 / 8.0;
constexpr double kMaxCoarseMb = 48.0;
// Rows handed to the sink at once from a quantized row of tiles (converted back to float).
constexpr int kSinkChunkRows = 64;
// Floor of the feathering weight (seam cells) of a covering image.
constexpr float kMinFeatherWeight = 1e-3f;
// Seam score of a cell the graph cut assigns to an image: above any distance in cells.
constexpr float kOwnedCellBonus = 1e6f;
// Tile sides of ComposeOptions::tile_px = 0, smallest first: the first whose margins at most
// kMaxAutoTileWork times its area's work (context area / core area).
constexpr int kAutoTileSizesPx[] = {256, 512};
constexpr double kMaxAutoTileWork = 1.75;
// Smallest tile the memory budget may shrink tiles to (the margins then dominate the work).
constexpr int kMinAutoTilePx = 128;
// Canvas sides beyond this are not a panorama but a degenerate warp (and would overflow int
// pixel indices downstream); the pipeline applies its own, much smaller, megapixel budget.
constexpr double kMaxCanvasSidePx = 1 << 30;
// Rounding slack when converting surface bounds to pixel centres, in surface pixels.
constexpr double kBoundsEpsPx = 1e-6;
// Border samples per image edge: at least this many, and at least one per source pixel.
constexpr int kMinBorderSamplesPerEdge = 64;
// Floor of the summed weights before dividing (OpenCV's WEIGHT_EPS); keeps the division finite
// where the weight pyramids have decayed to zero outside the coverage. A floor rather than
// OpenCV's `weight + eps`, which darkens every pixel by a relative 1e-5 (a 16-bit code value
// at mid-grey).
constexpr float kWeightEps = 1e-5f;
// OpenCV's multiband padding: 3 * 2^bands pixels of context around each image.
constexpr int kMultibandGapFactor = 3;
constexpr int kMinCoarsestLevelPx = 8;
constexpr int kMaxBands = 24;
// Blend width as a fraction of sqrt(canvas area): OpenCV's default blend strength of 5 %.
constexpr double kBlendWidthFraction = 0.05;
using Label = std::uint16_t;
constexpr Label kNoImage = std::numeric_limits<Label>::max();
constexpr int kMaxImages = kNoImage;

// Runs fn(i) for i in [begin, end) on up to num_threads threads, each on one contiguous chunk.
// Every index is processed by exactly one call, so per-index arithmetic does not depend on the
// thread count. The first exception thrown by any call is rethrown on the calling thread.
template <typename F>
void ParallelFor(int num_threads, int begin, int end, const F& fn) {
  const int n = end - begin;
  if (n <= 0) return;
  const int workers = std::clamp(num_threads, 1, n);
  if (workers == 1) {
    for (int i = begin; i < end; ++i) fn(i);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(workers));
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(workers));
  for (int w = 0; w < workers; ++w) {
    const int lo = begin + static_cast<int>(static_cast<long long>(n) * w / workers);
    const int hi = begin + static_cast<int>(static_cast<long long>(n) * (w + 1) / workers);
    threads.emplace_back([&fn, &errors, w, lo, hi] {
      try {
        for (int i = lo; i < hi; ++i) fn(i);
      } catch (...) {
        errors[static_cast<std::size_t>(w)] = std::current_exception();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

using internal::CeilDiv;
using internal::FloorDiv;
using internal::InverseMap;
using internal::RowMapper;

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

// Colour channels of an input: alpha (the 2nd of gray+alpha, the 4th of RGBA) is dropped.
int ColourChannels(int channels) {
  if (channels == 2) return 1;
  if (channels == 4) return 3;
  return channels;
}

int FormatRank(PixelFormat format) {
  switch (format) {
    case PixelFormat::kUInt8:
      return 0;
    case PixelFormat::kUInt16:
      return 1;
    case PixelFormat::kFloat32:
      return 2;
  }
  return 2;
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

// Converts src_channels-interleaved samples to out_channels (alpha dropped, gray replicated
// into RGB).
void ToOutputChannels(const float* src,
                      std::size_t pixels,
                      int src_channels,
                      int colour,
                      int out_channels,
                      float* dst) {
  for (std::size_t p = 0; p < pixels; ++p) {
    const float* s = src + p * static_cast<std::size_t>(src_channels);
    float* d = dst + p * static_cast<std::size_t>(out_channels);
    if (colour == 1 && out_channels > 1) {
      std::fill(d, d + out_channels, s[0]);
    } else {
      std::copy(s, s + out_channels, d);
    }
  }
}

// Bilinear cv::remap with BORDER_REPLICATE into `dst` (allocated: src's type, the maps' size;
// written in place). Plane by plane beyond the 4 channels remap takes.
void RemapReplicate(const cv::Mat& src, const cv::Mat& map_x, const cv::Mat& map_y, cv::Mat dst) {
  if (src.channels() <= 4) {
    cv::remap(src, dst, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    return;
  }
  std::vector<cv::Mat> planes, warped(static_cast<std::size_t>(src.channels()));
  cv::split(src, planes);
  for (std::size_t c = 0; c < planes.size(); ++c) {
    cv::remap(planes[c], warped[c], map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  }
  cv::merge(warped, dst);
}

// dst[i] = src[i] * scale[i % channels] for `count` interleaved samples (dst may be src).
template <typename T>
void ScaleRow(const T* src, std::size_t count, const float* scale, int channels, float* dst) {
  if (channels == 3) {
    const float s0 = scale[0], s1 = scale[1], s2 = scale[2];
    for (std::size_t i = 0; i + 2 < count; i += 3) {
      dst[i] = static_cast<float>(src[i]) * s0;
      dst[i + 1] = static_cast<float>(src[i + 1]) * s1;
      dst[i + 2] = static_cast<float>(src[i + 2]) * s2;
    }
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    dst[i] = static_cast<float>(src[i]) * scale[i % static_cast<std::size_t>(channels)];
  }
}

// Canvas -> source coordinates of the canvas rectangle `rect` of one image into `map_x`,
// `map_y` (CV_32F, rect.size(); skipped when null) and `mask` (CV_8U, 255 where the source
// point lies in the image's pixel area). Outside the mask the coordinates are clamped to the
// nearest image edge: remap's BORDER_REPLICATE then returns the edge samples there, a smooth
// extension that keeps the Laplacian pyramids free of the step a zero fill would cause.
void MapRegion(const WarpSource& ws,
               const CanvasBounds& canvas,
               const cv::Rect& rect,
               cv::Mat* map_x,
               cv::Mat* map_y,
               cv::Mat mask) {
  const double max_x = ws.size.width_px - 0.5, max_y = ws.size.height_px - 0.5;
  const bool need_maps = map_x != nullptr;
  if (need_maps) {
    map_x->create(rect.height, rect.width, CV_32F);
    map_y->create(rect.height, rect.width, CV_32F);
  }
  std::vector<double> xs(static_cast<std::size_t>(rect.width)), ys(xs.size());
  const RowMapper mapper(ws.inverse, canvas, rect);
  // Half-pixel margin: the pixel area, not just the span of pixel centres, is inside (with
  // the rounding slack of ComputeCanvas, so that a canvas pixel centred exactly on an image's
  // outer edge, which the canvas includes, is covered). NaN (no source point) and infinities
  // fail the comparisons.
  const double lo = -0.5 - kBoundsEpsPx, hi_x = max_x + kBoundsEpsPx, hi_y = max_y + kBoundsEpsPx;
  for (int r = 0; r < rect.height; ++r) {
    mapper.MapRow(rect.y + r, xs.data(), ys.data());
    std::uint8_t* valid = mask.ptr<std::uint8_t>(r);
    for (int c = 0; c < rect.width; ++c) {
      const double x = xs[static_cast<std::size_t>(c)], y = ys[static_cast<std::size_t>(c)];
      valid[c] = (x >= lo && x <= hi_x && y >= lo && y <= hi_y) ? 255 : 0;
    }
    if (!need_maps) continue;
    float* mx = map_x->ptr<float>(r);
    float* my = map_y->ptr<float>(r);
    for (int c = 0; c < rect.width; ++c) {
      double x = xs[static_cast<std::size_t>(c)], y = ys[static_cast<std::size_t>(c)];
      // No source point: any in-image value will do (masked). Points outside get the nearest
      // edge sample, exactly what BORDER_REPLICATE returns for them, without feeding huge
      // coordinates to remap's fixed-point conversion.
      if (!(std::isfinite(x) && std::isfinite(y))) x = y = -1.0;
      mx[c] = static_cast<float>(std::clamp(x, -1.0, max_x + 0.5));
      my[c] = static_cast<float>(std::clamp(y, -1.0, max_y + 0.5));
    }
  }
}

// Samples one image at the coordinates of MapRegion into `pixels` (the maps' size,
// CV_32FC(out_channels)), multiplied by `gain` (one per channel). Source regions beyond
// remap's limits or kMaxWarpCropPixels are split. Returns false with *error on a read failure.
bool SampleRegion(const WarpSource& ws,
                  const cv::Mat& map_x,
                  const cv::Mat& map_y,
                  int out_channels,
                  const std::vector<float>& gain,
                  cv::Mat pixels,
                  std::string* error) {
  // The source region: bilinear taps floor(x) and floor(x) + 1, clamped to the image.
  double min_x = 0.0, max_x = 0.0, min_y = 0.0, max_y = 0.0;
  cv::minMaxIdx(map_x, &min_x, &max_x);
  cv::minMaxIdx(map_y, &min_y, &max_y);
  const int crop_x0 = std::clamp(static_cast<int>(std::floor(min_x)), 0, ws.size.width_px - 1);
  const int crop_x1 = std::clamp(static_cast<int>(std::floor(max_x)) + 1, 0, ws.size.width_px - 1);
  const int crop_y0 = std::clamp(static_cast<int>(std::floor(min_y)), 0, ws.size.height_px - 1);
  const int crop_y1 = std::clamp(static_cast<int>(std::floor(max_y)) + 1, 0, ws.size.height_px - 1);
  const cv::Rect crop(crop_x0, crop_y0, crop_x1 - crop_x0 + 1, crop_y1 - crop_y0 + 1);
  const bool too_big = crop.width > kMaxRemapSidePx || crop.height > kMaxRemapSidePx ||
                       static_cast<double>(crop.area()) > kMaxWarpCropPixels;
  if (too_big && map_x.total() > 1) {
    // A strongly minifying warp: split until the source footprint fits.
    cv::Rect a, b;
    if (map_x.cols >= map_x.rows) {
      const int half = map_x.cols / 2;
      a = cv::Rect(0, 0, half, map_x.rows);
      b = cv::Rect(half, 0, map_x.cols - half, map_x.rows);
    } else {
      const int half = map_x.rows / 2;
      a = cv::Rect(0, 0, map_x.cols, half);
      b = cv::Rect(0, half, map_x.cols, map_x.rows - half);
    }
    return SampleRegion(ws, map_x(a), map_y(a), out_channels, gain, pixels(a), error) &&
           SampleRegion(ws, map_x(b), map_y(b), out_channels, gain, pixels(b), error);
  }
  cv::Mat local_x, local_y;  // Relative to the crop.
  cv::subtract(map_x, cv::Scalar(crop.x), local_x);
  cv::subtract(map_y, cv::Scalar(crop.y), local_y);
  std::string why;
  const PixelFormat format = ws.source->format();
  if (ws.source->has_native_samples() && format != PixelFormat::kFloat32) {
    // Integer files: warp the file's codes (cv::remap's fixed-point bilinear on 8/16-bit data,
    // a quarter / half of the float data and no conversion pass), then scale to [0, 1]. The
    // warped codes are rounded to integers, as cv::Stitcher's are: 0.5 code values at most,
    // below the output's own rounding for 16-bit and equal to it for 8-bit files.
    const bool eight_bit = format == PixelFormat::kUInt8;
    const int depth = eight_bit ? CV_8U : CV_16U;
    cv::Mat raw(crop.height, crop.width, CV_MAKETYPE(depth, ws.src_channels));
    if (ws.source->ReadRegionNative(crop.x, crop.y, crop.width, crop.height, raw.data, &why) !=
        Status::kOk) {
      *error = why;
      return false;
    }
    cv::Mat src = raw;
    if (ws.src_channels != out_channels) {  // Alpha dropped, gray replicated into RGB.
      src.create(crop.height, crop.width, CV_MAKETYPE(depth, out_channels));
      std::vector<int> from_to;
      for (int k = 0; k < out_channels; ++k) {
        from_to.push_back(ws.colour_channels == 1 ? 0 : k);
        from_to.push_back(k);
      }
      cv::mixChannels(&raw, 1, &src, 1, from_to.data(), static_cast<std::size_t>(out_channels));
    }
    cv::Mat warped(map_x.rows, map_x.cols, src.type());
    RemapReplicate(src, local_x, local_y, warped);
    // Codes to [0, 1] and the gain in one pass.
    std::vector<float> scale(static_cast<std::size_t>(out_channels));
    for (int k = 0; k < out_channels; ++k) {
      scale[static_cast<std::size_t>(k)] =
          gain[static_cast<std::size_t>(k)] / (eight_bit ? 255.0f : 65535.0f);
    }
    const std::size_t row_samples = static_cast<std::size_t>(map_x.cols) * out_channels;
    for (int r = 0; r < map_x.rows; ++r) {
      float* dst = pixels.ptr<float>(r);
      if (eight_bit) {
        ScaleRow(warped.ptr<std::uint8_t>(r), row_samples, scale.data(), out_channels, dst);
      } else {
        ScaleRow(warped.ptr<std::uint16_t>(r), row_samples, scale.data(), out_channels, dst);
      }
    }
    return true;
  }
  std::vector<float> raw(static_cast<std::size_t>(crop.area()) * ws.src_channels);
  if (ws.source->ReadRegion(crop.x, crop.y, crop.width, crop.height, raw.data(), &why) !=
      Status::kOk) {
    *error = why;
    return false;
  }
  cv::Mat src;
  if (ws.src_channels == out_channels) {
    src = cv::Mat(crop.height, crop.width, CV_32FC(out_channels), raw.data());
  } else {
    src.create(crop.height, crop.width, CV_32FC(out_channels));
    ToOutputChannels(raw.data(), static_cast<std::size_t>(crop.area()), ws.src_channels,
                     ws.colour_channels, out_channels, src.ptr<float>());
  }
  RemapReplicate(src, local_x, local_y, pixels);
  const std::size_t row_samples = static_cast<std::size_t>(map_x.cols) * out_channels;
  for (int r = 0; r < map_x.rows; ++r) {
    float* px = pixels.ptr<float>(r);
    ScaleRow(px, row_samples, gain.data(), out_channels, px);
  }
  return true;
}

// The canvas pixel centres inside the mapped border box of image `index`, plus one pixel
// against border samples that miss a curved extreme (the per-pixel masks are exact). An image
// whose border does not map completely (partly behind the camera) is searched on the whole
// canvas.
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

SeamGrid MakeSeamGrid(const CanvasBounds& canvas, double megapixels) {
  SeamGrid grid;
  const double area = static_cast<double>(canvas.width_px) * canvas.height_px;
  grid.scale = std::min(1.0, std::sqrt(megapixels * 1e6 / area));
  grid.width =
      std::clamp(static_cast<int>(std::lround(canvas.width_px * grid.scale)), 1, canvas.width_px);
  grid.height =
      std::clamp(static_cast<int>(std::lround(canvas.height_px * grid.scale)), 1, canvas.height_px);
  const auto fill = [](int full, int cells, std::vector<int>* cell_of, std::vector<int>* count,
                       std::vector<float>* coord) {
    cell_of->resize(static_cast<std::size_t>(full));
    coord->resize(static_cast<std::size_t>(full));
    count->assign(static_cast<std::size_t>(cells), 0);
    const double ratio = static_cast<double>(cells) / full;
    for (int i = 0; i < full; ++i) {
      const double x = (i + 0.5) * ratio;  // In cell units, cell k spans [k, k + 1).
      const int cell = std::min(cells - 1, static_cast<int>(x));
      (*cell_of)[static_cast<std::size_t>(i)] = cell;
      ++(*count)[static_cast<std::size_t>(cell)];
      (*coord)[static_cast<std::size_t>(i)] = static_cast<float>(x - 0.5);
    }
  };
  fill(canvas.width_px, grid.width, &grid.col_cell, &grid.cell_cols, &grid.col_coord);
  fill(canvas.height_px, grid.height, &grid.row_cell, &grid.cell_rows, &grid.row_coord);
  return grid;
}

// One image at seam resolution, on the cells its ROI touches.
struct SeamImage {
  cv::Rect cells;            // In seam-grid cells; empty if the image misses the canvas.
  std::vector<double> mean;  // Per cell, per colour channel: the image's colour at the cell.
  std::vector<char> full;    // Cell entirely covered by the image (gain statistics).
  cv::Mat mask;              // CV_8U, 255 where the image covers the cell's centre.
  cv::Mat distance;          // CV_32F: distance (cells) to the mask border, 0 outside.
  cv::Mat score;             // CV_32F: seam preference; the highest valid image takes a pixel.
};

// Box-downsamples a source by an integer factor (floor of the size; the remainder rows and
// columns are dropped), reading it in strips so that memory stays O(width * factor).
bool DownsampleSource(
    const WarpSource& ws, int factor, int out_channels, cv::Mat* out, std::string* error) {
  const int w = std::max(1, ws.size.width_px / factor), h = std::max(1, ws.size.height_px / factor);
  const int fx = std::min(factor, ws.size.width_px), fy = std::min(factor, ws.size.height_px);
  out->create(h, w, CV_32FC(out_channels));
  const int strip_rows = std::max(1, kDownsampleStripPx / fy);
  std::vector<float> raw, converted;
  std::vector<unsigned char> codes;
  const PixelFormat format = ws.source->format();
  const bool native = ws.source->has_native_samples() && format != PixelFormat::kFloat32;
  const bool eight_bit = format == PixelFormat::kUInt8;
  std::string why;
  for (int r0 = 0; r0 < h; r0 += strip_rows) {
    const int rows = std::min(strip_rows, h - r0);
    const int src_rows = rows * fy;
    const std::size_t samples = static_cast<std::size_t>(ws.size.width_px) * src_rows *
                                static_cast<std::size_t>(ws.src_channels);
    raw.resize(samples);
    if (native) {  // The file's codes, scaled here (cheaper than the cache's conversion).
      codes.resize(samples * BytesPerSample(format));
      if (ws.source->ReadRegionNative(0, r0 * fy, ws.size.width_px, src_rows, codes.data(), &why) !=
          Status::kOk) {
        *error = why;
        return false;
      }
      const cv::Mat coded(1, static_cast<int>(samples), eight_bit ? CV_8U : CV_16U, codes.data());
      cv::Mat as_float(1, static_cast<int>(samples), CV_32F, raw.data());
      coded.convertTo(as_float, CV_32F, eight_bit ? 1.0 / 255.0 : 1.0 / 65535.0);
    } else if (ws.source->ReadRegion(0, r0 * fy, ws.size.width_px, src_rows, raw.data(), &why) !=
               Status::kOk) {
      *error = why;
      return false;
    }
    converted.resize(static_cast<std::size_t>(ws.size.width_px) * src_rows * out_channels);
    ToOutputChannels(raw.data(), static_cast<std::size_t>(ws.size.width_px) * src_rows,
                     ws.src_channels, ws.colour_channels, out_channels, converted.data());
    const cv::Mat strip(src_rows, ws.size.width_px, CV_32FC(out_channels), converted.data());
    cv::Mat small;
    cv::resize(strip(cv::Rect(0, 0, w * fx, src_rows)), small, cv::Size(w, rows), 0, 0,
               cv::INTER_AREA);
    small.copyTo((*out)(cv::Rect(0, r0, w, rows)));
  }
  return true;
}

// Source pixels per canvas pixel near the image centre (sqrt of the Jacobian determinant of
// surface -> image), 1 where it cannot be measured.
double SourcePixelsPerCanvasPixel(const PanoramaMapping& mapping, int index) {
  const ImageSize size = mapping.image_sizes[static_cast<std::size_t>(index)];
  const Point2 c((size.width_px - 1) / 2.0, (size.height_px - 1) / 2.0);
  const auto s0 = mapping.ImageToSurface(index, c);
  const auto sx = mapping.ImageToSurface(index, c + Point2(1.0, 0.0));
  const auto sy = mapping.ImageToSurface(index, c + Point2(0.0, 1.0));
  if (!s0 || !sx || !sy) return 1.0;
  const double det =
      std::abs((*sx - *s0).x() * (*sy - *s0).y() - (*sx - *s0).y() * (*sy - *s0).x());
  return det > 0.0 && std::isfinite(det) ? 1.0 / std::sqrt(det) : 1.0;
}

// The image at seam resolution: every cell of its ROI samples the image at the cell centre
// (bilinear, on a copy box-downsampled to about the cell size, so the sample is an area mean).
// A cell is in the mask when its centre is in the image and "full" when its four corners are.
bool MakeSeamImage(const WarpSource& ws,
                   const ImageSource* preview,
                   const PanoramaMapping& mapping,
                   int index,
                   const CanvasBounds& canvas,
                   const SeamGrid& grid,
                   int channels,
                   SeamImage* seam,
                   std::string* error) {
  if (ws.roi.empty()) return true;
  const int cx0 = grid.col_cell[static_cast<std::size_t>(ws.roi.x)];
  const int cy0 = grid.row_cell[static_cast<std::size_t>(ws.roi.y)];
  const int cx1 = grid.col_cell[static_cast<std::size_t>(ws.roi.x + ws.roi.width - 1)];
  const int cy1 = grid.row_cell[static_cast<std::size_t>(ws.roi.y + ws.roi.height - 1)];
  seam->cells = cv::Rect(cx0, cy0, cx1 - cx0 + 1, cy1 - cy0 + 1);
  const double cell_w = static_cast<double>(canvas.width_px) / grid.width;
  const double cell_h = static_cast<double>(canvas.height_px) / grid.height;
  const double source_per_cell =
      SourcePixelsPerCanvasPixel(mapping, index) * std::sqrt(cell_w * cell_h);
  // From the preview when it has a pixel per cell or more (its pixels are area means too),
  // else from the source itself.
  const double preview_scale =
      preview == nullptr ? 0.0
                         : std::min(static_cast<double>(preview->width_px()) / ws.size.width_px,
                                    static_cast<double>(preview->height_px()) / ws.size.height_px);
  const bool from_preview = preview_scale * source_per_cell >= 1.0;
  WarpSource read = ws;
  if (from_preview) {
    read.source = preview;
    read.size = ImageSize{preview->width_px(), preview->height_px()};
  }
  const int factor = std::clamp(
      static_cast<int>(std::floor(source_per_cell * (from_preview ? preview_scale : 1.0))), 1,
      std::min(read.size.width_px, read.size.height_px));
  cv::Mat small;
  if (!DownsampleSource(read, factor, channels, &small, error)) return false;
  const double sx = static_cast<double>(small.cols) / ws.size.width_px;
  const double sy = static_cast<double>(small.rows) / ws.size.height_px;
  // Canvas coordinates of the cell corners (pixel-centre convention: cell k spans canvas
  // [k * cell - 0.5, (k + 1) * cell - 0.5]) mapped to the image, corner grid (cells + 1)^2.
  const double max_x = ws.size.width_px - 0.5, max_y = ws.size.height_px - 0.5;
  const auto inside = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && x >= -0.5 && x <= max_x && y >= -0.5 &&
           y <= max_y;
  };
  const auto map_point = [&](double u, double v, double* x, double* y) {
    const std::optional<Point2> p =
        mapping.SurfaceToImage(index, Point2(canvas.x0 + u, canvas.y0 + v));
    *x = p ? p->x() : std::numeric_limits<double>::quiet_NaN();
    *y = p ? p->y() : std::numeric_limits<double>::quiet_NaN();
  };
  const int cw = seam->cells.width, ch = seam->cells.height;
  std::vector<char> corner_in(static_cast<std::size_t>(cw + 1) * (ch + 1));
  for (int j = 0; j <= ch; ++j) {
    for (int i = 0; i <= cw; ++i) {
      double x, y;
      map_point((cx0 + i) * cell_w - 0.5, (cy0 + j) * cell_h - 0.5, &x, &y);
      corner_in[static_cast<std::size_t>(j) * (cw + 1) + i] = inside(x, y);
    }
  }
  seam->mean.assign(static_cast<std::size_t>(cw) * ch * channels, 0.0);
  seam->full.assign(static_cast<std::size_t>(cw) * ch, 0);
  seam->mask = cv::Mat::zeros(ch, cw, CV_8U);
  for (int j = 0; j < ch; ++j) {
    for (int i = 0; i < cw; ++i) {
      double x, y;
      map_point((cx0 + i + 0.5) * cell_w - 0.5, (cy0 + j + 0.5) * cell_h - 0.5, &x, &y);
      if (!inside(x, y)) continue;
      const std::size_t cell = static_cast<std::size_t>(j) * cw + i;
      seam->mask.at<std::uint8_t>(j, i) = 255;
      const auto corner = [&](int a, int b) {
        return corner_in[static_cast<std::size_t>(j + b) * (cw + 1) + (i + a)] != 0;
      };
      seam->full[cell] = corner(0, 0) && corner(1, 0) && corner(0, 1) && corner(1, 1);
      // Bilinear sample of the downsampled copy (same pixel-centre convention).
      const double qx = std::clamp((x + 0.5) * sx - 0.5, 0.0, small.cols - 1.0);
      const double qy = std::clamp((y + 0.5) * sy - 0.5, 0.0, small.rows - 1.0);
      const int ix = std::min(static_cast<int>(qx), small.cols - 1);
      const int iy = std::min(static_cast<int>(qy), small.rows - 1);
      const int ix1 = std::min(ix + 1, small.cols - 1), iy1 = std::min(iy + 1, small.rows - 1);
      const double ax = qx - ix, ay = qy - iy;
      for (int k = 0; k < channels; ++k) {
        const auto at = [&](int px, int py) {
          return static_cast<double>(
              small.ptr<float>(py)[static_cast<std::size_t>(px) * channels + k]);
        };
        seam->mean[cell * channels + k] = (1 - ay) * ((1 - ax) * at(ix, iy) + ax * at(ix1, iy)) +
                                          ay * ((1 - ax) * at(ix, iy1) + ax * at(ix1, iy1));
      }
    }
  }
  seam->distance = internal::DistanceInside(seam->mask);
  seam->score = seam->distance.clone();
  return true;
}

// kGraphCut: the cells an image owns after the graph cut score above any distance, so that a
// full-resolution pixel goes to the covering image that owns its cell (bilinear in between,
// which puts the boundary half-way between owned cell centres); elsewhere the distance rule.
void ApplyGraphCut(std::vector<SeamImage>* seams, int channels) {
  std::vector<internal::SeamCellImage> cells(seams->size());
  for (std::size_t i = 0; i < seams->size(); ++i) {
    const SeamImage& seam = (*seams)[i];
    cells[i].cells = seam.cells;
    if (seam.cells.empty()) continue;
    cells[i].colour.create(seam.cells.height, seam.cells.width, CV_32FC(channels));
    float* dst = cells[i].colour.ptr<float>();
    for (std::size_t k = 0; k < seam.mean.size(); ++k) dst[k] = static_cast<float>(seam.mean[k]);
    cells[i].mask = seam.mask;
  }
  const std::vector<cv::Mat> owned = internal::FindGraphCutSeams(cells);
  for (std::size_t i = 0; i < seams->size(); ++i) {
    SeamImage& seam = (*seams)[i];
    if (seam.cells.empty()) continue;
    cv::Mat bonus;
    owned[i].convertTo(bonus, CV_32F, kOwnedCellBonus / 255.0);
    seam.score = seam.distance + bonus;
  }
}

// Brown & Lowe (2007), Sec. 6: per channel, minimize over the gains g
//   e = 1/2 sum_{i != j} N_ij [ (g_i I_ij - g_j I_ji)^2 / sigma_N^2 + (1 - g_i)^2 / sigma_g^2 ]
// where N_ij counts the overlap cells of images i and j and I_ij is image i's mean there.
// Setting the gradient to zero gives a linear system in g. Images without overlap keep g = 1.
std::vector<std::vector<double>> EstimateGains(const std::vector<SeamImage>& seams,
                                               int channels,
                                               const ComposeOptions& options) {
  const int n = static_cast<int>(seams.size());
  const double alpha = 1.0 / (options.gain_sigma_noise * options.gain_sigma_noise);
  const double beta = 1.0 / (options.gain_sigma_gain * options.gain_sigma_gain);
  std::vector<std::vector<double>> gains(
      static_cast<std::size_t>(n), std::vector<double>(static_cast<std::size_t>(channels), 1.0));
  if (n < 2) return gains;
  // Overlap statistics of every pair, all channels at once.
  Eigen::MatrixXd overlap_cells = Eigen::MatrixXd::Zero(n, n);
  std::vector<Eigen::MatrixXd> mean(static_cast<std::size_t>(channels),
                                    Eigen::MatrixXd::Zero(n, n));
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const SeamImage& a = seams[static_cast<std::size_t>(i)];
      const SeamImage& b = seams[static_cast<std::size_t>(j)];
      const cv::Rect both = a.cells & b.cells;
      if (both.empty()) continue;
      long long count = 0;
      std::vector<double> sum_a(static_cast<std::size_t>(channels), 0.0), sum_b = sum_a;
      for (int y = both.y; y < both.y + both.height; ++y) {
        for (int x = both.x; x < both.x + both.width; ++x) {
          const std::size_t ca =
              static_cast<std::size_t>(y - a.cells.y) * a.cells.width + (x - a.cells.x);
          const std::size_t cb =
              static_cast<std::size_t>(y - b.cells.y) * b.cells.width + (x - b.cells.x);
          if (!a.full[ca] || !b.full[cb]) continue;
          ++count;
          for (int k = 0; k < channels; ++k) {
            sum_a[static_cast<std::size_t>(k)] += a.mean[ca * channels + k];
            sum_b[static_cast<std::size_t>(k)] += b.mean[cb * channels + k];
          }
        }
      }
      if (count == 0) continue;
      const double cells = static_cast<double>(count);
      overlap_cells(i, j) = overlap_cells(j, i) = cells;
      for (int k = 0; k < channels; ++k) {
        mean[static_cast<std::size_t>(k)](i, j) = sum_a[static_cast<std::size_t>(k)] / cells;
        mean[static_cast<std::size_t>(k)](j, i) = sum_b[static_cast<std::size_t>(k)] / cells;
      }
    }
  }
  for (int k = 0; k < channels; ++k) {
    const Eigen::MatrixXd& I = mean[static_cast<std::size_t>(k)];
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double N = overlap_cells(i, j);
        if (i == j || N == 0.0) continue;
        // d e / d g_i collects the (i, j) and the (j, i) data terms: hence the factor 2.
        A(i, i) += N * (2.0 * alpha * I(i, j) * I(i, j) + beta);
        A(i, j) -= N * 2.0 * alpha * I(i, j) * I(j, i);
        b(i) += N * beta;
      }
      if (A(i, i) == 0.0) {  // No overlap: g_i = 1.
        A(i, i) = 1.0;
        b(i) = 1.0;
      }
    }
    const Eigen::VectorXd g = A.ldlt().solve(b);
    const bool usable = g.allFinite() && (g.array() > 0.0).all();
    for (int i = 0; i < n; ++i) {
      gains[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = usable ? g(i) : 1.0;
    }
  }
  return gains;
}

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

// Bilinear sample of a per-cell map (CV_32F on `cells`) at seam-grid coordinates; 0 outside.
float SampleCells(const cv::Mat& map, const cv::Rect& cells, float x, float y) {
  if (cells.empty()) return 0.0f;
  const float lx = x - static_cast<float>(cells.x), ly = y - static_cast<float>(cells.y);
  const int ix = static_cast<int>(std::floor(lx)), iy = static_cast<int>(std::floor(ly));
  const float fx = lx - static_cast<float>(ix), fy = ly - static_cast<float>(iy);
  const auto at = [&](int cx, int cy) {
    if (cx < 0 || cy < 0 || cx >= cells.width || cy >= cells.height) return 0.0f;
    return map.at<float>(cy, cx);
  };
  return (1.0f - fy) * ((1.0f - fx) * at(ix, iy) + fx * at(ix + 1, iy)) +
         fy * ((1.0f - fx) * at(ix, iy + 1) + fx * at(ix + 1, iy + 1));
}

// Per-image state of a composition.
struct ImagePlan {
  WarpSource ws;
  SeamImage seam;
  std::vector<float> gain;  // Per colour channel.
  // kMultiband: the fine-level domain, the ROI grown by the reach of kMaxFineLevels levels and
  // aligned to 2^kMaxFineLevels (canvas pixels, inside the padded canvas); empty if the image
  // misses the canvas.
  cv::Rect fine_domain;
  // kMultiband: Gaussian level `fine` of the gain-corrected warped image (per channel) and of
  // its binary seam weight, over fine_domain >> fine (filled by the first pass).
  std::vector<cv::Mat> coarse_pixels;
  cv::Mat coarse_weight;
};

// Tiling and pyramid geometry shared by both passes.
struct Layout {
  BlendMode blend = BlendMode::kMultiband;
  int bands = 0;    // Multiband levels below full resolution (L).
  int fine = 0;     // Levels rendered per tile (K0 = min(L, kFineLevels)).
  int margin = 0;   // Context around a tile core, canvas pixels (multiple of 2^fine).
  int align = 1;    // 2^fine.
  cv::Rect domain;  // Padded canvas: [0, w) x [0, h), multiples of 2^bands.
  int tile = 512;
};

cv::Rect AlignOut(const cv::Rect& r, int step) {
  const int x0 = FloorDiv(r.x, step) * step, y0 = FloorDiv(r.y, step) * step;
  const int x1 = CeilDiv(r.x + r.width, step) * step, y1 = CeilDiv(r.y + r.height, step) * step;
  return cv::Rect(x0, y0, x1 - x0, y1 - y0);
}

cv::Rect Grow(const cv::Rect& r, int by) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by);
}

cv::Rect Shift(const cv::Rect& r, int levels) {  // r >> levels (r aligned to 2^levels).
  return cv::Rect(r.x >> levels, r.y >> levels, r.width >> levels, r.height >> levels);
}

// Whole-canvas buffers at level `fine` (multiband): BlendCoarse's sums and weights over the
// levels above (4/3) plus the images' stored Gaussians (about 2 canvases' worth with the
// overlaps).
double CoarseLevelMegabytes(const Layout& layout, int channels, int fine) {
  if (layout.blend != BlendMode::kMultiband) return 0.0;
  const double align = static_cast<double>(1 << fine);
  return 4.0 * (channels + 1) * (static_cast<double>(layout.domain.area()) / (align * align)) *
         (4.0 / 3.0 + 2.0) / 1e6;
}

// The layout of a canvas before any pixel is read: multiband levels, the per-tile reach of the
// fine levels, the padded domain and the tile side (before the budget may shrink it in pass 2).
Layout PlanLayout(const CanvasBounds& canvas, int channels, const ComposeOptions& options) {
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
             std::min(kCoarseBudgetFraction * options.memory_budget_mb, kMaxCoarseMb)) {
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

// kMultiband: an image's fine domain. The reach of the most fine levels whatever K is: the
// coarse levels then see the same extension of each image (and reflection beyond it) for every
// K the budget may pick.
cv::Rect FineDomain(const cv::Rect& roi, const Layout& layout) {
  return AlignOut(Grow(roi, kFineReachFactor << kMaxFineLevels), 1 << kMaxFineLevels) &
         layout.domain;
}

// The context of a tile core in pass 1 (multiband): only the Gaussian chain to level `fine`,
// whose reach is 2 (2^fine - 1) px.
cv::Rect Pass1Context(const cv::Rect& core, const Layout& layout) {
  return AlignOut(Grow(core, 2 * layout.align), layout.align) & layout.domain;
}
// The context of a tile core in pass 2: the reach of the fine levels.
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

// Source rows [first, last] that warping `region` of an image reads (bilinear: the row below
// each coordinate too), with MapRegion's coordinates (no source point: -1; clamped to the
// image). From the region's border only: the interior of the injective maps of camera.h lies
// inside the image of its border.
std::pair<int, int> SourceRowsOf(const WarpSource& ws,
                                 const CanvasBounds& canvas,
                                 const cv::Rect& region) {
  const double max_y = ws.size.height_px - 0.5;
  double y_min = std::numeric_limits<double>::infinity(), y_max = -y_min;
  const cv::Rect edges[] = {cv::Rect(region.x, region.y, region.width, 1),
                            cv::Rect(region.x, region.y + region.height - 1, region.width, 1),
                            cv::Rect(region.x, region.y, 1, region.height),
                            cv::Rect(region.x + region.width - 1, region.y, 1, region.height)};
  std::vector<double> xs, ys;
  for (const cv::Rect& edge : edges) {
    const RowMapper mapper(ws.inverse, canvas, edge);
    xs.resize(static_cast<std::size_t>(edge.width));
    ys.resize(xs.size());
    for (int v = edge.y; v < edge.y + edge.height; ++v) {
      mapper.MapRow(v, xs.data(), ys.data());
      for (std::size_t c = 0; c < ys.size(); ++c) {
        const double y = std::isfinite(xs[c]) && std::isfinite(ys[c])
                             ? std::clamp(ys[c], -1.0, max_y + 0.5)
                             : -1.0;
        y_min = std::min(y_min, y);
        y_max = std::max(y_max, y);
      }
    }
  }
  const int last_row = ws.size.height_px - 1;
  return {std::clamp(static_cast<int>(std::floor(y_min)), 0, last_row),
          std::clamp(static_cast<int>(std::floor(y_max)) + 1, 0, last_row)};
}

// What one tile sees: the warped images that touch its context rectangle and the seam labels.
struct TileInputs {
  cv::Rect context;               // Canvas pixels.
  std::vector<int> images;        // Indices of the images touching the context.
  std::vector<cv::Rect> regions;  // Per entry: warped region (canvas pixels).
  std::vector<cv::Mat> pixels;    // Per entry: CV_32FC(C), gain-corrected; empty when not needed
                                  // (rendering: the image owns no pixel of the context) or
                                  // handed to a consumer instead (multiband).
  std::vector<cv::Mat> masks;     // Per entry: CV_8U.
  cv::Mat labels;                 // context.size(), CV_16U: entry index, kNoImage = none.
};

// Takes the warped pixels of tile entry `entry` (CV_32FC(C) over its region) as soon as they
// exist, so that a tile holds one image's pixels at a time instead of all of them.
using ConsumePixels = std::function<void(std::size_t entry, const cv::Mat& pixels)>;

// Warps every image that touches `context` (pixels over its fine domain or ROI, masks) and
// labels each pixel with the valid image of highest seam score (ties: lower index). With
// `rendering` (pass 2), images whose ROI misses the context are left out: their seam weight
// is 0 over the whole context, so they add nothing to its fine levels (pass 1 needs them for
// their stored coarse Gaussian). With `consume`, each entry's pixels go to it (in entry
// order; when rendering, after the labels exist) and are dropped, instead of being kept in
// tile->pixels.
bool GatherTile(const std::vector<ImagePlan>& plans,
                const Layout& layout,
                const CanvasBounds& canvas,
                const SeamGrid& grid,
                const cv::Rect& context,
                int channels,
                bool need_pixels,
                bool rendering,
                const ConsumePixels& consume,
                TileInputs* tile,
                std::string* error) {
  tile->context = context;
  const cv::Rect canvas_rect(0, 0, canvas.width_px, canvas.height_px);
  // Rendering (except feathering, which mixes every covering image): masks first, pixels only
  // for the images that own some pixel of the context after the seams. An image without any
  // has a zero seam weight over the context, so it adds exactly nothing to the tile.
  const bool deferred = rendering && need_pixels && layout.blend != BlendMode::kFeather;
  std::vector<std::pair<cv::Mat, cv::Mat>> maps;  // Deferred: per entry, kept for sampling.
  for (int i = 0; i < static_cast<int>(plans.size()); ++i) {
    const ImagePlan& plan = plans[static_cast<std::size_t>(i)];
    if (plan.ws.roi.empty()) continue;
    const cv::Rect domain =
        (layout.blend == BlendMode::kMultiband && need_pixels) ? plan.fine_domain : plan.ws.roi;
    const cv::Rect region = domain & context;
    // Multiband needs every image's values over its whole fine domain (its level-`fine`
    // Gaussian is stored there), also where the image itself covers nothing.
    if (region.empty()) continue;
    if (domain == plan.ws.roi && (region & canvas_rect).empty()) continue;
    if (rendering && (plan.ws.roi & context).empty()) continue;
    cv::Mat pixels, map_x, map_y;
    cv::Mat mask(region.height, region.width, CV_8U);
    if (need_pixels) {
      MapRegion(plan.ws, canvas, region, &map_x, &map_y, mask);
      if (!deferred) {
        pixels.create(region.height, region.width, CV_32FC(channels));
        if (!SampleRegion(plan.ws, map_x, map_y, channels, plan.gain, pixels, error)) {
          return false;
        }
        map_x.release();
        map_y.release();
      }
    } else {
      MapRegion(plan.ws, canvas, region, nullptr, nullptr, mask);
    }
    // Pixels outside the canvas (the padded domain) are never covered.
    const cv::Rect outside_check = region & canvas_rect;
    if (outside_check != region) {
      cv::Mat keep = cv::Mat::zeros(region.height, region.width, CV_8U);
      if (!outside_check.empty()) keep(outside_check - region.tl()).setTo(255);
      cv::bitwise_and(mask, keep, mask);
    }
    tile->images.push_back(i);
    tile->regions.push_back(region);
    tile->pixels.push_back(std::move(pixels));
    tile->masks.push_back(std::move(mask));
    maps.emplace_back(std::move(map_x), std::move(map_y));
    if (consume && !tile->pixels.back().empty()) {
      consume(tile->images.size() - 1, tile->pixels.back());
      tile->pixels.back().release();
    }
  }
  tile->labels.create(context.height, context.width, CV_16U);
  tile->labels.setTo(kNoImage);
  // Bilinear seam scores, separably: per row and image, the two score rows around the pixel
  // row are blended once per cell column, then per pixel along the row. Seam-grid column of
  // every context column (floor and fraction) is shared by all rows and images.
  std::vector<int> cell_col(static_cast<std::size_t>(context.width));
  std::vector<float> cell_frac(static_cast<std::size_t>(context.width));
  for (int c = 0; c < context.width; ++c) {
    const int u = std::clamp(context.x + c, 0, canvas.width_px - 1);
    const float x = grid.col_coord[static_cast<std::size_t>(u)];
    cell_col[static_cast<std::size_t>(c)] = static_cast<int>(std::floor(x));
    cell_frac[static_cast<std::size_t>(c)] = x - std::floor(x);
  }
  std::vector<float> best(static_cast<std::size_t>(context.width));
  std::vector<float> blended;  // Scores of one row, cell columns -1 .. width (0 outside).
  for (int r = 0; r < context.height; ++r) {
    const int v = context.y + r;
    if (v < 0 || v >= canvas.height_px) continue;
    Label* label = tile->labels.ptr<Label>(r);
    std::fill(best.begin(), best.end(), -1.0f);
    const float ys = grid.row_coord[static_cast<std::size_t>(v)];
    for (std::size_t e = 0; e < tile->images.size(); ++e) {
      const cv::Rect& region = tile->regions[e];
      if (v < region.y || v >= region.y + region.height) continue;
      const SeamImage& seam = plans[static_cast<std::size_t>(tile->images[e])].seam;
      const float ly = ys - static_cast<float>(seam.cells.y);
      const int iy = static_cast<int>(std::floor(ly));
      const float fy = ly - static_cast<float>(iy);
      const int cw = seam.cells.width;
      const int offset = region.x - context.x;
      // Only the cell columns under the region (cell_col grows with the column).
      const int j_lo = std::max(
          0, std::clamp(cell_col[static_cast<std::size_t>(offset)] - seam.cells.x, -1, cw));
      const int j_hi = std::min(
          cw - 1,
          std::clamp(cell_col[static_cast<std::size_t>(offset + region.width - 1)] - seam.cells.x,
                     -1, cw) +
              1);
      blended.assign(static_cast<std::size_t>(cw) + 2, 0.0f);
      for (int k = 0; k < 2; ++k) {
        const int row = iy + k;
        if (row < 0 || row >= seam.cells.height) continue;
        const float weight = k == 0 ? 1.0f - fy : fy;
        const float* src = seam.score.ptr<float>(row);
        for (int j = j_lo; j <= j_hi; ++j) {
          blended[static_cast<std::size_t>(j) + 1] += weight * src[j];
        }
      }
      const std::uint8_t* valid = tile->masks[e].ptr<std::uint8_t>(v - region.y);
      for (int c = 0; c < region.width; ++c) {
        if (!valid[c]) continue;
        const std::size_t k = static_cast<std::size_t>(offset + c);
        const int j = std::clamp(cell_col[k] - seam.cells.x, -1, cw);  // Blended index j + 1.
        const float fx = cell_frac[k];
        const float a = blended[static_cast<std::size_t>(j + 1)];
        const float b = j + 2 <= cw + 1 ? blended[static_cast<std::size_t>(j + 2)] : 0.0f;
        const float score = (1.0f - fx) * a + fx * b;
        if (score > best[k]) {
          best[k] = score;
          label[k] = static_cast<Label>(e);
        }
      }
    }
  }
  if (deferred) {
    std::vector<char> owns(tile->images.size(), 0);
    for (int r = 0; r < context.height; ++r) {
      const Label* label = tile->labels.ptr<Label>(r);
      for (int c = 0; c < context.width; ++c) {
        if (label[c] != kNoImage) owns[label[c]] = 1;
      }
    }
    for (std::size_t e = 0; e < tile->images.size(); ++e) {
      auto [map_x, map_y] = std::move(maps[e]);  // Released at the end of the iteration.
      if (!owns[e]) continue;                    // Left empty: RenderTile skips it.
      const ImagePlan& plan = plans[static_cast<std::size_t>(tile->images[e])];
      const cv::Rect& region = tile->regions[e];
      cv::Mat pixels(region.height, region.width, CV_32FC(channels));
      if (!SampleRegion(plan.ws, map_x, map_y, channels, plan.gain, pixels, error)) {
        return false;
      }
      if (consume) {
        consume(e, pixels);
      } else {
        tile->pixels[e] = std::move(pixels);
      }
    }
  }
  return true;
}

// Pass 1 of multiband for one tile core: level `fine` of one image's Gaussian pyramid (its
// warped pixels over `region`) over the core, into its plan.
void CoarsePixelsOfTile(const cv::Rect& region,
                        const cv::Mat& pixels,
                        const cv::Rect& core,
                        const Layout& layout,
                        int channels,
                        ImagePlan* plan) {
  const cv::Rect part = region & core;  // Aligned to 2^fine: both are.
  if (part.empty()) return;
  const cv::Rect src = Shift(part - region.tl(), layout.fine);
  const cv::Rect dst = Shift(part - plan->fine_domain.tl(), layout.fine);
  std::vector<cv::Mat> planes;
  cv::split(pixels, planes);
  for (int c = 0; c < channels; ++c) {
    cv::Mat g = planes[static_cast<std::size_t>(c)];
    for (int k = 0; k < layout.fine; ++k) cv::pyrDown(g, g);
    g(src).copyTo(plan->coarse_pixels[static_cast<std::size_t>(c)](dst));
  }
}

// The same for the binary seam weights of every image of the tile (from its labels).
void CoarseWeightsOfTile(const TileInputs& tile,
                         const cv::Rect& core,
                         const Layout& layout,
                         std::vector<ImagePlan>* plans) {
  for (std::size_t e = 0; e < tile.images.size(); ++e) {
    ImagePlan& plan = (*plans)[static_cast<std::size_t>(tile.images[e])];
    const cv::Rect& region = tile.regions[e];
    const cv::Rect part = region & core;
    if (part.empty()) continue;
    cv::Mat weight = cv::Mat::zeros(region.height, region.width, CV_32F);
    const Label entry = static_cast<Label>(e);
    for (int r = 0; r < region.height; ++r) {
      const Label* l =
          tile.labels.ptr<Label>(region.y - tile.context.y + r) + (region.x - tile.context.x);
      float* w = weight.ptr<float>(r);
      for (int c = 0; c < region.width; ++c) w[c] = l[c] == entry ? 1.0f : 0.0f;
    }
    for (int k = 0; k < layout.fine; ++k) cv::pyrDown(weight, weight);
    const cv::Rect src = Shift(part - region.tl(), layout.fine);
    const cv::Rect dst = Shift(part - plan.fine_domain.tl(), layout.fine);
    weight(src).copyTo(plan.coarse_weight(dst));
  }
}

// The coarse part of the blend, for the whole canvas at level `fine`: Laplacian levels
// fine..bands of every image (from its level-`fine` Gaussian, mirrored beyond its fine domain
// like OpenCV pads each image by 3 * 2^bands px), weighted by the Gaussian pyramid of its seam
// weight, normalized per level and collapsed down to level `fine`. Per channel, CV_32F.
std::vector<cv::Mat> BlendCoarse(const std::vector<ImagePlan>& plans,
                                 const Layout& layout,
                                 int channels,
                                 int num_threads) {
  const int top = layout.bands - layout.fine;  // Levels above `fine`.
  const cv::Rect base = Shift(layout.domain, layout.fine);
  std::vector<std::vector<cv::Mat>> sum(static_cast<std::size_t>(top + 1));
  std::vector<cv::Mat> weight(static_cast<std::size_t>(top + 1));
  for (int j = 0; j <= top; ++j) {
    const cv::Size size(base.width >> j, base.height >> j);
    for (int c = 0; c < channels; ++c) sum[j].push_back(cv::Mat::zeros(size, CV_32F));
    weight[static_cast<std::size_t>(j)] = cv::Mat::zeros(size, CV_32F);
  }
  const int step = 1 << top;
  const int gap = kMultibandGapFactor * step;
  for (const ImagePlan& plan : plans) {
    if (plan.fine_domain.empty()) continue;
    const cv::Rect inner = Shift(plan.fine_domain, layout.fine);
    const cv::Rect padded = AlignOut(Grow(inner, gap), step) & base;
    std::vector<cv::Mat> w(static_cast<std::size_t>(top + 1));
    cv::copyMakeBorder(plan.coarse_weight, w[0], inner.y - padded.y,
                       padded.y + padded.height - inner.y - inner.height, inner.x - padded.x,
                       padded.x + padded.width - inner.x - inner.width, cv::BORDER_CONSTANT,
                       cv::Scalar(0));
    for (int j = 0; j < top; ++j) cv::pyrDown(w[j], w[j + 1]);
    for (int j = 0; j <= top; ++j) weight[j](Shift(padded, j)) += w[j];
    ParallelFor(num_threads, 0, channels, [&](int c) {
      cv::Mat current, next, up;
      cv::copyMakeBorder(plan.coarse_pixels[static_cast<std::size_t>(c)], current,
                         inner.y - padded.y, padded.y + padded.height - inner.y - inner.height,
                         inner.x - padded.x, padded.x + padded.width - inner.x - inner.width,
                         cv::BORDER_REFLECT);
      for (int j = 0; j <= top; ++j) {
        cv::Mat dst = sum[j][static_cast<std::size_t>(c)](Shift(padded, j));
        if (j < top) {
          cv::pyrDown(current, next);
          cv::pyrUp(next, up, current.size());
          cv::subtract(current, up, up);
          cv::accumulateProduct(up, w[j], dst);
          std::swap(current, next);
        } else {
          cv::accumulateProduct(current, w[j], dst);
        }
      }
    });
  }
  for (cv::Mat& w : weight) cv::max(w, kWeightEps, w);
  std::vector<cv::Mat> result(static_cast<std::size_t>(channels));
  ParallelFor(num_threads, 0, channels, [&](int c) {
    cv::Mat current;
    cv::divide(sum[top][c], weight[top], current);
    cv::Mat up, level;
    for (int j = top - 1; j >= 0; --j) {
      cv::divide(sum[j][c], weight[j], level);
      cv::pyrUp(current, up, level.size());
      current = level + up;
    }
    result[static_cast<std::size_t>(c)] = current;
  });
  return result;
}

// Values in [0, 1] rounded to integer codes 0 .. code_max (back: io CodesToValues).
template <typename T>
void ToCodes(const float* src, std::size_t count, float code_max, T* dst) {
  for (std::size_t k = 0; k < count; ++k) dst[k] = static_cast<T>(src[k] * code_max + 0.5f);
}

// dst += (a - b) * w per channel: a, b, dst CV_32FC(channels) of one size, w CV_32F.
void AccumulateWeightedDifference(
    const cv::Mat& a, const cv::Mat& b, const cv::Mat& w, int channels, cv::Mat& dst) {
  for (int r = 0; r < a.rows; ++r) {
    const float* pa = a.ptr<float>(r);
    const float* pb = b.ptr<float>(r);
    const float* pw = w.ptr<float>(r);
    float* pd = dst.ptr<float>(r);
    if (channels == 3) {
      for (int c = 0; c < a.cols; ++c, pa += 3, pb += 3, pd += 3) {
        const float wc = pw[c];
        pd[0] += (pa[0] - pb[0]) * wc;
        pd[1] += (pa[1] - pb[1]) * wc;
        pd[2] += (pa[2] - pb[2]) * wc;
      }
      continue;
    }
    for (int c = 0; c < a.cols; ++c) {
      const float wc = pw[c];
      for (int k = 0; k < channels; ++k, ++pa, ++pb, ++pd) *pd += (*pa - *pb) * wc;
    }
  }
}

// io += sum / weight per channel: sum, io CV_32FC(channels), weight CV_32F (floored > 0).
void AddNormalized(const cv::Mat& sum, const cv::Mat& weight, int channels, cv::Mat& io) {
  for (int r = 0; r < sum.rows; ++r) {
    const float* ps = sum.ptr<float>(r);
    const float* pw = weight.ptr<float>(r);
    float* pio = io.ptr<float>(r);
    for (int c = 0; c < sum.cols; ++c) {
      const float inv = 1.0f / pw[c];
      for (int k = 0; k < channels; ++k, ++ps, ++pio) *pio += *ps * inv;
    }
  }
}

// Pass 2 of multiband for one tile: the fine Laplacian levels 0 .. fine - 1 of the images that
// own pixels of the context, weighted by the Gaussian pyramids of their seam weights (Burt &
// Adelson), accumulated one image at a time (Add, in entry order), then normalized and
// collapsed onto the coarse blend (Collapse).
class FineBlend {
 public:
  FineBlend(const cv::Rect& context, const Layout& layout, int channels)
      : context_(context), fine_(layout.fine), channels_(channels) {
    for (int k = 0; k < fine_; ++k) {
      const cv::Size size(context.width >> k, context.height >> k);
      sum_.push_back(cv::Mat::zeros(size, CV_32FC(channels)));
      weight_.push_back(cv::Mat::zeros(size, CV_32F));
    }
    w_.resize(static_cast<std::size_t>(fine_));
  }
  // Tile entry `entry`'s warped pixels over its region (labels of `tile` known).
  void Add(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) {
    const cv::Rect& region = tile.regions[entry];
    w_[0].create(region.height, region.width, CV_32F);
    const Label label = static_cast<Label>(entry);
    for (int r = 0; r < region.height; ++r) {
      const Label* l = tile.labels.ptr<Label>(region.y - context_.y + r) + (region.x - context_.x);
      float* d = w_[0].ptr<float>(r);
      for (int c = 0; c < region.width; ++c) d[c] = l[c] == label ? 1.0f : 0.0f;
    }
    for (int k = 0; k + 1 < fine_; ++k) cv::pyrDown(w_[k], w_[k + 1]);
    const cv::Rect local = region - context_.tl();
    for (int k = 0; k < fine_; ++k) weight_[k](Shift(local, k)) += w_[k];
    // Laplacian level k = G_k - expand(G_k+1), accumulated with weight w_k, all channels at once.
    current_ = pixels;
    for (int k = 0; k < fine_; ++k) {
      cv::pyrDown(current_, next_);
      cv::pyrUp(next_, up_, current_.size());
      cv::Mat dst = sum_[static_cast<std::size_t>(k)](Shift(local, k));
      AccumulateWeightedDifference(current_, up_, w_[static_cast<std::size_t>(k)], channels_, dst);
      std::swap(current_, next_);
    }
    current_.release();
  }
  // The blended colour over the context (CV_32FC(channels)), from the coarse blend `coarse`
  // (per channel, whole canvas at level `fine`).
  cv::Mat Collapse(const std::vector<cv::Mat>& coarse) {
    for (cv::Mat& wk : weight_) cv::max(wk, kWeightEps, wk);
    const cv::Rect coarse_rect = Shift(context_, fine_);
    std::vector<cv::Mat> coarse_planes(static_cast<std::size_t>(channels_));
    for (int c = 0; c < channels_; ++c) {
      coarse_planes[static_cast<std::size_t>(c)] = coarse[static_cast<std::size_t>(c)](coarse_rect);
    }
    cv::Mat current, up;
    cv::merge(coarse_planes, current);
    for (int k = fine_ - 1; k >= 0; --k) {
      cv::pyrUp(current, up, sum_[static_cast<std::size_t>(k)].size());
      AddNormalized(sum_[static_cast<std::size_t>(k)], weight_[static_cast<std::size_t>(k)],
                    channels_, up);
      current = up;
      up = cv::Mat();
    }
    return current;
  }

 private:
  cv::Rect context_;
  int fine_;
  int channels_;
  std::vector<cv::Mat> sum_;     // CV_32FC(channels) per level.
  std::vector<cv::Mat> weight_;  // CV_32F per level.
  std::vector<cv::Mat> w_;       // One image's weight pyramid.
  cv::Mat current_, next_, up_;  // One image's Gaussian / expanded levels.
};

// Pass 2 for one tile: renders the core (canvas pixels) into `out` (core.size(),
// CV_32FC(channels + 1), alpha last). Multiband takes its colour from `colour` (FineBlend
// over the context); the other modes from the tile's pixels.
void RenderTile(const TileInputs& tile,
                const cv::Rect& core,
                const std::vector<ImagePlan>& plans,
                const Layout& layout,
                const SeamGrid& grid,
                const cv::Mat& colour,
                int channels,
                bool clamp,
                cv::Mat* out) {
  const cv::Rect& context = tile.context;
  const int out_channels = channels + 1;
  out->create(core.height, core.width, CV_32FC(out_channels));
  out->setTo(0);
  const bool multiband = layout.blend == BlendMode::kMultiband && layout.bands > 0;
  for (int r = 0; r < core.height; ++r) {
    const int cr = core.y - context.y + r;
    const Label* label = tile.labels.ptr<Label>(cr) + (core.x - context.x);
    float* dst = out->ptr<float>(r);
    const float ys = grid.row_coord[static_cast<std::size_t>(core.y + r)];
    for (int c = 0; c < core.width; ++c) {
      if (label[c] == kNoImage) continue;
      float* px = dst + static_cast<std::size_t>(c) * out_channels;
      const int cc = core.x - context.x + c;
      if (multiband) {
        const float* src = colour.ptr<float>(cr) + static_cast<std::size_t>(cc) * channels;
        std::copy(src, src + channels, px);
      } else if (layout.blend == BlendMode::kFeather) {
        // Weighted mean with the seam-resolution distance to each image's border (in cells;
        // a floor keeps pixels at the very border, where it interpolates to 0, defined).
        float total = 0.0f;
        const int u = core.x + c, v = core.y + r;
        for (std::size_t e = 0; e < tile.images.size(); ++e) {
          const cv::Rect& region = tile.regions[e];
          if (!region.contains(cv::Point(u, v))) continue;
          if (!tile.masks[e].at<std::uint8_t>(v - region.y, u - region.x)) continue;
          const SeamImage& seam = plans[static_cast<std::size_t>(tile.images[e])].seam;
          const float wt = std::max(kMinFeatherWeight,
                                    SampleCells(seam.distance, seam.cells,
                                                grid.col_coord[static_cast<std::size_t>(u)], ys));
          const float* s = tile.pixels[e].ptr<float>(v - region.y) +
                           static_cast<std::size_t>(u - region.x) * channels;
          for (int k = 0; k < channels; ++k) px[k] += wt * s[k];
          total += wt;
        }
        for (int k = 0; k < channels; ++k) px[k] /= total;
      } else {
        const std::size_t e = label[c];
        const cv::Rect& region = tile.regions[e];
        const float* s = tile.pixels[e].ptr<float>(core.y + r - region.y) +
                         static_cast<std::size_t>(core.x + c - region.x) * channels;
        std::copy(s, s + channels, px);
      }
      if (clamp) {
        for (int k = 0; k < channels; ++k) px[k] = std::clamp(px[k], 0.0f, 1.0f);
      }
      px[channels] = 1.0f;
    }
  }
}

// Largest axis-aligned rectangle of covered pixels, streamed row by row (row-wise histograms
// + a monotonic stack, O(width * height), O(width) memory). Ties keep the first rectangle
// found in row-major order.
class LargestRectangle {
 public:
  explicit LargestRectangle(int width) : height_(static_cast<std::size_t>(width) + 1, 0) {}
  void AddRow(int v, const std::vector<std::uint8_t>& bits) {  // One bit per pixel.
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
  cv::Rect best() const { return best_; }

 private:
  std::vector<int> height_;  // Sentinel 0 at the end.
  std::vector<int> stack_;
  long long best_area_ = 0;
  cv::Rect best_;
};

}  // namespace

bool ComposeOptions::Validate(std::string* why) const {
  const auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  switch (blend) {
    case BlendMode::kMultiband:
    case BlendMode::kFeather:
    case BlendMode::kNone:
      break;
    default:
      return fail("blend is not a BlendMode value");
  }
  switch (seam) {
    case SeamMode::kDistance:
    case SeamMode::kGraphCut:
      break;
    default:
      return fail("seam is not a SeamMode value");
  }
  if (num_bands < 0 || num_bands > kMaxBands) {
    return fail("num_bands must be in [0, " + std::to_string(kMaxBands) + "], got " +
                std::to_string(num_bands));
  }
  if (!(std::isfinite(seam_megapixels) && seam_megapixels > 0.0)) {
    return fail("seam_megapixels must be positive and finite");
  }
  if (!(std::isfinite(gain_sigma_noise) && gain_sigma_noise > 0.0)) {
    return fail("gain_sigma_noise must be positive and finite");
  }
  if (!(std::isfinite(gain_sigma_gain) && gain_sigma_gain > 0.0)) {
    return fail("gain_sigma_gain must be positive and finite");
  }
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (tile_px != 0 && (tile_px < 64 || tile_px > 8192 || tile_px % 64 != 0)) {
    return fail("tile_px must be 0 (auto) or a multiple of 64 in [64, 8192], got " +
                std::to_string(tile_px));
  }
  if (!(std::isfinite(memory_budget_mb) && memory_budget_mb > 0.0)) {
    return fail("memory_budget_mb must be positive and finite");
  }
  return true;
}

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

Status MemoryPanoramaSink::Begin(const CanvasBounds& canvas,
                                 int channels,
                                 PixelFormat format,
                                 std::string* /*message*/) {
  image = Image::Zeros(canvas.width_px, canvas.height_px, channels, format);
  return Status::kOk;
}

Status PanoramaSink::WriteCodeRows(int y0,
                                   int width_px,
                                   int rows,
                                   int channels,
                                   PixelFormat format,
                                   const void* codes,
                                   std::string* message) {
  CONVEXSTITCH_CHECK(format == PixelFormat::kUInt8 || format == PixelFormat::kUInt16,
                     "WriteCodeRows takes 8- or 16-bit codes");
  const std::size_t row_samples = static_cast<std::size_t>(width_px) * channels;
  const auto* bytes = static_cast<const unsigned char*>(codes);
  // A few dozen rows of float at a time, not the whole band (4x the 8-bit codes).
  for (int r0 = 0; r0 < rows; r0 += kSinkChunkRows) {
    Image chunk;
    chunk.width_px = width_px;
    chunk.height_px = std::min(kSinkChunkRows, rows - r0);
    chunk.channels = channels;
    chunk.source_format = format;
    chunk.pixels.resize(row_samples * chunk.height_px);
    const std::size_t first = row_samples * static_cast<std::size_t>(r0);
    CodesToValues(format, bytes + first * BytesPerSample(format), chunk.pixels.size(),
                  chunk.pixels.data());
    const Status status = WriteRows(y0 + r0, chunk, message);
    if (status != Status::kOk) return status;
  }
  return Status::kOk;
}

Status MemoryPanoramaSink::WriteRows(int y0, const Image& rows, std::string* /*message*/) {
  CONVEXSTITCH_CHECK(rows.width_px == image.width_px && rows.channels == image.channels &&
                         y0 >= 0 && y0 + rows.height_px <= image.height_px,
                     "rows do not fit the panorama");
  std::copy(rows.pixels.begin(), rows.pixels.end(),
            image.pixels.begin() + static_cast<std::ptrdiff_t>(image.Index(0, y0)));
  return Status::kOk;
}

namespace {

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

double ComposeRowBandMegabytes(const std::vector<const ImageSource*>& sources,
                               const PanoramaMapping& mapping,
                               const CanvasBounds& canvas,
                               const ComposeOptions& options,
                               int strip_rows) {
  CONVEXSTITCH_CHECK(strip_rows >= 1, "strip_rows must be >= 1");
  std::string why;
  const std::size_t n = sources.size();
  if (!options.Validate(&why) || n == 0 || mapping.cameras.size() != n ||
      mapping.image_sizes.size() != n || canvas.width_px < 1 || canvas.height_px < 1 ||
      canvas.width_px > kMaxCanvasSidePx || canvas.height_px > kMaxCanvasSidePx) {
    return 0.0;
  }
  int channels = 0;
  for (const ImageSource* source : sources) {
    if (source == nullptr) return 0.0;
    channels = std::max(channels, ColourChannels(source->channels()));
  }
  const Layout layout = PlanLayout(canvas, channels, options);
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

ComposeResult Compose(const std::vector<const ImageSource*>& sources,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options,
                      PanoramaSink* sink,
                      const std::vector<const ImageSource*>& previews) {
  ComposeResult result;
  std::string why;
  if (!options.Validate(&why)) {
    result.status = Status::kInvalidOptions;
    result.message = why;
    return result;
  }
  CONVEXSTITCH_CHECK(sink != nullptr, "Compose needs a sink");
  const int n = static_cast<int>(sources.size());
  CONVEXSTITCH_CHECK(
      mapping.cameras.size() == sources.size() && mapping.image_sizes.size() == sources.size(),
      "Compose needs one camera and one image size per image");
  CONVEXSTITCH_CHECK(n <= kMaxImages, "too many images");
  CONVEXSTITCH_CHECK(previews.empty() || previews.size() == sources.size(),
                     "Compose needs no previews or one (or null) per image");
  for (int i = 0; i < n; ++i) {
    const ImageSource* source = sources[static_cast<std::size_t>(i)];
    CONVEXSTITCH_CHECK(source != nullptr, "image " + std::to_string(i) + " is null");
    const ImageSize size = mapping.image_sizes[static_cast<std::size_t>(i)];
    CONVEXSTITCH_CHECK(source->width_px() == size.width_px &&
                           source->height_px() == size.height_px && source->channels() > 0,
                       "image " + std::to_string(i) + " does not match mapping.image_sizes");
    const ImageSource* preview = previews.empty() ? nullptr : previews[static_cast<std::size_t>(i)];
    CONVEXSTITCH_CHECK(
        preview == nullptr || (preview->channels() == source->channels() &&
                               preview->width_px() >= 1 && preview->width_px() <= size.width_px &&
                               preview->height_px() >= 1 && preview->height_px() <= size.height_px),
        "the preview of image " + std::to_string(i) + " is not a reduced copy (channels, size)");
  }
  if (n == 0) {
    result.message = "no images";
    return result;
  }
  if (canvas.width_px < 1 || canvas.height_px < 1 || !std::isfinite(canvas.x0) ||
      !std::isfinite(canvas.y0) || canvas.width_px > kMaxCanvasSidePx ||
      canvas.height_px > kMaxCanvasSidePx) {
    result.message = "invalid canvas " + std::to_string(canvas.width_px) + " x " +
                     std::to_string(canvas.height_px);
    return result;
  }
  // Output channels: the inputs' colour channels; gray mixed with RGB is promoted to RGB.
  int channels = 0;
  PixelFormat format = PixelFormat::kUInt8;
  for (const ImageSource* source : sources) {
    channels = std::max(channels, ColourChannels(source->channels()));
    if (FormatRank(source->format()) > FormatRank(format)) format = source->format();
  }
  for (int i = 0; i < n; ++i) {
    const int c = ColourChannels(sources[static_cast<std::size_t>(i)]->channels());
    if (c != channels && !(c == 1 && channels == 3)) {
      result.message = "image " + std::to_string(i) + " has " + std::to_string(c) +
                       " colour channels, the others " + std::to_string(channels);
      return result;
    }
  }
  const auto fail = [&result](Status status, const std::string& message) {
    result.status = status;
    result.message = message;
    return result;
  };

  std::vector<ImagePlan> plans;
  plans.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const ImageSource* source = sources[static_cast<std::size_t>(i)];
    plans.push_back(
        ImagePlan{WarpSource{source, mapping.image_sizes[static_cast<std::size_t>(i)],
                             InverseMap(mapping, i), source->channels(),
                             ColourChannels(source->channels()), ImageRoi(mapping, canvas, i)},
                  {},
                  {},
                  {},
                  {},
                  {}});
  }

  using Clock = std::chrono::steady_clock;
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  Clock::time_point stage_start = Clock::now();
  // 1. Seam-resolution images, then gains (before seams, as in cv::Stitcher), then seams.
  const SeamGrid grid = MakeSeamGrid(canvas, options.seam_megapixels);
  {
    std::vector<SeamImage> seams(static_cast<std::size_t>(n));
    std::vector<std::string> errors(static_cast<std::size_t>(n));
    ParallelFor(options.num_threads, 0, n, [&](int i) {
      MakeSeamImage(plans[static_cast<std::size_t>(i)].ws,
                    previews.empty() ? nullptr : previews[static_cast<std::size_t>(i)], mapping, i,
                    canvas, grid, channels, &seams[static_cast<std::size_t>(i)],
                    &errors[static_cast<std::size_t>(i)]);
    });
    for (int i = 0; i < n; ++i) {
      if (!errors[static_cast<std::size_t>(i)].empty()) {
        return fail(Status::kIoError,
                    "image " + std::to_string(i) + ": " + errors[static_cast<std::size_t>(i)]);
      }
    }
    result.gains.assign(static_cast<std::size_t>(n),
                        std::vector<double>(static_cast<std::size_t>(channels), 1.0));
    if (options.gain_compensation) result.gains = EstimateGains(seams, channels, options);
    if (options.seam == SeamMode::kGraphCut) ApplyGraphCut(&seams, channels);
    for (int i = 0; i < n; ++i) {
      ImagePlan& plan = plans[static_cast<std::size_t>(i)];
      plan.seam = std::move(seams[static_cast<std::size_t>(i)]);
      for (int k = 0; k < channels; ++k) {
        plan.gain.push_back(static_cast<float>(
            result.gains[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)]));
      }
    }
  }

  // 2. Layout: multiband levels, the per-tile reach of the fine levels, the padded domain.
  Layout layout = PlanLayout(canvas, channels, options);
  const bool multiband = layout.blend == BlendMode::kMultiband;
  if (multiband) {
    for (ImagePlan& plan : plans) {
      if (plan.ws.roi.empty()) continue;
      plan.fine_domain = FineDomain(plan.ws.roi, layout);
      const cv::Rect level = Shift(plan.fine_domain, layout.fine);
      for (int c = 0; c < channels; ++c) {
        plan.coarse_pixels.push_back(cv::Mat::zeros(level.size(), CV_32F));
      }
      plan.coarse_weight = cv::Mat::zeros(level.size(), CV_32F);
    }
  }
  // Scheduling: how many tiles fit the budget at once (never more than the threads). Pass 2
  // also buffers a row of finished tiles for the sink: when that alone would take more than
  // half the budget, its tiles shrink (down to kMinAutoTilePx), which changes the result only
  // by float rounding (see ComposeOptions).
  const double level_mb = CoarseLevelMegabytes(layout, channels, layout.fine);
  const double coverage_mb = canvas.width_px / 8.0 * canvas.height_px / 1e6;
  int max_overlap = 1;
  for (const auto& row : TilesOver(layout.domain, layout.tile)) {
    for (const cv::Rect& core : row) {
      const cv::Rect context = RenderContext(core, layout);
      int count = 0;
      for (const ImagePlan& plan : plans) {
        const cv::Rect d = multiband ? plan.fine_domain : plan.ws.roi;
        if (!(d & context).empty()) ++count;
      }
      max_overlap = std::max(max_overlap, count);
    }
  }
  struct Schedule {
    int workers = 1;
    double peak_mb = 0.0;
  };
  const auto schedule = [&](int tile, double fixed_mb) {
    const cv::Rect probe = RenderContext(cv::Rect(0, 0, tile, tile), layout);
    const double tile_mb = TileBytes(probe, max_overlap, channels, multiband) / 1e6;
    const int fit = static_cast<int>(std::floor((options.memory_budget_mb - fixed_mb) / tile_mb));
    Schedule sched;
    sched.workers = std::clamp(fit, 1, options.num_threads);
    sched.peak_mb = fixed_mb + sched.workers * tile_mb;
    return sched;
  };
  const Schedule pass1 = schedule(layout.tile, coverage_mb + level_mb);

  result.seams_s = seconds_since(stage_start);
  stage_start = Clock::now();
  // 3. Pass 1 over the (padded) domain: coverage bits, and for multiband the level-`fine`
  // Gaussians of every image.
  const std::size_t row_bytes = static_cast<std::size_t>(canvas.width_px + 7) / 8;
  std::vector<std::uint8_t> coverage(row_bytes * static_cast<std::size_t>(canvas.height_px), 0);
  const cv::Rect canvas_rect(0, 0, canvas.width_px, canvas.height_px);
  {
    // One row of tiles at a time, its tiles in parallel (as pass 2): the threads then read the
    // same input rows, which a row-band cache holds once, instead of two distant parts of the
    // canvas each (at small budgets the cache then re-decoded sequential files from the top).
    std::vector<cv::Rect> cores;
    std::vector<int> row_starts;
    for (const auto& row : TilesOver(layout.domain, layout.tile)) {
      row_starts.push_back(static_cast<int>(cores.size()));
      cores.insert(cores.end(), row.begin(), row.end());
    }
    row_starts.push_back(static_cast<int>(cores.size()));
    result.num_tiles = static_cast<int>(cores.size());
    std::vector<std::string> errors(cores.size());
    const auto render_core = [&](int t) {
      const cv::Rect& core = cores[static_cast<std::size_t>(t)];
      TileInputs tile;
      // Each image's level-`fine` Gaussian as soon as it is warped (its pixels dropped then).
      const ConsumePixels coarse_pixels = [&](std::size_t e, const cv::Mat& pixels) {
        CoarsePixelsOfTile(tile.regions[e], pixels, core, layout, channels,
                           &plans[static_cast<std::size_t>(tile.images[e])]);
      };
      if (!GatherTile(plans, layout, canvas, grid, multiband ? Pass1Context(core, layout) : core,
                      channels, multiband, /*rendering=*/false,
                      multiband ? coarse_pixels : ConsumePixels(), &tile,
                      &errors[static_cast<std::size_t>(t)])) {
        return;
      }
      // Tile columns start at multiples of tile_px (a multiple of 8): each coverage byte
      // belongs to one tile.
      const cv::Rect visible = core & canvas_rect;
      for (int v = visible.y; v < visible.y + visible.height; ++v) {
        const Label* label = tile.labels.ptr<Label>(v - tile.context.y);
        std::uint8_t* bits = coverage.data() + static_cast<std::size_t>(v) * row_bytes;
        for (int u = visible.x; u < visible.x + visible.width; ++u) {
          if (label[u - tile.context.x] != kNoImage) {
            bits[static_cast<std::size_t>(u >> 3)] |= static_cast<std::uint8_t>(1u << (u & 7));
          }
        }
      }
      if (multiband) CoarseWeightsOfTile(tile, core, layout, &plans);
    };
    for (std::size_t r = 0; r + 1 < row_starts.size(); ++r) {
      ParallelFor(pass1.workers, row_starts[r], row_starts[r + 1], render_core);
      for (int t = row_starts[r]; t < row_starts[r + 1]; ++t) {
        const std::string& error = errors[static_cast<std::size_t>(t)];
        if (!error.empty()) return fail(Status::kIoError, error);
      }
    }
  }
  // 4. The output rectangle: the canvas, or the largest fully covered rectangle.
  cv::Rect output = canvas_rect;
  {
    bool any = false;
    for (std::uint8_t b : coverage) any = any || b != 0;
    if (!any) return fail(Status::kInvalidInput, "no image covers the canvas");
    if (options.crop) {
      LargestRectangle largest(canvas.width_px);
      std::vector<std::uint8_t> bits(row_bytes);
      for (int v = 0; v < canvas.height_px; ++v) {
        std::copy_n(coverage.begin() + static_cast<std::ptrdiff_t>(row_bytes) * v, row_bytes,
                    bits.begin());
        largest.AddRow(v, bits);
      }
      output = largest.best();
    }
  }
  std::vector<std::uint8_t>().swap(coverage);
  result.canvas = canvas;
  result.canvas.x0 += output.x;
  result.canvas.y0 += output.y;
  result.canvas.width_px = output.width;
  result.canvas.height_px = output.height;
  result.num_bands = multiband ? layout.bands : 0;
  result.fine_levels = multiband ? layout.fine : 0;
  result.seam_scale = grid.scale;
  if (sink->Begin(result.canvas, channels + 1, format, &why) != Status::kOk) {
    return fail(Status::kIoError, why);
  }

  result.pass1_s = seconds_since(stage_start);
  stage_start = Clock::now();
  // 5. The coarse levels for the whole canvas (multiband).
  std::vector<cv::Mat> coarse;
  if (multiband) {
    coarse = BlendCoarse(plans, layout, channels, options.num_threads);
    for (ImagePlan& plan : plans) {
      plan.coarse_pixels.clear();
      plan.coarse_weight.release();
    }
  }

  result.coarse_s = seconds_since(stage_start);
  stage_start = Clock::now();
  // 6. Pass 2 over the output, one row of tiles at a time, into the sink. A sink that rounds
  // to an integer format gets the row of tiles buffered in that format's codes.
  const std::optional<PixelFormat> quantized =
      format == PixelFormat::kFloat32 ? std::nullopt : sink->quantized_format();
  const bool quantize = quantized && *quantized != PixelFormat::kFloat32;
  const bool eight_bit_codes = quantize && *quantized == PixelFormat::kUInt8;
  const std::size_t band_sample_bytes = quantize ? BytesPerSample(*quantized) : sizeof(float);
  const float code_max = !quantize ? 1.0f : eight_bit_codes ? 255.0f : 65535.0f;
  const auto band_mb = [&](int tile) {
    return static_cast<double>(band_sample_bytes) * (channels + 1) * output.width * tile / 1e6;
  };
  while (layout.tile > kMinAutoTilePx && band_mb(layout.tile) > 0.5 * options.memory_budget_mb) {
    layout.tile = std::max(kMinAutoTilePx, layout.tile / 2 / 64 * 64);
  }
  // With more than one thread, the sink writes a row of tiles (compression, file I/O) while
  // the next one renders, when two rows fit half the budget.
  const bool overlap_writes =
      options.num_threads > 1 && 2.0 * band_mb(layout.tile) <= 0.5 * options.memory_budget_mb;
  const Schedule pass2 =
      schedule(layout.tile, (overlap_writes ? 2.0 : 1.0) * band_mb(layout.tile) + level_mb);
  result.tile_px = layout.tile;
  result.concurrent_tiles = pass2.workers;
  result.estimated_peak_mb = std::max(pass1.peak_mb, pass2.peak_mb);
  const bool clamp = format != PixelFormat::kFloat32;
  const std::size_t row_samples = static_cast<std::size_t>(output.width) * (channels + 1);
  struct Band {
    int y = 0, h = 0;                    // Output rows.
    std::vector<float> values;           // Float rows (no quantization).
    std::vector<std::uint8_t> codes8;    // Quantized rows, 8-bit codes.
    std::vector<std::uint16_t> codes16;  // Quantized rows, 16-bit codes.
  };
  // Hands a band to the sink.
  const auto deliver = [&](Band* band, std::string* message) {
    if (quantize) {
      const void* codes = eight_bit_codes ? static_cast<const void*>(band->codes8.data())
                                          : static_cast<const void*>(band->codes16.data());
      return sink->WriteCodeRows(band->y, output.width, band->h, channels + 1, *quantized, codes,
                                 message) == Status::kOk;
    }
    Image rows;
    rows.width_px = output.width;
    rows.height_px = band->h;
    rows.channels = channels + 1;
    rows.source_format = format;
    rows.pixels = std::move(band->values);
    return sink->WriteRows(band->y, rows, message) == Status::kOk;
  };
  Band bands[2];
  int next_band = 0;
  std::thread writer;
  // Joins a running write on every way out (early returns, exceptions from the tiles).
  struct JoinOnExit {
    std::thread* thread;
    ~JoinOnExit() {
      if (thread->joinable()) thread->join();
    }
  } join_on_exit{&writer};
  bool write_ok = true;
  std::string write_error;
  std::exception_ptr write_exception;
  const auto finish_write = [&]() {
    if (writer.joinable()) writer.join();
    if (write_exception) std::rethrow_exception(write_exception);
    return write_ok;
  };
  for (const std::vector<cv::Rect>& row : TilesOver(output, layout.tile)) {
    if (row.empty()) continue;
    Band& band = bands[next_band];
    band.y = row.front().y - output.y;
    band.h = row.front().height;
    if (eight_bit_codes) {
      band.codes8.assign(row_samples * band.h, 0);
    } else if (quantize) {
      band.codes16.assign(row_samples * band.h, 0);
    } else {
      band.values.assign(row_samples * band.h, 0.0f);
    }
    std::vector<std::string> errors(row.size());
    ParallelFor(pass2.workers, 0, static_cast<int>(row.size()), [&](int t) {
      const cv::Rect& core = row[static_cast<std::size_t>(t)];
      TileInputs tile;
      const cv::Rect context = RenderContext(core, layout);
      std::optional<FineBlend> blend;  // Multiband: layout.bands > 0 (else blend is kNone).
      if (multiband) blend.emplace(context, layout, channels);
      const ConsumePixels add = [&](std::size_t e, const cv::Mat& pixels) {
        blend->Add(tile, e, pixels);
      };
      if (!GatherTile(plans, layout, canvas, grid, context, channels, true,
                      /*rendering=*/true, multiband ? add : ConsumePixels(), &tile,
                      &errors[static_cast<std::size_t>(t)])) {
        return;
      }
      cv::Mat colour;
      if (multiband) colour = blend->Collapse(coarse);
      blend.reset();
      cv::Mat rendered;
      RenderTile(tile, core, plans, layout, grid, colour, channels, clamp, &rendered);
      const std::size_t count = static_cast<std::size_t>(core.width) * (channels + 1);
      for (int r = 0; r < core.height; ++r) {
        const float* src = rendered.ptr<float>(r);
        const std::size_t at =
            static_cast<std::size_t>(r) * row_samples +
            static_cast<std::size_t>(core.x - output.x) * static_cast<std::size_t>(channels + 1);
        // Quantized: the values are in [0, 1] already (clamp).
        if (eight_bit_codes) {
          ToCodes(src, count, code_max, &band.codes8[at]);
        } else if (quantize) {
          ToCodes(src, count, code_max, &band.codes16[at]);
        } else {
          std::copy(src, src + count, band.values.begin() + static_cast<std::ptrdiff_t>(at));
        }
      }
    });
    // The previous band's write must end before this one starts (rows go in order).
    if (!finish_write()) return fail(Status::kIoError, write_error);
    for (const std::string& error : errors) {
      if (!error.empty()) return fail(Status::kIoError, error);
    }
    if (!overlap_writes) {
      if (!deliver(&band, &why)) return fail(Status::kIoError, why);
      continue;
    }
    writer = std::thread([&deliver, &band, &write_ok, &write_error, &write_exception] {
      try {
        write_ok = deliver(&band, &write_error);
      } catch (...) {
        write_exception = std::current_exception();
      }
    });
    next_band = 1 - next_band;
  }
  if (!finish_write()) return fail(Status::kIoError, write_error);
  result.pass2_s = seconds_since(stage_start);
  result.status = Status::kOk;
  result.message = "composed " + std::to_string(n) + " images on " +
                   std::to_string(result.canvas.width_px) + " x " +
                   std::to_string(result.canvas.height_px) + " px";
  return result;
}

ComposeResult Compose(const std::vector<const Image*>& images,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options) {
  std::vector<MemoryImageSource> sources;
  sources.reserve(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const Image* image = images[i];
    CONVEXSTITCH_CHECK(image != nullptr, "image " + std::to_string(i) + " is null");
    CONVEXSTITCH_CHECK(image->IsConsistent() && !image->empty(),
                       "image " + std::to_string(i) + " is empty or inconsistent");
    sources.emplace_back(*image);
  }
  std::vector<const ImageSource*> pointers;
  for (const MemoryImageSource& source : sources) pointers.push_back(&source);
  MemoryPanoramaSink sink;
  ComposeResult result = Compose(pointers, mapping, canvas, options, &sink);
  if (result.ok()) result.panorama = std::move(sink.image);
  return result;
}

std::string_view BlendModeToString(BlendMode mode) {
  switch (mode) {
    case BlendMode::kMultiband:
      return "multiband";
    case BlendMode::kFeather:
      return "feather";
    case BlendMode::kNone:
      return "none";
  }
  return "unknown";
}

bool BlendModeFromString(std::string_view name, BlendMode* mode) {
  return internal::EnumFromName(name,
                                {BlendMode::kMultiband, BlendMode::kFeather, BlendMode::kNone},
                                &BlendModeToString, mode);
}

std::string_view SeamModeToString(SeamMode mode) {
  switch (mode) {
    case SeamMode::kDistance:
      return "distance";
    case SeamMode::kGraphCut:
      return "graphcut";
  }
  return "unknown";
}

bool SeamModeFromString(std::string_view name, SeamMode* mode) {
  return internal::EnumFromName(name, {SeamMode::kDistance, SeamMode::kGraphCut}, &SeamModeToString,
                                mode);
}

}  // namespace convexstitch
