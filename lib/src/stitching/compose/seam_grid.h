// The seam grid and the seam-resolution images (not installed): the canvas downscaled to
// ComposeOptions::seam_megapixels, and each image's colour, coverage and border distance on
// it, from which exposure compensation and seam finding work.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

// The grid of `canvas` at `megapixels` (never upscaled).
SeamGrid MakeSeamGrid(const CanvasBounds& canvas, double megapixels);

// Image `index` at seam resolution (`ws` its warp source, `preview` a reduced copy or null):
// every cell of its ROI samples the image at the cell centre (bilinear, on a copy
// box-downsampled to about the cell size, so the sample is an area mean). A cell is in the mask
// when its centre is in the image and "full" when its four corners are. The seam score is left
// to the SeamFinder. Returns false with *error when the image cannot be read.
bool MakeSeamImage(const WarpSource& ws,
                   const ImageSource* preview,
                   const PanoramaMapping& mapping,
                   int index,
                   const CanvasBounds& canvas,
                   const SeamGrid& grid,
                   int channels,
                   SeamImage* seam,
                   std::string* error);

// Bilinear sample of a per-cell map (CV_32F on `cells`) at seam-grid coordinates; 0 outside.
float SampleCells(const cv::Mat& map, const cv::Rect& cells, float x, float y);

}  // namespace convexstitch::internal::compose
