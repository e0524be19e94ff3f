#include "stitching/seam_graphcut.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <opencv2/core/ocl.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/stitching/detail/seam_finders.hpp>
#include <string>
#include <vector>

#include "convexstitch/core/status.h"

namespace convexstitch::internal {
namespace {

constexpr std::uint8_t kAssigned = 255;
constexpr int kNoImage = -1;
// An image one cell wide or high is a sliver at seam resolution; keeping it out of OpenCV's
// seam finder (Sobel gradients, 10-cell gaps) avoids exercising OpenCV on shapes its stitcher
// never produces, and costs nothing: such an image has no interior worth protecting.
constexpr int kMinGraphCutSideCells = 2;

// Switches OpenCL off on the calling thread for the lifetime of the guard (OpenCV keeps the
// switch per thread, so other threads are unaffected). The seam finder takes UMat inputs; on a
// machine with an OpenCL device, kernels would round differently from the CPU code and the
// seam would depend on the hardware present.
class CpuOnlyOnThisThread {
 public:
  CpuOnlyOnThisThread() : previous_(cv::ocl::useOpenCL()) { cv::ocl::setUseOpenCL(false); }
  ~CpuOnlyOnThisThread() { cv::ocl::setUseOpenCL(previous_); }
  CpuOnlyOnThisThread(const CpuOnlyOnThisThread&) = delete;
  CpuOnlyOnThisThread& operator=(const CpuOnlyOnThisThread&) = delete;

 private:
  bool previous_;
};

// Row-major cell index on the union of all rectangles.
struct Canvas {
  cv::Rect rect;
  std::size_t Index(const cv::Rect& cells, int x, int y) const {
    return static_cast<std::size_t>(y + cells.y - rect.y) * static_cast<std::size_t>(rect.width) +
           static_cast<std::size_t>(x + cells.x - rect.x);
  }
};

// Calls fn(x, y, canvas_index) for every cell the image covers, in row-major order.
template <typename F>
void ForEachCoveredCell(const SeamCellImage& image, const Canvas& canvas, const F& fn) {
  if (image.cells.empty()) return;
  for (int y = 0; y < image.cells.height; ++y) {
    const std::uint8_t* mask = image.mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < image.cells.width; ++x) {
      if (mask[x] != 0) fn(x, y, canvas.Index(image.cells, x, y));
    }
  }
}

void Validate(const std::vector<SeamCellImage>& images) {
  CONVEXSTITCH_CHECK(images.size() <= static_cast<std::size_t>(INT_MAX), "too many images");
  for (std::size_t i = 0; i < images.size(); ++i) {
    const SeamCellImage& image = images[i];
    const std::string which = "image " + std::to_string(i);
    CONVEXSTITCH_CHECK(image.cells.width >= 0 && image.cells.height >= 0,
                       which + ": negative cells size");
    CONVEXSTITCH_CHECK(static_cast<std::int64_t>(image.cells.x) + image.cells.width <= INT_MAX &&
                           static_cast<std::int64_t>(image.cells.y) + image.cells.height <= INT_MAX,
                       which + ": cells rectangle overflows int");
    if (image.cells.empty()) continue;
    CONVEXSTITCH_CHECK(image.mask.dims == 2 && image.mask.type() == CV_8UC1 &&
                           image.mask.size() == image.cells.size(),
                       which + ": mask must be CV_8U of cells.size()");
    CONVEXSTITCH_CHECK(image.colour.dims == 2 && image.colour.depth() == CV_32F &&
                           image.colour.size() == image.cells.size(),
                       which + ": colour must be CV_32FC(C) of cells.size()");
  }
}

// The union of the non-empty rectangles (empty if there is none).
cv::Rect UnionOfCells(const std::vector<SeamCellImage>& images) {
  std::int64_t x0 = INT64_MAX, y0 = INT64_MAX, x1 = INT64_MIN, y1 = INT64_MIN;
  for (const SeamCellImage& image : images) {
    if (image.cells.empty()) continue;
    x0 = std::min<std::int64_t>(x0, image.cells.x);
    y0 = std::min<std::int64_t>(y0, image.cells.y);
    x1 = std::max<std::int64_t>(x1, static_cast<std::int64_t>(image.cells.x) + image.cells.width);
    y1 = std::max<std::int64_t>(y1, static_cast<std::int64_t>(image.cells.y) + image.cells.height);
  }
  if (x0 > x1) return {};
  // The per-cell bookkeeping below is indexed over the union; at seam resolution the union is
  // the seam grid (~0.1 MP), so a union beyond int is a caller bug, not a panorama.
  CONVEXSTITCH_CHECK((x1 - x0) * (y1 - y0) <= INT_MAX, "union of the cells rectangles too large");
  return {static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1 - x0),
          static_cast<int>(y1 - y0)};
}

