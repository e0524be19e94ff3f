// Area-averaging downscale of an image that arrives as bands of rows (io-internal).
//
// LoadImage uses it to decode a large file in strips and reduce each strip into the
// registration image as it arrives, so the full-resolution image never exists in memory. It
// computes exactly what cv::resize(INTER_AREA) computes on the whole image (OpenCV 4.6,
// modules/imgproc/src/resize.cpp), bit for bit, so that a file gives the same registration
// image - and the same panorama - whether it was decoded whole or in strips:
//  - in general, output pixel X covers the input interval [X * s, (X + 1) * s) with
//    s = 1 / (output size / input size) (OpenCV's rounding), whole input pixels weigh 1 / s and
//    the partial ones at the ends their covered fraction / s (slivers under 1e-3 px dropped);
//    each input row is reduced horizontally in float, tap by tap, then added with its vertical
//    weight to the (at most two) output rows it overlaps, in float;
//  - when both ratios are whole numbers, OpenCV averages whole blocks instead: 2 x 2 blocks of
//    8/16-bit samples as (a + b + c + d + 2) >> 2, larger blocks as their sum times
//    1 / area (summed four samples at a time, as OpenCV's unrolled loop does);
//  - integer results are rounded to the nearest code, ties to even (cvRound), and clamped.
#pragma once

#include <cstddef>
#include <vector>

#include "convexstitch/io/image.h"

namespace convexstitch::internal {

class AreaReducer {
 public:
  // Reduces in_width x in_height pixels of `channels` samples of `type` to out_width x
  // out_height (1 <= out <= in on each axis). Throws PreconditionError otherwise.
  AreaReducer(
      int in_width, int in_height, int out_width, int out_height, int channels, PixelFormat type);

  // The next `rows` input rows, in_width * channels samples per row, rows in order from the top,
  // as floats in the file's units: codes 0..255 or 0..65535 for integer types (not scaled to
  // [0, 1]), values for float. Completed output rows go to `out` (out_width * out_height *
  // channels floats, row-major), in the same units (whole codes for integer types).
  void AddRows(const float* samples, int rows, float* out);

  // Input rows consumed so far; the output is complete when it equals in_height.
  int rows_added() const { return next_row_; }

 private:
  struct Tap {
    int index;     // Input column (horizontal) or output row (vertical).
    float weight;  // OpenCV's alpha / beta.
  };
  void AddRowGeneral(const float* row, float* out);
  void AddRowBlocks(const float* row, float* out);
  float Finish(float value) const;

  int in_width_, in_height_, out_width_, out_height_, channels_;
  PixelFormat type_;
  bool blocks_ = false;  // Both ratios are whole numbers: OpenCV's block average.
  int block_x_ = 1, block_y_ = 1;
  int next_row_ = 0;

  // General path. Horizontal: for each output column its taps (CSR layout); vertical: for
  // each input row the output rows it contributes to (one or two).
  std::vector<int> column_begin_;
  std::vector<Tap> column_taps_;
  std::vector<int> row_begin_;
  std::vector<Tap> row_taps_;
  std::vector<float> reduced_row_;  // One input row reduced horizontally.
  // Sums of output rows not yet complete, by output row modulo 2 (an input row overlaps at
  // most two consecutive output rows because s_y >= 1).
  std::vector<float> sums_;
  std::vector<int> sum_row_;  // Output row held by each sum, or -1.

  // Block path: the input rows of the current block.
  std::vector<float> block_rows_;
};

}  // namespace convexstitch::internal
