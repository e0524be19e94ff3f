// Bounded decoding of inputs: header limits before any pixel is decoded (decompression bombs),
// strip-wise area reduction of large files (io/area_reducer.h) against cv::INTER_AREA and
// against whole-file decoding, its memory, and lenient EXIF orientations.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "io/area_reducer.h"
#include "io/io_test_util.h"
#include "support/hostile_files.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

// A rotated or mirrored file is reduced in its stored frame and then turned upright, where whole
// decoding turns it first: the same weights in another order of float additions. Integer
// results may then round to the neighbouring code (rarely), float ones differ by rounding.
// The comparison is made on the float values k / 65535, whose representation error adds up to
// 0.01 code at 16 bits.
constexpr double kMaxCodeDifference = 1.01;
constexpr double kMinExactFraction = 0.99;
constexpr double kRotatedFloatTolerance = 1e-5;

class BoundedDecodeTest : public test::ScratchDirTest {
 protected:
  BoundedDecodeTest() : ScratchDirTest("convexstitch_bounded_decode_test_") {}
};

// Smooth content with detail at every scale (so that averaging is exercised) in [0, 1].
Image Procedural(int w, int h, int channels, PixelFormat format) {
  Image image = Image::Zeros(w, h, channels, format);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < channels; ++c) {
        const double v = 0.5 + 0.25 * std::sin(0.037 * x + 1.3 * c) * std::cos(0.051 * y) +
                         0.2 * std::sin(0.9 * x + 0.7 * y + c);
        image.at(x, y, c) = static_cast<float>(std::clamp(v, 0.0, 1.0));
      }
    }
  }
  if (format == PixelFormat::kUInt8 || format == PixelFormat::kUInt16) {
    const float code_max = format == PixelFormat::kUInt8 ? 255.0f : 65535.0f;
    for (float& v : image.pixels) v = std::round(v * code_max) / code_max;
  }
  return image;
}

TEST_F(BoundedDecodeTest, AreaReducerIsBitIdenticalToInterArea) {
  struct Case {
    int in_w, in_h, out_w, out_h, channels, band_rows;
  };
  const Case cases[] = {
      {97, 61, 13, 9, 1, 1},        // non-integer ratios
      {100, 80, 50, 40, 3, 7},      // exactly 2 x 2 (OpenCV's block average)
      {99, 60, 33, 20, 4, 3},       // 3 x 3 blocks
      {64, 48, 32, 48, 2, 5},       // 2 x 1 blocks
      {64, 48, 64, 12, 4, 48},      // one axis unscaled, the other 4 x
      {640, 48, 64, 13, 3, 9},      // one ratio whole (10), the other not
      {1000, 3, 7, 1, 2, 2},        // a thin strip
      {33, 33, 32, 32, 3, 5},       // barely reduced: slivers under 1e-3 px
      {641, 479, 211, 157, 3, 64},  // a typical registration ratio
      {300, 200, 10, 10, 5, 11},    // more channels than OpenCV's unrolled cases
  };
  for (const PixelFormat format :
       {PixelFormat::kUInt8, PixelFormat::kUInt16, PixelFormat::kFloat32}) {
    const int depth = format == PixelFormat::kUInt8    ? CV_8U
                      : format == PixelFormat::kUInt16 ? CV_16U
                                                       : CV_32F;
    const double code_max = format == PixelFormat::kUInt8    ? 255.0
                            : format == PixelFormat::kUInt16 ? 65535.0
                                                             : 1.0;
    for (const Case& c : cases) {
      SCOPED_TRACE(std::string(PixelFormatToString(format)) + " " + std::to_string(c.in_w) + "x" +
                   std::to_string(c.in_h) + " -> " + std::to_string(c.out_w) + "x" +
                   std::to_string(c.out_h) + " x " + std::to_string(c.channels) + " in bands of " +
                   std::to_string(c.band_rows));
      const Image values = Procedural(c.in_w, c.in_h, c.channels, format);
      // The file's units: codes for integer types.
      std::vector<float> samples(values.pixels.size());
      for (std::size_t k = 0; k < samples.size(); ++k) {
        samples[k] = static_cast<float>(std::round(values.pixels[k] * code_max * 1e6) / 1e6);
        if (format != PixelFormat::kFloat32) samples[k] = std::round(samples[k]);
      }
      internal::AreaReducer reducer(c.in_w, c.in_h, c.out_w, c.out_h, c.channels, format);
      std::vector<float> out(static_cast<std::size_t>(c.out_w) * c.out_h * c.channels, -1.0f);
      const std::size_t row_samples = static_cast<std::size_t>(c.in_w) * c.channels;
      for (int y = 0; y < c.in_h; y += c.band_rows) {
        const int rows = std::min(c.band_rows, c.in_h - y);
        reducer.AddRows(samples.data() + static_cast<std::size_t>(y) * row_samples, rows,
                        out.data());
      }
      EXPECT_EQ(reducer.rows_added(), c.in_h);
      cv::Mat src_float(c.in_h, c.in_w, CV_32FC(c.channels), samples.data());
      cv::Mat src;
      src_float.convertTo(src, CV_MAKETYPE(depth, c.channels));
      cv::Mat expected;
      cv::resize(src, expected, cv::Size(c.out_w, c.out_h), 0, 0, cv::INTER_AREA);
      cv::Mat expected_float;
      expected.convertTo(expected_float, CV_32FC(c.channels));
      std::size_t mismatches = 0;
      float worst = 0.0f;
      for (std::size_t k = 0; k < out.size(); ++k) {
        const float e = expected_float.ptr<float>()[k];
        if (out[k] != e) {
          ++mismatches;
          worst = std::max(worst, std::abs(out[k] - e));
        }
      }
      EXPECT_EQ(mismatches, 0u) << "largest difference " << worst;
    }
  }
}

