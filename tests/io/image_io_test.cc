// Tests of the io module: file round trips, EXIF orientation, failure reporting, atomic saves,
// grayscale conversion and resizing. All images are generated here; files go to a temp dir.
#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "io_test_util.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// Integer samples come back as k / (2^bits - 1) computed by OpenImageIO; allow a quarter of a
// quantisation step so that a one-ulp difference in the float conversion does not matter while
// an off-by-one code would.
constexpr float kQuarterStep8 = 0.25f / 255.0f;
constexpr float kQuarterStep16 = 0.25f / 65535.0f;
// Downscaled loads average integer codes with cv::INTER_AREA's fixed-point weights: beyond
// the half-code rounding, float rounding of the averages.
constexpr double kDownscaleTolerance = 1e-6;
// Signed codes k come back as k / (2^(bits-1) - 1) computed by OpenImageIO in float.
constexpr float kSignedValueTolerance = 1e-6f;

class ImageIoTest : public test::ScratchDirTest {
 protected:
  ImageIoTest() : ScratchDirTest("convexstitch_io_test_") {}
};

using test::QuantizedImage;

float MaxAbsDifference(const Image& a, const Image& b) {
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  float max_diff = 0.0f;
  for (std::size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i) {
    max_diff = std::max(max_diff, std::abs(a.pixels[i] - b.pixels[i]));
  }
  return max_diff;
}

SaveImageOptions WithFormat(PixelFormat format) {
  SaveImageOptions options;
  options.format = format;
  return options;
}

SaveImageOptions WithQuality(int jpeg_quality) {
  SaveImageOptions options;
  options.jpeg_quality = jpeg_quality;
  return options;
}

void ExpectSameShape(const Image& a, const Image& b) {
  EXPECT_EQ(a.width_px, b.width_px);
  EXPECT_EQ(a.height_px, b.height_px);
  EXPECT_EQ(a.channels, b.channels);
}

TEST_F(ImageIoTest, Png8BitRoundTripIsExact) {
  const Image image = QuantizedImage(37, 23, 3, 255, PixelFormat::kUInt8, 1);
  const SaveImageResult saved = SaveImage(Path("a.png"), image);
  ASSERT_TRUE(saved.ok()) << saved.message;
  EXPECT_EQ(saved.written_format, PixelFormat::kUInt8);
  const LoadImageResult loaded = LoadImage(Path("a.png"));
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  EXPECT_EQ(loaded.format_name, "png");
  EXPECT_EQ(loaded.image.source_format, PixelFormat::kUInt8);
  ExpectSameShape(loaded.image, image);
  EXPECT_LT(MaxAbsDifference(loaded.image, image), kQuarterStep8);
}

TEST_F(ImageIoTest, SixteenBitPngAndTiffKeepValuesThatEightBitsCannotRepresent) {
  const Image image = QuantizedImage(31, 17, 1, 65535, PixelFormat::kUInt16, 2);
  // The data must really need 16 bits, or the test would pass for an 8-bit file too.
  int off_8bit_grid = 0;
  for (float v : image.pixels) {
    if (std::abs(v * 255.0f - std::round(v * 255.0f)) > 0.01f) ++off_8bit_grid;
  }
  ASSERT_GT(off_8bit_grid, static_cast<int>(image.pixels.size()) / 2);
  for (const char* name : {"b.png", "b.tif"}) {
    SCOPED_TRACE(name);
    const SaveImageResult saved = SaveImage(Path(name), image);
    ASSERT_TRUE(saved.ok()) << saved.message;
    EXPECT_EQ(saved.written_format, PixelFormat::kUInt16);
    const LoadImageResult loaded = LoadImage(Path(name));
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    EXPECT_EQ(loaded.image.source_format, PixelFormat::kUInt16);
    ExpectSameShape(loaded.image, image);
    EXPECT_LT(MaxAbsDifference(loaded.image, image), kQuarterStep16);
  }
}

TEST_F(ImageIoTest, FloatExrAndTiffRoundTripsAreBitExactIncludingHdrValues) {
  Image image = Image::Zeros(19, 11, 3, PixelFormat::kFloat32);
  std::mt19937 rng(3);
  for (float& v : image.pixels) v = static_cast<float>(rng() % 100000) / 9999.0f - 2.0f;
  image.pixels[0] = 1234.5678f;  // HDR
  image.pixels[1] = -0.001234f;  // negative
  image.pixels[2] = 1e-7f;       // tiny
  for (const char* name : {"c.exr", "c.tif"}) {
    SCOPED_TRACE(name);
    const SaveImageResult saved = SaveImage(Path(name), image);
    ASSERT_TRUE(saved.ok()) << saved.message;
    EXPECT_EQ(saved.written_format, PixelFormat::kFloat32);
    const LoadImageResult loaded = LoadImage(Path(name));
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    EXPECT_EQ(loaded.image.source_format, PixelFormat::kFloat32);
    ExpectSameShape(loaded.image, image);
    EXPECT_EQ(loaded.image.pixels, image.pixels);
  }
}

