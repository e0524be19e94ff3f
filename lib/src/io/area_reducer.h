// Area-averaging downscale of an image that arrives as bands of rows (io-internal).
//
// LoadImage uses it to decode a large file in strips and reduce each strip into the
// registration image as it arrives, so the full-resolution image never exists in memory. The
// weights are cv::INTER_AREA's: output pixel X covers the input interval [X * s, (X + 1) * s)
// with s = input size / output size (>= 1), full input pixels count 1, the two partial ones at
// the interval's ends their covered fraction, and the sum is divided by the area s_x * s_y. The
// filter is separable: each input row is reduced horizontally once, then added with its
// vertical weight to the (at most two) output rows it overlaps.
#pragma once

#include <cstddef>
#include <vector>

namespace convexstitch::internal {

class AreaReducer {
 public:
  // Reduces in_width x in_height pixels of `channels` samples to out_width x out_height
  // (1 <= out <= in on each axis). Throws PreconditionError otherwise.
  AreaReducer(int in_width, int in_height, int out_width, int out_height, int channels);

  // The next `rows` input rows (interleaved float samples, in_width * channels per row, rows
  // in order from the top). Completed output rows go to `out` (out_width * out_height *
  // channels floats, row-major), unrounded.
  void AddRows(const float* samples, int rows, float* out);

  // Input rows consumed so far; the output is complete when it equals in_height.
  int rows_added() const { return next_row_; }

 private:
  struct Tap {
    int index;     // Input column (horizontal) or output row (vertical).
    float weight;  // Covered fraction of the input pixel, divided by the cell size.
  };
  // Horizontal: for each output column, its input columns and weights (CSR layout).
  std::vector<int> column_begin_;
  std::vector<Tap> column_taps_;
  // Vertical: for each input row, the output rows it contributes to (one or two).
  std::vector<int> row_begin_;
  std::vector<Tap> row_taps_;
  int in_width_, in_height_, out_width_, out_height_, channels_;
  int next_row_ = 0;
  std::vector<float> reduced_row_;  // One input row reduced horizontally.
  // Accumulators of output rows not yet complete, indexed by output row modulo 2 (an input
  // row overlaps at most two consecutive output rows because s_y >= 1).
  std::vector<double> accumulators_;
  std::vector<int> accumulator_row_;  // Output row held by each accumulator, or -1.
};

}  // namespace convexstitch::internal
