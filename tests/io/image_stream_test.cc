// Tests of streaming image I/O: region reads through a bounded cache must equal LoadImage
// (bit for bit, every EXIF orientation), and row-streamed writes must equal SaveImage, in
// scanline, tiled, BigTIFF and pyramid files, with the same failure behaviour (no file and no
// temporary left behind). All images are generated here; files go to a temp dir.
#include "convexstitch/io/image_stream.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "io_test_util.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// A pyramid level is a 2x2 float average of the level above; summing four floats and dividing
// by four rounds at most twice, so a few ulps of values in [0, 1] suffice.
constexpr float kAverageTolerance = 1e-6f;

class ImageStreamTest : public test::ScratchDirTest {
 protected:
  ImageStreamTest() : ScratchDirTest("convexstitch_stream_test_") {}
};

using test::QuantizedImage;

// Float samples including HDR and negative values.
Image FloatImage(int w, int h, int channels, int seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  Image image = Image::Zeros(w, h, channels, PixelFormat::kFloat32);
  for (float& v : image.pixels) v = static_cast<float>(rng() % 100000) / 9999.0f - 2.0f;
  image.pixels[0] = 1234.5678f;
  return image;
}

// A smooth pattern plus noise: compressible like a photo, yet every pixel differs.
Image PhotoLikeImage(int w, int h, int channels, int seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  Image image = Image::Zeros(w, h, channels, PixelFormat::kUInt8);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < channels; ++c) {
        const double smooth = 0.5 + 0.4 * std::sin(0.01 * x + 0.7 * c) * std::cos(0.013 * y);
        const double noisy = smooth + static_cast<double>(rng() % 9) / 255.0;
        image.at(x, y, c) =
            static_cast<float>(std::round(std::clamp(noisy, 0.0, 1.0) * 255.0) / 255.0);
      }
    }
  }
  return image;
}

Image Crop(const Image& image, int x0, int y0, int w, int h) {
  Image out = Image::Zeros(w, h, image.channels, image.source_format);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < image.channels; ++c) out.at(x, y, c) = image.at(x0 + x, y0 + y, c);
    }
  }
  return out;
}

struct Region {
  int x0, y0, w, h;
};

std::vector<Region> RandomRegions(int width, int height, int count, int max_side, int seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::vector<Region> regions = {{0, 0, width, height}, {width - 1, height - 1, 1, 1}};
  for (int i = 0; i < count; ++i) {
    const int w = 1 + static_cast<int>(rng() % static_cast<unsigned>(std::min(width, max_side)));
    const int h = 1 + static_cast<int>(rng() % static_cast<unsigned>(std::min(height, max_side)));
    const int x0 = static_cast<int>(rng() % static_cast<unsigned>(width - w + 1));
    const int y0 = static_cast<int>(rng() % static_cast<unsigned>(height - h + 1));
    regions.push_back({x0, y0, w, h});
  }
  return regions;
}

// Reads each region from `source` and checks it equals the same crop of `expected`, exactly.
void ExpectRegionsMatch(const ImageSource& source,
                        const Image& expected,
                        const std::vector<Region>& regions) {
  ASSERT_EQ(source.width_px(), expected.width_px);
  ASSERT_EQ(source.height_px(), expected.height_px);
  ASSERT_EQ(source.channels(), expected.channels);
  for (const Region& r : regions) {
    SCOPED_TRACE(std::to_string(r.w) + "x" + std::to_string(r.h) + " at " + std::to_string(r.x0) +
                 "," + std::to_string(r.y0));
    std::vector<float> pixels(static_cast<std::size_t>(r.w) * r.h * source.channels(), -7.0f);
    std::string message;
    ASSERT_EQ(source.ReadRegion(r.x0, r.y0, r.w, r.h, pixels.data(), &message), Status::kOk)
        << message;
    ASSERT_EQ(pixels, Crop(expected, r.x0, r.y0, r.w, r.h).pixels);
  }
}

