// Stitch from and into memory: image views instead of files, the panorama kept at its depth,
// and a progress callback that cancels (core/progress.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "convexstitch/core/progress.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/pipeline.h"
#include "support/synthetic_panorama.h"
#include "support/temp_dir_test.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

class PipelineMemoryTest : public test::TempDirTest {};

// The 8-bit codes of a PNG, as a caller's buffer would hold them, with `pad_bytes` of padding
// at the end of each row (a crop of a larger array).
struct CodeBuffer {
  std::vector<std::uint8_t> bytes;
  ImageView view;
};
CodeBuffer ReadCodes(const std::string& path, int pad_bytes) {
  const LoadImageResult loaded = LoadImage(path);
  EXPECT_TRUE(loaded.ok()) << loaded.message;
  const Image& image = loaded.image;
  const std::size_t row = static_cast<std::size_t>(image.width_px) * image.channels;
  CodeBuffer buffer;
  buffer.bytes.assign((row + pad_bytes) * image.height_px, 0xAB);
  for (int y = 0; y < image.height_px; ++y) {
    for (std::size_t k = 0; k < row; ++k) {
      const float v = image.pixels[static_cast<std::size_t>(y) * row + k];
      buffer.bytes[y * (row + pad_bytes) + k] = static_cast<std::uint8_t>(std::lround(v * 255.0f));
    }
  }
  buffer.view = {.data = buffer.bytes.data(),
                 .width_px = image.width_px,
                 .height_px = image.height_px,
                 .channels = image.channels,
                 .format = PixelFormat::kUInt8,
                 .row_stride_bytes = static_cast<std::ptrdiff_t>(row + pad_bytes),
                 .orientation = 1};
  return buffer;
}

// A sink that writes the panorama with ImageWriter (as the CLI's FileSink) and finishes it.
class WriterSink final : public PanoramaSink {
 public:
  WriterSink(std::string path, ImageWriterOptions options)
      : path_(std::move(path)), options_(std::move(options)) {}
  Status Begin(const CanvasBounds& canvas,
               int channels,
               PixelFormat format,
               std::string* message) override {
    ImageWriter::OpenResult opened =
        ImageWriter::Open(path_, canvas.width_px, canvas.height_px, channels, format, options_);
    if (!opened.ok()) *message = opened.message;
    writer_ = std::move(opened.writer);
    return opened.status;
  }
  Status WriteRows(int y0, const Image& rows, std::string* message) override {
    return writer_->WriteRows(y0, rows, message);
  }
  std::optional<PixelFormat> quantized_format() const override {
    if (!writer_ || writer_->written_format() == PixelFormat::kFloat32) return std::nullopt;
    return writer_->written_format();
  }
  Status WriteCodeRows(int y0,
                       int /*width_px*/,
                       int rows,
                       int /*channels*/,
                       PixelFormat format,
                       const void* codes,
                       std::string* message) override {
    return writer_->WriteCodeRows(y0, rows, format, codes, message);
  }
  Status Finish(std::string* message) { return writer_->Finish(message); }

 private:
  std::string path_;
  ImageWriterOptions options_;
  std::unique_ptr<ImageWriter> writer_;
};

TEST_F(PipelineMemoryTest, ViewInputsGiveTheFileInputsPanorama) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 21);
  const std::vector<std::string> paths = WriteViews(truth.views);
  std::vector<CodeBuffer> buffers;
  std::vector<StitchInput> inputs;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    buffers.push_back(ReadCodes(paths[i], static_cast<int>(7 * i)));  // Strides 960, 967, 974.
  }
  for (std::size_t i = 0; i < paths.size(); ++i) {
    inputs.push_back({.path = i == 0 ? "first" : "", .view = buffers[i].view});
  }
  const StitchResult from_files = Stitch(paths);
  const StitchResult from_views = Stitch(inputs);
  ASSERT_TRUE(from_files.ok()) << from_files.message;
  ASSERT_TRUE(from_views.ok()) << from_views.message;
  EXPECT_EQ(from_views.inputs[0].path, "first");
  EXPECT_EQ(from_views.inputs[1].path, "memory:1");
  ASSERT_EQ(from_views.pairs.size(), from_files.pairs.size());
  for (std::size_t k = 0; k < from_files.pairs.size(); ++k) {
    EXPECT_EQ(from_views.pairs[k].num_inliers, from_files.pairs[k].num_inliers);
  }
  ASSERT_TRUE(from_views.panoramas[0].rendered);
  const Image& a = from_files.panoramas[0].composed.panorama;
  const Image& b = from_views.panoramas[0].composed.panorama;
  ASSERT_EQ(a.width_px, b.width_px);
  ASSERT_EQ(a.height_px, b.height_px);
  EXPECT_EQ(a.pixels, b.pixels);  // Bit-identical: same codes, plan and reads.
}

TEST_F(PipelineMemoryTest, InvalidViewIsAnInputLeftOutWithItsReason) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 21);
  const std::vector<std::string> paths = WriteViews(truth.views);
  std::vector<CodeBuffer> buffers;
  std::vector<StitchInput> inputs;
  for (const std::string& path : paths) buffers.push_back(ReadCodes(path, 0));
  for (const CodeBuffer& buffer : buffers) inputs.push_back({.path = "", .view = buffer.view});
  inputs[2].view->channels = 7;
  const StitchResult result = Stitch(inputs);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_FALSE(result.inputs[2].used);
  EXPECT_NE(result.inputs[2].reason.find("channels must be 1, 2, 3 or 4"), std::string::npos)
      << result.inputs[2].reason;
}

