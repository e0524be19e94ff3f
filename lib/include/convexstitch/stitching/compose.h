// Compositing: warping at full resolution, gain compensation, seams, multi-band blending.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "convexstitch/core/progress.h"
#include "convexstitch/core/status.h"
#include "convexstitch/core/thread_pool.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/camera.h"

namespace convexstitch {

enum class BlendMode {
  kMultiband,  // Burt & Adelson Laplacian pyramids of the seam-masked images (OpenCV's default).
  kFeather,    // Weighted mean, weights = distance to each image's border (ignores seams).
  kNone,       // Hard seams: each pixel from one image.
};
// "multiband", "feather", "none" (the CLI's --blend names).
std::string_view BlendModeToString(BlendMode mode);
// Parses the names above; returns false for anything else.
bool BlendModeFromString(std::string_view name, BlendMode* mode);

enum class SeamMode {
  kDistance,  // Each canvas pixel goes to the covering image for which it is farthest from
              // that image's border (distance transforms at seam resolution, bilinearly
              // upsampled); ties go to the lower image index.
  kGraphCut,  // Colour-gradient graph cut (OpenCV's GraphCutSeamFinder, COST_COLOR_GRAD) on the
              // seam-resolution images; a full-resolution pixel takes the covering image that
              // owns its seam cell, falling back to the distance rule where none does.
};
// "distance", "graphcut" (the CLI's --seam names).
std::string_view SeamModeToString(SeamMode mode);
// Parses the names above; returns false for anything else.
bool SeamModeFromString(std::string_view name, SeamMode* mode);

// Compositing of already aligned images, tile by tile. The canvas is cut into square tiles
// (ComposeOptions::tile_px), each rendered with a margin of the pixels its pyramid levels depend
// on, so that memory is bounded by the tiles in flight, one row of finished tiles (4 (C + 1) bytes
// per canvas column per row, 1 or 2 for a sink that quantizes) and small seam-resolution and
// low-resolution buffers -- never by the canvas. Multi-band blending is split exactly: the K
// fine levels (K = 2 .. 4, the fewest whose whole-canvas coarse buffers fit an eighth of the
// budget and 48 MB: fewer levels per tile mean narrower tile margins) are computed in each
// tile, the coarse ones once for the whole canvas on the 1 / 2^K-scale Gaussian level that a
// first pass over the tiles produces. Results do not depend on the thread pool, and depend on
// tile_px and ComposeResources::memory_budget_mb only through float rounding at tile margins
// (tested).
struct ComposeOptions {
  BlendMode blend = BlendMode::kMultiband;
  SeamMode seam = SeamMode::kDistance;
  // Per-image, per-channel gains estimated on the overlaps before seams (Brown & Lowe 2007,
  // Sec. 6), from the mean intensities of the pairwise overlaps at seam resolution.
  bool gain_compensation = true;
  // The gain model's priors, in [0, 1] intensity units and in gain units: the standard
  // deviation of the normalized intensity error (B&L: 10 grey levels of 255) and of the gains
  // around 1 (B&L: 0.1). The gain prior leaves a fraction of about
  // 1 / (1 + 4 I^2 sigma_gain^2 / sigma_noise^2) of an exposure mismatch uncorrected (I = mean
  // overlap intensity) between two images: ~13 % at I = 0.5, ~20 % at I = 0.4 with these
  // defaults (a 25 % exposure step is corrected to ~4-6 %), and chains of images accumulate
  // it. OpenCV's GainCompensator uses the same prior. Raise sigma_gain to trust the data more
  // (1.0 leaves < 0.5 %).
  double gain_sigma_noise = 10.0 / 255.0;
  double gain_sigma_gain = 0.1;
  // Gains to apply instead of estimating them: empty = estimate (or all 1 without
  // gain_compensation); else per image, per colour channel of the panorama (ComposeResult::
  // gains' layout, e.g. those of an earlier render of the same rig), each finite and > 0, and
  // then gain_compensation is not consulted. A count that does not match the images or the
  // panorama's colour channels is kInvalidInput.
  std::vector<std::vector<double>> fixed_gains;
  // kMultiband: 0 = derived like OpenCV's blend strength 5: blend_width = 5 % of
  // sqrt(canvas area), bands = max(1, ceil(log2(blend_width)) - 1); else the number of bands
  // (pyramid levels below full resolution), in [0, 24]. Either way it is reduced so that the
  // coarsest level keeps >= 8 px on the canvas's shorter side (0 bands = hard seams).
  int num_bands = 0;
  // Resolution at which gains and seams are computed, megapixels of the canvas (never upscaled).
  double seam_megapixels = 0.1;
  // Crop the output to the largest axis-aligned rectangle fully covered by images.
  bool crop = false;
  // Side of the square render tiles, in canvas pixels: a multiple of 64 in [64, 8192], or 0
  // (auto): 256 px when the multiband margins of the chosen split (5 * 2^K px) add at most 75 %
  // work (K = 2, 3, and the other blend modes), else 512 px.
  int tile_px = 0;
  bool Validate(std::string* why) const;
};

// What the caller lends compositing (resources, not options: they change how it runs, never
// the panorama beyond the float rounding ComposeOptions describes).
struct ComposeResources {
  // The threads the tiles, the seam images and the coarse blend run on; null: the calling
  // thread only. Results are bit-identical for every thread count.
  ThreadPool* thread_pool = nullptr;
  // Working-memory budget of compositing in MB (the inputs' pixel cache is the caller's):
  // limits how many tiles are rendered at once, and shrinks the tiles (to >= 128 px) when a
  // row of finished tiles would take more than half of it. When even that exceeds it,
  // compositing proceeds with one tile at a time and ComposeResult::estimated_peak_mb says so.
  double memory_budget_mb = 1024.0;
  // Optional progress: ("compose pass 1", rows of tiles done, rows in pass 1), then the same
  // for "compose pass 2" (rows of the output). Called on the calling thread only, between rows
  // of tiles (the rows' tiles run on thread_pool), with done = 0 before the first row; it
  // must not call back into the compositor. Null: no calls. When it cancels (returns false,
  // core/progress.h), Compose stops before the next row of tiles with kCancelled.
  ProgressCallback progress = {};
  bool Validate(std::string* why) const;
};

// The axis-aligned canvas in surface coordinates that covers every image. Canvas pixel (u, v)
// is centred at surface point (x0 + u, y0 + v).
struct CanvasBounds {
  double x0 = 0.0, y0 = 0.0;  // Surface coordinate of canvas pixel (0, 0).
  int width_px = 0, height_px = 0;
};
// Bounds of the mapped image borders (the outer edges of the border pixels, sampled at least
// once per pixel): the canvas holds the pixel centres inside them (an identity mapping of a
// w x h image gives x0 = y0 = 0 and w x h). kImplausibleWarp when a border point has no surface
// point or the bounds are unbounded or larger than 2^30 px per side; kInvalidInput for an
// empty or malformed mapping. The caller applies its own megapixel budget.
struct CanvasResult {
  Status status = Status::kInvalidInput;
  std::string message;
  CanvasBounds bounds;
  bool ok() const { return status == Status::kOk; }
};
CanvasResult ComputeCanvas(const PanoramaMapping& mapping);

struct ComposeResult {
  Status status = Status::kInvalidInput;
  std::string message = "Compose() was not called.";
  // The panorama: the images' colour channels (alpha dropped; gray mixed with RGB becomes RGB)
  // plus one alpha/coverage channel: 1 where a source pixel's area covers the canvas pixel's
  // centre, else 0, with all channels 0 there. source_format is the highest of the inputs'
  // (uint8 < uint16 < float32); integer formats are clamped to [0, 1], float is not.
  Image panorama;
  CanvasBounds canvas;                     // After cropping.
  std::vector<std::vector<double>> gains;  // Per image, per channel (all 1 when disabled).
  int num_bands = 0;                       // Multiband levels actually used (0 for other modes).
  int fine_levels = 0;                     // Of those, rendered per tile (the rest canvas-wide).
  double seam_scale = 0.0;                 // Seam-resolution pixels per canvas pixel (<= 1).
  int num_tiles = 0;                       // Render tiles (per pass).
  int tile_px = 0;                 // Tile side used (tile_px or auto; smaller for the budget).
  int concurrent_tiles = 0;        // Tiles rendered at once (budget and threads).
  double estimated_peak_mb = 0.0;  // Working set estimate of the chosen schedule.
  // Wall time of the stages, seconds: seam grid, gains and seams; pass 1 (coverage, coarse
  // Gaussians); the canvas-wide coarse blend; pass 2 (rendering, including the sink's writes).
  double seams_s = 0.0, pass1_s = 0.0, coarse_s = 0.0, pass2_s = 0.0;
  bool ok() const { return status == Status::kOk; }
};

// Megabytes of decoded input that the busiest row of Compose's tiles reads with these arguments:
// per image the full-width strips of `strip_rows` rows (ImageSourceCache::kStripRows) under the
// row's contexts, pass 2's margins included, for the tile side and multiband split that Compose
// will choose. A decoded-pixel cache of at least this size decodes each input strip once per
// pass over the canvas; a smaller one decodes sequential files (JPEG, PNG) again from the top.
// Only the sources' sizes and sample types are used (no pixel is read). 0 when Compose would
// reject the arguments. `memory_budget_mb`: ComposeResources::memory_budget_mb.
double ComposeRowBandMegabytes(const std::vector<const ImageSource*>& sources,
                               const PanoramaMapping& mapping,
                               const CanvasBounds& canvas,
                               const ComposeOptions& options,
                               double memory_budget_mb,
                               int strip_rows);

// Receives a composed panorama row band by row band, top to bottom. With a thread pool of more
// than one thread, Compose may call WriteRows from a thread of its own (never two calls at once,
// always in row order) while it renders the next band.
class PanoramaSink {
 public:
  virtual ~PanoramaSink() = default;
  // Once, before any rows: the output canvas (after cropping), its samples per pixel (colour
  // channels + alpha) and the inputs' highest sample format. A non-ok status aborts Compose.
  virtual Status Begin(const CanvasBounds& canvas,
                       int channels,
                       PixelFormat format,
                       std::string* message) = 0;
  // Rows [y0, y0 + rows.height_px) of the output, full width; y0 is the number of rows
  // delivered before. A non-ok status aborts Compose (with this message).
  virtual Status WriteRows(int y0, const Image& rows, std::string* message) = 0;
  // Asked after Begin: the integer format the sink stores the samples in, if it rounds them to
  // one (a file writer), else nullopt (keep the float values). When set, Compose may deliver
  // rows already rounded to that format's codes (values k / 255 or k / 65535, clamped to
  // [0, 1]), which lets it buffer a row of finished tiles in 1 or 2 bytes per sample instead
  // of 4; the sink's own rounding then reproduces the same codes.
  virtual std::optional<PixelFormat> quantized_format() const { return std::nullopt; }
  // With quantized_format() set, Compose delivers its rows through this instead of WriteRows:
  // rows [y0, y0 + rows) as codes of `format` (that format; width_px x channels interleaved
  // samples per row, native byte order; code k stands for k / 255 or k / 65535). The default
  // converts them to those values and calls WriteRows, a few dozen rows at a time; a sink that
  // stores the codes (ImageWriter::WriteCodeRows) overrides it and skips both conversions.
  virtual Status WriteCodeRows(int y0,
                               int width_px,
                               int rows,
                               int channels,
                               PixelFormat format,
                               const void* codes,
                               std::string* message);
};

// A sink that keeps the panorama in memory.
class MemoryPanoramaSink final : public PanoramaSink {
 public:
  Status Begin(const CanvasBounds& canvas,
               int channels,
               PixelFormat format,
               std::string* message) override;
  Status WriteRows(int y0, const Image& rows, std::string* message) override;
  Image image;  // The panorama after a successful Compose.
};

// A sink that keeps the panorama in memory at a sample depth, as a file of that depth would
// store it: for 8- and 16-bit, the very codes Compose hands a file writer (quantized_format),
// so the pixels equal those of a PNG or TIFF written from the same run; for float, the values.
// Unset depth: the inputs' highest sample format (what Begin is given; the depth a file
// format that stores it gets, `--depth auto`).
class CodedPanoramaSink final : public PanoramaSink {
 public:
  explicit CodedPanoramaSink(std::optional<PixelFormat> depth = std::nullopt) : depth_(depth) {}
  Status Begin(const CanvasBounds& canvas,
               int channels,
               PixelFormat format,
               std::string* message) override;
  Status WriteRows(int y0, const Image& rows, std::string* message) override;
  std::optional<PixelFormat> quantized_format() const override;
  Status WriteCodeRows(int y0,
                       int width_px,
                       int rows,
                       int channels,
                       PixelFormat format,
                       const void* codes,
                       std::string* message) override;

