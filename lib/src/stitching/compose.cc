#include "convexstitch/stitching/compose.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "internal/enum_names.h"
#include "stitching/compose/blender.h"
#include "stitching/compose/canvas.h"
#include "stitching/compose/exposure_compensator.h"
#include "stitching/compose/gather.h"
#include "stitching/compose/layout.h"
#include "stitching/compose/seam_finder.h"
#include "stitching/compose/seam_grid.h"
#include "stitching/compose/tile.h"

namespace convexstitch {
namespace {

using namespace internal::compose;  // The parts of compositing (stitching/compose/).
using internal::InverseMap;

// Rows handed to the sink at once from a quantized row of tiles (converted back to float).
constexpr int kSinkChunkRows = 64;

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

// Values in [0, 1] rounded to integer codes 0 .. code_max (back: io CodesToValues).
template <typename T>
void ToCodes(const float* src, std::size_t count, float code_max, T* dst) {
  for (std::size_t k = 0; k < count; ++k) dst[k] = static_cast<T>(src[k] * code_max + 0.5f);
}

// Pass 2's rows of finished tiles on their way to the sink: buffered in the sink's integer
// codes when it quantizes (1 or 2 bytes per sample instead of 4), and, with `overlap`, written
// on a thread of its own while the next row renders. That thread is the one thread
// compositing starts itself: ThreadPool::ParallelFor returns only when its loop is done, so a
// write handed to the pool could not run alongside the next row's tiles, which is the point
// of it (the sink compresses and writes files).
class RowWriter {
 public:
  RowWriter(PanoramaSink* sink, PixelFormat format, int width_px, int channels)
      : sink_(sink), format_(format), width_px_(width_px), channels_(channels) {
    const std::optional<PixelFormat> quantized =
        format == PixelFormat::kFloat32 ? std::nullopt : sink->quantized_format();
    quantize_ = quantized && *quantized != PixelFormat::kFloat32;
    if (quantize_) quantized_ = *quantized;
    eight_bit_ = quantize_ && quantized_ == PixelFormat::kUInt8;
    code_max_ = !quantize_ ? 1.0f : eight_bit_ ? 255.0f : 65535.0f;
  }
  RowWriter(const RowWriter&) = delete;
  RowWriter& operator=(const RowWriter&) = delete;
  // Joins a running write on every way out (early returns, exceptions from the tiles).
  ~RowWriter() {
    if (writer_.joinable()) writer_.join();
  }

  std::size_t sample_bytes() const {
    return quantize_ ? BytesPerSample(quantized_) : sizeof(float);
  }
  void set_overlap(bool overlap) { overlap_ = overlap; }

  // Starts the next row of tiles: output rows [y, y + h), zeroed.
  void Begin(int y, int h) {
    Band& band = bands_[next_];
    band.y = y;
    band.h = h;
    const std::size_t samples = row_samples() * static_cast<std::size_t>(h);
    if (eight_bit_) {
      band.codes8.assign(samples, 0);
    } else if (quantize_) {
      band.codes16.assign(samples, 0);
    } else {
      band.values.assign(samples, 0.0f);
    }
  }
  // A rendered tile core (CV_32FC(channels), the row's height) at output column x; the cores
  // of a row may be stored concurrently. Quantized: the values are in [0, 1] already (clamp).
  void Store(int x, const cv::Mat& rendered) {
    Band& band = bands_[next_];
    const std::size_t count = static_cast<std::size_t>(rendered.cols) * channels_;
    for (int r = 0; r < rendered.rows; ++r) {
      const float* src = rendered.ptr<float>(r);
      const std::size_t at = static_cast<std::size_t>(r) * row_samples() +
                             static_cast<std::size_t>(x) * static_cast<std::size_t>(channels_);
      if (eight_bit_) {
        ToCodes(src, count, code_max_, &band.codes8[at]);
      } else if (quantize_) {
        ToCodes(src, count, code_max_, &band.codes16[at]);
      } else {
        std::copy(src, src + count, band.values.begin() + static_cast<std::ptrdiff_t>(at));
      }
    }
  }
  // Waits for the previous row's write (rows go in order): false with *message when it
  // failed; rethrows what it threw.
  bool FinishWrite(std::string* message) {
    if (writer_.joinable()) writer_.join();
    if (write_exception_) std::rethrow_exception(write_exception_);
    if (!write_ok_) *message = write_error_;
    return write_ok_;
  }
  // Hands the row begun last to the sink: now, or with overlap on the writer thread (its
  // outcome then comes from the next FinishWrite).
  bool Write(std::string* message) {
    Band& band = bands_[next_];
    if (!overlap_) return Deliver(&band, message);
    writer_ = std::thread([this, &band] {
      try {
        write_ok_ = Deliver(&band, &write_error_);
      } catch (...) {
        write_exception_ = std::current_exception();
      }
    });
    next_ = 1 - next_;
    return true;
  }