// Orientation 3 (180 degrees): the stored rows and columns reversed read back upright.
TEST_F(PipelineMemoryTest, ViewSourceTurnsAnOrientedViewUpright) {
  constexpr int kW = 5, kH = 3, kC = 2;
  std::vector<std::uint16_t> upright(kW * kH * kC), stored(kW * kH * kC);
  for (int i = 0; i < kW * kH * kC; ++i) upright[i] = static_cast<std::uint16_t>(1000 + 7 * i);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      for (int c = 0; c < kC; ++c) {
        stored[(y * kW + x) * kC + c] = upright[((kH - 1 - y) * kW + (kW - 1 - x)) * kC + c];
      }
    }
  }
  const ImageViewSource source({.data = stored.data(),
                                .width_px = kW,
                                .height_px = kH,
                                .channels = kC,
                                .format = PixelFormat::kUInt16,
                                .row_stride_bytes = 0,
                                .orientation = 3});
  std::vector<std::uint16_t> read(upright.size());
  ASSERT_EQ(source.ReadRegionNative(0, 0, kW, kH, read.data(), nullptr), Status::kOk);
  EXPECT_EQ(read, upright);
  std::vector<float> values(upright.size());
  ASSERT_EQ(source.ReadRegion(0, 0, kW, kH, values.data(), nullptr), Status::kOk);
  EXPECT_FLOAT_EQ(values[3], upright[3] / 65535.0f);
}

TEST_F(PipelineMemoryTest, InMemoryPanoramaEqualsTheWrittenFile) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 45);
  const std::vector<std::string> paths = WriteViews(truth.views);
  for (const PixelFormat depth : {PixelFormat::kUInt8, PixelFormat::kUInt16}) {
    SCOPED_TRACE(std::string(PixelFormatToString(depth)));
    const std::string file =
        (dir_ / ("pano_" + std::string(PixelFormatToString(depth)) + ".png")).string();
    std::unique_ptr<WriterSink> writer;
    const StitchResult written = Stitch(paths, {}, {}, [&](const StitchPanorama&) {
      writer = std::make_unique<WriterSink>(file, ImageWriterOptions{.format = depth});
      return writer.get();
    });
    ASSERT_TRUE(written.ok()) << written.message;
    std::string why;
    ASSERT_EQ(writer->Finish(&why), Status::kOk) << why;
    std::unique_ptr<CodedPanoramaSink> memory;
    const StitchResult kept = Stitch(paths, {}, {}, [&](const StitchPanorama&) {
      memory = std::make_unique<CodedPanoramaSink>(depth);
      return memory.get();
    });
    ASSERT_TRUE(kept.ok()) << kept.message;
    const LoadImageResult loaded = LoadImage(file);
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    ASSERT_EQ(memory->format, depth);
    ASSERT_EQ(memory->width_px, loaded.image.width_px);
    ASSERT_EQ(memory->height_px, loaded.image.height_px);
    ASSERT_EQ(memory->channels, loaded.image.channels);
    const std::size_t count = loaded.image.pixels.size();
    ASSERT_EQ(memory->samples.size(), count * BytesPerSample(depth));
    std::vector<float> values(count);
    CodesToValues(depth, memory->samples.data(), count, values.data());
    std::size_t differing = 0;
    for (std::size_t k = 0; k < count; ++k) differing += values[k] != loaded.image.pixels[k];
    EXPECT_EQ(differing, 0u);
  }
}

// Cancelling in each stage: kCancelled, nothing rendered, the sink never finished, and the
// callback not called again once it said stop.
TEST_F(PipelineMemoryTest, CancelInEveryStageStopsWithCancelled) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 47);
  const std::vector<std::string> paths = WriteViews(truth.views);
  for (const std::string stop_at :
       {"load+features", "match", "align", "compose", "compose pass 1", "compose pass 2"}) {
    SCOPED_TRACE(stop_at);
    bool stopped = false;
    int calls_after_stop = 0;
    bool reached = false;
    const StitchProgress progress = [&](const std::string& stage, int done, int /*total*/) {
      if (stopped) ++calls_after_stop;
      // "compose pass 2" only after a row: cancels mid-way through the output.
      const bool here = stage.rfind(stop_at, 0) == 0 && (stop_at != "compose pass 2" || done > 0);
      if (here) reached = stopped = true;
      return !here;
    };
    int sinks_made = 0;
    std::unique_ptr<CodedPanoramaSink> sink;
    const StitchResult result = Stitch(paths, {}, progress, [&](const StitchPanorama&) {
      ++sinks_made;
      sink = std::make_unique<CodedPanoramaSink>();
      return sink.get();
    });
    ASSERT_TRUE(reached);
    EXPECT_EQ(result.status, Status::kCancelled) << result.message;
    EXPECT_EQ(StatusToString(result.status), "cancelled");
    EXPECT_EQ(calls_after_stop, 0);
    for (const StitchPanorama& pano : result.panoramas) EXPECT_FALSE(pano.rendered);
    if (stop_at.rfind("compose pass", 0) == 0) {
      EXPECT_EQ(sinks_made, 1);
    }
  }
}

// Cancel() from another thread (or before the run): the stages stop at their first check.
TEST_F(PipelineMemoryTest, CancelWithoutACallbackFunction) {
  const test::PlanarViews truth = test::MakePlanarViews(2, 320, 240, 0.5, 49);
  const std::vector<std::string> paths = WriteViews(truth.views);
  const StitchProgress progress = ProgressCallback::MakeCancellable();
  progress.Cancel();
  const StitchResult result = Stitch(paths, {}, progress);
  EXPECT_EQ(result.status, Status::kCancelled);
  EXPECT_EQ(result.inputs[0].reason, kCancelledReason);
}

}  // namespace
}  // namespace convexstitch