TEST_F(ImageIoTest, DefaultDepthFollowsTheFileFormatAndExplicitDepthIsEnforced) {
  Image image = QuantizedImage(8, 8, 3, 65535, PixelFormat::kFloat32, 4);
  EXPECT_EQ(SaveImage(Path("f.png"), image).written_format, PixelFormat::kUInt16);
  image.source_format = PixelFormat::kUInt16;
  EXPECT_EQ(SaveImage(Path("g.jpg"), image).written_format, PixelFormat::kUInt8);
  image.source_format = PixelFormat::kUInt8;
  EXPECT_EQ(SaveImage(Path("h.exr"), image).written_format, PixelFormat::kFloat32);
  EXPECT_EQ(SaveImage(Path("i.tif"), image, WithFormat(PixelFormat::kUInt16)).written_format,
            PixelFormat::kUInt16);
  EXPECT_EQ(LoadImage(Path("i.tif")).image.source_format, PixelFormat::kUInt16);

  // PNG cannot store float samples: explicit request fails and leaves nothing behind.
  const auto before = DirEntries();
  const SaveImageResult r = SaveImage(Path("j.png"), image, WithFormat(PixelFormat::kFloat32));
  EXPECT_EQ(r.status, Status::kInvalidOptions);
  EXPECT_NE(r.message.find("float32"), std::string::npos) << r.message;
  EXPECT_EQ(DirEntries(), before);
}

TEST_F(ImageIoTest, JpegQualityOptionChangesSizeAndHighQualityIsClose) {
  const Image image = QuantizedImage(64, 64, 3, 255, PixelFormat::kUInt8, 5);
  ASSERT_TRUE(SaveImage(Path("q10.jpg"), image, WithQuality(10)).ok());
  ASSERT_TRUE(SaveImage(Path("q100.jpg"), image, WithQuality(100)).ok());
  EXPECT_LT(fs::file_size(Path("q10.jpg")), fs::file_size(Path("q100.jpg")));
  // Smooth content is needed for a meaningful closeness check: a horizontal ramp.
  Image ramp = Image::Zeros(64, 64, 1, PixelFormat::kUInt8);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) ramp.at(x, y) = static_cast<float>(x) / 63.0f;
  ASSERT_TRUE(SaveImage(Path("ramp.jpg"), ramp, WithQuality(100)).ok());
  const LoadImageResult loaded = LoadImage(Path("ramp.jpg"));
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  EXPECT_EQ(loaded.format_name, "jpeg");
  EXPECT_LT(MaxAbsDifference(loaded.image, ramp), 3.0f / 255.0f);
  EXPECT_EQ(SaveImage(Path("bad.jpg"), image, WithQuality(0)).status, Status::kInvalidOptions);
  EXPECT_FALSE(fs::exists(Path("bad.jpg")));
}