 private:
  struct Band {
    int y = 0, h = 0;                    // Output rows.
    std::vector<float> values;           // Float rows (no quantization).
    std::vector<std::uint8_t> codes8;    // Quantized rows, 8-bit codes.
    std::vector<std::uint16_t> codes16;  // Quantized rows, 16-bit codes.
  };

  std::size_t row_samples() const { return static_cast<std::size_t>(width_px_) * channels_; }

  bool Deliver(Band* band, std::string* message) {
    if (quantize_) {
      const void* codes = eight_bit_ ? static_cast<const void*>(band->codes8.data())
                                     : static_cast<const void*>(band->codes16.data());
      return sink_->WriteCodeRows(band->y, width_px_, band->h, channels_, quantized_, codes,
                                  message) == Status::kOk;
    }
    Image rows;
    rows.width_px = width_px_;
    rows.height_px = band->h;
    rows.channels = channels_;
    rows.source_format = format_;
    rows.pixels = std::move(band->values);
    return sink_->WriteRows(band->y, rows, message) == Status::kOk;
  }

  PanoramaSink* sink_;
  PixelFormat format_;
  int width_px_, channels_;  // Output pixels per row, samples per pixel (alpha included).
  bool quantize_ = false, eight_bit_ = false, overlap_ = false;
  PixelFormat quantized_ = PixelFormat::kUInt8;
  float code_max_ = 1.0f;
  Band bands_[2];
  int next_ = 0;
  std::thread writer_;
  bool write_ok_ = true;
  std::string write_error_;
  std::exception_ptr write_exception_;
};

// The output's colour channels (the inputs'; gray mixed with RGB is promoted to RGB) and
// sample format (the highest of the inputs'), or kInvalidInput in *result.
bool OutputFormat(const std::vector<const ImageSource*>& sources,
                  int* channels,
                  PixelFormat* format,
                  ComposeResult* result) {
  *channels = 0;
  *format = PixelFormat::kUInt8;
  for (const ImageSource* source : sources) {
    *channels = std::max(*channels, ColourChannels(source->channels()));
    if (FormatRank(source->format()) > FormatRank(*format)) *format = source->format();
  }
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const int c = ColourChannels(sources[i]->channels());
    if (c != *channels && !(c == 1 && *channels == 3)) {
      result->message = "image " + std::to_string(i) + " has " + std::to_string(c) +
                        " colour channels, the others " + std::to_string(*channels);
      return false;
    }
  }
  return true;
}

// False (kInvalidInput) unless `gains` is empty or has one gain per colour channel of each image.
bool CheckFixedGains(const std::vector<std::vector<double>>& gains,
                     std::size_t num_images,
                     int channels,
                     ComposeResult* result) {
  if (gains.empty()) return true;
  if (gains.size() != num_images) {
    result->message = "fixed_gains has " + std::to_string(gains.size()) + " images' gains for " +
                      std::to_string(num_images) + " images";
    return false;
  }
  for (std::size_t i = 0; i < gains.size(); ++i) {
    if (gains[i].size() != static_cast<std::size_t>(channels)) {
      result->message = "fixed_gains[" + std::to_string(i) + "] has " +
                        std::to_string(gains[i].size()) + " gains, the panorama " +
                        std::to_string(channels) + " colour channels";
      return false;
    }
  }
  return true;
}

// Throws PreconditionError when the sources or previews do not match the mapping.
void CheckSources(const std::vector<const ImageSource*>& sources,
                  const PanoramaMapping& mapping,
                  const std::vector<const ImageSource*>& previews) {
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
}

// Everything Compose checks before it reads a pixel: false with *result set when the
// arguments are rejected; throws PreconditionError for programmer errors.
bool CheckArguments(const std::vector<const ImageSource*>& sources,
                    const PanoramaMapping& mapping,
                    const CanvasBounds& canvas,
                    const ComposeOptions& options,
                    const ComposeResources& resources,
                    PanoramaSink* sink,
                    const std::vector<const ImageSource*>& previews,
                    ComposeResult* result) {
  std::string why;
  if (!options.Validate(&why) || !resources.Validate(&why)) {
    result->status = Status::kInvalidOptions;
    result->message = why;
    return false;
  }
  CONVEXSTITCH_CHECK(sink != nullptr, "Compose needs a sink");
  CheckSources(sources, mapping, previews);
  if (sources.empty()) {
    result->message = "no images";
    return false;
  }
  if (canvas.width_px < 1 || canvas.height_px < 1 || !std::isfinite(canvas.x0) ||
      !std::isfinite(canvas.y0) || canvas.width_px > kMaxCanvasSidePx ||
      canvas.height_px > kMaxCanvasSidePx) {
    result->message = "invalid canvas " + std::to_string(canvas.width_px) + " x " +
                      std::to_string(canvas.height_px);
    return false;
  }
  return true;
}

// One run of Compose, stage by stage (Run): seams, pass 1, crop, coarse levels, pass 2.
class Composition {
 public:
  Composition(const std::vector<const ImageSource*>& sources,
              const PanoramaMapping& mapping,
              const CanvasBounds& canvas,
              const ComposeOptions& options,
              const ComposeResources& resources,
              PanoramaSink* sink,
              const std::vector<const ImageSource*>& previews,
              int channels,
              PixelFormat format);
  ComposeResult Run();

