// Streaming image I/O for images larger than memory: region reads of input files through a
// bounded cache, and row-ordered writes of an output file (scanline or tiled, BigTIFF when
// needed) that never holds the whole image. OpenImageIO stays inside the .cc file.
//
// Value conventions are those of io/image.h and image_io.h: integer samples scaled to [0, 1],
// float samples unchanged, pixel frames upright (EXIF orientation applied, as LoadImage does).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_attribute.h"

namespace convexstitch {

// Read access to an image by rectangular regions. Implementations are thread-safe: several
// threads may call ReadRegion at once.
class ImageSource {
 public:
  virtual ~ImageSource() = default;
  virtual int width_px() const = 0;
  virtual int height_px() const = 0;
  virtual int channels() const = 0;
  virtual PixelFormat format() const = 0;  // The file's (or image's) sample type.
  // Writes the w x h region with top-left pixel (x0, y0) as interleaved float samples, row-major,
  // channels() per pixel, into out[0 .. w * h * channels()). The region must lie inside the
  // image (throws PreconditionError otherwise; an empty region is fine). kIoError when the file
  // cannot be decoded; *message (if not null) is "ok" or says why.
  virtual Status ReadRegion(
      int x0, int y0, int w, int h, float* out, std::string* message) const = 0;
  // True if ReadRegionNative is available: the samples in the file's own type, without the
  // conversion to float (a quarter of the data for 8-bit files, and no conversion pass).
  virtual bool has_native_samples() const { return false; }
  // As ReadRegion, but the samples in format()'s type: uint8 or uint16 codes (unscaled), or
  // float, w * h * channels() of them into `out`. Throws PreconditionError when
  // !has_native_samples(). For integer formats ReadRegion returns these codes / 255 or / 65535.
  virtual Status ReadRegionNative(
      int x0, int y0, int w, int h, void* out, std::string* message) const;
};

// An ImageSource over decoded file samples held in memory: uint8 or uint16 codes (unscaled)
// or floats, channels() per pixel, row-major (LoadImage keeps them with
// LoadImageOptions::keep_full_resolution). Float reads convert exactly as the cache's sources
// do, so both kinds of source give the same values for the same file.
class CodedImageSource final : public ImageSource {
 public:
  // codes.size() must be width_px * height_px * channels * (1, 2 or 4 bytes by format).
  CodedImageSource(int width_px,
                   int height_px,
                   int channels,
                   PixelFormat format,
                   std::vector<unsigned char> codes);
  int width_px() const override { return width_px_; }
  int height_px() const override { return height_px_; }
  int channels() const override { return channels_; }
  PixelFormat format() const override { return format_; }
  Status ReadRegion(int x0, int y0, int w, int h, float* out, std::string* message) const override;
  bool has_native_samples() const override { return true; }
  Status ReadRegionNative(
      int x0, int y0, int w, int h, void* out, std::string* message) const override;
  std::size_t size_bytes() const { return codes_.size(); }

 private:
  int width_px_, height_px_, channels_;
  PixelFormat format_;
  std::vector<unsigned char> codes_;
};

// An ImageSource over pixels in the caller's memory (an ImageView): native reads copy the
// codes, float reads convert them exactly as CodedImageSource does, so a view and a file of the
// same codes read the same values. Upright views (orientation 1) are read in place, not
// copied (the memory must outlive the source); another orientation is turned upright once, into
// a buffer the source owns. Throws PreconditionError for an invalid view (ImageView::Validate).
class ImageViewSource final : public ImageSource {
 public:
  explicit ImageViewSource(const ImageView& view);
  int width_px() const override { return upright_.width_px; }
  int height_px() const override { return upright_.height_px; }
  int channels() const override { return upright_.channels; }
  PixelFormat format() const override { return upright_.format; }
  Status ReadRegion(int x0, int y0, int w, int h, float* out, std::string* message) const override;
  bool has_native_samples() const override { return true; }
  Status ReadRegionNative(
      int x0, int y0, int w, int h, void* out, std::string* message) const override;
  // The upright pixels: the caller's view, or the source's own upright copy (orientation 1).
  const ImageView& upright() const { return upright_; }