// Writes an image with EXIF Orientation directly through OpenImageIO (SaveImage never writes
// orientation tags), as `type` samples.
void WriteWithOrientation(const std::string& path,
                          const Image& image,
                          int orientation,
                          OIIO::TypeDesc type = OIIO::TypeDesc::UINT8) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(image.width_px, image.height_px, image.channels, type);
  spec.attribute("Orientation", orientation);
  ASSERT_TRUE(out->open(path, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

TEST_F(ImageIoTest, ExifOrientationSixIsHonoured) {
  // Stored 40 x 30; orientation 6 means "rotate 90 degrees clockwise for display", so the
  // upright image is 30 x 40 and stored (x, y) appears at (H - 1 - y, x).
  constexpr int kW = 40, kH = 30;
  const int marker_x = 3, marker_y = 7;
  Image stored = Image::Zeros(kW, kH, 1, PixelFormat::kUInt8);
  stored.at(marker_x, marker_y) = 1.0f;
  WriteWithOrientation(Path("o6.tif"), stored, 6);

  const LoadImageResult upright = LoadImage(Path("o6.tif"));
  ASSERT_TRUE(upright.ok()) << upright.message;
  EXPECT_EQ(upright.file_orientation, 6);
  EXPECT_EQ(upright.file_width_px, kW);
  EXPECT_EQ(upright.file_height_px, kH);
  ASSERT_EQ(upright.image.width_px, kH);
  ASSERT_EQ(upright.image.height_px, kW);
  const int expected_x = kH - 1 - marker_y, expected_y = marker_x;
  for (int y = 0; y < upright.image.height_px; ++y) {
    for (int x = 0; x < upright.image.width_px; ++x) {
      EXPECT_EQ(upright.image.at(x, y), (x == expected_x && y == expected_y) ? 1.0f : 0.0f)
          << "at " << x << "," << y;
    }
  }

  const LoadImageResult raw = LoadImage(Path("o6.tif"), {.apply_orientation = false});
  ASSERT_TRUE(raw.ok()) << raw.message;
  EXPECT_EQ(raw.image.width_px, kW);
  EXPECT_EQ(raw.image.at(marker_x, marker_y), 1.0f);

  // JPEG carries the tag in EXIF; lossy, so use a 8 x 8 marker block and a threshold.
  Image block = Image::Zeros(64, 48, 1, PixelFormat::kUInt8);
  for (int y = 8; y < 16; ++y)
    for (int x = 0; x < 8; ++x) block.at(x, y) = 1.0f;
  WriteWithOrientation(Path("o6.jpg"), block, 6);
  const LoadImageResult jpeg = LoadImage(Path("o6.jpg"));
  ASSERT_TRUE(jpeg.ok()) << jpeg.message;
  EXPECT_EQ(jpeg.file_orientation, 6);
  ASSERT_EQ(jpeg.image.width_px, 48);
  ASSERT_EQ(jpeg.image.height_px, 64);
  // Block centre (3.5, 11.5) -> (47 - 11.5, 3.5) = (35.5, 3.5).
  EXPECT_GT(jpeg.image.at(35, 3), 0.8f);
  EXPECT_LT(jpeg.image.at(3, 11), 0.2f);
}

// A downscaled load (max_megapixels) equals the full load resized, up to the rounding of the
// area averages to whole codes (half a code), in every orientation, and reports the full size.
TEST_F(ImageIoTest, DownscaledLoadEqualsResizedFullLoad) {
  constexpr int kW = 300, kH = 200;
  constexpr double kMegapixels = 0.012;  // 134 x 89.
  std::mt19937 rng(23);
  Image stored = Image::Zeros(kW, kH, 3, PixelFormat::kUInt8);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      for (int c = 0; c < 3; ++c) {
        const double v = 0.5 + 0.3 * std::sin(0.05 * x + c) * std::cos(0.07 * y) +
                         static_cast<double>(rng() % 20) / 255.0;
        stored.at(x, y, c) = static_cast<float>(std::round(std::clamp(v, 0.0, 1.0) * 255) / 255);
      }
    }
  }
  using Case = std::pair<int, OIIO::TypeDesc>;
  for (const auto& [orientation, type] :
       {Case{1, OIIO::TypeDesc::UINT8}, Case{6, OIIO::TypeDesc::UINT8},
        Case{1, OIIO::TypeDesc::UINT16}, Case{8, OIIO::TypeDesc::FLOAT}}) {
    SCOPED_TRACE("orientation " + std::to_string(orientation) + " type " + type.c_str());
    const std::string path = Path("d" + std::to_string(orientation) + type.c_str() + ".tif");
    WriteWithOrientation(path, stored, orientation, type);
    const LoadImageResult full = LoadImage(path);
    ASSERT_TRUE(full.ok()) << full.message;
    LoadImageOptions options;
    options.max_megapixels = kMegapixels;
    const LoadImageResult small = LoadImage(path, options);
    ASSERT_TRUE(small.ok()) << small.message;
    EXPECT_EQ(small.full_size.width_px, full.image.width_px);
    EXPECT_EQ(small.full_size.height_px, full.image.height_px);
    EXPECT_EQ(small.image.source_format, full.image.source_format);
    const Image expected = ResizeToMegapixels(full.image, kMegapixels);
    ASSERT_EQ(small.image.width_px, expected.width_px);
    ASSERT_EQ(small.image.height_px, expected.height_px);
    const double half_code = type == OIIO::TypeDesc::UINT8    ? 0.5 / 255.0
                             : type == OIIO::TypeDesc::UINT16 ? 0.5 / 65535.0
                                                              : 0.0;
    double max_error = 0.0;
    for (std::size_t k = 0; k < expected.pixels.size(); ++k) {
      max_error = std::max(
          max_error, std::abs(static_cast<double>(small.image.pixels[k]) - expected.pixels[k]));
    }
    // cv::INTER_AREA's fixed-point weights on integer data add a little to the rounding.
    EXPECT_LE(max_error, half_code + kDownscaleTolerance) << max_error;
  }
  LoadImageOptions bad;
  bad.max_megapixels = -1.0;
  std::string why;
  EXPECT_FALSE(bad.Validate(&why));
  EXPECT_EQ(LoadImage(Path("none.tif"), bad).status, Status::kInvalidOptions);
}

// Where the EXIF / TIFF 6 standard displays stored pixel (x, y) of a w x h file, written out
// from the tag's definition ("the 0th row represents the visual ..., the 0th column the visual
// ..."), independently of the library's own (inverse) map.
struct Displayed {
  int x;
  int y;
};
Displayed DisplayedPixelOfStored(int orientation, int w, int h, int x, int y) {
  switch (orientation) {
    case 1:  // Row 0 top, column 0 left.
      return {x, y};
    case 2:  // Row 0 top, column 0 right: mirror horizontally.
      return {w - 1 - x, y};
    case 3:  // Row 0 bottom, column 0 right: rotate 180 degrees.
      return {w - 1 - x, h - 1 - y};
    case 4:  // Row 0 bottom, column 0 left: mirror vertically.
      return {x, h - 1 - y};
    case 5:  // Row 0 left, column 0 top: transpose.
      return {y, x};
    case 6:  // Row 0 right, column 0 top: rotate 90 degrees clockwise.
      return {h - 1 - y, x};
    case 7:  // Row 0 right, column 0 bottom: transverse.
      return {h - 1 - y, w - 1 - x};
    case 8:  // Row 0 left, column 0 bottom: rotate 90 degrees counter-clockwise.
      return {y, w - 1 - x};
    default:
      ADD_FAILURE() << "orientation " << orientation;
      return {x, y};
  }
}