 private:
  using Clock = std::chrono::steady_clock;

  bool Fail(Status status, const std::string& message) {
    result_.status = status;
    result_.message = message;
    return false;
  }
  // 1. Seam-resolution images, then gains (before seams, as in cv::Stitcher), then seams.
  bool FindSeams();
  // The layout (multiband levels, the per-tile reach of the fine levels, the padded domain),
  // the blender and the memory model of the tiles.
  void PlanTiles();
  // 2. Pass 1 over the (padded) domain: coverage bits and what the blender collects.
  bool Pass1();
  bool Pass1Tile(const cv::Rect& core, std::string* error);
  // 3. The output rectangle: the canvas, or the largest fully covered rectangle; the sink
  // begins.
  bool Crop();
  // 4. The blender's canvas-wide step (multiband: the coarse levels).
  void CoarseLevels() { blender_->BetweenPasses(resources_.thread_pool); }
  // 5. Pass 2 over the output, one row of tiles at a time, into the sink.
  bool Pass2();
  bool Pass2Row(const std::vector<cv::Rect>& row, int workers, RowWriter* writer);
  // Progress between rows of tiles, on the calling thread (ComposeResources::progress).
  // False (and the result kCancelled) when the callback cancels.
  bool Report(const char* stage, int done, int total) {
    if (resources_.progress(stage, done, total)) return true;
    return Fail(Status::kCancelled, std::string("cancelled by the progress callback in ") + stage);
  }
  static constexpr const char* kPass1Stage = "compose pass 1";
  static constexpr const char* kPass2Stage = "compose pass 2";
  int num_threads() const {
    return resources_.thread_pool != nullptr ? resources_.thread_pool->num_threads() : 1;
  }

  const std::vector<const ImageSource*>& sources_;
  const PanoramaMapping& mapping_;
  const CanvasBounds& canvas_;
  const ComposeOptions& options_;
  const ComposeResources& resources_;
  PanoramaSink* sink_;
  const std::vector<const ImageSource*>& previews_;
  const int channels_;
  const PixelFormat format_;
  std::vector<ImagePlan> plans_;
  SeamGrid grid_;
  const ComposeInputs inputs_{plans_, canvas_, grid_, channels_};
  Layout layout_;
  std::unique_ptr<Blender> blender_;
  std::optional<TileScheduler> scheduler_;
  double pass1_peak_mb_ = 0.0;
  std::optional<Coverage> coverage_;
  cv::Rect output_;
  ComposeResult result_;
};

Composition::Composition(const std::vector<const ImageSource*>& sources,
                         const PanoramaMapping& mapping,
                         const CanvasBounds& canvas,
                         const ComposeOptions& options,
                         const ComposeResources& resources,
                         PanoramaSink* sink,
                         const std::vector<const ImageSource*>& previews,
                         int channels,
                         PixelFormat format)
    : sources_(sources),
      mapping_(mapping),
      canvas_(canvas),
      options_(options),
      resources_(resources),
      sink_(sink),
      previews_(previews),
      channels_(channels),
      format_(format) {
  const int n = static_cast<int>(sources.size());
  plans_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const ImageSource* source = sources[static_cast<std::size_t>(i)];
    plans_.push_back(
        ImagePlan{WarpSource{source, mapping.image_sizes[static_cast<std::size_t>(i)],
                             InverseMap(mapping, i), source->channels(),
                             ColourChannels(source->channels()), ImageRoi(mapping, canvas, i)},
                  {},
                  {}});
  }
}

