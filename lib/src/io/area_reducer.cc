#include "area_reducer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "convexstitch/core/status.h"

namespace convexstitch::internal {
namespace {

struct AxisTap {
  int src;
  int dst;
  float weight;
};

// The input pixels that each output pixel of one axis covers, with their weights, in the order
// of cv::INTER_AREA's table (OpenCV's computeResizeAreaTab): the partial pixel before the
// cell's first whole one, the whole ones, the partial one after. The cell at the far edge may
// be cut by the image border (cell size min(s, in - start)); fractions under 1e-3 px are
// dropped as OpenCV drops them, so both give the same weights.
std::vector<AxisTap> AreaTaps(int in_size, int out_size) {
  const double scale = static_cast<double>(in_size) / static_cast<double>(out_size);
  std::vector<AxisTap> taps;
  taps.reserve(static_cast<std::size_t>(in_size) + 2 * static_cast<std::size_t>(out_size));
  for (int d = 0; d < out_size; ++d) {
    const double start = d * scale;
    const double end = start + scale;
    const double cell = std::min(scale, in_size - start);
    int first_whole = static_cast<int>(std::ceil(start));
    int last_end = std::min(static_cast<int>(std::floor(end)), in_size - 1);
    first_whole = std::min(first_whole, last_end);
    if (first_whole - start > 1e-3) {
      taps.push_back({first_whole - 1, d, static_cast<float>((first_whole - start) / cell)});
    }
    for (int s = first_whole; s < last_end; ++s) {
      taps.push_back({s, d, static_cast<float>(1.0 / cell)});
    }
    if (end - last_end > 1e-3) {
      taps.push_back(
          {last_end, d, static_cast<float>(std::min(std::min(end - last_end, 1.0), cell) / cell)});
    }
  }
  return taps;
}

}  // namespace

AreaReducer::AreaReducer(int in_width, int in_height, int out_width, int out_height, int channels)
    : in_width_(in_width),
      in_height_(in_height),
      out_width_(out_width),
      out_height_(out_height),
      channels_(channels) {
  CONVEXSTITCH_CHECK(channels >= 1 && out_width >= 1 && out_height >= 1 && out_width <= in_width &&
                         out_height <= in_height,
                     "AreaReducer downscales: " + std::to_string(in_width) + "x" +
                         std::to_string(in_height) + " -> " + std::to_string(out_width) + "x" +
                         std::to_string(out_height));
  // Horizontal taps grouped by output column (they come in that order).
  column_begin_.assign(static_cast<std::size_t>(out_width) + 1, 0);
  for (const AxisTap& t : AreaTaps(in_width, out_width)) {
    column_taps_.push_back({t.src, t.weight});
    ++column_begin_[static_cast<std::size_t>(t.dst) + 1];
  }
  for (int x = 0; x < out_width; ++x) column_begin_[x + 1] += column_begin_[x];
  // Vertical taps grouped by input row: they come by output row, and within the image's rows in
  // increasing order, so a stable sort by input row keeps each row's output rows ascending.
  std::vector<AxisTap> rows = AreaTaps(in_height, out_height);
  std::stable_sort(rows.begin(), rows.end(),
                   [](const AxisTap& a, const AxisTap& b) { return a.src < b.src; });
  row_begin_.assign(static_cast<std::size_t>(in_height) + 1, 0);
  for (const AxisTap& t : rows) {
    row_taps_.push_back({t.dst, t.weight});
    ++row_begin_[static_cast<std::size_t>(t.src) + 1];
  }
  for (int y = 0; y < in_height; ++y) row_begin_[y + 1] += row_begin_[y];
  const std::size_t row_samples = static_cast<std::size_t>(out_width) * channels;
  reduced_row_.assign(row_samples, 0.0f);
  accumulators_.assign(2 * row_samples, 0.0);
  accumulator_row_.assign(2, -1);
}

void AreaReducer::AddRows(const float* samples, int rows, float* out) {
  CONVEXSTITCH_CHECK(rows >= 0 && rows <= in_height_ - next_row_,
                     "AreaReducer: " + std::to_string(rows) + " rows past the input's " +
                         std::to_string(in_height_));
  const std::size_t c = static_cast<std::size_t>(channels_);
  const std::size_t out_row_samples = static_cast<std::size_t>(out_width_) * c;
  for (int r = 0; r < rows; ++r, ++next_row_) {
    const float* row =
        samples + static_cast<std::size_t>(r) * static_cast<std::size_t>(in_width_) * c;
    for (int x = 0; x < out_width_; ++x) {
      float* dst = reduced_row_.data() + static_cast<std::size_t>(x) * c;
      std::fill(dst, dst + c, 0.0f);
      for (int k = column_begin_[x]; k < column_begin_[x + 1]; ++k) {
        const Tap& tap = column_taps_[static_cast<std::size_t>(k)];
        const float* src = row + static_cast<std::size_t>(tap.index) * c;
        for (std::size_t ch = 0; ch < c; ++ch) dst[ch] += tap.weight * src[ch];
      }
    }
    const int y = next_row_;
    for (int k = row_begin_[y]; k < row_begin_[y + 1]; ++k) {
      const Tap& tap = row_taps_[static_cast<std::size_t>(k)];
      const std::size_t slot = static_cast<std::size_t>(tap.index % 2);
      double* acc = accumulators_.data() + slot * out_row_samples;
      if (accumulator_row_[slot] != tap.index) {
        std::fill(acc, acc + out_row_samples, 0.0);
        accumulator_row_[slot] = tap.index;
      }
      for (std::size_t i = 0; i < out_row_samples; ++i) {
        acc[i] += static_cast<double>(tap.weight) * static_cast<double>(reduced_row_[i]);
      }
    }
    // An output row is complete after its last input row: the next row does not touch it.
    for (int slot = 0; slot < 2; ++slot) {
      const int dst_row = accumulator_row_[static_cast<std::size_t>(slot)];
      if (dst_row < 0) continue;
      const bool next_touches =
          y + 1 < in_height_ &&
          std::any_of(row_taps_.begin() + row_begin_[y + 1], row_taps_.begin() + row_begin_[y + 2],
                      [dst_row](const Tap& t) { return t.index == dst_row; });
      if (next_touches) continue;
      const double* acc = accumulators_.data() + static_cast<std::size_t>(slot) * out_row_samples;
      float* dst = out + static_cast<std::size_t>(dst_row) * out_row_samples;
      for (std::size_t i = 0; i < out_row_samples; ++i) dst[i] = static_cast<float>(acc[i]);
      accumulator_row_[static_cast<std::size_t>(slot)] = -1;
    }
  }
}

}  // namespace convexstitch::internal