// The colour as OpenCV's seam finder wants it: CV_32FC3, zero outside the mask (as a warped
// image is in OpenCV's stitcher, so that the colour there cannot steer the seam) and where the
// input is not finite (NaN would poison the max-flow capacities).
cv::Mat ThreeChannelColour(const SeamCellImage& image) {
  const int channels = image.colour.channels();
  cv::Mat out(image.cells.size(), CV_32FC3, cv::Scalar::all(0));
  for (int y = 0; y < image.cells.height; ++y) {
    const float* in = image.colour.ptr<float>(y);
    const std::uint8_t* mask = image.mask.ptr<std::uint8_t>(y);
    float* px = out.ptr<float>(y);
    for (int x = 0; x < image.cells.width; ++x) {
      if (mask[x] == 0) continue;
      for (int k = 0; k < 3; ++k) {
        const float v = in[static_cast<std::size_t>(x) * channels + (channels >= 3 ? k : 0)];
        px[3 * x + k] = std::isfinite(v) ? v : 0.0f;
      }
    }
  }
  return out;
}

// The masks OpenCV's graph cut leaves to each of `participants`, or an empty vector if OpenCV
// reported an error (the caller then resolves every overlap by its fallback rule).
std::vector<cv::Mat> GraphCutMasks(const std::vector<SeamCellImage>& images,
                                   const std::vector<int>& participants) {
  const CpuOnlyOnThisThread cpu_only;  // Before the UMats, so they live in host memory.
  const std::size_t count = participants.size();
  std::vector<cv::UMat> colours(count), masks(count);
  std::vector<cv::Point> corners(count);
  for (std::size_t j = 0; j < count; ++j) {
    const SeamCellImage& image = images[static_cast<std::size_t>(participants[j])];
    ThreeChannelColour(image).copyTo(colours[j]);
    // The seam finder keeps a cell where the mask is non-zero; 0/255 keeps the output binary.
    cv::Mat binary = image.mask != 0;
    binary.copyTo(masks[j]);
    corners[j] = image.cells.tl();
  }
  try {
    // OpenCV's stitcher default. Each overlapping pair (in index order) is cut by a max-flow on
    // the pair's overlap; a cell both images still hold keeps exactly one of them, a cell only
    // one holds is never taken from it, so the result partitions the union of the masks. The
    // max-flow and the CPU Sobel involve no randomness and no thread-dependent reductions.
    cv::detail::GraphCutSeamFinder finder(cv::detail::GraphCutSeamFinderBase::COST_COLOR_GRAD);
    finder.find(colours, corners, masks);
  } catch (const cv::Exception&) {
    return {};
  }
  std::vector<cv::Mat> result(count);
  for (std::size_t j = 0; j < count; ++j) masks[j].copyTo(result[j]);
  return result;
}

}  // namespace

cv::Mat DistanceInside(const cv::Mat& mask) {
  cv::Mat padded;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat distance;
  cv::distanceTransform(padded, distance, cv::DIST_L2, cv::DIST_MASK_5, CV_32F);
  return distance(cv::Rect(1, 1, mask.cols, mask.rows)).clone();
}