int Code16(float v) { return static_cast<int>(std::lround(v * 65535.0f)); }

TEST_F(ImageIoTest, AllEightExifOrientationsFollowTheStandard) {
  // Ground truth: every stored pixel of a non-square 16-bit TIFF carries its own coordinates
  // (R = (x + 1) * 1000, G = (y + 1) * 1000 as 16-bit codes, B = 7 as a constant), so the
  // upright image shows exactly where each stored pixel went. Orientations 5 and 7 are the
  // ones OpenImageIO 2.4's reorient() swaps (OpenImageIO issue #4661).
  constexpr int kW = 13, kH = 7;
  Image stored = Image::Zeros(kW, kH, 3, PixelFormat::kUInt16);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      stored.at(x, y, 0) = static_cast<float>((x + 1) * 1000) / 65535.0f;
      stored.at(x, y, 1) = static_cast<float>((y + 1) * 1000) / 65535.0f;
      stored.at(x, y, 2) = 7.0f / 65535.0f;
    }
  }
  for (int orientation = 1; orientation <= 8; ++orientation) {
    SCOPED_TRACE("orientation " + std::to_string(orientation));
    std::string name = "o";
    name += std::to_string(orientation);
    name += ".tif";
    const std::string path = Path(name);
    WriteWithOrientation(path, stored, orientation, OIIO::TypeDesc::UINT16);

    const LoadImageResult loaded = LoadImage(path);
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    ASSERT_EQ(loaded.file_orientation, orientation);  // The file really carries the tag.
    EXPECT_EQ(loaded.file_width_px, kW);
    EXPECT_EQ(loaded.file_height_px, kH);
    const bool swapped = orientation >= 5;
    ASSERT_EQ(loaded.image.width_px, swapped ? kH : kW);
    ASSERT_EQ(loaded.image.height_px, swapped ? kW : kH);
    ASSERT_EQ(loaded.image.channels, 3);
    // Distinct codes and equal pixel counts: checking every stored pixel at its displayed
    // position also checks every displayed pixel.
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const Displayed d = DisplayedPixelOfStored(orientation, kW, kH, x, y);
        ASSERT_TRUE(d.x >= 0 && d.x < loaded.image.width_px && d.y >= 0 &&
                    d.y < loaded.image.height_px);
        EXPECT_EQ(Code16(loaded.image.at(d.x, d.y, 0)), (x + 1) * 1000)
            << "stored (" << x << ", " << y << ") displayed at (" << d.x << ", " << d.y << ")";
        EXPECT_EQ(Code16(loaded.image.at(d.x, d.y, 1)), (y + 1) * 1000)
            << "stored (" << x << ", " << y << ") displayed at (" << d.x << ", " << d.y << ")";
        EXPECT_EQ(Code16(loaded.image.at(d.x, d.y, 2)), 7);
      }
    }

    // Without apply_orientation the pixels come back in file order.
    const LoadImageResult raw = LoadImage(path, {.apply_orientation = false});
    ASSERT_TRUE(raw.ok()) << raw.message;
    EXPECT_EQ(raw.file_orientation, orientation);
    ASSERT_EQ(raw.image.width_px, kW);
    ASSERT_EQ(raw.image.height_px, kH);
    EXPECT_EQ(MaxAbsDifference(raw.image, stored), 0.0f);
  }
}

TEST_F(ImageIoTest, AllEightExifOrientationsFollowTheStandardInJpeg) {
  // JPEG carries the tag in its EXIF block. Lossy, so each stored 8 x 8 DCT block is constant
  // and one channel (no chroma subsampling): block (bx, by) of a 4 x 3 grid has level
  // (by * 4 + bx) * 20 + 10 out of 255, which JPEG keeps to within a few levels.
  constexpr int kBlocksX = 4, kBlocksY = 3, kW = 8 * kBlocksX, kH = 8 * kBlocksY;
  auto level = [](int bx, int by) { return (by * kBlocksX + bx) * 20 + 10; };
  Image stored = Image::Zeros(kW, kH, 1, PixelFormat::kUInt8);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      stored.at(x, y) = static_cast<float>(level(x / 8, y / 8)) / 255.0f;
    }
  }
  for (int orientation = 1; orientation <= 8; ++orientation) {
    SCOPED_TRACE("orientation " + std::to_string(orientation));
    std::string name = "o";
    name += std::to_string(orientation);
    name += ".jpg";
    const std::string path = Path(name);
    WriteWithOrientation(path, stored, orientation);

    const LoadImageResult loaded = LoadImage(path);
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    ASSERT_EQ(loaded.file_orientation, orientation);
    const bool swapped = orientation >= 5;
    ASSERT_EQ(loaded.image.width_px, swapped ? kH : kW);
    ASSERT_EQ(loaded.image.height_px, swapped ? kW : kH);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const Displayed d = DisplayedPixelOfStored(orientation, kW, kH, x, y);
        const float got = loaded.image.at(d.x, d.y) * 255.0f;
        EXPECT_NEAR(got, static_cast<float>(level(x / 8, y / 8)), 5.0f)
            << "stored (" << x << ", " << y << ") displayed at (" << d.x << ", " << d.y << ")";
      }
    }
  }
}

