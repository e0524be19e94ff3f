#include "convexstitch/io/image_io.h"

#include <unistd.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <atomic>
#include <filesystem>
#include <string>
#include <system_error>

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// OpenImageIO error text ends with a newline and may span lines; make it one clean clause.
std::string Clean(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

// Appends ": <oiio error>" when OpenImageIO has something to say.
std::string WithDetail(const std::string& what, const std::string& detail) {
  const std::string d = Clean(detail);
  return d.empty() ? what : what + ": " + d;
}

PixelFormat PixelFormatFromTypeDesc(OIIO::TypeDesc type) {
  switch (type.basetype) {
    case OIIO::TypeDesc::UINT8:
    case OIIO::TypeDesc::INT8:
      return PixelFormat::kUInt8;
    case OIIO::TypeDesc::UINT16:
    case OIIO::TypeDesc::INT16:
      return PixelFormat::kUInt16;
    default:
      return PixelFormat::kFloat32;
  }
}

OIIO::TypeDesc TypeDescFromPixelFormat(PixelFormat format) {
  switch (format) {
    case PixelFormat::kUInt8:
      return OIIO::TypeDesc::UINT8;
    case PixelFormat::kUInt16:
      return OIIO::TypeDesc::UINT16;
    case PixelFormat::kFloat32:
      return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::FLOAT;
}

LoadImageResult LoadFailure(Status status, std::string message) {
  LoadImageResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
}

SaveImageResult SaveFailure(Status status, std::string message) {
  SaveImageResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
}

// A temporary name next to `path` (same directory, hence same file system, so the final rename
// is atomic). Unique per process and call; the pid separates concurrent processes.
fs::path TemporaryPathFor(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  // Built with += : GCC 12 gives a false -Wrestrict for "literal" + std::string&& (PR 105329).
  std::string name = ".";
  name += path.filename().string();
  name += ".convexstitch-tmp-";
  name += std::to_string(::getpid());
  name += "-";
  name += std::to_string(counter++);
  return path.parent_path() / name;
}

}  // namespace

bool LoadImageOptions::Validate(std::string* why) const {
  if (why != nullptr) why->clear();
  return true;
}

bool SaveImageOptions::Validate(std::string* why) const {
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    if (why != nullptr) {
      *why = "jpeg_quality must be in [1, 100], got " + std::to_string(jpeg_quality);
    }
    return false;
  }
  if (why != nullptr) why->clear();
  return true;
}

LoadImageResult LoadImage(const std::string& path, const LoadImageOptions& options) {
  std::string why;
  if (!options.Validate(&why)) return LoadFailure(Status::kInvalidOptions, why);

  // OpenImageIO's message for these cases is a generic "could not open"; say what is wrong.
  std::error_code ec;
  const fs::file_status file_status = fs::status(path, ec);
  if (file_status.type() == fs::file_type::not_found) {
    return LoadFailure(Status::kIoError, path + ": cannot read image: no such file");
  }
  if (ec) return LoadFailure(Status::kIoError, path + ": cannot read image: " + ec.message());
  if (fs::is_directory(file_status)) {
    return LoadFailure(Status::kIoError, path + ": cannot read image: is a directory");
  }

  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) {
    // The global (per-thread) error of the failed factory call.
    return LoadFailure(Status::kIoError,
                       WithDetail(path + ": cannot read image", OIIO::geterror()));
  }
  const OIIO::ImageSpec spec = in->spec();
  LoadImageResult result;
  result.format_name = in->format_name();
  result.file_width_px = spec.width;
  result.file_height_px = spec.height;
  result.file_orientation = spec.get_int_attribute("Orientation", 1);
  if (spec.deep || spec.depth > 1) {
    return LoadFailure(Status::kIoError,
                       path + ": cannot read image: deep and volume images are not supported");
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    return LoadFailure(Status::kIoError, path + ": cannot read image: empty image (" +
                                             std::to_string(spec.width) + "x" +
                                             std::to_string(spec.height) + "x" +
                                             std::to_string(spec.nchannels) + ")");
  }

  Image image =
      Image::Zeros(spec.width, spec.height, spec.nchannels, PixelFormatFromTypeDesc(spec.format));
  // Converting to FLOAT scales integer samples to [0, 1] (OpenImageIO convention).
  const bool read_ok =
      in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data());
  // Some readers (libjpeg, libpng) report truncation as an error but still return data;
  // treat any pending error as a failure rather than hand out a half-grey image.
  const std::string read_error = in->geterror();
  if (!read_ok || !read_error.empty()) {
    return LoadFailure(Status::kIoError, WithDetail(path + ": cannot decode image (truncated or "
                                                           "corrupt file?)",
                                                    read_error));
  }
  if (!in->close()) {
    return LoadFailure(Status::kIoError,
                       WithDetail(path + ": error closing image", in->geterror()));
  }

  if (options.apply_orientation && result.file_orientation != 1) {
    if (result.file_orientation < 1 || result.file_orientation > 8) {
      return LoadFailure(Status::kIoError, path + ": invalid EXIF orientation " +
                                               std::to_string(result.file_orientation) +
                                               " (expected 1..8)");
    }
    OIIO::ImageSpec float_spec(spec.width, spec.height, spec.nchannels, OIIO::TypeDesc::FLOAT);
    float_spec.attribute("Orientation", result.file_orientation);
    // Wraps image.pixels without copying; reorient() produces a new buffer.
    const OIIO::ImageBuf wrapped(float_spec, image.pixels.data());
    OIIO::ImageBuf upright = OIIO::ImageBufAlgo::reorient(wrapped);
    if (upright.has_error()) {
      return LoadFailure(Status::kIoError,
                         WithDetail(path + ": cannot apply EXIF orientation", upright.geterror()));
    }
    const OIIO::ROI roi = upright.roi();
    Image rotated = Image::Zeros(roi.width(), roi.height(), spec.nchannels, image.source_format);
    if (!upright.get_pixels(roi, OIIO::TypeDesc::FLOAT, rotated.pixels.data())) {
      return LoadFailure(Status::kIoError,
                         WithDetail(path + ": cannot apply EXIF orientation", upright.geterror()));
    }
    image = std::move(rotated);
  }

  result.image = std::move(image);
  result.status = Status::kOk;
  result.message = "ok";
  return result;
}