// Writes through OpenImageIO directly, to set tags (Orientation) that SaveImage never writes.
void WriteWithOiio(const std::string& path,
                   const Image& image,
                   OIIO::TypeDesc type,
                   int orientation) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(image.width_px, image.height_px, image.channels, type);
  spec.attribute("Orientation", orientation);
  ASSERT_TRUE(out->open(path, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

Image Load(const std::string& path) {
  LoadImageResult loaded = LoadImage(path);
  EXPECT_TRUE(loaded.ok()) << loaded.message;
  return std::move(loaded.image);
}

// Streams `image` into `path` in bands of random heights (1 .. max_band rows).
Status StreamImage(const std::string& path,
                   const Image& image,
                   const ImageWriterOptions& options,
                   int max_band,
                   int seed,
                   std::string* message,
                   PixelFormat* written = nullptr) {
  ImageWriter::OpenResult opened = ImageWriter::Open(path, image.width_px, image.height_px,
                                                     image.channels, image.source_format, options);
  if (!opened.ok()) {
    *message = opened.message;
    return opened.status;
  }
  std::mt19937 rng(static_cast<unsigned>(seed));
  for (int y0 = 0; y0 < image.height_px;) {
    const int rows = std::min(image.height_px - y0,
                              1 + static_cast<int>(rng() % static_cast<unsigned>(max_band)));
    const Status status =
        opened.writer->WriteRows(y0, Crop(image, 0, y0, image.width_px, rows), message);
    if (status != Status::kOk) return status;
    y0 += rows;
  }
  if (written != nullptr) *written = opened.writer->written_format();
  return opened.writer->Finish(message);
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string FileHead(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// Reading

TEST_F(ImageStreamTest, MemorySourceCopiesRegionsAndChecksBounds) {
  const Image image = FloatImage(13, 9, 3, 1);
  const MemoryImageSource source(image);
  EXPECT_EQ(source.format(), PixelFormat::kFloat32);
  ExpectRegionsMatch(source, image, RandomRegions(13, 9, 20, 9, 2));
  std::vector<float> buffer(1000);
  EXPECT_THROW(source.ReadRegion(10, 0, 4, 1, buffer.data(), nullptr), PreconditionError);
  EXPECT_THROW(source.ReadRegion(-1, 0, 1, 1, buffer.data(), nullptr), PreconditionError);
  EXPECT_THROW(source.ReadRegion(0, 0, 1, 10, buffer.data(), nullptr), PreconditionError);
}

TEST_F(ImageStreamTest, FileRegionsEqualLoadImageForEveryFormat) {
  ASSERT_TRUE(SaveImage(Path("a.jpg"), PhotoLikeImage(211, 157, 3, 1)).ok());
  ASSERT_TRUE(
      SaveImage(Path("a.png"), QuantizedImage(211, 157, 4, 255, PixelFormat::kUInt8, 2)).ok());
  ASSERT_TRUE(
      SaveImage(Path("a.tif"), QuantizedImage(211, 157, 1, 65535, PixelFormat::kUInt16, 3)).ok());
  ASSERT_TRUE(SaveImage(Path("a.exr"), FloatImage(211, 157, 3, 4)).ok());
  struct Case {
    std::string name;
    PixelFormat format;
  };
  ImageSourceCache cache(16.0);
  for (const Case& c :
       {Case{"a.jpg", PixelFormat::kUInt8}, Case{"a.png", PixelFormat::kUInt8},
        Case{"a.tif", PixelFormat::kUInt16}, Case{"a.exr", PixelFormat::kFloat32}}) {
    SCOPED_TRACE(c.name);
    ImageSourceCache::OpenResult opened = cache.Open(Path(c.name));
    ASSERT_TRUE(opened.ok()) << opened.message;
    EXPECT_EQ(opened.source->format(), c.format);
    ExpectRegionsMatch(*opened.source, Load(Path(c.name)), RandomRegions(211, 157, 25, 120, 5));
  }
}

TEST_F(ImageStreamTest, AllEightOrientationsEqualLoadImage) {
  // Non-square, with distinct values everywhere, so any wrong flip or transpose shows.
  constexpr int kFileW = 37, kFileH = 23;
  // JPEG, not PNG: OpenImageIO 2.4 keeps no orientation tag in PNG files.
  const Image stored8 = QuantizedImage(kFileW, kFileH, 3, 255, PixelFormat::kUInt8, 6);
  const Image stored16 = QuantizedImage(kFileW, kFileH, 3, 65535, PixelFormat::kUInt16, 7);
  ImageSourceCache cache;
  for (int orientation = 1; orientation <= 8; ++orientation) {
    SCOPED_TRACE("orientation " + std::to_string(orientation));
    // Built with += : GCC 12 gives a false -Wrestrict for "literal" + std::string&& (PR 105329).
    std::string stem = "o";
    stem += std::to_string(orientation);
    const std::string tif = Path(stem + ".tif");
    const std::string jpg = Path(stem + ".jpg");
    WriteWithOiio(tif, stored16, OIIO::TypeDesc::UINT16, orientation);
    WriteWithOiio(jpg, stored8, OIIO::TypeDesc::UINT8, orientation);
    for (const std::string& path : {tif, jpg}) {
      SCOPED_TRACE(path);
      const LoadImageResult loaded = LoadImage(path);
      ASSERT_TRUE(loaded.ok()) << loaded.message;
      // The test is only meaningful if the file really carries the tag.
      ASSERT_EQ(loaded.file_orientation, orientation);
      const bool swapped = orientation >= 5;
      ASSERT_EQ(loaded.image.width_px, swapped ? kFileH : kFileW);
      ImageSourceCache::OpenResult opened = cache.Open(path);
      ASSERT_TRUE(opened.ok()) << opened.message;
      ExpectRegionsMatch(
          *opened.source, loaded.image,
          RandomRegions(loaded.image.width_px, loaded.image.height_px, 30, 20, orientation));
    }
  }
}

// Native reads return the file's integer codes: exactly the float reads times 255 / 65535
// (which are code / 255 or code / 65535), in every orientation; memory sources have none.
TEST_F(ImageStreamTest, NativeRegionsAreTheFileCodesOfTheFloatRegions) {
  constexpr int kFileW = 37, kFileH = 23;
  const Image stored8 = QuantizedImage(kFileW, kFileH, 3, 255, PixelFormat::kUInt8, 16);
  const Image stored16 = QuantizedImage(kFileW, kFileH, 2, 65535, PixelFormat::kUInt16, 17);
  ImageSourceCache cache(4.0);
  for (int orientation : {1, 3, 6}) {
    SCOPED_TRACE("orientation " + std::to_string(orientation));
    std::string stem = "n";
    stem += std::to_string(orientation);
    WriteWithOiio(Path(stem + ".png"), stored8, OIIO::TypeDesc::UINT8, orientation);
    WriteWithOiio(Path(stem + ".tif"), stored16, OIIO::TypeDesc::UINT16, orientation);
    for (const std::string& path : {Path(stem + ".png"), Path(stem + ".tif")}) {
      ImageSourceCache::OpenResult opened = cache.Open(path);
      ASSERT_TRUE(opened.ok()) << opened.message;
      const ImageSource& source = *opened.source;
      ASSERT_TRUE(source.has_native_samples());
      const bool eight = source.format() == PixelFormat::kUInt8;
      const float code_max = eight ? 255.0f : 65535.0f;
      for (const Region& r :
           RandomRegions(source.width_px(), source.height_px(), 12, 20, orientation)) {
        const std::size_t n = static_cast<std::size_t>(r.w) * r.h * source.channels();
        std::vector<float> expected(n);
        ASSERT_EQ(source.ReadRegion(r.x0, r.y0, r.w, r.h, expected.data(), nullptr), Status::kOk);
        std::vector<std::uint16_t> codes16(n);
        std::vector<std::uint8_t> codes8(n);
        void* out = eight ? static_cast<void*>(codes8.data()) : codes16.data();
        std::string message;
        ASSERT_EQ(source.ReadRegionNative(r.x0, r.y0, r.w, r.h, out, &message), Status::kOk)
            << message;
        for (std::size_t k = 0; k < n; ++k) {
          const int code = eight ? codes8[k] : codes16[k];
          ASSERT_EQ(code, static_cast<int>(std::lround(expected[k] * code_max))) << k;
        }
      }
    }
  }
  const Image image = FloatImage(5, 4, 1, 18);
  const MemoryImageSource memory(image);
  EXPECT_FALSE(memory.has_native_samples());
  float buffer[20];
  EXPECT_THROW(memory.ReadRegionNative(0, 0, 1, 1, buffer, nullptr), PreconditionError);
}

// The full-resolution codes a downscaled load keeps read exactly like the file through the
// cache: same floats, same codes, every orientation; float files keep none.
TEST_F(ImageStreamTest, KeptFullResolutionCodesReadLikeTheFile) {
  constexpr int kFileW = 61, kFileH = 45;
  WriteWithOiio(Path("k8.tif"), QuantizedImage(kFileW, kFileH, 3, 255, PixelFormat::kUInt8, 24),
                OIIO::TypeDesc::UINT8, 6);
  WriteWithOiio(Path("k16.tif"), QuantizedImage(kFileW, kFileH, 1, 65535, PixelFormat::kUInt16, 25),
                OIIO::TypeDesc::UINT16, 1);
  ImageSourceCache cache(4.0);
  LoadImageOptions options;
  options.max_megapixels = 0.001;
  options.keep_full_resolution = true;
  for (const std::string name : {"k8.tif", "k16.tif"}) {
    SCOPED_TRACE(name);
    const LoadImageResult loaded = LoadImage(Path(name), options);
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    ASSERT_NE(loaded.full_resolution, nullptr);
    EXPECT_LT(loaded.image.width_px, loaded.full_size.width_px);  // The downscaled copy.
    ImageSourceCache::OpenResult opened = cache.Open(Path(name));
    ASSERT_TRUE(opened.ok()) << opened.message;
    const ImageSource& file = *opened.source;
    const CodedImageSource& kept = *loaded.full_resolution;
    ASSERT_EQ(kept.width_px(), file.width_px());
    ASSERT_EQ(kept.height_px(), file.height_px());
    ASSERT_EQ(kept.channels(), file.channels());
    ASSERT_EQ(kept.format(), file.format());
    const std::size_t sample_bytes = file.format() == PixelFormat::kUInt8 ? 1 : 2;
    for (const Region& r : RandomRegions(file.width_px(), file.height_px(), 15, 30, 26)) {
      const std::size_t n = static_cast<std::size_t>(r.w) * r.h * file.channels();
      std::vector<float> a(n), b(n);
      ASSERT_EQ(file.ReadRegion(r.x0, r.y0, r.w, r.h, a.data(), nullptr), Status::kOk);
      ASSERT_EQ(kept.ReadRegion(r.x0, r.y0, r.w, r.h, b.data(), nullptr), Status::kOk);
      ASSERT_EQ(a, b);
      std::vector<unsigned char> ca(n * sample_bytes), cb(n * sample_bytes);
      ASSERT_EQ(file.ReadRegionNative(r.x0, r.y0, r.w, r.h, ca.data(), nullptr), Status::kOk);
      ASSERT_EQ(kept.ReadRegionNative(r.x0, r.y0, r.w, r.h, cb.data(), nullptr), Status::kOk);
      ASSERT_EQ(ca, cb);
    }
  }
  ASSERT_TRUE(SaveImage(Path("f.exr"), FloatImage(40, 30, 3, 27)).ok());
  const LoadImageResult float_file = LoadImage(Path("f.exr"), options);
  ASSERT_TRUE(float_file.ok()) << float_file.message;
  EXPECT_EQ(float_file.full_resolution, nullptr);
  EXPECT_THROW(CodedImageSource(4, 4, 3, PixelFormat::kUInt8, std::vector<unsigned char>(47)),
               PreconditionError);
}

// The deflate level trades size for time; every level decodes to the same pixels.
TEST_F(ImageStreamTest, DeflateLevelChangesTheSizeNotThePixels) {
  const Image image = PhotoLikeImage(320, 240, 3, 19);
  for (const std::string ext : {".tif", ".png"}) {
    SCOPED_TRACE(ext);
    std::string message;
    ImageWriterOptions fastest, smallest;
    fastest.deflate_level = 1;
    smallest.deflate_level = 9;
    ASSERT_EQ(StreamImage(Path("fast" + ext), image, fastest, 50, 20, &message), Status::kOk)
        << message;
    ASSERT_EQ(StreamImage(Path("small" + ext), image, smallest, 50, 21, &message), Status::kOk)
        << message;
    EXPECT_GT(fs::file_size(Path("fast" + ext)), fs::file_size(Path("small" + ext)));
    const auto codes = [](const Image& im) {
      std::vector<long> out;
      for (float v : im.pixels) out.push_back(std::lround(v * 255.0f));
      return out;
    };
    EXPECT_EQ(codes(Load(Path("fast" + ext))), codes(image));
    EXPECT_EQ(codes(Load(Path("small" + ext))), codes(image));
  }
  std::string why;
  ImageWriterOptions bad;
  bad.deflate_level = 0;
  EXPECT_FALSE(bad.Validate(&why));
  EXPECT_NE(why.find("deflate_level"), std::string::npos) << why;
  bad.deflate_level = 10;
  EXPECT_FALSE(bad.Validate(&why));
  SaveImageOptions bad_save;
  bad_save.deflate_level = 0;
  EXPECT_FALSE(bad_save.Validate(&why));
}

TEST_F(ImageStreamTest, CacheSmallerThanTheImageStillReturnsCorrectRegions) {
  // 3000 x 2000 x 3 is 18 MB as 8-bit samples and 72 MB as float; the cache holds 2 MB.
  constexpr int kW = 3000, kH = 2000;
  const Image image = PhotoLikeImage(kW, kH, 3, 8);
  ASSERT_TRUE(SaveImage(Path("big.png"), image).ok());
  ImageSourceCache cache(2.0);
  ImageSourceCache::OpenResult opened = cache.Open(Path("big.png"));
  ASSERT_TRUE(opened.ok()) << opened.message;
  ExpectRegionsMatch(*opened.source, Load(Path("big.png")), RandomRegions(kW, kH, 30, 400, 9));
}

TEST_F(ImageStreamTest, TwoThreadsReadTheSameSourceConcurrently) {
  constexpr int kW = 640, kH = 480;
  ASSERT_TRUE(SaveImage(Path("t.tif"), PhotoLikeImage(kW, kH, 3, 10)).ok());
  const Image image = Load(Path("t.tif"));
  ImageSourceCache cache(1.0);  // Small, so that the threads evict each other's tiles.
  ImageSourceCache::OpenResult opened = cache.Open(Path("t.tif"));
  ASSERT_TRUE(opened.ok()) << opened.message;
  const ImageSource& source = *opened.source;
  int mismatches[2] = {0, 0};
  int failures[2] = {0, 0};
  auto worker = [&](int index) {
    for (const Region& r : RandomRegions(kW, kH, 60, 200, 100 + index)) {
      std::vector<float> pixels(static_cast<std::size_t>(r.w) * r.h * 3);
      std::string message;
      if (source.ReadRegion(r.x0, r.y0, r.w, r.h, pixels.data(), &message) != Status::kOk) {
        ++failures[index];
      } else if (pixels != Crop(image, r.x0, r.y0, r.w, r.h).pixels) {
        ++mismatches[index];
      }
    }
  };
  std::thread a(worker, 0), b(worker, 1);
  a.join();
  b.join();
  EXPECT_EQ(failures[0] + failures[1], 0);
  EXPECT_EQ(mismatches[0] + mismatches[1], 0);
}

TEST_F(ImageStreamTest, OpenFailuresGiveIoErrorWithMessage) {
  std::ofstream(Path("text.png")) << "this is not an image\n";
  fs::create_directories(Path("folder.png"));
  ImageSourceCache cache;
  struct Case {
    std::string name;
    std::string message_part;
  };
  for (const Case& c : {Case{"missing.png", "no such file"}, Case{"folder.png", "directory"},
                        Case{"text.png", "text.png"}}) {
    SCOPED_TRACE(c.name);
    const ImageSourceCache::OpenResult r = cache.Open(Path(c.name));
    EXPECT_EQ(r.status, Status::kIoError);
    EXPECT_EQ(r.source, nullptr);
    EXPECT_NE(r.message.find(c.message_part), std::string::npos) << r.message;
  }
  // A broken file is not remembered once it has been fixed.
  ASSERT_TRUE(
      SaveImage(Path("text.png"), QuantizedImage(5, 4, 1, 255, PixelFormat::kUInt8, 11)).ok());
  EXPECT_TRUE(cache.Open(Path("text.png")).ok());
}

// A truncated OpenEXR file: its header and chunk table are intact, the last chunks are gone.
// (Not PNG: OpenImageIO 2.4 leaks when libpng aborts on a truncated PNG, which the sanitizer run
// tolerates only in the one test scripts/test.sh runs with full unwinding. Not JPEG: see
// ImageSourceCache in image_stream.h.)
TEST_F(ImageStreamTest, TruncatedFileGivesIoErrorOnRead) {
  ASSERT_TRUE(SaveImage(Path("full.exr"), FloatImage(300, 200, 3, 31)).ok());
  std::string bytes;
  {
    std::ifstream in(Path("full.exr"), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(Path("cut.exr"), std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  ImageSourceCache cache;
  ImageSourceCache::OpenResult opened = cache.Open(Path("cut.exr"));
  ASSERT_TRUE(opened.ok()) << opened.message;
  std::vector<float> pixels(300 * 10 * 3);
  std::string message;
  EXPECT_EQ(opened.source->ReadRegion(0, 190, 300, 10, pixels.data(), &message), Status::kIoError);
  EXPECT_NE(message.find("cut.exr"), std::string::npos) << message;
  std::cout << "  " << message << "\n";
}

// ---------------------------------------------------------------------------------------------
// Writing

TEST_F(ImageStreamTest, StreamedScanlineFilesEqualSaveImage) {
  struct Case {
    std::string ext;
    Image image;
    PixelFormat written;
  };
  const std::vector<Case> cases = {
      {"png", QuantizedImage(129, 97, 4, 255, PixelFormat::kUInt8, 12), PixelFormat::kUInt8},
      {"jpg", PhotoLikeImage(129, 97, 3, 13), PixelFormat::kUInt8},
      {"tif", QuantizedImage(129, 97, 3, 65535, PixelFormat::kUInt16, 14), PixelFormat::kUInt16},
      {"exr", FloatImage(129, 97, 3, 15), PixelFormat::kFloat32},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.ext);
    const SaveImageResult saved = SaveImage(Path("saved." + c.ext), c.image);
    ASSERT_TRUE(saved.ok()) << saved.message;
    std::string message;
    PixelFormat written = PixelFormat::kFloat32;
    ASSERT_EQ(StreamImage(Path("streamed." + c.ext), c.image, {}, 17, 16, &message, &written),
              Status::kOk)
        << message;
    EXPECT_EQ(written, c.written);
    // Bit-exact for every format, JPEG included: the encoder sees the same samples.
    EXPECT_EQ(Load(Path("streamed." + c.ext)).pixels, Load(Path("saved." + c.ext)).pixels);
  }
  EXPECT_EQ(DirEntries().size(), 2 * cases.size());  // No temporaries left.
}

// JPEG has no alpha: gray + alpha rows (a grey panorama) become a grey file holding exactly the
// gray channel (OpenImageIO 2.4's writer alone made RGB = (gray, alpha, 0) of them), from
// values and from codes alike.
TEST_F(ImageStreamTest, GrayAlphaRowsWriteAGreyJpegOfTheGrayChannel) {
  constexpr int kW = 97, kH = 61;
  const Image gray = PhotoLikeImage(kW, kH, 1, 23);
  Image gray_alpha = Image::Zeros(kW, kH, 2, PixelFormat::kUInt8);
  std::vector<std::uint8_t> codes;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      gray_alpha.at(x, y, 0) = gray.at(x, y, 0);
      gray_alpha.at(x, y, 1) = (x + y) % 3 == 0 ? 0.0f : 1.0f;  // Alpha must not leak in.
      codes.push_back(static_cast<std::uint8_t>(std::lround(gray.at(x, y, 0) * 255.0f)));
      codes.push_back(static_cast<std::uint8_t>(std::lround(gray_alpha.at(x, y, 1) * 255.0f)));
    }
  }
  ASSERT_TRUE(SaveImage(Path("gray.jpg"), gray).ok());
  std::string message;
  ASSERT_EQ(StreamImage(Path("values.jpg"), gray_alpha, {}, 17, 5, &message), Status::kOk)
      << message;
  ImageWriter::OpenResult opened =
      ImageWriter::Open(Path("codes.jpg"), kW, kH, 2, PixelFormat::kUInt8);
  ASSERT_TRUE(opened.ok()) << opened.message;
  ASSERT_EQ(opened.writer->WriteCodeRows(0, kH, PixelFormat::kUInt8, codes.data(), &message),
            Status::kOk)
      << message;
  ASSERT_EQ(opened.writer->Finish(&message), Status::kOk) << message;
  const Image expected = Load(Path("gray.jpg"));
  for (const char* name : {"values.jpg", "codes.jpg"}) {
    SCOPED_TRACE(name);
    const Image written = Load(Path(name));
    EXPECT_EQ(written.channels, 1);
    EXPECT_EQ(written.pixels, expected.pixels);  // The encoder saw the same samples.
  }
}

TEST_F(ImageStreamTest, CodeRowsWriteTheSameFileAsTheirValues) {
  // WriteCodeRows(codes k) must give the bytes of WriteRows(values k / code_max): unchanged
  // codes for the file's own type, converted ones otherwise, scanline and tiled, with pyramid
  // levels (fed from the values).
  struct Case {
    std::string name, ext;
    PixelFormat codes;
    std::optional<PixelFormat> file;
    bool tiled, pyramid;
  };
  const std::vector<Case> cases = {
      {"png8", "png", PixelFormat::kUInt8, std::nullopt, false, false},
      {"tif16", "tif", PixelFormat::kUInt16, std::nullopt, false, false},
      {"tif8_tiled", "tif", PixelFormat::kUInt8, std::nullopt, true, false},
      {"tif16_tiled_pyramid", "tif", PixelFormat::kUInt16, std::nullopt, true, true},
      {"codes16_in_tif8", "tif", PixelFormat::kUInt16, PixelFormat::kUInt8, false, false},
      {"codes8_in_tif16_tiled", "tif", PixelFormat::kUInt8, PixelFormat::kUInt16, true, false},
      {"codes8_in_exr", "exr", PixelFormat::kUInt8, std::nullopt, false, false},
  };
  constexpr int kW = 131, kH = 77, kChannels = 4;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const bool eight = c.codes == PixelFormat::kUInt8;
    const int code_max = eight ? 255 : 65535;
    std::mt19937 rng(31);
    std::vector<std::uint8_t> codes8;
    std::vector<std::uint16_t> codes16;
    Image values = Image::Zeros(kW, kH, kChannels, c.codes);
    const float scale = 1.0f / static_cast<float>(code_max);
    for (float& v : values.pixels) {
      const auto k = static_cast<unsigned>(rng() % static_cast<unsigned>(code_max + 1));
      if (eight) {
        codes8.push_back(static_cast<std::uint8_t>(k));
      } else {
        codes16.push_back(static_cast<std::uint16_t>(k));
      }
      v = static_cast<float>(k) * scale;
    }
    ImageWriterOptions options;
    options.format = c.file;
    options.tiled = c.tiled;
    options.pyramid = c.pyramid;
    options.tile_px = 32;
    const std::string from_values = Path(c.name + "_values." + c.ext);
    const std::string from_codes = Path(c.name + "_codes." + c.ext);
    std::string message;
    ASSERT_EQ(StreamImage(from_values, values, options, 19, 5, &message), Status::kOk) << message;
    ImageWriter::OpenResult opened =
        ImageWriter::Open(from_codes, kW, kH, kChannels, c.codes, options);
    ASSERT_TRUE(opened.ok()) << opened.message;
    const std::size_t row_samples = static_cast<std::size_t>(kW) * kChannels;
    for (int y0 = 0, band = 1; y0 < kH; band = band % 23 + 7) {
      const int rows = std::min(band, kH - y0);
      const void* at = eight ? static_cast<const void*>(&codes8[y0 * row_samples])
                             : static_cast<const void*>(&codes16[y0 * row_samples]);
      ASSERT_EQ(opened.writer->WriteCodeRows(y0, rows, c.codes, at, &message), Status::kOk)
          << message;
      y0 += rows;
    }
    ASSERT_EQ(opened.writer->Finish(&message), Status::kOk) << message;
    EXPECT_EQ(FileBytes(from_codes), FileBytes(from_values));
    EXPECT_EQ(Load(from_codes).pixels, Load(from_values).pixels);
  }
  EXPECT_THROW(
      {
        ImageWriter::OpenResult opened =
            ImageWriter::Open(Path("f.tif"), 4, 4, 1, PixelFormat::kUInt8);
        ASSERT_TRUE(opened.ok());
        const float zeros[16] = {};
        opened.writer->WriteCodeRows(0, 4, PixelFormat::kFloat32, zeros, nullptr);
      },
      PreconditionError);
}

TEST_F(ImageStreamTest, OutOfRangeFloatsAreClampedAndRoundedLikeSaveImage) {
  Image image = FloatImage(40, 30, 3, 17);
  image.source_format = PixelFormat::kUInt16;
  ASSERT_TRUE(SaveImage(Path("saved.png"), image).ok());
  std::string message;
  ASSERT_EQ(StreamImage(Path("streamed.png"), image, {}, 7, 18, &message), Status::kOk) << message;
  const Image loaded = Load(Path("streamed.png"));
  EXPECT_EQ(loaded.pixels, Load(Path("saved.png")).pixels);
  EXPECT_EQ(*std::max_element(loaded.pixels.begin(), loaded.pixels.end()), 1.0f);
  EXPECT_EQ(*std::min_element(loaded.pixels.begin(), loaded.pixels.end()), 0.0f);
}

TEST_F(ImageStreamTest, SixteenBitTiffStreamKeepsValuesThatEightBitsCannotRepresent) {
  Image image = QuantizedImage(61, 43, 3, 65535, PixelFormat::kUInt16, 19);
  int off_8bit_grid = 0;  // Codes that are not multiples of 257 need 16 bits.
  for (const float v : image.pixels) {
    if (static_cast<int>(std::lround(v * 65535.0f)) % 257 != 0) ++off_8bit_grid;
  }
  ASSERT_GT(off_8bit_grid, static_cast<int>(image.pixels.size()) * 9 / 10);
  for (const bool tiled : {false, true}) {
    SCOPED_TRACE(tiled ? "tiled" : "scanline");
    ImageWriterOptions options;
    options.tiled = tiled;
    options.tile_px = 16;
    const std::string path = Path(tiled ? "tiled.tif" : "scan.tif");
    std::string message;
    ASSERT_EQ(StreamImage(path, image, options, 9, 20, &message), Status::kOk) << message;
    const LoadImageResult loaded = LoadImage(path);
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    EXPECT_EQ(loaded.image.source_format, PixelFormat::kUInt16);
    ASSERT_EQ(loaded.image.pixels.size(), image.pixels.size());
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
      ASSERT_EQ(std::lround(loaded.image.pixels[i] * 65535.0f),
                std::lround(image.pixels[i] * 65535.0f))
          << "sample " << i;
    }
  }
}

TEST_F(ImageStreamTest, TiledFilesWithAPartialLastTileRowReadBackExactly) {
  // 77 rows = 2 full 32-px tile rows + 13; 100 columns = 3 tiles + 4.
  struct Case {
    std::string name;
    Image image;
  };
  for (const Case& c : {Case{"t.tif", QuantizedImage(100, 77, 3, 255, PixelFormat::kUInt8, 21)},
                        Case{"t.exr", FloatImage(100, 77, 4, 22)}}) {
    SCOPED_TRACE(c.name);
    ImageWriterOptions options;
    options.tiled = true;
    options.tile_px = 32;
    std::string message;
    ASSERT_EQ(StreamImage(Path(c.name), c.image, options, 45, 23, &message), Status::kOk)
        << message;
    auto in = OIIO::ImageInput::open(Path(c.name));
    ASSERT_TRUE(in) << OIIO::geterror();
    EXPECT_EQ(in->spec().tile_width, 32);
    EXPECT_EQ(in->spec().tile_height, 32);
    in->close();
    // The same values as a whole-image save (decoding 8-bit codes is not bit-exact to k / 255).
    ASSERT_TRUE(SaveImage(Path("saved_" + c.name), c.image).ok());
    EXPECT_EQ(Load(Path(c.name)).pixels, Load(Path("saved_" + c.name)).pixels);
  }
}

TEST_F(ImageStreamTest, BigTiffIsWrittenOnRequestAndReadsBack) {
  const Image image = QuantizedImage(50, 40, 3, 65535, PixelFormat::kUInt16, 24);
  for (const bool tiled : {false, true}) {
    SCOPED_TRACE(tiled ? "tiled" : "scanline");
    ImageWriterOptions options;
    options.bigtiff = true;
    options.tiled = tiled;
    options.tile_px = 16;
    const std::string path = Path(tiled ? "big_tiled.tif" : "big.tif");
    ImageWriter::OpenResult opened =
        ImageWriter::Open(path, 50, 40, 3, PixelFormat::kUInt16, options);
    ASSERT_TRUE(opened.ok()) << opened.message;
    EXPECT_TRUE(opened.writer->bigtiff());
    std::string message;
    ASSERT_EQ(opened.writer->WriteRows(0, image, &message), Status::kOk) << message;
    ASSERT_EQ(opened.writer->Finish(&message), Status::kOk) << message;
    // Classic TIFF: "II" 42; BigTIFF: "II" 43 (little-endian byte order on x86).
    EXPECT_EQ(FileHead(path, 4), std::string("II\x2B\x00", 4));
    const Image loaded = Load(path);
    ASSERT_EQ(loaded.pixels.size(), image.pixels.size());
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
      ASSERT_EQ(std::lround(loaded.pixels[i] * 65535.0f), std::lround(image.pixels[i] * 65535.0f));
    }
  }
  // Small files without the option stay classic TIFF.
  ImageWriter::OpenResult classic = ImageWriter::Open(Path("c.tif"), 8, 8, 1, PixelFormat::kUInt8);
  ASSERT_TRUE(classic.ok()) << classic.message;
  EXPECT_FALSE(classic.writer->bigtiff());
  std::string message;
  ASSERT_EQ(classic.writer->WriteRows(0, Image::Zeros(8, 8, 1), &message), Status::kOk);
  ASSERT_EQ(classic.writer->Finish(&message), Status::kOk) << message;
  EXPECT_EQ(FileHead(Path("c.tif"), 4), std::string("II\x2A\x00", 4));
}

// Sizes of the subimages (TIFF directories) of `path`, and whether each one after the first is
// marked as a reduced-resolution image (NewSubfileType 1), as pyramidal TIFF readers expect.
struct Level {
  int width_px;
  int height_px;
  bool reduced;
  bool operator==(const Level&) const = default;
};
void PrintTo(const Level& level, std::ostream* os) {
  *os << level.width_px << "x" << level.height_px << (level.reduced ? " reduced" : "");
}
std::vector<Level> Levels(const std::string& path) {
  std::vector<Level> levels;
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return levels;
  for (int sub = 0; in->seek_subimage(sub, 0); ++sub) {
    levels.push_back({in->spec().width, in->spec().height,
                      in->spec().get_int_attribute("tiff:subfiletype", 0) == 1});
  }
  in->geterror();  // The error of the seek past the last subimage.
  return levels;
}

// Reads subimage `index` as float.
Image ReadSubimage(const std::string& path, int index) {
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in);
  Image image;
  if (!in || !in->seek_subimage(index, 0)) return image;
  const OIIO::ImageSpec spec = in->spec();
  image = Image::Zeros(spec.width, spec.height, spec.nchannels);
  EXPECT_TRUE(
      in->read_image(index, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
      << in->geterror();
  return image;
}

TEST_F(ImageStreamTest, PyramidTiffHasHalvingLevelsOfBoxAverages) {
  // 300 x 201 with 64-px tiles: 150 x 101, 75 x 51, 38 x 26 (down to <= 64; odd sizes round up).
  const Image image = FloatImage(300, 201, 2, 25);
  const std::vector<Level> expected = {
      {300, 201, false}, {150, 101, true}, {75, 51, true}, {38, 26, true}};
  for (const bool tiled : {false, true}) {
    SCOPED_TRACE(tiled ? "tiled" : "scanline");
    ImageWriterOptions options;
    options.pyramid = true;
    options.tiled = tiled;
    options.tile_px = 64;
    const std::string path = Path(tiled ? "pyr_tiled.tif" : "pyr.tif");
    std::string message;
    ASSERT_EQ(StreamImage(path, image, options, 40, 26, &message), Status::kOk) << message;
    EXPECT_EQ(Levels(path), expected);
    EXPECT_EQ(Load(path).pixels, image.pixels);  // The base is untouched.
    // Level 1 is the 2x2 average of the base; its last row averages the base's last row alone.
    const Image level1 = ReadSubimage(path, 1);
    ASSERT_EQ(level1.width_px, 150);
    ASSERT_EQ(level1.height_px, 101);
    for (int y = 0; y < 101; ++y) {
      for (int x = 0; x < 150; ++x) {
        for (int c = 0; c < 2; ++c) {
          const int y1 = std::min(2 * y + 1, 200);
          const float mean =
              y1 > 2 * y ? (image.at(2 * x, 2 * y, c) + image.at(2 * x + 1, 2 * y, c) +
                            image.at(2 * x, y1, c) + image.at(2 * x + 1, y1, c)) /
                               4.0f
                         : (image.at(2 * x, 2 * y, c) + image.at(2 * x + 1, 2 * y, c)) / 2.0f;
          ASSERT_NEAR(level1.at(x, y, c), mean, kAverageTolerance * std::max(1.0f, std::abs(mean)))
              << x << "," << y << "," << c;
        }
      }
    }
  }
  EXPECT_EQ(DirEntries().size(), 2u);  // No scratch files left.
}

TEST_F(ImageStreamTest, MetadataIsWrittenAsStringAttributes) {
  ImageWriterOptions options;
  options.metadata = {{"Software", "convexstitch test"}, {"Artist", "A. Tester"}};
  std::string message;
  ASSERT_EQ(StreamImage(Path("m.tif"), QuantizedImage(9, 7, 3, 255, PixelFormat::kUInt8, 27),
                        options, 3, 28, &message),
            Status::kOk)
      << message;
  auto in = OIIO::ImageInput::open(Path("m.tif"));
  ASSERT_TRUE(in) << OIIO::geterror();
  EXPECT_EQ(in->spec().get_string_attribute("Software"), "convexstitch test");
  EXPECT_EQ(in->spec().get_string_attribute("Artist"), "A. Tester");
}

TEST_F(ImageStreamTest, FailuresLeaveNoFileAndNoTemporary) {
  // A missing directory, and a "directory" that is a regular file (fails even for root).
  std::ofstream(Path("plain_file")) << "x";
  for (const std::string& path : {Path("no/such/dir/out.tif"), Path("plain_file/out.png")}) {
    SCOPED_TRACE(path);
    const ImageWriter::OpenResult r = ImageWriter::Open(path, 8, 8, 3, PixelFormat::kUInt8);
    EXPECT_EQ(r.status, Status::kIoError);
    EXPECT_EQ(r.writer, nullptr);
    EXPECT_NE(r.message.find("out."), std::string::npos) << r.message;
  }
  const ImageWriter::OpenResult unknown =
      ImageWriter::Open(Path("out.xyz"), 8, 8, 3, PixelFormat::kUInt8);
  EXPECT_EQ(unknown.status, Status::kIoError);
  EXPECT_NE(unknown.message.find(".xyz"), std::string::npos) << unknown.message;
  EXPECT_EQ(DirEntries(), std::vector<std::string>{"plain_file"});

  // Destroyed half-way (scanline, tiled, pyramid): neither the output nor a temporary remains.
  struct Abandoned {
    std::string name;
    bool tiled;
    bool pyramid;
  };
  for (const Abandoned& c :
       {Abandoned{"half.png", false, false}, Abandoned{"half.jpg", false, false},
        Abandoned{"half.exr", true, false}, Abandoned{"half.tif", false, true},
        Abandoned{"half.tif", true, true}}) {
    SCOPED_TRACE(c.name + (c.tiled ? " tiled" : ""));
    ImageWriterOptions options;
    options.tiled = c.tiled;
    options.tile_px = 16;
    options.pyramid = c.pyramid;
    ImageWriter::OpenResult opened =
        ImageWriter::Open(Path(c.name), 40, 40, 3, PixelFormat::kUInt8, options);
    ASSERT_TRUE(opened.ok()) << opened.message;
    std::string message;
    ASSERT_EQ(opened.writer->WriteRows(0, Image::Zeros(40, 20, 3), &message), Status::kOk)
        << message;
    EXPECT_GT(DirEntries().size(), 1u);  // The temporary exists while writing.
    opened.writer.reset();
    EXPECT_EQ(DirEntries(), std::vector<std::string>{"plain_file"});
  }

  // The rename fails (target is a directory): the temporary is removed, the target kept.
  fs::create_directories(Path("taken.png"));
  std::string message;
  EXPECT_EQ(StreamImage(Path("taken.png"), QuantizedImage(8, 8, 1, 255, PixelFormat::kUInt8, 29),
                        {}, 3, 30, &message),
            Status::kIoError);
  EXPECT_NE(message.find("taken.png"), std::string::npos) << message;
  EXPECT_EQ(DirEntries(), (std::vector<std::string>{"plain_file", "taken.png"}));
}

TEST_F(ImageStreamTest, FormatRulesFollowSaveImage) {
  // Float source into JPEG: unset format -> uint8 (SaveImage's nearest-format rule); an explicit
  // float32 request -> kInvalidOptions and no file.
  ImageWriter::OpenResult jpeg = ImageWriter::Open(Path("f.jpg"), 8, 8, 3, PixelFormat::kFloat32);
  ASSERT_TRUE(jpeg.ok()) << jpeg.message;
  EXPECT_EQ(jpeg.writer->written_format(), PixelFormat::kUInt8);
  jpeg.writer.reset();
  ImageWriterOptions float_options;
  float_options.format = PixelFormat::kFloat32;
  const ImageWriter::OpenResult refused =
      ImageWriter::Open(Path("g.jpg"), 8, 8, 3, PixelFormat::kFloat32, float_options);
  EXPECT_EQ(refused.status, Status::kInvalidOptions);
  EXPECT_NE(refused.message.find("float32"), std::string::npos) << refused.message;
  EXPECT_EQ(
      ImageWriter::Open(Path("h.png"), 8, 8, 3, PixelFormat::kFloat32).writer->written_format(),
      PixelFormat::kUInt16);
  EXPECT_EQ(ImageWriter::Open(Path("i.exr"), 8, 8, 3, PixelFormat::kUInt8).writer->written_format(),
            PixelFormat::kFloat32);

  // Options a format cannot honour, and invalid values.
  ImageWriterOptions tiled_png;
  tiled_png.tiled = true;
  EXPECT_EQ(ImageWriter::Open(Path("t.png"), 8, 8, 3, PixelFormat::kUInt8, tiled_png).status,
            Status::kInvalidOptions);
  ImageWriterOptions pyramid_exr;
  pyramid_exr.pyramid = true;
  EXPECT_EQ(ImageWriter::Open(Path("p.exr"), 8, 8, 3, PixelFormat::kUInt8, pyramid_exr).status,
            Status::kInvalidOptions);
  ImageWriterOptions bad_tile;
  bad_tile.tile_px = 40;
  std::string why;
  EXPECT_FALSE(bad_tile.Validate(&why));
  EXPECT_NE(why.find("tile_px"), std::string::npos) << why;
  EXPECT_EQ(ImageWriter::Open(Path("b.tif"), 8, 8, 3, PixelFormat::kUInt8, bad_tile).status,
            Status::kInvalidOptions);
  ImageWriterOptions bad_quality;
  bad_quality.jpeg_quality = 0;
  EXPECT_EQ(ImageWriter::Open(Path("q.jpg"), 8, 8, 3, PixelFormat::kUInt8, bad_quality).status,
            Status::kInvalidOptions);
  EXPECT_TRUE(DirEntries().empty());
}

TEST_F(ImageStreamTest, ProtocolViolationsThrow) {
  EXPECT_THROW(ImageWriter::Open(Path("z.png"), 0, 8, 3, PixelFormat::kUInt8), PreconditionError);
  ImageWriter::OpenResult opened = ImageWriter::Open(Path("w.png"), 8, 8, 3, PixelFormat::kUInt8);
  ASSERT_TRUE(opened.ok()) << opened.message;
  ImageWriter& writer = *opened.writer;
  std::string message;
  EXPECT_THROW(writer.WriteRows(1, Image::Zeros(8, 1, 3), &message), PreconditionError);
  EXPECT_THROW(writer.WriteRows(0, Image::Zeros(7, 1, 3), &message), PreconditionError);
  EXPECT_THROW(writer.WriteRows(0, Image::Zeros(8, 9, 3), &message), PreconditionError);
  ASSERT_EQ(writer.WriteRows(0, Image::Zeros(8, 5, 3), &message), Status::kOk);
  EXPECT_THROW(writer.Finish(&message), PreconditionError);  // 3 rows missing.
  ASSERT_EQ(writer.WriteRows(5, Image::Zeros(8, 3, 3), &message), Status::kOk);
  ASSERT_EQ(writer.Finish(&message), Status::kOk) << message;
  EXPECT_THROW(writer.Finish(&message), PreconditionError);
  EXPECT_EQ(DirEntries(), std::vector<std::string>{"w.png"});
}

}  // namespace
}  // namespace convexstitch
