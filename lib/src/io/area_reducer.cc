#include "area_reducer.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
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
// in which OpenCV's area resize visits them (its computeResizeAreaTab): the partial pixel
// before the cell's first whole one, the whole ones, the partial one after; the cell at the far
// edge may be cut by the border (cell size min(s, in - start)).
std::vector<AxisTap> AreaTaps(int in_size, int out_size, double scale) {
  std::vector<AxisTap> taps;
  taps.reserve(static_cast<std::size_t>(in_size) + 2 * static_cast<std::size_t>(out_size));
  for (int d = 0; d < out_size; ++d) {
    const double start = d * scale;
    const double end = start + scale;
    const double cell = std::min(scale, in_size - start);
    const int last_end = std::min(static_cast<int>(std::floor(end)), in_size - 1);
    const int first_whole = std::min(static_cast<int>(std::ceil(start)), last_end);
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

// OpenCV's scale: the inverse of the inverse ratio, which is not always in / out in doubles.
double AreaScale(int in_size, int out_size) {
  return 1.0 / (static_cast<double>(out_size) / static_cast<double>(in_size));
}

}  // namespace

AreaReducer::AreaReducer(
    int in_width, int in_height, int out_width, int out_height, int channels, PixelFormat type)
    : in_width_(in_width),
      in_height_(in_height),
      out_width_(out_width),
      out_height_(out_height),
      channels_(channels),
      type_(type) {
  CONVEXSTITCH_CHECK(channels >= 1 && out_width >= 1 && out_height >= 1 && out_width <= in_width &&
                         out_height <= in_height,
                     "AreaReducer downscales: " + std::to_string(in_width) + "x" +
                         std::to_string(in_height) + " -> " + std::to_string(out_width) + "x" +
                         std::to_string(out_height));
  const double scale_x = AreaScale(in_width, out_width);
  const double scale_y = AreaScale(in_height, out_height);
  // saturate_cast<int>: rounded to the nearest.
  const int iscale_x = static_cast<int>(std::lrint(scale_x));
  const int iscale_y = static_cast<int>(std::lrint(scale_y));
  blocks_ =
      std::abs(scale_x - iscale_x) < DBL_EPSILON && std::abs(scale_y - iscale_y) < DBL_EPSILON;
  const std::size_t out_row_samples = static_cast<std::size_t>(out_width) * channels;
  if (blocks_) {
    block_x_ = iscale_x;
    block_y_ = iscale_y;
    block_rows_.assign(
        static_cast<std::size_t>(block_y_) * static_cast<std::size_t>(in_width) * channels, 0.0f);
    return;
  }
  // Horizontal taps grouped by output column (they come in that order).
  column_begin_.assign(static_cast<std::size_t>(out_width) + 1, 0);
  for (const AxisTap& t : AreaTaps(in_width, out_width, scale_x)) {
    column_taps_.push_back({t.src, t.weight});
    ++column_begin_[static_cast<std::size_t>(t.dst) + 1];
  }
  for (int x = 0; x < out_width; ++x) column_begin_[x + 1] += column_begin_[x];
  // Vertical taps grouped by input row: they come by output row and, within one, by input
  // row, so a stable sort by input row keeps each row's output rows ascending.
  std::vector<AxisTap> rows = AreaTaps(in_height, out_height, scale_y);
  std::stable_sort(rows.begin(), rows.end(),
                   [](const AxisTap& a, const AxisTap& b) { return a.src < b.src; });
  row_begin_.assign(static_cast<std::size_t>(in_height) + 1, 0);
  for (const AxisTap& t : rows) {
    row_taps_.push_back({t.dst, t.weight});
    ++row_begin_[static_cast<std::size_t>(t.src) + 1];
  }
  for (int y = 0; y < in_height; ++y) row_begin_[y + 1] += row_begin_[y];
  reduced_row_.assign(out_row_samples, 0.0f);
  sums_.assign(2 * out_row_samples, 0.0f);
  sum_row_.assign(2, -1);
}

// saturate_cast to the sample type: integer codes rounded to the nearest, ties to even (the
// default rounding mode, as cvRound), and clamped.
float AreaReducer::Finish(float value) const {
  if (type_ == PixelFormat::kFloat32) return value;
  const float code_max = type_ == PixelFormat::kUInt8 ? 255.0f : 65535.0f;
  return std::clamp(std::nearbyint(value), 0.0f, code_max);
}

void AreaReducer::AddRows(const float* samples, int rows, float* out) {
  CONVEXSTITCH_CHECK(rows >= 0 && rows <= in_height_ - next_row_,
                     "AreaReducer: " + std::to_string(rows) + " rows past the input's " +
                         std::to_string(in_height_));
  const std::size_t row_samples = static_cast<std::size_t>(in_width_) * channels_;
  for (int r = 0; r < rows; ++r) {
    const float* row = samples + static_cast<std::size_t>(r) * row_samples;
    if (blocks_) {
      AddRowBlocks(row, out);
    } else {
      AddRowGeneral(row, out);
    }
    ++next_row_;
  }
}

void AreaReducer::AddRowGeneral(const float* row, float* out) {
  const std::size_t c = static_cast<std::size_t>(channels_);
  const std::size_t out_row_samples = static_cast<std::size_t>(out_width_) * c;
  std::fill(reduced_row_.begin(), reduced_row_.end(), 0.0f);
  for (int x = 0; x < out_width_; ++x) {
    float* dst = reduced_row_.data() + static_cast<std::size_t>(x) * c;
    for (int k = column_begin_[x]; k < column_begin_[x + 1]; ++k) {
      const Tap& tap = column_taps_[static_cast<std::size_t>(k)];
      const float* src = row + static_cast<std::size_t>(tap.index) * c;
      for (std::size_t ch = 0; ch < c; ++ch) dst[ch] = dst[ch] + src[ch] * tap.weight;
    }
  }
  const int y = next_row_;
  for (int k = row_begin_[y]; k < row_begin_[y + 1]; ++k) {
    const Tap& tap = row_taps_[static_cast<std::size_t>(k)];
    const std::size_t slot = static_cast<std::size_t>(tap.index % 2);
    float* sum = sums_.data() + slot * out_row_samples;
    if (sum_row_[slot] != tap.index) {  // The output row's first input row.
      for (std::size_t i = 0; i < out_row_samples; ++i) sum[i] = tap.weight * reduced_row_[i];
      sum_row_[slot] = tap.index;
    } else {
      for (std::size_t i = 0; i < out_row_samples; ++i) sum[i] += tap.weight * reduced_row_[i];
    }
  }
  // An output row is complete after its last input row: the next row does not touch it.
  for (std::size_t slot = 0; slot < 2; ++slot) {
    const int dst_row = sum_row_[slot];
    if (dst_row < 0) continue;
    const bool next_touches =
        y + 1 < in_height_ &&
        std::any_of(row_taps_.begin() + row_begin_[y + 1], row_taps_.begin() + row_begin_[y + 2],
                    [dst_row](const Tap& t) { return t.index == dst_row; });
    if (next_touches) continue;
    const float* sum = sums_.data() + slot * out_row_samples;
    float* dst = out + static_cast<std::size_t>(dst_row) * out_row_samples;
    for (std::size_t i = 0; i < out_row_samples; ++i) dst[i] = Finish(sum[i]);
    sum_row_[slot] = -1;
  }
}

void AreaReducer::AddRowBlocks(const float* row, float* out) {
  const std::size_t c = static_cast<std::size_t>(channels_);
  const std::size_t row_samples = static_cast<std::size_t>(in_width_) * c;
  const int in_block_row = next_row_ % block_y_;
  std::copy(row, row + row_samples,
            block_rows_.begin() + static_cast<std::ptrdiff_t>(in_block_row * row_samples));
  if (in_block_row != block_y_ - 1) return;
  const int dst_row = next_row_ / block_y_;
  float* dst = out + static_cast<std::size_t>(dst_row) * static_cast<std::size_t>(out_width_) * c;
  const bool integer = type_ != PixelFormat::kFloat32;
  const bool two_by_two = integer && block_x_ == 2 && block_y_ == 2 &&
                          (channels_ == 1 || channels_ == 3 || channels_ == 4);
  const int area = block_x_ * block_y_;
  const float scale = 1.0f / static_cast<float>(area);
  const auto sample = [&](int k, std::size_t x0, std::size_t ch) {
    // OpenCV's ofs[k]: the block's samples row by row.
    const std::size_t by = static_cast<std::size_t>(k / block_x_);
    const std::size_t bx = static_cast<std::size_t>(k % block_x_);
    return block_rows_[by * row_samples + (x0 + bx) * c + ch];
  };
  for (int x = 0; x < out_width_; ++x) {
    const std::size_t x0 = static_cast<std::size_t>(x) * static_cast<std::size_t>(block_x_);
    for (std::size_t ch = 0; ch < c; ++ch) {
      float* d = dst + static_cast<std::size_t>(x) * c + ch;
      if (two_by_two) {
        const int s = static_cast<int>(sample(0, x0, ch)) + static_cast<int>(sample(1, x0, ch)) +
                      static_cast<int>(sample(2, x0, ch)) + static_cast<int>(sample(3, x0, ch));
        *d = static_cast<float>((s + 2) >> 2);
        continue;
      }
      if (type_ == PixelFormat::kUInt8) {
        // 8-bit: an integer sum (exact), times 1 / area in float.
        int s = 0;
        for (int k = 0; k < area; ++k) s += static_cast<int>(sample(k, x0, ch));
        *d = Finish(static_cast<float>(s) * scale);
        continue;
      }
      // 16-bit and float: a float sum, four samples at a time (integers for 16-bit, whose
      // groups of four are exact), then the remainder one by one.
      float s = 0.0f;
      int k = 0;
      for (; k <= area - 4; k += 4) {
        if (integer) {
          s += static_cast<float>(
              static_cast<int>(sample(k, x0, ch)) + static_cast<int>(sample(k + 1, x0, ch)) +
              static_cast<int>(sample(k + 2, x0, ch)) + static_cast<int>(sample(k + 3, x0, ch)));
        } else {
          s += sample(k, x0, ch) + sample(k + 1, x0, ch) + sample(k + 2, x0, ch) +
               sample(k + 3, x0, ch);
        }
      }
      for (; k < area; ++k) s += sample(k, x0, ch);
      *d = Finish(s * scale);
    }
  }
}

}  // namespace convexstitch::internal