SaveImageResult SaveImage(const std::string& path,
                          const Image& image,
                          const SaveImageOptions& options) {
  CONVEXSTITCH_CHECK(image.IsConsistent(), "pixel buffer does not match the image shape");
  CONVEXSTITCH_CHECK(!image.empty(), "cannot save an empty image");
  std::string why;
  if (!options.Validate(&why)) return SaveFailure(Status::kInvalidOptions, why);

  // The writer is chosen from the real path's extension; the data then go to a temporary.
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
  if (!out) {
    return SaveFailure(Status::kIoError,
                       WithDetail(path + ": cannot write image: no writer for the extension '" +
                                      fs::path(path).extension().string() + "'",
                                  OIIO::geterror()));
  }
  const std::string format_name = out->format_name();

  // Default depth: the source depth, adapted to what the common formats can store.
  PixelFormat format = options.format.value_or(image.source_format);
  if (!options.format) {
    if (format_name == "jpeg") {
      format = PixelFormat::kUInt8;
    } else if (format_name == "png" && format == PixelFormat::kFloat32) {
      format = PixelFormat::kUInt16;
    } else if (format_name == "openexr") {
      format = PixelFormat::kFloat32;
    }
  }

  OIIO::ImageSpec spec(image.width_px, image.height_px, image.channels,
                       TypeDescFromPixelFormat(format));
  if (format_name == "jpeg") {
    spec.attribute("Compression", "jpeg:" + std::to_string(options.jpeg_quality));
  }

  const fs::path temporary = TemporaryPathFor(path);
  std::error_code ec;
  // Removes the temporary on every failure path below.
  auto fail = [&](Status status, std::string message) {
    out.reset();  // Closes the file (if open) before removing it.
    fs::remove(temporary, ec);
    return SaveFailure(status, std::move(message));
  };

  if (!out->open(temporary.string(), spec)) {
    return fail(Status::kIoError, WithDetail(path + ": cannot write image", out->geterror()));
  }
  // Plugins adjust the spec to what they can store; an explicit request must be honoured.
  const PixelFormat written = PixelFormatFromTypeDesc(out->spec().format);
  if (options.format && written != *options.format) {
    out->close();
    return fail(Status::kInvalidOptions, path + ": the " + format_name + " format cannot store " +
                                             std::string(PixelFormatToString(*options.format)) +
                                             " samples");
  }
  if (!out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data())) {
    const std::string detail = out->geterror();
    out->close();
    return fail(Status::kIoError, WithDetail(path + ": cannot write image", detail));
  }
  if (!out->close()) {
    return fail(Status::kIoError,
                WithDetail(path + ": cannot finish writing image", out->geterror()));
  }
  out.reset();
  fs::rename(temporary, path, ec);
  if (ec) {
    const std::string reason = ec.message();
    fs::remove(temporary, ec);
    return SaveFailure(Status::kIoError,
                       path + ": cannot move the written image into place: " + reason);
  }

  SaveImageResult result;
  result.status = Status::kOk;
  result.message = "ok";
  result.written_format = written;
  return result;
}

}  // namespace convexstitch