std::vector<cv::Mat> FindGraphCutSeams(const std::vector<SeamCellImage>& images) {
  Validate(images);
  const std::size_t n = images.size();
  std::vector<cv::Mat> seams(n);
  for (std::size_t i = 0; i < n; ++i) {
    seams[i] = cv::Mat(images[i].cells.size(), CV_8U, cv::Scalar(0));
  }
  const Canvas canvas{UnionOfCells(images)};
  if (canvas.rect.empty()) return seams;

  const std::size_t num_cells = static_cast<std::size_t>(canvas.rect.area());
  std::vector<int> coverage(num_cells, 0), cut_coverage(num_cells, 0);
  const auto can_be_cut = [&](std::size_t i) {
    return images[i].cells.width >= kMinGraphCutSideCells &&
           images[i].cells.height >= kMinGraphCutSideCells;
  };
  for (std::size_t i = 0; i < n; ++i) {
    ForEachCoveredCell(images[i], canvas, [&](int, int, std::size_t cell) {
      ++coverage[cell];
      if (can_be_cut(i)) ++cut_coverage[cell];
    });
  }

  // Only images sharing a cell with another cuttable image go to OpenCV: a pair without shared
  // cells leaves both masks unchanged, so leaving such images out changes nothing, and with
  // fewer than two participants OpenCV is not called at all.
  std::vector<int> participants;
  for (std::size_t i = 0; i < n; ++i) {
    if (!can_be_cut(i)) continue;
    bool overlaps = false;
    ForEachCoveredCell(images[i], canvas,
                       [&](int, int, std::size_t cell) { overlaps |= cut_coverage[cell] >= 2; });
    if (overlaps) participants.push_back(static_cast<int>(i));
  }

  std::vector<int> owner(num_cells, kNoImage);
  if (participants.size() >= 2) {
    const std::vector<cv::Mat> cut = GraphCutMasks(images, participants);
    // Lowest index first, so a cell OpenCV left to several images goes to the lowest index (by
    // the argument in GraphCutMasks this does not happen; the contract must hold regardless).
    for (std::size_t j = 0; j < cut.size(); ++j) {
      const int i = participants[j];
      ForEachCoveredCell(images[static_cast<std::size_t>(i)], canvas,
                         [&](int x, int y, std::size_t cell) {
                           if (owner[cell] == kNoImage && cut[j].at<std::uint8_t>(y, x) != 0) {
                             owner[cell] = i;
                           }
                         });
    }
  }

  // Cells the cut did not assign (cells of slivers or of images without overlap, or all overlap
  // cells if OpenCV failed): to the covering image farthest from its mask border, i.e. the
  // distance (Voronoi) seam, the lowest index on ties. The distance is computed only for images
  // that compete for such a cell.
  std::vector<int> fallback(num_cells, kNoImage);
  std::vector<float> fallback_distance(num_cells, -1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    bool competes = false;
    ForEachCoveredCell(images[i], canvas, [&](int, int, std::size_t cell) {
      competes |= owner[cell] == kNoImage && coverage[cell] >= 2;
    });
    const cv::Mat distance = competes ? DistanceInside(images[i].mask) : cv::Mat();
    ForEachCoveredCell(images[i], canvas, [&](int x, int y, std::size_t cell) {
      if (owner[cell] != kNoImage) return;
      const float d = competes ? distance.at<float>(y, x) : 0.0f;
      if (d > fallback_distance[cell]) {  // Strict: the lowest index wins ties.
        fallback_distance[cell] = d;
        fallback[cell] = static_cast<int>(i);
      }
    });
  }

  for (std::size_t i = 0; i < n; ++i) {
    ForEachCoveredCell(images[i], canvas, [&](int x, int y, std::size_t cell) {
      const int assigned = owner[cell] != kNoImage ? owner[cell] : fallback[cell];
      if (assigned == static_cast<int>(i)) seams[i].at<std::uint8_t>(y, x) = kAssigned;
    });
  }
  return seams;
}

}  // namespace convexstitch::internal