 private:
  std::vector<unsigned char> owned_;  // The upright copy, for orientations other than 1.
  ImageView upright_;
};

// An ImageSource over an Image in memory (not copied: `image` must outlive the source).
class MemoryImageSource final : public ImageSource {
 public:
  explicit MemoryImageSource(const Image& image);
  int width_px() const override { return image_->width_px; }
  int height_px() const override { return image_->height_px; }
  int channels() const override { return image_->channels; }
  PixelFormat format() const override { return image_->source_format; }
  Status ReadRegion(int x0, int y0, int w, int h, float* out, std::string* message) const override;

 private:
  const Image* image_;
};

// A cache of decoded file pixels shared by the FileImageSources opened from it, at most
// max_megabytes of decoded pixels (least recently used tiles are evicted). Private to the
// caller: it does not use or modify OpenImageIO's process-wide shared cache. Untiled files
// (JPEG, PNG, scanline TIFF) are cached as full-width strips of 64 rows, so a region decodes
// only the strips it touches (but sequential formats such as PNG and JPEG may re-decode from
// the top of the file when an evicted strip is needed again). Limitation: a truncated JPEG
// whose decoder only warns (libjpeg fills the missing rows with grey) is not reported by
// OpenImageIO's ImageCache, so ReadRegion returns the grey rows with kOk where LoadImage gives
// kIoError; truncated PNG, TIFF and OpenEXR data give kIoError.
class ImageSourceCache {
 public:
  explicit ImageSourceCache(double max_megabytes = 256.0);
  ~ImageSourceCache();
  ImageSourceCache(const ImageSourceCache&) = delete;
  ImageSourceCache& operator=(const ImageSourceCache&) = delete;

  struct OpenResult {
    Status status = Status::kIoError;
    std::string message;
    std::unique_ptr<ImageSource> source;  // Valid while this cache lives.
    bool ok() const { return status == Status::kOk; }
  };
  // Opens `path` (first subimage, all channels, EXIF orientation applied). kIoError for
  // missing, unreadable or non-image files.
  OpenResult Open(const std::string& path);
  // Changes the bound of the decoded pixels (> 0); tiles beyond it are evicted as needed.
  void SetMaxMegabytes(double max_megabytes);
  // Megabytes of pixels decoded from files so far (a strip evicted and read again counts
  // twice).
  double DecodedMegabytes() const;

  // Files without tiles (JPEG, PNG, strip TIFF) are cached as full-width strips of this many
  // rows.
  static constexpr int kStripRows = 64;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

struct ImageWriterOptions {
  // Sample type of the file. Unset: as SaveImage (the nearest the format can store to
  // `source_format` given to Open). A type that the file format cannot store gives
  // kInvalidOptions.
  std::optional<PixelFormat> format;
  int jpeg_quality = 95;  // 1 .. 100; JPEG only.
  // Deflate effort of the lossless formats, 1 (fastest) .. 9 (smallest): TIFF's zip
  // compression and PNG. The default 4 writes a 20 MP RGBA TIFF ~2.4x faster than OpenImageIO's
  // default 6 for a 6.6 % larger file (docs/benchmarks.md); other formats ignore it.
  int deflate_level = 4;
  // Tiled TIFF (tile_px x tile_px tiles). Only for formats that support tiles (TIFF, EXR);
  // others give kInvalidOptions.
  bool tiled = false;
  int tile_px = 256;  // Multiple of 16, in [16, 4096].
  // TIFF only (other formats give kInvalidOptions): BigTIFF when true, or automatically when the
  // uncompressed pixel data (pyramid levels included) would exceed 4 GiB - 64 MiB.
  bool bigtiff = false;
  // TIFF only (other formats give kInvalidOptions): also write reduced-resolution levels, each
  // the 2x2 box average of the previous one (odd sizes round up), until both sides are
  // <= tile_px, as further TIFF directories (OpenImageIO subimages 1, 2, ...) marked as
  // reduced-resolution images (NewSubfileType 1), tiled like the base, for viewers. The levels
  // are spooled to unlinked scratch files next to the output while the rows arrive (about a
  // third of the base size as float; memory stays O(width)). Integer formats average the values
  // clamped to [0, 1]. Pyramid files carry no EXIF directory (OpenImageIO 2.4 cannot write one
  // into a multi-directory TIFF); metadata that are plain TIFF tags are kept.
  bool pyramid = false;
  // Typed metadata (EXIF, GPS, IPTC, XMP fields, "ICCProfile"), e.g. LoadImageResult::
  // attributes of another file, written in order before `metadata` (which wins on equal
  // names). Names must not be empty nor format controls ("oiio:*", "jpeg:*", "png:*",
  // "tiff:*", ..., "compression", "planarconfig"); types must parse and match the value's size
  // (else kInvalidOptions). Each format stores what OpenImageIO 2.4's writer for it stores,
  // with two of its gaps closed: PNG gets EXIF and GPS values as a "Raw profile type exif"
  // text chunk (the writer alone keeps only strings, as text chunks), TIFF gets unsigned EXIF
  // integers and IPTC. Not stored: GPS and the ISO speed in TIFF (OpenImageIO 2.4's TIFF writer
  // has no GPS directory; libtiff refuses the ISO tag), any EXIF in pyramid TIFFs (see
  // `pyramid`), the ICC profile and arrays of more than 3 numbers in OpenEXR; XMP fields only
  // as far as OpenImageIO re-encodes them (JPEG: IPTC as IIM; PNG: string fields as text
  // chunks, read back under their names; TIFF: IPTC).
  std::vector<ImageAttribute> attributes = {};
  // Metadata written as string attributes (e.g. {"Make", "Canon"}, {"Software", "..."}); keys
  // must not be empty.
  std::vector<std::pair<std::string, std::string>> metadata = {};

