// Warp sampling (not installed): canvas -> source coordinates of a canvas rectangle, and the
// bilinear samples of an image there, read from its ImageSource region by region.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

// Converts src_channels-interleaved samples to out_channels (alpha dropped, gray replicated
// into RGB).
void ToOutputChannels(const float* src,
                      std::size_t pixels,
                      int src_channels,
                      int colour,
                      int out_channels,
                      float* dst);

// Bilinear cv::remap with BORDER_REPLICATE into `dst` (allocated: src's type, the maps' size;
// written in place). Plane by plane beyond the 4 channels remap takes.
void RemapReplicate(const cv::Mat& src, const cv::Mat& map_x, const cv::Mat& map_y, cv::Mat dst);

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
               cv::Mat mask);

// Samples one image at the coordinates of MapRegion into `pixels` (the maps' size,
// CV_32FC(out_channels)), multiplied by `gain` (one per channel). Source regions beyond
// remap's limits or kMaxWarpCropPixels are split. Returns false with *error on a read failure.
bool SampleRegion(const WarpSource& ws,
                  const cv::Mat& map_x,
                  const cv::Mat& map_y,
                  int out_channels,
                  const std::vector<float>& gain,
                  cv::Mat pixels,
                  std::string* error);

// Source rows [first, last] that warping `region` of an image reads (bilinear: the row below
// each coordinate too), with MapRegion's coordinates (no source point: -1; clamped to the
// image). From the region's border only: the interior of the injective maps of camera.h lies
// inside the image of its border.
std::pair<int, int> SourceRowsOf(const WarpSource& ws,
                                 const CanvasBounds& canvas,
                                 const cv::Rect& region);

}  // namespace convexstitch::internal::compose