// Writes `image` with OpenImageIO directly (tiles, orientation), as `type`.
void WriteFile(const std::string& path,
               const Image& image,
               OIIO::TypeDesc type,
               int orientation = 1,
               int tile_px = 0) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(image.width_px, image.height_px, image.channels, type);
  if (orientation != 1) spec.attribute("Orientation", orientation);
  if (tile_px > 0) spec.tile_width = spec.tile_height = tile_px;
  ASSERT_TRUE(out->open(path, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

TEST_F(BoundedDecodeTest, StripDecodingGivesTheWholeDecodesRegistrationImage) {
  struct Case {
    std::string name;
    PixelFormat format;
    OIIO::TypeDesc type;
    int orientation;
    int tile_px;
  };
  const Case cases[] = {
      {"rgb8.png", PixelFormat::kUInt8, OIIO::TypeDesc::UINT8, 1, 0},
      {"rgb16.tif", PixelFormat::kUInt16, OIIO::TypeDesc::UINT16, 1, 0},
      {"float.tif", PixelFormat::kFloat32, OIIO::TypeDesc::FLOAT, 1, 0},
      {"tiled.tif", PixelFormat::kUInt8, OIIO::TypeDesc::UINT8, 1, 64},
      {"o6.tif", PixelFormat::kUInt8, OIIO::TypeDesc::UINT8, 6, 0},
      {"o5.tif", PixelFormat::kUInt16, OIIO::TypeDesc::UINT16, 5, 0},
      {"o3.jpg", PixelFormat::kUInt8, OIIO::TypeDesc::UINT8, 3, 0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Image stored = Procedural(900, 700, 3, c.format);
    WriteFile(Path(c.name), stored, c.type, c.orientation, c.tile_px);
    LoadImageOptions whole_options;
    whole_options.max_megapixels = 0.05;
    const LoadImageResult whole = LoadImage(Path(c.name), whole_options);
    ASSERT_TRUE(whole.ok()) << whole.message;
    LoadImageOptions strip_options = whole_options;
    // Far below the file's 1.9 MB (8-bit) of codes: bands of a few rows.
    strip_options.max_decode_megabytes = 0.05;
    const LoadImageResult strips = LoadImage(Path(c.name), strip_options);
    ASSERT_TRUE(strips.ok()) << strips.message;
    ASSERT_EQ(strips.image.width_px, whole.image.width_px);
    ASSERT_EQ(strips.image.height_px, whole.image.height_px);
    EXPECT_EQ(strips.full_size.width_px, whole.full_size.width_px);
    EXPECT_EQ(strips.full_size.height_px, whole.full_size.height_px);
    EXPECT_EQ(strips.image.source_format, whole.image.source_format);
    const double code_max = c.format == PixelFormat::kUInt8    ? 255.0
                            : c.format == PixelFormat::kUInt16 ? 65535.0
                                                               : 1.0;
    double max_codes = 0.0;
    std::size_t exact = 0;
    for (std::size_t k = 0; k < whole.image.pixels.size(); ++k) {
      const double d = std::abs(double(strips.image.pixels[k]) - whole.image.pixels[k]) * code_max;
      max_codes = std::max(max_codes, d);
      exact += strips.image.pixels[k] == whole.image.pixels[k];
    }
    if (c.orientation == 1) {
      // Upright files: the registration image of whole decoding, bit for bit.
      EXPECT_EQ(exact, whole.image.pixels.size()) << "largest difference " << max_codes;
    } else if (c.format == PixelFormat::kFloat32) {
      EXPECT_LE(max_codes, kRotatedFloatTolerance);
    } else {
      EXPECT_LE(max_codes, kMaxCodeDifference);
      EXPECT_GE(double(exact) / double(whole.image.pixels.size()), kMinExactFraction);
    }
  }
}

TEST_F(BoundedDecodeTest, TruncatedFileFailsAtItsFirstMissingStrip) {
  const Image stored = Procedural(800, 600, 3, PixelFormat::kUInt8);
  LoadImageOptions options;
  options.max_megapixels = 0.05;
  options.max_decode_megabytes = 0.1;  // Bands of ~20 rows.
  // A JPEG cut in half: the first bands decode, the first band past the cut fails (libjpeg
  // would fill it with grey and only warn).
  ASSERT_TRUE(SaveImage(Path("full.jpg"), stored).ok());
  std::ifstream in(Path("full.jpg"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(Path("cut.jpg"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const LoadImageResult loaded = LoadImage(Path("cut.jpg"), options);
  EXPECT_EQ(loaded.status, Status::kIoError);
  EXPECT_NE(loaded.message.find(Path("cut.jpg")), std::string::npos) << loaded.message;
  const std::size_t at = loaded.message.find("cannot decode rows ");
  ASSERT_NE(at, std::string::npos) << loaded.message;
  const int first_failing_row = std::stoi(loaded.message.substr(at + 19));
  EXPECT_GT(first_failing_row, 0) << loaded.message;  // The bands before the cut decoded.
  EXPECT_LT(first_failing_row, 600) << loaded.message;
  // A PNG cut in half is refused before any decoding: its IDAT chunk declares more bytes than
  // the file holds (oiio_helpers.h DeclaredLengthPastEnd).
  ASSERT_TRUE(SaveImage(Path("full.png"), stored).ok());
  std::ifstream png_in(Path("full.png"), std::ios::binary);
  const std::string png((std::istreambuf_iterator<char>(png_in)), std::istreambuf_iterator<char>());
  std::ofstream(Path("cut.png"), std::ios::binary) << png.substr(0, png.size() / 2);
  const LoadImageResult cut_png = LoadImage(Path("cut.png"), options);
  EXPECT_EQ(cut_png.status, Status::kIoError);
  EXPECT_NE(cut_png.message.find("past the end"), std::string::npos) << cut_png.message;
}

// Peak resident memory of `work` run in a child process, above the child's resident memory
// when it starts (Linux: /proc/self/clear_refs 5 resets the peak to the current size).
double ChildPeakMegabytes(const std::function<bool()>& work) {
  int fds[2];
  if (pipe(fds) != 0) return -1.0;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const auto status_kb = [](const char* key) {
      std::ifstream status("/proc/self/status");
      std::string line;
      while (std::getline(status, line)) {
        if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::string(key).size()));
      }
      return -1.0;
    };
    std::ofstream("/proc/self/clear_refs") << "5";
    const double start_kb = status_kb("VmRSS:");
    const bool ok = work();
    const double peak_mb = ok ? (status_kb("VmHWM:") - start_kb) / 1024.0 : -1.0;
    const ssize_t written = write(fds[1], &peak_mb, sizeof(peak_mb));
    _exit(written == sizeof(peak_mb) ? 0 : 1);
  }
  close(fds[1]);
  double peak_mb = -1.0;
  if (read(fds[0], &peak_mb, sizeof(peak_mb)) != sizeof(peak_mb)) peak_mb = -1.0;
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return peak_mb;
}

TEST_F(BoundedDecodeTest, StripDecodingBoundsThePeakMemory) {
  if (test::kSanitizerBuild) {
    // ASan keeps freed blocks in a quarantine (256 MB by default) and adds shadow memory and
    // redzones, so resident memory says nothing about what the code allocates (83 MB for a
    // 16 MB bound in strips, 225 MB whole). The bound is measured in the other builds; every
    // other property of strip decoding runs under the sanitizers.
    GTEST_SKIP() << "resident memory is not measurable under AddressSanitizer";
  }
  // A 30 MP RGB scan: 90 MB of codes decoded whole, which a 16 MB bound must not need.
  constexpr int kW = 6000, kH = 5000;
  constexpr double kBoundMb = 16.0;
  // The registration image (0.6 MP RGB, as float: 7.2 MB), OpenImageIO's and libpng's own
  // buffers and allocator slack.
  constexpr double kResultAndSlackMb = 16.0;
  const double codes_mb = double(kW) * kH * 3 / 1e6;
  {
    const Image scan = Procedural(kW, kH, 3, PixelFormat::kUInt8);
    SaveImageOptions save;
    save.deflate_level = 1;
    ASSERT_TRUE(SaveImage(Path("scan.png"), scan, save).ok());
  }
  const auto load = [this](double bound_mb) {
    return [this, bound_mb] {
      LoadImageOptions options;
      options.max_megapixels = 0.6;
      options.max_decode_megabytes = bound_mb;
      const LoadImageResult loaded = LoadImage(Path("scan.png"), options);
      return loaded.ok() && loaded.full_size.width_px == kW && loaded.full_size.height_px == kH;
    };
  };
  const double bounded_mb = ChildPeakMegabytes(load(kBoundMb));
  const double whole_mb = ChildPeakMegabytes(load(0.0));
  std::printf("peak above start: %.1f MB in strips (bound %.0f MB), %.1f MB whole\n", bounded_mb,
              kBoundMb, whole_mb);
  ASSERT_GE(bounded_mb, 0.0);
  EXPECT_LE(bounded_mb, kBoundMb + kResultAndSlackMb);
  // The test can fail: decoding whole needs the codes.
  EXPECT_GE(whole_mb, codes_mb);
}

TEST_F(BoundedDecodeTest, DecompressionBombsAreRefusedFromTheHeader) {
  ASSERT_TRUE(test::WritePngBomb(Path("bomb.png"), 60000, 60000));
  ASSERT_TRUE(test::WriteJpegBomb(Path("bomb.jpg"), 65000, 65000));
  for (const std::string name : {"bomb.png", "bomb.jpg"}) {
    SCOPED_TRACE(name);
    for (const double work_megapixels : {0.0, 0.6}) {
      LoadImageOptions options;
      options.max_megapixels = work_megapixels;
      const LoadImageResult loaded = LoadImage(Path(name), options);
      EXPECT_EQ(loaded.status, Status::kInvalidInput);
      const std::string size = name == "bomb.png" ? "60000 x 60000 px" : "65000 x 65000 px";
      EXPECT_NE(loaded.message.find(size), std::string::npos) << loaded.message;
      EXPECT_NE(loaded.message.find("max_input_megapixels"), std::string::npos) << loaded.message;
    }
    // The decoded-pixel cache opens headers only; the pipeline checks the same limit there.
    ImageSourceCache cache(16.0);
    EXPECT_TRUE(cache.Open(Path(name)).ok());
  }
  // The limit is an option: 0 lifts it, and a lower one refuses a normal file.
  ASSERT_TRUE(SaveImage(Path("small.png"), Procedural(300, 200, 3, PixelFormat::kUInt8)).ok());
  LoadImageOptions strict;
  strict.max_input_megapixels = 0.05;
  const LoadImageResult refused = LoadImage(Path("small.png"), strict);
  EXPECT_EQ(refused.status, Status::kInvalidInput);
  EXPECT_NE(refused.message.find("300 x 200 px"), std::string::npos) << refused.message;
  strict.max_input_megapixels = 0.06;
  EXPECT_TRUE(LoadImage(Path("small.png"), strict).ok());
  LoadImageOptions bad;
  bad.max_input_megapixels = -1.0;
  EXPECT_EQ(LoadImage(Path("small.png"), bad).status, Status::kInvalidOptions);
}

TEST_F(BoundedDecodeTest, MislabelledFilesAreRefusedNotProbedByEveryReader) {
  // Only the extension's reader opens a file: OpenImageIO's fallback would hand a file that
  // reader refuses to every other reader, some of which abort the process on hostile data
  // (tests/fuzz/regressions/image_load/rla_reader_asserts_invalid_channel_type).
  ASSERT_TRUE(SaveImage(Path("photo.png"), Procedural(64, 48, 3, PixelFormat::kUInt8)).ok());
  std::filesystem::copy_file(Path("photo.png"), Path("photo.jpg"));
  const LoadImageResult loaded = LoadImage(Path("photo.jpg"));
  EXPECT_EQ(loaded.status, Status::kIoError);
  EXPECT_NE(loaded.message.find("the file is png, not jpeg"), std::string::npos) << loaded.message;
  ImageSourceCache cache(16.0);
  EXPECT_FALSE(cache.Open(Path("photo.jpg")).ok());
  std::filesystem::copy_file(Path("photo.png"), Path("photo.xyz"));
  const LoadImageResult unknown = LoadImage(Path("photo.xyz"));
  EXPECT_EQ(unknown.status, Status::kIoError);
  EXPECT_NE(unknown.message.find("no image reader"), std::string::npos) << unknown.message;
  // The correctly named file loads.
  EXPECT_TRUE(LoadImage(Path("photo.png")).ok());
}

TEST_F(BoundedDecodeTest, OutOfRangeOrientationIsUsedAsStoredWithAWarning) {
  const Image stored = Procedural(40, 30, 3, PixelFormat::kUInt8);
  for (const int orientation : {0, 9}) {
    const std::string path = Path("o" + std::to_string(orientation) + ".jpg");
    WriteFile(path, stored, OIIO::TypeDesc::UINT8, orientation);
    const LoadImageResult loaded = LoadImage(path);
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    EXPECT_EQ(loaded.file_orientation, 1);
    EXPECT_EQ(loaded.image.width_px, 40);
    EXPECT_EQ(loaded.image.height_px, 30);
    ASSERT_EQ(loaded.warnings.size(), 1u);
    EXPECT_NE(loaded.warnings[0].find("orientation " + std::to_string(orientation)),
              std::string::npos)
        << loaded.warnings[0];
    ImageSourceCache cache(16.0);
    const ImageSourceCache::OpenResult opened = cache.Open(path);
    ASSERT_TRUE(opened.ok()) << opened.message;
    EXPECT_EQ(opened.source->width_px(), 40);
  }
  // An upright file has no warning.
  WriteFile(Path("o1.jpg"), stored, OIIO::TypeDesc::UINT8, 1);
  EXPECT_TRUE(LoadImage(Path("o1.jpg")).warnings.empty());
}

}  // namespace
}  // namespace convexstitch