  bool Validate(std::string* why) const;
};

// Writes an image of known size row by row, in order. The data go to a temporary file in the
// output's directory; Finish() renames it over `path`. Destroying a writer that was not
// finished (or whose Finish failed) removes the temporary: `path` is then untouched. Memory is
// O(width_px * tile_px) for tiled files and O(width_px) otherwise, never the whole image.
// Values are converted exactly as SaveImage converts them (SaveImage is implemented with this
// class): float samples clamped to [0, 1] and rounded for integer formats. Not thread-safe: one
// thread writes.
class ImageWriter {
 public:
  struct OpenResult;
  // Opens a writer for a width_px x height_px image with `channels` samples per pixel whose
  // values come from images of `source_format`. Format by extension, like SaveImage.
  static OpenResult Open(const std::string& path,
                         int width_px,
                         int height_px,
                         int channels,
                         PixelFormat source_format,
                         const ImageWriterOptions& options = {});
  // Writes and reads back a tiny image of `channels` channels as Open + Finish would write the
  // output `path`, without creating `path`: before a long computation, this finds the formats
  // that OpenImageIO cannot write (no writer, a channel count it refuses, a writer that leaves
  // an unreadable file). Leaves nothing behind. kInvalidOptions as Open gives it; kIoError when
  // the format cannot store such an image or the probe does not read back (*message says why).
  static Status Probe(const std::string& path,
                      int channels,
                      PixelFormat source_format,
                      const ImageWriterOptions& options,
                      std::string* message);
  ~ImageWriter();
  ImageWriter(const ImageWriter&) = delete;
  ImageWriter& operator=(const ImageWriter&) = delete;

  // The next rows: rows.width_px == width, rows.channels == channels, y0 == rows written so far.
  // Any band height is accepted (tiled output is buffered internally up to one tile row).
  // Violations throw PreconditionError; I/O errors give kIoError.
  Status WriteRows(int y0, const Image& rows, std::string* message);
  // The same for rows given as integer codes of `format` (kUInt8 or kUInt16; code k stands for
  // k / 255 or k / 65535): `rows` rows of width x channels interleaved samples at `codes`, in
  // native byte order. Codes of the written format go to the file unchanged, which skips the
  // float conversion both ways (a compositor that buffers its output as codes); the file holds
  // the same bytes as WriteRows of the values k / 255 or k / 65535 gives. Other formats are
  // converted. kFloat32, a null `codes` with rows > 0 and WriteRows' violations throw.
  Status WriteCodeRows(
      int y0, int rows, PixelFormat format, const void* codes, std::string* message);
  // After all rows: flushes, closes, reads the file's header back (size and channels must be
  // what was written; JPEG drops alpha) and renames into place. A file that does not read back
  // is kIoError and is removed: `path` is then untouched.
  Status Finish(std::string* message);
  PixelFormat written_format() const;
  bool bigtiff() const;  // True if the file is (or will be) written as BigTIFF.

  struct Impl;

 private:
  explicit ImageWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct ImageWriter::OpenResult {
  Status status = Status::kIoError;
  std::string message;
  std::unique_ptr<ImageWriter> writer;
  bool ok() const { return status == Status::kOk; }
};

}  // namespace convexstitch