ComposeResult Composition::Run() {
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  Clock::time_point stage_start = Clock::now();
  if (!FindSeams()) return result_;
  PlanTiles();
  result_.seams_s = seconds_since(stage_start);
  stage_start = Clock::now();
  if (!Pass1() || !Crop()) return result_;
  result_.pass1_s = seconds_since(stage_start);
  stage_start = Clock::now();
  CoarseLevels();
  result_.coarse_s = seconds_since(stage_start);
  stage_start = Clock::now();
  if (!Pass2()) return result_;
  result_.pass2_s = seconds_since(stage_start);
  result_.status = Status::kOk;
  result_.message = "composed " + std::to_string(sources_.size()) + " images on " +
                    std::to_string(result_.canvas.width_px) + " x " +
                    std::to_string(result_.canvas.height_px) + " px";
  return result_;
}

bool Composition::FindSeams() {
  const int n = static_cast<int>(plans_.size());
  grid_ = MakeSeamGrid(canvas_, options_.seam_megapixels);
  std::vector<SeamImage> seams(static_cast<std::size_t>(n));
  std::vector<std::string> errors(static_cast<std::size_t>(n));
  RunParallel(resources_.thread_pool, n, [&](int i) {
    const std::size_t k = static_cast<std::size_t>(i);
    MakeSeamImage(plans_[k].ws, previews_.empty() ? nullptr : previews_[k], mapping_, i, canvas_,
                  grid_, channels_, &seams[k], &errors[k]);
  });
  for (int i = 0; i < n; ++i) {
    if (!errors[static_cast<std::size_t>(i)].empty()) {
      return Fail(Status::kIoError,
                  "image " + std::to_string(i) + ": " + errors[static_cast<std::size_t>(i)]);
    }
  }
  if (options_.fixed_gains.empty()) {
    result_.gains = MakeExposureCompensator(options_)->Gains(seams, channels_);
  } else {
    result_.gains = options_.fixed_gains;  // Checked against n and channels_ by Compose.
  }
  MakeSeamFinder(options_.seam)->Find(&seams, channels_);
  for (int i = 0; i < n; ++i) {
    ImagePlan& plan = plans_[static_cast<std::size_t>(i)];
    plan.seam = std::move(seams[static_cast<std::size_t>(i)]);
    for (int k = 0; k < channels_; ++k) {
      plan.gain.push_back(static_cast<float>(
          result_.gains[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)]));
    }
  }
  return true;
}

void Composition::PlanTiles() {
  layout_ = PlanLayout(canvas_, channels_, options_, resources_.memory_budget_mb);
  blender_ = MakeBlender(BlenderSetup{inputs_, layout_, format_ != PixelFormat::kFloat32});
  std::vector<cv::Rect> rois;
  for (const ImagePlan& plan : plans_) rois.push_back(plan.ws.roi);
  scheduler_.emplace(layout_, WarpDomains(rois, layout_), channels_, resources_.memory_budget_mb,
                     num_threads());
}

bool Composition::Pass1Tile(const cv::Rect& core, std::string* error) {
  TileInputs tile;
  if (!GatherTile(inputs_, blender_->Pass1Request(core), &tile, error)) return false;
  coverage_->Mark(tile, core);
  blender_->Pass1Collect(tile, core);
  return true;
}

