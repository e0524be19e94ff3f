// libFuzzer target: image files of arbitrary bytes through the io module, the way the stitcher
// reads its inputs: LoadImage at full resolution, LoadImage downscaled (the registration path,
// with a small decode budget so that the strip decoder runs once it exists), and
// ImageSourceCache::Open + ReadRegion of the whole image (the compositing path; of the top and
// bottom rows only for tall images, see CheckCache).
//
// Input layout: byte 0 selects the file name extension (kExtensions[byte % size]), the rest is
// the file. The extension picks OpenImageIO's first reader, so each seed reaches the decoder of
// its format directly, and a mutated byte 0 feeds the same bytes to another decoder (when the
// extension's reader rejects the file, OpenImageIO tries the others, i.e. content sniffing;
// ".bin" has no reader of its own and reaches sniffing directly). A selector byte rather than
// sniffing alone because most fuzzed files are broken, and a broken file of format X would then
// mostly exercise the header checks of every other reader instead of X's decoder.
//
// Checked (the library contract, io/image_io.h and io/image_stream.h):
//   - no exception escapes (expected failures are a Status; only programmer errors throw, and
//     the target makes none), no crash, no sanitizer report;
//   - ok => the image is consistent and non-empty, within kMaxChannels and the input limit,
//     of the size the options ask for, integer samples in [0, 1];
//   - not ok => kIoError or kInvalidInput with a non-empty message;
//   - the cache's source has the same size and channels as LoadImage's image when both succeed.
// The input limit (kMaxInputMegapixels) is small so that a fuzzed header cannot make the
// fuzzer run out of memory or time: a 1 MP image of 64 float channels is 256 MB.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"

namespace {

namespace fs = std::filesystem;
using convexstitch::Image;
using convexstitch::ImageSize;
using convexstitch::ImageSource;
using convexstitch::ImageSourceCache;
using convexstitch::LoadImage;
using convexstitch::LoadImageOptions;
using convexstitch::LoadImageResult;
using convexstitch::PixelFormat;
using convexstitch::Status;

constexpr const char* kExtensions[] = {"png", "jpg", "tif", "exr", "bmp", "hdr",  "tga", "ppm",
                                       "gif", "psd", "dpx", "sgi", "ico", "webp", "bin"};
constexpr std::size_t kNumExtensions = std::size(kExtensions);

constexpr double kMaxInputMegapixels = 1.0;
// The registration path's settings, scaled down: a 0.05 MP target and a 0.5 MB decode budget.
constexpr double kDownscaledMegapixels = 0.05;
constexpr double kDecodeMegabytes = 0.5;
// Float samples a whole-image ReadRegion may allocate (64 MB): the cache has no input limit.
constexpr std::size_t kMaxRegionSamples = std::size_t{16} << 20;

[[noreturn]] void Fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "image_load_fuzzer: %s (%s)\n", what, detail.c_str());
  std::abort();
}

void Check(bool condition, const char* what, const std::string& detail = "") {
  if (!condition) Fail(what, detail);
}

