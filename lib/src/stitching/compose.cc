#include "convexstitch/stitching/compose.h"

#include <Eigen/Dense>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace convexstitch {
namespace {

// cv::remap asserts dst.cols/rows < SHRT_MAX and src.cols/rows < SHRT_MAX.
constexpr int kMaxRemapSidePx = SHRT_MAX - 1;
// Warp tiles: small enough that the per-tile maps stay in cache and the source crop of one
// tile stays far below kMaxRemapSidePx for any sane warp; large enough to amortize overhead.
constexpr int kTileRowsPx = 64;
constexpr int kTileColsPx = 2048;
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

int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int CeilDiv(int a, int b) { return -FloorDiv(-a, b); }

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

// One image warped onto its part of the canvas (full resolution).
struct WarpedImage {
  cv::Rect roi;  // Canvas pixels that the image may cover; empty if it misses the canvas.
  // roi.size(), CV_32FC(colour channels). Outside `mask` the values are the nearest image edge
  // samples (BORDER_REPLICATE), a smooth extension that keeps the Laplacian pyramid free of
  // the dark step a zero fill would cause; such values never reach the output directly.
  cv::Mat pixels;
  cv::Mat mask;  // roi.size(), CV_8U: 255 where the source point lies in the image's pixel area.
};

// The source image's colour channels as Mats that cv::remap accepts (at most 4 channels each)
// plus, per Mat, the index of its first channel in the warped image.
struct SourcePlanes {
  std::vector<cv::Mat> mats;
  std::vector<int> first_channel;
  bool replicate_gray = false;  // A gray source on an RGB panorama: channel 0 into all three.
};

SourcePlanes MakeSourcePlanes(const Image& image, int out_channels) {
  SourcePlanes planes;
  const int colour = ColourChannels(image.channels);
  planes.replicate_gray = colour == 1 && out_channels == 3;
  const cv::Mat all(image.height_px, image.width_px, CV_32FC(image.channels),
                    const_cast<float*>(image.pixels.data()));
  if (colour == image.channels && colour <= 4) {
    planes.mats.push_back(all);  // No copy: wraps the caller's buffer (read only).
    planes.first_channel.push_back(0);
    return planes;
  }
  if (colour <= 4) {  // Drop alpha.
    cv::Mat colour_mat(image.height_px, image.width_px, CV_32FC(colour));
    std::vector<int> from_to;
    for (int c = 0; c < colour; ++c) from_to.insert(from_to.end(), {c, c});
    cv::mixChannels(&all, 1, &colour_mat, 1, from_to.data(), static_cast<std::size_t>(colour));
    planes.mats.push_back(colour_mat);
    planes.first_channel.push_back(0);
    return planes;
  }
  for (int c = 0; c < colour; ++c) {  // Many-channel images: one plane per channel.
    cv::Mat plane(image.height_px, image.width_px, CV_32F);
    const int from_to[2] = {c, 0};
    cv::mixChannels(&all, 1, &plane, 1, from_to, 1);
    planes.mats.push_back(plane);
    planes.first_channel.push_back(c);
  }
  return planes;
}

// Warps the canvas rectangle `tile` (inside warped->roi) of image `index`.
void WarpTile(const PanoramaMapping& mapping,
              const CanvasBounds& canvas,
              int index,
              const SourcePlanes& source,
              int out_channels,
              const cv::Rect& tile,
              WarpedImage* warped) {
  const ImageSize size = mapping.image_sizes[static_cast<std::size_t>(index)];
  const double max_x = size.width_px - 0.5, max_y = size.height_px - 0.5;
  cv::Mat map_x(tile.height, tile.width, CV_32F), map_y(tile.height, tile.width, CV_32F);
  int crop_x0 = INT_MAX, crop_y0 = INT_MAX, crop_x1 = INT_MIN, crop_y1 = INT_MIN;
  for (int r = 0; r < tile.height; ++r) {
    float* mx = map_x.ptr<float>(r);
    float* my = map_y.ptr<float>(r);
    std::uint8_t* valid =
        warped->mask.ptr<std::uint8_t>(tile.y - warped->roi.y + r) + (tile.x - warped->roi.x);
    const double surface_y = canvas.y0 + (tile.y + r);
    for (int c = 0; c < tile.width; ++c) {
      const Point2 surface(canvas.x0 + (tile.x + c), surface_y);
      const std::optional<Point2> p = mapping.SurfaceToImage(index, surface);
      double x = -1.0, y = -1.0;  // No source point: any in-image value will do (masked).
      valid[c] = 0;
      if (p && p->allFinite()) {
        // Half-pixel margin: the pixel area, not just the span of pixel centres, is inside
        // (with the rounding slack of ComputeCanvas, so that a canvas pixel centred exactly on
        // an image's outer edge, which the canvas includes, is covered).
        valid[c] = (p->x() >= -0.5 - kBoundsEpsPx && p->x() <= max_x + kBoundsEpsPx &&
                    p->y() >= -0.5 - kBoundsEpsPx && p->y() <= max_y + kBoundsEpsPx)
                       ? 255
                       : 0;
        // Points outside get the nearest edge sample, exactly what BORDER_REPLICATE returns
        // for them, without feeding huge coordinates to remap's fixed-point conversion.
        x = std::clamp(p->x(), -1.0, max_x + 0.5);
        y = std::clamp(p->y(), -1.0, max_y + 0.5);
      }
      mx[c] = static_cast<float>(x);
      my[c] = static_cast<float>(y);
      // Bilinear taps floor(x) and floor(x) + 1, clamped to the image.
      const int fx = static_cast<int>(std::floor(x)), fy = static_cast<int>(std::floor(y));
      crop_x0 = std::min(crop_x0, fx);
      crop_x1 = std::max(crop_x1, fx + 1);
      crop_y0 = std::min(crop_y0, fy);
      crop_y1 = std::max(crop_y1, fy + 1);
    }
  }
  crop_x0 = std::clamp(crop_x0, 0, size.width_px - 1);
  crop_x1 = std::clamp(crop_x1, 0, size.width_px - 1);
  crop_y0 = std::clamp(crop_y0, 0, size.height_px - 1);
  crop_y1 = std::clamp(crop_y1, 0, size.height_px - 1);
  const cv::Rect crop(crop_x0, crop_y0, crop_x1 - crop_x0 + 1, crop_y1 - crop_y0 + 1);
  if (crop.width > kMaxRemapSidePx || crop.height > kMaxRemapSidePx) {
    // A strongly minifying warp: split the tile until its source footprint fits remap.
    if (tile.width >= tile.height) {
      const int half = tile.width / 2;
      WarpTile(mapping, canvas, index, source, out_channels,
               cv::Rect(tile.x, tile.y, half, tile.height), warped);
      WarpTile(mapping, canvas, index, source, out_channels,
               cv::Rect(tile.x + half, tile.y, tile.width - half, tile.height), warped);
    } else {
      const int half = tile.height / 2;
      WarpTile(mapping, canvas, index, source, out_channels,
               cv::Rect(tile.x, tile.y, tile.width, half), warped);
      WarpTile(mapping, canvas, index, source, out_channels,
               cv::Rect(tile.x, tile.y + half, tile.width, tile.height - half), warped);
    }
    return;
  }
  // Shift the maps into the crop. Taps outside the crop lie outside the image (the crop holds
  // every in-image tap), where replicating the crop's edge equals replicating the image's.
  map_x -= static_cast<double>(crop.x);
  map_y -= static_cast<double>(crop.y);
  const cv::Rect in_roi(tile.x - warped->roi.x, tile.y - warped->roi.y, tile.width, tile.height);
  for (std::size_t m = 0; m < source.mats.size(); ++m) {
    const cv::Mat& src = source.mats[m];
    const int src_channels = src.channels();
    cv::Mat out = (source.mats.size() == 1 && src_channels == out_channels)
                      ? warped->pixels(in_roi)  // remap writes straight into the ROI buffer.
                      : cv::Mat(tile.height, tile.width, src.type());
    cv::remap(src(crop), out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    if (out.data == warped->pixels(in_roi).data) continue;
    // Gray into RGB (replicated), or one plane of a many-channel image.
    const int first = source.first_channel[m];
    for (int r = 0; r < tile.height; ++r) {
      const float* s = out.ptr<float>(r);
      float* d = warped->pixels.ptr<float>(in_roi.y + r) +
                 static_cast<std::size_t>(in_roi.x) * out_channels;
      for (int c = 0; c < tile.width; ++c) {
        const float* sp = s + static_cast<std::size_t>(c) * src_channels;
        float* dp = d + static_cast<std::size_t>(c) * out_channels;
        if (source.replicate_gray) {
          std::fill(dp, dp + out_channels, sp[0]);
        } else {
          std::copy(sp, sp + src_channels, dp + first);
        }
      }
    }
  }
}

WarpedImage WarpImage(const Image& image,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      int index,
                      int out_channels,
                      int num_threads) {
  WarpedImage warped;
  // ROI: the canvas pixel centres inside the mapped border box, plus one pixel against border
  // samples that miss a curved extreme; the per-pixel mask below is exact. An image whose
  // border does not map completely (partly behind the camera) is searched on the whole canvas.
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
  if (u1 < u0 || v1 < v0) return warped;  // Misses the canvas.
  warped.roi = cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  warped.pixels.create(warped.roi.height, warped.roi.width, CV_32FC(out_channels));
  warped.mask.create(warped.roi.height, warped.roi.width, CV_8U);
  const SourcePlanes source = MakeSourcePlanes(image, out_channels);
  // Tiles depend only on the ROI, never on num_threads, so every pixel sees the same remap call
  // geometry (crop origin) whatever the thread count.
  std::vector<cv::Rect> tiles;
  for (int y = warped.roi.y; y <= v1; y += kTileRowsPx) {
    for (int x = warped.roi.x; x <= u1; x += kTileColsPx) {
      tiles.emplace_back(x, y, std::min(kTileColsPx, u1 - x + 1),
                         std::min(kTileRowsPx, v1 - y + 1));
    }
  }
  ParallelFor(num_threads, 0, static_cast<int>(tiles.size()), [&](int t) {
    WarpTile(mapping, canvas, index, source, out_channels, tiles[static_cast<std::size_t>(t)],
             &warped);
  });
  return warped;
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

// One warped image at seam resolution, on the cells its ROI touches.
struct SeamImage {
  cv::Rect cells;            // In seam-grid cells; empty if the image misses the canvas.
  std::vector<double> mean;  // Per cell, per channel: mean over the valid pixels.
  std::vector<char> full;    // Cell entirely covered by valid pixels (gain statistics).
  cv::Mat distance;          // CV_32F: distance (cells) to the mask border, 0 outside.

  float DistanceAt(float x, float y) const {  // Bilinear, seam-grid coordinates.
    if (cells.empty()) return 0.0f;
    const float lx = x - static_cast<float>(cells.x), ly = y - static_cast<float>(cells.y);
    const int ix = static_cast<int>(std::floor(lx)), iy = static_cast<int>(std::floor(ly));
    const float fx = lx - static_cast<float>(ix), fy = ly - static_cast<float>(iy);
    const auto at = [&](int cx, int cy) {
      if (cx < 0 || cy < 0 || cx >= cells.width || cy >= cells.height) return 0.0f;
      return distance.at<float>(cy, cx);
    };
    return (1.0f - fy) * ((1.0f - fx) * at(ix, iy) + fx * at(ix + 1, iy)) +
           fy * ((1.0f - fx) * at(ix, iy + 1) + fx * at(ix + 1, iy + 1));
  }
};

// Distance of each non-zero pixel of `mask` (CV_8U) to the nearest zero pixel, treating
// everything outside the mask's rectangle as zero. The 5x5 chamfer approximation of the
// Euclidean distance (relative error ~1 %): OpenCV 4.6's exact DIST_MASK_PRECISE computes the
// parabola envelope in float and returns non-zero distances OUTSIDE the mask once a row is a
// few thousand pixels long (measured: 1 px at 8000 px, 4 px at 20000 px).
cv::Mat DistanceInside(const cv::Mat& mask) {
  cv::Mat padded;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat distance;
  cv::distanceTransform(padded, distance, cv::DIST_L2, cv::DIST_MASK_5, CV_32F);
  return distance(cv::Rect(1, 1, mask.cols, mask.rows)).clone();
}

SeamImage MakeSeamImage(const WarpedImage& warped, const SeamGrid& grid, int channels) {
  SeamImage seam;
  if (warped.roi.empty()) return seam;
  const int cx0 = grid.col_cell[static_cast<std::size_t>(warped.roi.x)];
  const int cy0 = grid.row_cell[static_cast<std::size_t>(warped.roi.y)];
  const int cx1 = grid.col_cell[static_cast<std::size_t>(warped.roi.x + warped.roi.width - 1)];
  const int cy1 = grid.row_cell[static_cast<std::size_t>(warped.roi.y + warped.roi.height - 1)];
  seam.cells = cv::Rect(cx0, cy0, cx1 - cx0 + 1, cy1 - cy0 + 1);
  const std::size_t num_cells = static_cast<std::size_t>(seam.cells.area());
  std::vector<double> sum(num_cells * channels, 0.0);
  std::vector<int> count(num_cells, 0);
  for (int r = 0; r < warped.roi.height; ++r) {
    const float* px = warped.pixels.ptr<float>(r);
    const std::uint8_t* valid = warped.mask.ptr<std::uint8_t>(r);
    const std::size_t row_offset =
        static_cast<std::size_t>(grid.row_cell[static_cast<std::size_t>(warped.roi.y + r)] - cy0) *
        seam.cells.width;
    for (int c = 0; c < warped.roi.width; ++c) {
      if (!valid[c]) continue;
      const std::size_t cell =
          row_offset + (grid.col_cell[static_cast<std::size_t>(warped.roi.x + c)] - cx0);
      ++count[cell];
      for (int k = 0; k < channels; ++k) {
        sum[cell * channels + k] += px[static_cast<std::size_t>(c) * channels + k];
      }
    }
  }
  seam.mean.assign(num_cells * channels, 0.0);
  seam.full.assign(num_cells, 0);
  cv::Mat mask(seam.cells.height, seam.cells.width, CV_8U);
  for (int cy = 0; cy < seam.cells.height; ++cy) {
    for (int cx = 0; cx < seam.cells.width; ++cx) {
      const std::size_t cell = static_cast<std::size_t>(cy) * seam.cells.width + cx;
      const int area = grid.cell_cols[static_cast<std::size_t>(cx0 + cx)] *
                       grid.cell_rows[static_cast<std::size_t>(cy0 + cy)];
      seam.full[cell] = count[cell] == area;
      // A cell belongs to the seam-resolution mask when the image covers most of it.
      mask.at<std::uint8_t>(cy, cx) = 2 * count[cell] > area ? 255 : 0;
      if (count[cell] > 0) {
        for (int k = 0; k < channels; ++k) {
          seam.mean[cell * channels + k] = sum[cell * channels + k] / count[cell];
        }
      }
    }
  }
  seam.distance = DistanceInside(mask);
  return seam;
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

// A canvas-sized (padded) pyramid level of the multiband blender, planar channels.
struct BandLevel {
  std::vector<cv::Mat> sum;  // Per channel, CV_32F: sum_i Laplacian_i * weight_i.
  cv::Mat weight;            // CV_32F: sum_i weight_i.
};

// Burt & Adelson multiband blending with OpenCV's MultiBandBlender layout: per image, the
// Laplacian pyramid of its warped pixels and the Gaussian pyramid of its binary seam mask,
// accumulated on canvas pyramids in image order; every level is normalized by its summed
// weight and the normalized pyramid is collapsed into `panorama` (allocated here, after the
// pyramids' upper levels are freed). Each warped image is released once it has been fed.
void BlendMultiband(std::vector<WarpedImage>* warped,
                    const cv::Mat& labels,
                    const CanvasBounds& canvas,
                    int channels,
                    int bands,
                    PixelFormat format,
                    int num_threads,
                    Image* panorama) {
  const int step = 1 << bands;
  const int padded_w = CeilDiv(canvas.width_px, step) * step;
  const int padded_h = CeilDiv(canvas.height_px, step) * step;
  std::vector<BandLevel> levels(static_cast<std::size_t>(bands + 1));
  for (int k = 0; k <= bands; ++k) {
    BandLevel& level = levels[static_cast<std::size_t>(k)];
    for (int c = 0; c < channels; ++c) {
      level.sum.push_back(cv::Mat::zeros(padded_h >> k, padded_w >> k, CV_32F));
    }
    level.weight = cv::Mat::zeros(padded_h >> k, padded_w >> k, CV_32F);
  }
  const int gap = kMultibandGapFactor * step;
  for (std::size_t i = 0; i < warped->size(); ++i) {
    WarpedImage& w = (*warped)[i];
    if (w.roi.empty()) continue;
    // The image's ROI padded by `gap` and aligned to the coarsest level's grid, so that each
    // level's ROI is exactly the level-0 ROI divided by 2^k.
    const int x0 = std::max(0, FloorDiv(w.roi.x - gap, step) * step);
    const int y0 = std::max(0, FloorDiv(w.roi.y - gap, step) * step);
    const int x1 = std::min(padded_w, CeilDiv(w.roi.x + w.roi.width + gap, step) * step);
    const int y1 = std::min(padded_h, CeilDiv(w.roi.y + w.roi.height + gap, step) * step);
    const cv::Rect roi(x0, y0, x1 - x0, y1 - y0);
    std::vector<cv::Mat> weight_pyr(static_cast<std::size_t>(bands + 1));
    weight_pyr[0] = cv::Mat::zeros(roi.height, roi.width, CV_32F);
    const Label label = static_cast<Label>(i);
    for (int r = w.roi.y; r < w.roi.y + w.roi.height; ++r) {
      const Label* l = labels.ptr<Label>(r);
      float* dst = weight_pyr[0].ptr<float>(r - y0);
      for (int c = w.roi.x; c < w.roi.x + w.roi.width; ++c) {
        if (l[c] == label) dst[c - x0] = 1.0f;
      }
    }
    for (int k = 0; k < bands; ++k) {
      cv::pyrDown(weight_pyr[static_cast<std::size_t>(k)],
                  weight_pyr[static_cast<std::size_t>(k + 1)]);
    }
    for (int k = 0; k <= bands; ++k) {
      const cv::Rect level_roi(x0 >> k, y0 >> k, roi.width >> k, roi.height >> k);
      cv::Mat dst = levels[static_cast<std::size_t>(k)].weight(level_roi);
      dst += weight_pyr[static_cast<std::size_t>(k)];
    }
    std::vector<cv::Mat> planes;
    {
      cv::Mat padded;  // Mirrored beyond the ROI, like OpenCV (BORDER_REFLECT), to avoid steps.
      cv::copyMakeBorder(w.pixels, padded, w.roi.y - y0, y1 - (w.roi.y + w.roi.height),
                         w.roi.x - x0, x1 - (w.roi.x + w.roi.width), cv::BORDER_REFLECT);
      w = WarpedImage();  // No longer needed: free it before the pyramids grow.
      cv::split(padded, planes);
    }
    // Channels are independent: one per thread (the per-pixel arithmetic is the same).
    ParallelFor(num_threads, 0, channels, [&](int c) {
      cv::Mat current = std::move(planes[static_cast<std::size_t>(c)]);
      cv::Mat next, band;
      for (int k = 0; k <= bands; ++k) {
        const cv::Rect level_roi(x0 >> k, y0 >> k, roi.width >> k, roi.height >> k);
        cv::Mat dst =
            levels[static_cast<std::size_t>(k)].sum[static_cast<std::size_t>(c)](level_roi);
        if (k < bands) {
          cv::pyrDown(current, next);
          cv::pyrUp(next, band, current.size());
          cv::subtract(current, band, band);  // The Laplacian band, in place.
          cv::accumulateProduct(band, weight_pyr[static_cast<std::size_t>(k)], dst);
          std::swap(current, next);
        } else {
          cv::accumulateProduct(current, weight_pyr[static_cast<std::size_t>(k)], dst);
        }
      }
    });
  }
  // Normalize every level in place (one clamped weight per level for all channels), then
  // collapse in place from the coarsest level, freeing each level once it is consumed.
  for (BandLevel& level : levels) cv::max(level.weight, kWeightEps, level.weight);
  ParallelFor(num_threads, 0, channels, [&](int c) {
    const std::size_t ch = static_cast<std::size_t>(c);
    cv::divide(levels[static_cast<std::size_t>(bands)].sum[ch],
               levels[static_cast<std::size_t>(bands)].weight,
               levels[static_cast<std::size_t>(bands)].sum[ch]);
    cv::Mat up;
    for (int k = bands - 1; k >= 0; --k) {
      BandLevel& level = levels[static_cast<std::size_t>(k)];
      cv::divide(level.sum[ch], level.weight, level.sum[ch]);
      cv::pyrUp(levels[static_cast<std::size_t>(k + 1)].sum[ch], up, level.sum[ch].size());
      levels[static_cast<std::size_t>(k + 1)].sum[ch].release();
      level.sum[ch] += up;
    }
  });
  for (int k = 0; k <= bands; ++k) levels[static_cast<std::size_t>(k)].weight.release();
  *panorama = Image::Zeros(canvas.width_px, canvas.height_px, channels + 1, format);
  ParallelFor(num_threads, 0, channels, [&](int c) {
    const cv::Mat& result = levels[0].sum[static_cast<std::size_t>(c)];
    for (int r = 0; r < canvas.height_px; ++r) {
      const float* src = result.ptr<float>(r);
      float* dst = &panorama->at(0, r, c);
      for (int u = 0; u < canvas.width_px; ++u) {
        dst[static_cast<std::size_t>(u) * panorama->channels] = src[u];
      }
    }
  });
}

// Feathering (Szeliski 2006): per image, weights = distance to its mask border; the output is
// the weighted mean. Accumulated in image order into `panorama` (colour sums, weight in alpha).
void BlendFeather(const std::vector<WarpedImage>& warped,
                  const CanvasBounds& canvas,
                  int channels,
                  int num_threads,
                  Image* panorama) {
  for (const WarpedImage& w : warped) {
    if (w.roi.empty()) continue;
    const cv::Mat weight = DistanceInside(w.mask);
    ParallelFor(num_threads, 0, w.roi.height, [&](int r) {
      const int v = w.roi.y + r;
      if (v >= canvas.height_px) return;
      const float* px = w.pixels.ptr<float>(r);
      const float* wt = weight.ptr<float>(r);
      for (int c = 0; c < w.roi.width; ++c) {
        if (wt[c] <= 0.0f) continue;
        float* dst = &panorama->at(w.roi.x + c, v, 0);
        for (int k = 0; k < channels; ++k) {
          dst[k] += wt[c] * px[static_cast<std::size_t>(c) * channels + k];
        }
        dst[channels] += wt[c];
      }
    });
  }
  ParallelFor(num_threads, 0, canvas.height_px, [&](int v) {
    for (int u = 0; u < canvas.width_px; ++u) {
      float* dst = &panorama->at(u, v, 0);
      if (dst[channels] <= 0.0f) continue;
      for (int k = 0; k < channels; ++k) dst[k] /= dst[channels];
    }
  });
}

// Largest axis-aligned rectangle of non-zero cells (row-wise histograms + a monotonic stack,
// O(width * height)). Ties keep the first rectangle found in row-major order.
cv::Rect LargestCoveredRectangle(const cv::Mat& covered) {
  std::vector<int> height(static_cast<std::size_t>(covered.cols) + 1, 0);  // Sentinel 0 at end.
  std::vector<int> stack;
  long long best_area = 0;
  cv::Rect best;
  for (int v = 0; v < covered.rows; ++v) {
    const std::uint8_t* row = covered.ptr<std::uint8_t>(v);
    for (int u = 0; u < covered.cols; ++u) {
      height[static_cast<std::size_t>(u)] = row[u] ? height[static_cast<std::size_t>(u)] + 1 : 0;
    }
    stack.clear();
    for (int u = 0; u <= covered.cols; ++u) {
      const int h = height[static_cast<std::size_t>(u)];
      while (!stack.empty() && height[static_cast<std::size_t>(stack.back())] >= h) {
        const int top_h = height[static_cast<std::size_t>(stack.back())];
        stack.pop_back();
        const int left = stack.empty() ? 0 : stack.back() + 1;
        const long long area = static_cast<long long>(top_h) * (u - left);
        if (area > best_area) {
          best_area = area;
          best = cv::Rect(left, v - top_h + 1, u - left, top_h);
        }
      }
      stack.push_back(u);
    }
  }
  return best;
}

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

ComposeResult Compose(const std::vector<const Image*>& images,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options) {
  ComposeResult result;
  std::string why;
  if (!options.Validate(&why)) {
    result.status = Status::kInvalidOptions;
    result.message = why;
    return result;
  }
  const int n = static_cast<int>(images.size());
  CONVEXSTITCH_CHECK(
      mapping.cameras.size() == images.size() && mapping.image_sizes.size() == images.size(),
      "Compose needs one camera and one image size per image");
  CONVEXSTITCH_CHECK(n <= kMaxImages, "too many images");
  for (int i = 0; i < n; ++i) {
    const Image* image = images[static_cast<std::size_t>(i)];
    CONVEXSTITCH_CHECK(image != nullptr, "image " + std::to_string(i) + " is null");
    CONVEXSTITCH_CHECK(image->IsConsistent() && !image->empty(),
                       "image " + std::to_string(i) + " is empty or inconsistent");
    const ImageSize size = mapping.image_sizes[static_cast<std::size_t>(i)];
    CONVEXSTITCH_CHECK(size.width_px == image->width_px && size.height_px == image->height_px,
                       "image " + std::to_string(i) + " does not match mapping.image_sizes");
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
  for (const Image* image : images) {
    channels = std::max(channels, ColourChannels(image->channels));
    if (FormatRank(image->source_format) > FormatRank(format)) format = image->source_format;
  }
  for (int i = 0; i < n; ++i) {
    const int c = ColourChannels(images[static_cast<std::size_t>(i)]->channels);
    if (c != channels && !(c == 1 && channels == 3)) {
      result.message = "image " + std::to_string(i) + " has " + std::to_string(c) +
                       " colour channels, the others " + std::to_string(channels);
      return result;
    }
  }

  // 1. Warp at full resolution, image by image (tiles in parallel).
  std::vector<WarpedImage> warped;
  warped.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    warped.push_back(WarpImage(*images[static_cast<std::size_t>(i)], mapping, canvas, i, channels,
                               options.num_threads));
  }

  // 2. Seam-resolution statistics, then gains (before seams, as in cv::Stitcher).
  const SeamGrid grid = MakeSeamGrid(canvas, options.seam_megapixels);
  std::vector<SeamImage> seams(static_cast<std::size_t>(n));
  ParallelFor(options.num_threads, 0, n, [&](int i) {
    seams[static_cast<std::size_t>(i)] =
        MakeSeamImage(warped[static_cast<std::size_t>(i)], grid, channels);
  });
  result.gains.assign(static_cast<std::size_t>(n),
                      std::vector<double>(static_cast<std::size_t>(channels), 1.0));
  if (options.gain_compensation) {
    result.gains = EstimateGains(seams, channels, options);
    for (int i = 0; i < n; ++i) {
      WarpedImage& w = warped[static_cast<std::size_t>(i)];
      if (w.roi.empty()) continue;
      std::vector<float> g(static_cast<std::size_t>(channels));
      for (int k = 0; k < channels; ++k) {
        g[static_cast<std::size_t>(k)] = static_cast<float>(
            result.gains[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)]);
      }
      ParallelFor(options.num_threads, 0, w.roi.height, [&](int r) {
        float* px = w.pixels.ptr<float>(r);
        for (int c = 0; c < w.roi.width; ++c) {
          for (int k = 0; k < channels; ++k) {
            px[static_cast<std::size_t>(c) * channels + k] *= g[static_cast<std::size_t>(k)];
          }
        }
      });
    }
  }

  // 3. Seams: each covered canvas pixel goes to the valid image that maximizes the
  // (bilinearly upsampled) seam-resolution distance to its mask border; ties to the lower
  // index. Evaluated at full resolution over the full-resolution masks, so every covered pixel
  // gets exactly one image even where the seam-resolution masks are coarser.
  // SeamMode::kGraphCut is not implemented yet and uses these distance seams.
  cv::Mat labels(canvas.height_px, canvas.width_px, CV_16U);
  ParallelFor(options.num_threads, 0, canvas.height_px, [&](int v) {
    Label* label = labels.ptr<Label>(v);
    std::fill(label, label + canvas.width_px, kNoImage);
    std::vector<float> best(static_cast<std::size_t>(canvas.width_px), -1.0f);
    const float ys = grid.row_coord[static_cast<std::size_t>(v)];
    for (int i = 0; i < n; ++i) {
      const WarpedImage& w = warped[static_cast<std::size_t>(i)];
      if (w.roi.empty() || v < w.roi.y || v >= w.roi.y + w.roi.height) continue;
      const std::uint8_t* valid = w.mask.ptr<std::uint8_t>(v - w.roi.y);
      for (int c = 0; c < w.roi.width; ++c) {
        if (!valid[c]) continue;
        const int u = w.roi.x + c;
        const float d = seams[static_cast<std::size_t>(i)].DistanceAt(
            grid.col_coord[static_cast<std::size_t>(u)], ys);
        if (d > best[static_cast<std::size_t>(u)]) {
          best[static_cast<std::size_t>(u)] = d;
          label[u] = static_cast<Label>(i);
        }
      }
    }
  });
  seams.clear();
  const cv::Mat covered = labels != kNoImage;  // CV_8U, 255 where covered.
  if (cv::countNonZero(covered) == 0) {
    result.message = "no image covers the canvas";
    return result;
  }

  // 4. Blend.
  result.num_bands =
      options.blend == BlendMode::kMultiband ? DeriveNumBands(canvas, options.num_bands) : 0;
  Image panorama;
  if (options.blend == BlendMode::kFeather) {
    panorama = Image::Zeros(canvas.width_px, canvas.height_px, channels + 1, format);
    BlendFeather(warped, canvas, channels, options.num_threads, &panorama);
  } else if (options.blend == BlendMode::kMultiband && result.num_bands > 0) {
    BlendMultiband(&warped, labels, canvas, channels, result.num_bands, format, options.num_threads,
                   &panorama);
  } else {  // Hard seams (kNone, or a canvas too small for any pyramid level).
    panorama = Image::Zeros(canvas.width_px, canvas.height_px, channels + 1, format);
    ParallelFor(options.num_threads, 0, canvas.height_px, [&](int v) {
      const Label* label = labels.ptr<Label>(v);
      for (int u = 0; u < canvas.width_px; ++u) {
        if (label[u] == kNoImage) continue;
        const WarpedImage& w = warped[label[u]];
        const float* src =
            w.pixels.ptr<float>(v - w.roi.y) + static_cast<std::size_t>(u - w.roi.x) * channels;
        std::copy(src, src + channels, &panorama.at(u, v, 0));
      }
    });
  }
  warped.clear();

  // 5. Coverage as alpha, zeros outside it, integer formats clamped to their range.
  const bool clamp = format != PixelFormat::kFloat32;
  ParallelFor(options.num_threads, 0, canvas.height_px, [&](int v) {
    const std::uint8_t* cov = covered.ptr<std::uint8_t>(v);
    for (int u = 0; u < canvas.width_px; ++u) {
      float* px = &panorama.at(u, v, 0);
      if (!cov[u]) {
        std::fill(px, px + channels + 1, 0.0f);
        continue;
      }
      if (clamp) {
        for (int k = 0; k < channels; ++k) px[k] = std::clamp(px[k], 0.0f, 1.0f);
      }
      px[channels] = 1.0f;
    }
  });

  // 6. Crop to the largest fully covered rectangle.
  result.canvas = canvas;
  if (options.crop) {
    const cv::Rect r = LargestCoveredRectangle(covered);
    Image cropped = Image::Zeros(r.width, r.height, channels + 1, format);
    for (int v = 0; v < r.height; ++v) {
      const float* src = &panorama.at(r.x, r.y + v, 0);
      std::copy(src, src + static_cast<std::size_t>(r.width) * (channels + 1),
                &cropped.at(0, v, 0));
    }
    panorama = std::move(cropped);
    result.canvas.x0 += r.x;
    result.canvas.y0 += r.y;
    result.canvas.width_px = r.width;
    result.canvas.height_px = r.height;
  }
  result.panorama = std::move(panorama);
  result.seam_scale = grid.scale;
  result.status = Status::kOk;
  result.message = "composed " + std::to_string(n) + " images on " +
                   std::to_string(result.canvas.width_px) + " x " +
                   std::to_string(result.canvas.height_px) + " px";
  return result;
}

}  // namespace convexstitch