bool Composition::Pass1() {
  const Schedule schedule = scheduler_->Pass1(canvas_);
  pass1_peak_mb_ = schedule.peak_mb;
  coverage_.emplace(canvas_);
  // One row of tiles at a time, its tiles in parallel (as pass 2): the threads then read the
  // same input rows, which a row-band cache holds once, instead of two distant parts of the
  // canvas each (at small budgets the cache then re-decoded sequential files from the top).
  result_.num_tiles = 0;
  const std::vector<std::vector<cv::Rect>> rows = TilesOver(layout_.domain, layout_.tile);
  const int num_rows = static_cast<int>(rows.size());
  if (!Report(kPass1Stage, 0, num_rows)) return false;
  for (int r = 0; r < num_rows; ++r) {
    const std::vector<cv::Rect>& row = rows[static_cast<std::size_t>(r)];
    result_.num_tiles += static_cast<int>(row.size());
    std::vector<std::string> errors(row.size());
    RunParallel(
        resources_.thread_pool, static_cast<int>(row.size()),
        [&](int t) {
          const std::size_t k = static_cast<std::size_t>(t);
          Pass1Tile(row[k], &errors[k]);
        },
        schedule.workers);
    for (const std::string& error : errors) {
      if (!error.empty()) return Fail(Status::kIoError, error);
    }
    if (!Report(kPass1Stage, r + 1, num_rows)) return false;
  }
  return true;
}

bool Composition::Crop() {
  if (!coverage_->any()) return Fail(Status::kInvalidInput, "no image covers the canvas");
  output_ = coverage_->Output(options_.crop);
  coverage_.reset();
  const bool multiband = layout_.blend == BlendMode::kMultiband;
  result_.canvas = canvas_;
  result_.canvas.x0 += output_.x;
  result_.canvas.y0 += output_.y;
  result_.canvas.width_px = output_.width;
  result_.canvas.height_px = output_.height;
  result_.num_bands = multiband ? layout_.bands : 0;
  result_.fine_levels = multiband ? layout_.fine : 0;
  result_.seam_scale = grid_.scale;
  std::string why;
  if (sink_->Begin(result_.canvas, channels_ + 1, format_, &why) != Status::kOk) {
    return Fail(Status::kIoError, why);
  }
  return true;
}

bool Composition::Pass2Row(const std::vector<cv::Rect>& row, int workers, RowWriter* writer) {
  writer->Begin(row.front().y - output_.y, row.front().height);
  std::vector<std::string> errors(row.size());
  RunParallel(
      resources_.thread_pool, static_cast<int>(row.size()),
      [&](int t) {
        const cv::Rect& core = row[static_cast<std::size_t>(t)];
        const std::unique_ptr<TileBlender> blend = blender_->StartTile(core);
        TileInputs tile;
        if (!GatherTile(inputs_, blend->Request(), &tile, &errors[static_cast<std::size_t>(t)])) {
          return;
        }
        cv::Mat rendered;
        blend->Finish(tile, core, &rendered);
        writer->Store(core.x - output_.x, rendered);
      },
      workers);
  std::string why;
  if (!writer->FinishWrite(&why)) return Fail(Status::kIoError, why);
  for (const std::string& error : errors) {
    if (!error.empty()) return Fail(Status::kIoError, error);
  }
  if (!writer->Write(&why)) return Fail(Status::kIoError, why);
  return true;
}

bool Composition::Pass2() {
  // A sink that rounds to an integer format gets the row of tiles buffered in that format's
  // codes. When a row of tiles alone would take more than half the budget, its tiles shrink
  // (down to kMinAutoTilePx), which changes the result only by float rounding (see
  // ComposeOptions); with more than one thread, the sink writes a row of tiles while the next
  // one renders, when two rows fit half the budget.
  RowWriter writer(sink_, format_, output_.width, channels_ + 1);
  bool overlap_writes = false;
  const Schedule schedule =
      scheduler_->Pass2(output_.width, writer.sample_bytes(), &layout_, &overlap_writes);
  writer.set_overlap(overlap_writes);
  result_.tile_px = layout_.tile;
  result_.concurrent_tiles = schedule.workers;
  result_.estimated_peak_mb = std::max(pass1_peak_mb_, schedule.peak_mb);
  const std::vector<std::vector<cv::Rect>> rows = TilesOver(output_, layout_.tile);
  const int num_rows = static_cast<int>(rows.size());
  if (!Report(kPass2Stage, 0, num_rows)) return false;
  for (int r = 0; r < num_rows; ++r) {
    const std::vector<cv::Rect>& row = rows[static_cast<std::size_t>(r)];
    if (!row.empty() && !Pass2Row(row, schedule.workers, &writer)) return false;
    if (!Report(kPass2Stage, r + 1, num_rows)) return false;
  }
  std::string why;
  if (!writer.FinishWrite(&why)) return Fail(Status::kIoError, why);
  return true;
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
  for (std::size_t i = 0; i < fixed_gains.size(); ++i) {
    for (const double gain : fixed_gains[i]) {
      if (!(std::isfinite(gain) && gain > 0.0)) {
        return fail("fixed_gains[" + std::to_string(i) + "] must be positive and finite");
      }
    }
  }
  if (tile_px != 0 && (tile_px < 64 || tile_px > 8192 || tile_px % 64 != 0)) {
    return fail("tile_px must be 0 (auto) or a multiple of 64 in [64, 8192], got " +
                std::to_string(tile_px));
  }
  return true;
}