// A directory of this process for the input files, removed at exit (not after a crash, which
// leaves it for inspection; the pid keeps concurrent runs apart). /dev/shm when there is one:
// every input is written and read back, and tmpfs keeps that off the disk.
class ScratchDir {
 public:
  ScratchDir() {
    std::error_code ec;
    const fs::path base =
        fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    dir_ = base / ("convexstitch-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return dir_; }

 private:
  fs::path dir_;
};

std::string Describe(const LoadImageResult& r) {
  return r.message + " [" + std::to_string(r.image.width_px) + "x" +
         std::to_string(r.image.height_px) + "x" + std::to_string(r.image.channels) + "]";
}

void CheckLoad(const LoadImageResult& r, const LoadImageOptions& options) {
  if (!r.ok()) {
    Check(r.status == Status::kIoError || r.status == Status::kInvalidInput,
          "LoadImage failed with an unexpected status", r.message);
    Check(!r.message.empty(), "LoadImage failed without a message");
    return;
  }
  const Image& image = r.image;
  Check(image.IsConsistent() && !image.empty(), "inconsistent or empty image", Describe(r));
  Check(image.channels <= convexstitch::kMaxChannels, "more channels than kMaxChannels",
        Describe(r));
  Check(r.file_width_px > 0 && r.file_height_px > 0 &&
            static_cast<double>(r.file_width_px) * r.file_height_px <= kMaxInputMegapixels * 1e6,
        "a file over the input limit was decoded", Describe(r));
  // The full size is the file's, transposed by orientations 5..8.
  const bool swapped = options.apply_orientation && r.file_orientation >= 5;
  Check(r.file_orientation >= 1 && r.file_orientation <= 8, "orientation outside 1..8",
        std::to_string(r.file_orientation));
  Check(r.full_size.width_px == (swapped ? r.file_height_px : r.file_width_px) &&
            r.full_size.height_px == (swapped ? r.file_width_px : r.file_height_px),
        "full_size does not match the file's size", Describe(r));
  const ImageSize expected = convexstitch::SizeForMegapixels(
      r.full_size.width_px, r.full_size.height_px, options.max_megapixels);
  Check(image.width_px == expected.width_px && image.height_px == expected.height_px,
        "image size differs from SizeForMegapixels(full_size, max_megapixels)", Describe(r));
  if (image.source_format != PixelFormat::kFloat32) {
    for (float v : image.pixels) {
      // Integer codes scaled to [0, 1]; area averages of them stay inside too.
      Check(v >= 0.0f && v <= 1.0f, "integer sample outside [0, 1]", std::to_string(v));
    }
  }
}

void CheckCache(const std::string& path, const LoadImageResult& full) {
  // A small cache, so that strips are evicted and decoded again within one read.
  ImageSourceCache cache(/*max_megabytes=*/4.0);
  ImageSourceCache::OpenResult opened = cache.Open(path);
  if (!opened.ok()) {
    Check(opened.status == Status::kIoError && !opened.message.empty(),
          "Open failed without kIoError and a message", opened.message);
    return;
  }
  const ImageSource& source = *opened.source;
  const int w = source.width_px(), h = source.height_px(), channels = source.channels();
  Check(w > 0 && h > 0 && channels > 0, "opened an empty image");
  if (full.ok()) {
    Check(w == full.image.width_px && h == full.image.height_px &&
              channels == full.image.channels && source.format() == full.image.source_format,
          "cache and LoadImage disagree on the image's shape or format",
          std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(channels) + " vs " +
              Describe(full));
  }
  const double samples = static_cast<double>(w) * h * channels;
  if (static_cast<double>(w) * h > kMaxInputMegapixels * 1e6 ||
      samples > static_cast<double>(kMaxRegionSamples)) {
    return;
  }
  // The whole image, or for tall images its first and last kBandRows rows: under ASan each of
  // the cache's 64-row strips costs OpenImageIO's reader tens of milliseconds (a 4 x 197121 px
  // DPX took 84 s, against 0.6 s without sanitizers), which would turn every tall image into a
  // timeout. Both bands still cross strip boundaries and reach the file's end.
  constexpr int kBandRows = 3 * ImageSourceCache::kStripRows / 2;
  std::vector<std::pair<int, int>> bands;  // (first row, rows)
  if (h <= 2 * kBandRows) {
    bands.emplace_back(0, h);
  } else {
    bands.emplace_back(0, kBandRows);
    bands.emplace_back(h - kBandRows, kBandRows);
  }
  std::vector<float> pixels;
  std::string message;
  for (const auto& [y0, rows] : bands) {
    pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(rows) *
                  static_cast<std::size_t>(channels));
    const Status status = source.ReadRegion(0, y0, w, rows, pixels.data(), &message);
    Check(status == Status::kOk || status == Status::kIoError, "ReadRegion: unexpected status",
          message);
    Check(!message.empty(), "ReadRegion without a message");
    if (status != Status::kOk) break;
  }
}

void Run(const std::uint8_t* data, std::size_t size) {
  static const ScratchDir scratch;
  if (size == 0) return;
  const std::string path =
      (scratch.path() / (std::string("input.") + kExtensions[data[0] % kNumExtensions])).string();
  {
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    Check(static_cast<bool>(file), "cannot write the input file", path);
  }

  LoadImageOptions full_options;
  full_options.max_input_megapixels = kMaxInputMegapixels;
  const LoadImageResult full = LoadImage(path, full_options);
  CheckLoad(full, full_options);

  LoadImageOptions small_options = full_options;
  small_options.max_megapixels = kDownscaledMegapixels;
  small_options.max_decode_megabytes = kDecodeMegabytes;
  CheckLoad(LoadImage(path, small_options), small_options);

  CheckCache(path, full);
  std::error_code ec;
  fs::remove(path, ec);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    Run(data, size);
  } catch (const std::exception& e) {
    Fail("exception escaped the io module", e.what());
  } catch (...) {
    Fail("exception escaped the io module", "not a std::exception");
  }
  return 0;
}