TEST_F(ImageIoTest, UnreadableFilesGiveIoErrorWithMessage) {
  // A valid JPEG cut in half.
  const Image image = QuantizedImage(128, 96, 3, 255, PixelFormat::kUInt8, 6);
  ASSERT_TRUE(SaveImage(Path("full.jpg"), image).ok());
  std::string bytes = ReadBytes("full.jpg");
  WriteBytes("truncated.jpg", bytes.substr(0, bytes.size() / 2));
  ASSERT_TRUE(SaveImage(Path("full.png"), image).ok());
  bytes = ReadBytes("full.png");
  WriteBytes("truncated.png", bytes.substr(0, bytes.size() / 2));
  std::ofstream(Path("text.png")) << "this is not an image\n";
  std::ofstream(Path("empty.png"));
  fs::create_directories(Path("folder.png"));

  struct Case {
    std::string name;
    std::string message_part;
  };
  for (const Case& c :
       {Case{"truncated.jpg", "truncated.jpg"}, Case{"truncated.png", "truncated.png"},
        Case{"text.png", "text.png"}, Case{"empty.png", "empty.png"},
        Case{"missing.png", "no such file"}, Case{"folder.png", "directory"}}) {
    SCOPED_TRACE(c.name);
    const LoadImageResult r = LoadImage(Path(c.name));
    EXPECT_EQ(r.status, Status::kIoError);
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.message.find(c.message_part), std::string::npos) << r.message;
    EXPECT_TRUE(r.image.pixels.empty());
    std::cout << "  " << c.name << ": " << r.message << "\n";
  }
}