bool ComposeResources::Validate(std::string* why) const {
  if (!(std::isfinite(memory_budget_mb) && memory_budget_mb > 0.0)) {
    if (why != nullptr) *why = "memory_budget_mb must be positive and finite";
    return false;
  }
  return true;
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

Status CodedPanoramaSink::Begin(const CanvasBounds& canvas,
                                int num_channels,
                                PixelFormat source_format,
                                std::string* /*message*/) {
  width_px = canvas.width_px;
  height_px = canvas.height_px;
  channels = num_channels;
  format = depth_.value_or(source_format);
  samples.assign(static_cast<std::size_t>(width_px) * height_px * channels * BytesPerSample(format),
                 0);
  return Status::kOk;
}

std::optional<PixelFormat> CodedPanoramaSink::quantized_format() const {
  if (format == PixelFormat::kFloat32) return std::nullopt;
  return format;
}

Status CodedPanoramaSink::WriteRows(int y0, const Image& rows, std::string* /*message*/) {
  CONVEXSTITCH_CHECK(rows.width_px == width_px && rows.channels == channels && y0 >= 0 &&
                         y0 + rows.height_px <= height_px,
                     "rows do not fit the panorama");
  const std::size_t first = static_cast<std::size_t>(y0) * width_px * channels;
  if (format == PixelFormat::kFloat32) {
    std::memcpy(samples.data() + first * sizeof(float), rows.pixels.data(),
                rows.pixels.size() * sizeof(float));
  } else {
    // Clamped first, as RowWriter::Store before its ToCodes.
    std::vector<float> clamped(rows.pixels.size());
    for (std::size_t k = 0; k < clamped.size(); ++k) {
      clamped[k] = std::clamp(rows.pixels[k], 0.0f, 1.0f);
    }
    if (format == PixelFormat::kUInt8) {
      ToCodes(clamped.data(), clamped.size(), 255.0f, samples.data() + first);
    } else {
      ToCodes(clamped.data(), clamped.size(), 65535.0f,
              reinterpret_cast<std::uint16_t*>(samples.data()) + first);
    }
  }
  return Status::kOk;
}

Status CodedPanoramaSink::WriteCodeRows(int y0,
                                        int width,
                                        int rows,
                                        int num_channels,
                                        PixelFormat codes_format,
                                        const void* codes,
                                        std::string* message) {
  if (codes_format != format) {
    return PanoramaSink::WriteCodeRows(y0, width, rows, num_channels, codes_format, codes, message);
  }
  CONVEXSTITCH_CHECK(
      width == width_px && num_channels == channels && y0 >= 0 && y0 + rows <= height_px,
      "rows do not fit the panorama");
  const std::size_t row_bytes =
      static_cast<std::size_t>(width_px) * channels * BytesPerSample(format);
  std::memcpy(samples.data() + static_cast<std::size_t>(y0) * row_bytes, codes,
              static_cast<std::size_t>(rows) * row_bytes);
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

ComposeResult Compose(const std::vector<const ImageSource*>& sources,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options,
                      const ComposeResources& resources,
                      PanoramaSink* sink,
                      const std::vector<const ImageSource*>& previews) {
  ComposeResult result;
  if (!CheckArguments(sources, mapping, canvas, options, resources, sink, previews, &result)) {
    return result;
  }
  int channels = 0;
  PixelFormat format = PixelFormat::kUInt8;
  if (!OutputFormat(sources, &channels, &format, &result)) return result;
  if (!CheckFixedGains(options.fixed_gains, sources.size(), channels, &result)) return result;
  return Composition(sources, mapping, canvas, options, resources, sink, previews, channels, format)
      .Run();
}

ComposeResult Compose(const std::vector<const Image*>& images,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options,
                      const ComposeResources& resources) {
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
  ComposeResult result = Compose(pointers, mapping, canvas, options, resources, &sink);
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
