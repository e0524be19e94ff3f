// Graph-cut seams at seam resolution (not installed): the seam finder of OpenCV's stitcher
// (cv::detail::GraphCutSeamFinder, COST_COLOR_GRAD), wrapped so that its output is an exact
// partition of the covered cells and so that degenerate inputs never reach OpenCV.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace convexstitch::internal {

// One warped image on the seam grid.
struct SeamCellImage {
  // The image's rectangle on the seam grid, in cell coordinates of the whole canvas. May be
  // empty (the image misses the canvas); `colour` and `mask` are then ignored.
  cv::Rect cells;
  // cells.size(), CV_32FC(C) with C >= 1: per-cell mean colour, values ~[0, 1]. Only the first
  // three channels are used; one- and two-channel images are treated as grey (channel 0).
  // Non-finite values are treated as 0. Values outside `mask` are ignored.
  cv::Mat colour;
  // cells.size(), CV_8U: non-zero (255) where the image covers the cell.
  cv::Mat mask;
};

// For each image, a CV_8U mask of size images[i].cells.size(): 255 where the seam assigns the
// cell to image i, 0 elsewhere. Every cell covered by at least one image is assigned to exactly
// one image that covers it; uncovered cells are assigned to none.
//
// Overlaps are resolved by OpenCV's pairwise graph cut (pairs in index order, colour difference
// normalised by the gradient). Images one cell wide or high take no part in the cut: their
// cells go to an overlapping image the cut assigned them to, else by the rule for cells the cut
// leaves unassigned: to the covering image farthest (chamfer distance) from its mask border,
// the lowest index on ties. The result depends only on the input (not on the run, the thread
// count or whether OpenCL is available).
//
// Throws PreconditionError when a rectangle has a negative size, the union of the rectangles
// does not fit in int, or a non-empty image's colour / mask has the wrong type or size.
std::vector<cv::Mat> FindGraphCutSeams(const std::vector<SeamCellImage>& images);

// Distance of each non-zero pixel of `mask` (CV_8U) to the nearest zero pixel, treating
// everything outside the mask's rectangle as zero (CV_32F, 0 outside the mask). The 5x5
// chamfer approximation of the Euclidean distance (relative error ~1 %): OpenCV 4.6's exact
// DIST_MASK_PRECISE computes the parabola envelope in float and returns non-zero distances
// OUTSIDE the mask once a row is a few thousand pixels long (measured: 1 px at 8000 px, 4 px at
// 20000 px). Shared by the seam finder and the compositor's seam scores.
cv::Mat DistanceInside(const cv::Mat& mask);

}  // namespace convexstitch::internal