// libpng zero-fills a chunk's declared length before reading it: a small PNG whose chunk
// declares 1.6 GB (found by tests/fuzz) must be refused from the chunk headers, by LoadImage
// and by the cache, before libpng sees it.
TEST_F(ImageIoTest, PngChunkPastTheEndOfTheFileIsRefusedBeforeDecoding) {
  ASSERT_TRUE(
      SaveImage(Path("small.png"), QuantizedImage(8, 6, 3, 255, PixelFormat::kUInt8, 8)).ok());
  std::string bytes = ReadBytes("small.png");
  // Signature (8 bytes) and IHDR (25), then a tEXt chunk declaring 0x60000000 bytes.
  bytes.resize(33);
  bytes += std::string("\x60\x00\x00\x00tEXtComment\0oversized", 26);
  WriteBytes("huge_chunk.png", bytes);

  const LoadImageResult r = LoadImage(Path("huge_chunk.png"));
  EXPECT_EQ(r.status, Status::kIoError);
  EXPECT_NE(r.message.find("huge_chunk.png"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("chunk 'tEXt' at byte 33 declares 1610612736 bytes"), std::string::npos)
      << r.message;
  ImageSourceCache cache;
  const ImageSourceCache::OpenResult opened = cache.Open(Path("huge_chunk.png"));
  EXPECT_EQ(opened.status, Status::kIoError);
  EXPECT_NE(opened.message.find("past the end"), std::string::npos) << opened.message;
  // The file itself is fine once the chunk fits.
  EXPECT_TRUE(LoadImage(Path("small.png")).ok());
}

// An SGI header field outside the format (bytes per channel 226: OpenImageIO 2.4 then aborted
// the process inside its ImageCache; found by the image_load fuzzer) is refused before the
// reader sees it, by LoadImage and by the cache alike.
TEST_F(ImageIoTest, SgiHeaderFieldsOutsideTheFormatAreRefusedBeforeDecoding) {
  ASSERT_TRUE(
      SaveImage(Path("small.sgi"), QuantizedImage(8, 6, 3, 255, PixelFormat::kUInt8, 8)).ok());
  const std::string bytes = ReadBytes("small.sgi");
  ASSERT_GE(bytes.size(), 512u);
  ASSERT_EQ(bytes.substr(0, 2), std::string("\x01\xDA", 2));  // The SGI magic.
  struct Case {
    std::size_t offset;
    char value;
    std::string expected;
  };
  const Case cases[] = {
      {3, '\xE2', "bytes per channel 226"}, {2, '\x05', "storage 5"}, {5, '\x07', "dimension 7"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.expected);
    std::string broken = bytes;
    broken[c.offset] = c.value;
    WriteBytes("broken.sgi", broken);
    const LoadImageResult r = LoadImage(Path("broken.sgi"));
    EXPECT_EQ(r.status, Status::kIoError);
    EXPECT_NE(r.message.find("broken.sgi: cannot read image: corrupt SGI header (" + c.expected),
              std::string::npos)
        << r.message;
    ImageSourceCache cache;
    const ImageSourceCache::OpenResult opened = cache.Open(Path("broken.sgi"));
    EXPECT_EQ(opened.status, Status::kIoError);
    EXPECT_NE(opened.message.find(c.expected), std::string::npos) << opened.message;
  }
  // The file itself is fine, with 1 byte per channel.
  const LoadImageResult fine = LoadImage(Path("small.sgi"));
  ASSERT_TRUE(fine.ok()) << fine.message;
  EXPECT_EQ(fine.image.width_px, 8);
  EXPECT_EQ(fine.image.channels, 3);
}

TEST_F(ImageIoTest, SaveFailuresLeaveNoFile) {
  const Image image = QuantizedImage(8, 8, 3, 255, PixelFormat::kUInt8, 7);
  const SaveImageResult missing_dir = SaveImage(Path("no/such/dir/out.png"), image);
  EXPECT_EQ(missing_dir.status, Status::kIoError);
  EXPECT_NE(missing_dir.message.find("out.png"), std::string::npos) << missing_dir.message;
  EXPECT_FALSE(fs::exists(Path("no")));

  const SaveImageResult unknown = SaveImage(Path("out.xyz"), image);
  EXPECT_EQ(unknown.status, Status::kIoError);
  EXPECT_NE(unknown.message.find(".xyz"), std::string::npos) << unknown.message;
  EXPECT_EQ(SaveImage(Path("no_extension"), image).status, Status::kIoError);
  EXPECT_TRUE(DirEntries().empty());

  // Target is an existing directory: the temporary is written, the rename fails, and the
  // temporary is removed again.
  fs::create_directories(Path("taken.png"));
  const SaveImageResult onto_dir = SaveImage(Path("taken.png"), image);
  EXPECT_EQ(onto_dir.status, Status::kIoError);
  EXPECT_EQ(DirEntries(), std::vector<std::string>{"taken.png"});

  // A read-only directory (meaningless for root, who may write anyway).
  if (::geteuid() != 0) {
    const fs::path ro = dir_ / "ro";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_EQ(SaveImage((ro / "out.png").string(), image).status, Status::kIoError);
    fs::permissions(ro, fs::perms::owner_all);
    EXPECT_TRUE(fs::is_empty(ro));
  }
}

TEST_F(ImageIoTest, SaveReplacesExistingFileAndLeavesNoTemporary) {
  const Image first = QuantizedImage(8, 8, 1, 255, PixelFormat::kUInt8, 8);
  const Image second = QuantizedImage(16, 4, 3, 255, PixelFormat::kUInt8, 9);
  ASSERT_TRUE(SaveImage(Path("x.png"), first).ok());
  ASSERT_TRUE(SaveImage(Path("x.png"), second).ok());
  EXPECT_EQ(DirEntries(), std::vector<std::string>{"x.png"});
  const LoadImageResult loaded = LoadImage(Path("x.png"));
  ASSERT_TRUE(loaded.ok());
  ExpectSameShape(loaded.image, second);
}

// Value of `name` in `metadata`, or "<absent>".
std::string MetadataValue(const std::vector<std::pair<std::string, std::string>>& metadata,
                          const std::string& name) {
  for (const auto& [key, value] : metadata) {
    if (key == name) return value;
  }
  return "<absent>";
}

// TIFF's DateTime and OpenEXR's capDate would be stamped with the wall clock by OpenImageIO,
// so two equal writes in different seconds gave different bytes (a flaky byte-identity test
// showed it for EXR). Without a DateTime of the input the files carry the epoch; a given one
// is kept.
TEST_F(ImageIoTest, TiffAndExrCarryTheEpochNotTheClockWithoutADateTime) {
  const Image image = QuantizedImage(16, 12, 3, 255, PixelFormat::kUInt8, 7);
  for (const std::string name : {"d.tif", "d.exr"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(SaveImage(Path(name), image).ok());
    const LoadImageResult loaded = LoadImage(Path(name));
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    EXPECT_EQ(MetadataValue(loaded.metadata, "DateTime"), "1970:01:01 00:00:00");
    SaveImageOptions dated;
    dated.metadata = {{"DateTime", "2024:05:06 07:08:09"}};
    ASSERT_TRUE(SaveImage(Path("dated_" + name), image, dated).ok());
    const LoadImageResult kept = LoadImage(Path("dated_" + name));
    ASSERT_TRUE(kept.ok()) << kept.message;
    EXPECT_EQ(MetadataValue(kept.metadata, "DateTime"), "2024:05:06 07:08:09");
  }
}

TEST_F(ImageIoTest, BasicMetadataRoundTripsThroughJpegPngAndTiff) {
  const Image image = QuantizedImage(32, 24, 3, 255, PixelFormat::kUInt8, 5);
  SaveImageOptions options;
  options.metadata = {{"Make", "TestCam"},
                      {"Model", "X-1 Mark II"},
                      {"Artist", "A. Photographer"},
                      {"Copyright", "CC BY 4.0"},
                      {"Software", "convexstitch"},
                      {"DateTime", "2024:05:06 07:08:09"},
                      {"ImageDescription", "not copied"}};
  for (const std::string name : {"m.jpg", "m.png", "m.tif"}) {
    const SaveImageResult saved = SaveImage(Path(name), image, options);
    ASSERT_TRUE(saved.ok()) << saved.message;
    const LoadImageResult loaded = LoadImage(Path(name));
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    // Only the copied names, in kCopiedMetadataNames order.
    const std::vector<std::pair<std::string, std::string>> expected(options.metadata.begin(),
                                                                    options.metadata.end() - 1);
    EXPECT_EQ(loaded.metadata, expected) << name;
  }
  // A file without metadata gives none.
  ASSERT_TRUE(SaveImage(Path("plain.png"), image).ok());
  const LoadImageResult plain = LoadImage(Path("plain.png"));
  ASSERT_TRUE(plain.ok());
  EXPECT_TRUE(plain.metadata.empty()) << ::testing::PrintToString(plain.metadata);
  // Empty keys are invalid options.
  SaveImageOptions bad;
  bad.metadata = {{"", "x"}};
  std::string why;
  EXPECT_FALSE(bad.Validate(&why));
  EXPECT_EQ(SaveImage(Path("bad.png"), image, bad).status, Status::kInvalidOptions);
}

TEST_F(ImageIoTest, NumericExifAttributesAreReadAsShortestText) {
  // Typed EXIF values as a camera writes them (OpenImageIO decodes rationals to float).
  OIIO::ImageSpec spec(16, 16, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("Make", "TestCam");
  spec.attribute("ExposureTime", 0.004f);  // 1/250 s.
  spec.attribute("FNumber", 2.8f);
  spec.attribute("Exif:FocalLength", 35.0f);
  spec.attribute("Exif:PhotographicSensitivity", 200);
  const std::vector<unsigned char> pixels(16 * 16 * 3, 128);
  const std::string path = Path("exif.jpg");
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
  ASSERT_TRUE(out->close());
  const LoadImageResult loaded = LoadImage(path);
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  EXPECT_EQ(MetadataValue(loaded.metadata, "Make"), "TestCam");
  EXPECT_EQ(MetadataValue(loaded.metadata, "ExposureTime"), "0.004");
  EXPECT_EQ(MetadataValue(loaded.metadata, "FNumber"), "2.8");
  EXPECT_EQ(MetadataValue(loaded.metadata, "Exif:FocalLength"), "35");
  EXPECT_EQ(MetadataValue(loaded.metadata, "Exif:PhotographicSensitivity"), "200");
}

TEST_F(ImageIoTest, SignedIntegerFilesLoadAsFloatWithTheirNegativeValues) {
  // OpenImageIO maps signed codes k to k / (2^(bits-1) - 1) in [-1, 1]. The integer formats
  // promise samples in [0, 1], so a signed file must come back as kFloat32, with its negative
  // values, in all three read paths (tests/fuzz/regressions/image_load/
  // dpx_int8_sample_below_zero: an INT8 DPX handed out -0.52 as a uint8 sample).
  constexpr int kW = 24, kH = 16;
  struct Case {
    OIIO::TypeDesc type;
    double max_code;
  };
  for (const Case& c : {Case{OIIO::TypeDesc::INT8, 127.0}, Case{OIIO::TypeDesc::INT16, 32767.0}}) {
    SCOPED_TRACE(c.type.c_str());
    // Codes over the whole symmetric range, both signs in every row.
    std::vector<double> codes(static_cast<std::size_t>(kW) * kH);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        codes[static_cast<std::size_t>(y) * kW + x] =
            std::round(c.max_code * (2.0 * ((x * 7 + y * 3) % kW) / (kW - 1) - 1.0));
      }
    }
    std::vector<unsigned char> file_samples(codes.size() * c.type.size());
    for (std::size_t i = 0; i < codes.size(); ++i) {
      if (c.type == OIIO::TypeDesc::INT8) {
        reinterpret_cast<std::int8_t*>(file_samples.data())[i] = static_cast<std::int8_t>(codes[i]);
      } else {
        reinterpret_cast<std::int16_t*>(file_samples.data())[i] =
            static_cast<std::int16_t>(codes[i]);
      }
    }
    const std::string path = Path("signed.tif");
    OIIO::ImageSpec spec(kW, kH, 1, c.type);
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out && out->open(path, spec));
    ASSERT_TRUE(out->write_image(c.type, file_samples.data()));
    ASSERT_TRUE(out->close());

    const LoadImageResult full = LoadImage(path);
    ASSERT_TRUE(full.ok()) << full.message;
    EXPECT_EQ(full.image.source_format, PixelFormat::kFloat32);
    ASSERT_EQ(full.image.pixels.size(), codes.size());
    float min_value = 1.0f;
    for (std::size_t i = 0; i < codes.size(); ++i) {
      EXPECT_NEAR(full.image.pixels[i], codes[i] / c.max_code, kSignedValueTolerance) << i;
      min_value = std::min(min_value, full.image.pixels[i]);
    }
    EXPECT_LT(min_value, -0.99f);  // The negative half is kept, not clamped to 0.

    // The registration path (downscaled; in strips with a tiny budget) and the compositing
    // path (the cache, float and native reads) agree with the full load.
    LoadImageOptions reduced;
    reduced.max_megapixels = 1e-4;
    reduced.max_decode_megabytes = 1e-4;
    const LoadImageResult small = LoadImage(path, reduced);
    ASSERT_TRUE(small.ok()) << small.message;
    EXPECT_TRUE(small.decoded_in_strips);
    EXPECT_EQ(small.image.source_format, PixelFormat::kFloat32);
    const ImageSize small_size = SizeForMegapixels(kW, kH, reduced.max_megapixels);
    ASSERT_EQ(small.image.width_px, small_size.width_px);
    ASSERT_EQ(small.image.height_px, small_size.height_px);
    const Image expected_small =
        ResizeImage(full.image, small.image.width_px, small.image.height_px);
    EXPECT_LT(MaxAbsDifference(small.image, expected_small), kDownscaleTolerance);

    ImageSourceCache cache;
    const ImageSourceCache::OpenResult opened = cache.Open(path);
    ASSERT_TRUE(opened.ok()) << opened.message;
    EXPECT_EQ(opened.source->format(), PixelFormat::kFloat32);
    std::vector<float> region(codes.size()), native(codes.size());
    std::string message;
    ASSERT_EQ(opened.source->ReadRegion(0, 0, kW, kH, region.data(), &message), Status::kOk)
        << message;
    ASSERT_EQ(opened.source->ReadRegionNative(0, 0, kW, kH, native.data(), &message), Status::kOk)
        << message;
    EXPECT_EQ(region, full.image.pixels);
    EXPECT_EQ(native, full.image.pixels);
  }
}