  // After a successful Compose: the panorama, width_px x height_px x channels interleaved
  // samples of `format` (native byte order), row-major and packed; channels is the colour
  // channels + alpha.
  int width_px = 0;
  int height_px = 0;
  int channels = 0;
  PixelFormat format = PixelFormat::kUInt8;
  std::vector<unsigned char> samples;

 private:
  std::optional<PixelFormat> depth_;
};

// Renders the panorama of `sources` (same order as mapping.cameras) on `canvas` into `sink`:
// estimates gains and seams at seam resolution, then warps the images at full resolution
// (cv::remap bilinear, split below remap's 32767 px limit) tile by tile, reading only the
// source regions each tile needs, and blends. Throws PreconditionError when the sources do not
// match the mapping (count, size, null); kInvalidOptions for invalid options or resources,
// kInvalidInput for an invalid canvas, incompatible channel counts or no coverage at all,
// kIoError when a source cannot be read, and the sink's status when it fails.
// ComposeResult::panorama stays empty.
// `previews` (empty, or one per source, null for none): reduced copies of the sources (any
// size below theirs; the same frame, e.g. the registration images), from which the
// seam-resolution images are made when a preview has at least one pixel per seam cell, instead
// of reading the whole source once more. Both give area means per cell; which one is used
// changes the seams and gains only within that averaging.
ComposeResult Compose(const std::vector<const ImageSource*>& sources,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options,
                      const ComposeResources& resources,
                      PanoramaSink* sink,
                      const std::vector<const ImageSource*>& previews = {});

// The same for images in memory, returning the panorama in ComposeResult::panorama.
ComposeResult Compose(const std::vector<const Image*>& images,
                      const PanoramaMapping& mapping,
                      const CanvasBounds& canvas,
                      const ComposeOptions& options = {},
                      const ComposeResources& resources = {});

}  // namespace convexstitch