TEST(ImageTest, ShapeAccessorsAndPreconditions) {
  Image image = Image::Zeros(4, 3, 2);
  EXPECT_EQ(image.pixels.size(), 24u);
  EXPECT_EQ(image.Index(1, 2, 1), (2u * 4u + 1u) * 2u + 1u);
  image.at(3, 2, 1) = 5.0f;
  EXPECT_EQ(image.pixels.back(), 5.0f);
  EXPECT_TRUE(image.IsConsistent());
  image.pixels.pop_back();
  EXPECT_FALSE(image.IsConsistent());
  EXPECT_THROW(ToGray(image), PreconditionError);
  EXPECT_THROW(Image::Zeros(-1, 3, 1), PreconditionError);
  EXPECT_THROW(Image::Zeros(1, 3, 0), PreconditionError);
  EXPECT_THROW(SaveImage("/tmp/never.png", Image{}), PreconditionError);
  EXPECT_EQ(PixelFormatToString(PixelFormat::kUInt16), "uint16");
}

TEST(ImageTest, ToGrayUsesRec601AndIgnoresAlpha) {
  Image rgba = Image::Zeros(2, 1, 4, PixelFormat::kUInt16);
  rgba.pixels = {1.0f, 0.0f, 0.0f, 0.5f, 0.2f, 0.4f, 0.6f, 1.0f};
  const Image gray = ToGray(rgba);
  ASSERT_EQ(gray.channels, 1);
  EXPECT_EQ(gray.source_format, PixelFormat::kUInt16);
  EXPECT_NEAR(gray.pixels[0], 0.299f, 1e-6f);
  EXPECT_NEAR(gray.pixels[1], 0.299f * 0.2f + 0.587f * 0.4f + 0.114f * 0.6f, 1e-6f);
  Image gray_alpha = Image::Zeros(1, 1, 2);
  gray_alpha.pixels = {0.25f, 1.0f};
  EXPECT_EQ(ToGray(gray_alpha).pixels, std::vector<float>{0.25f});
}

TEST(ImageTest, ResizeAveragesAreasAndKeepsConstants) {
  Image image = Image::Zeros(4, 4, 2);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      image.at(x, y, 0) = static_cast<float>(y * 4 + x);
      image.at(x, y, 1) = 0.5f;
    }
  const Image half = ResizeImage(image, 2, 2);
  ASSERT_EQ(half.width_px, 2);
  ASSERT_EQ(half.channels, 2);
  // Mean of the top-left 2 x 2 block {0, 1, 4, 5} and of the bottom-right {10, 11, 14, 15}.
  EXPECT_NEAR(half.at(0, 0, 0), 2.5f, 1e-5f);
  EXPECT_NEAR(half.at(1, 1, 0), 12.5f, 1e-5f);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) EXPECT_NEAR(half.at(x, y, 1), 0.5f, 1e-6f);
  EXPECT_THROW(ResizeImage(image, 0, 2), PreconditionError);
}

TEST(ImageTest, MegapixelTargetKeepsAspectAndNeverUpscales) {
  const ImageSize size = SizeForMegapixels(4000, 3000, 3.0);
  EXPECT_EQ(size.width_px, 2000);
  EXPECT_EQ(size.height_px, 1500);
  const ImageSize odd = SizeForMegapixels(1001, 777, 0.5);
  EXPECT_LE(static_cast<long>(odd.width_px) * odd.height_px, 500000);
  EXPECT_NEAR(static_cast<double>(odd.width_px) / odd.height_px, 1001.0 / 777.0, 0.01);
  EXPECT_EQ(SizeForMegapixels(640, 480, 1.0).width_px, 640);
  EXPECT_EQ(SizeForMegapixels(640, 480, 0.0).width_px, 640);
  const Image image = Image::Zeros(400, 300, 1);
  const Image small = ResizeToMegapixels(image, 0.03);
  EXPECT_EQ(small.width_px, 200);
  EXPECT_EQ(small.height_px, 150);
  EXPECT_EQ(ResizeToMegapixels(image, 5.0).width_px, 400);
}

}  // namespace
}  // namespace convexstitch
