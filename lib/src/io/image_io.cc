#include "convexstitch/io/image_io.h"

#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <charconv>
#include <cstddef>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

#include "convexstitch/io/image_stream.h"
#include "oiio_helpers.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using internal::PixelFormatFromTypeDesc;
using internal::WithDetail;

LoadImageResult LoadFailure(Status status, std::string message) {
  LoadImageResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
}

// An attribute's value as text: strings as they are, single numbers in their shortest
// round-trip form (locale-independent, unlike OpenImageIO's printf-based formatting), anything
// else as OpenImageIO formats it.
std::string AttributeText(const OIIO::ParamValue& p) {
  const OIIO::TypeDesc type = p.type();
  if (type == OIIO::TypeDesc::STRING) return p.get_string();
  char buffer[64];
  std::to_chars_result converted{buffer, std::errc::invalid_argument};
  if (type.aggregate == OIIO::TypeDesc::SCALAR && type.arraylen == 0) {
    if (type.basetype == OIIO::TypeDesc::FLOAT) {
      converted = std::to_chars(buffer, buffer + sizeof(buffer), p.get_float());
    } else if (type.basetype == OIIO::TypeDesc::DOUBLE) {
      converted = std::to_chars(buffer, buffer + sizeof(buffer), p.get<double>());
    } else if (type.basetype >= OIIO::TypeDesc::UINT8 && type.basetype <= OIIO::TypeDesc::INT64) {
      converted = std::to_chars(buffer, buffer + sizeof(buffer), p.get_int());
    }
  }
  if (converted.ec == std::errc()) return std::string(buffer, converted.ptr);
  return p.get_string();
}

SaveImageResult SaveFailure(Status status, std::string message) {
  SaveImageResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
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
  for (const auto& [key, value] : metadata) {
    if (key.empty()) {
      if (why != nullptr) *why = "metadata keys must not be empty (value '" + value + "')";
      return false;
    }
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
  for (const char* name : kCopiedMetadataNames) {
    const OIIO::ParamValue* p = spec.find_attribute(name);
    if (p != nullptr) result.metadata.emplace_back(name, AttributeText(*p));
  }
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
    // Explicit index map (the one ReadRegion uses), not OIIO::ImageBufAlgo::reorient, which in
    // OpenImageIO 2.4 swaps orientations 5 and 7 with respect to the EXIF standard.
    const int orientation = result.file_orientation;
    const bool swapped = internal::OrientationSwapsAxes(orientation);
    const int upright_w = swapped ? spec.height : spec.width;
    const int upright_h = swapped ? spec.width : spec.height;
    Image rotated = Image::Zeros(upright_w, upright_h, spec.nchannels, image.source_format);
    const std::size_t nc = static_cast<std::size_t>(spec.nchannels);
    float* dst = rotated.pixels.data();
    for (int v = 0; v < upright_h; ++v) {
      for (int u = 0; u < upright_w; ++u, dst += nc) {
        const internal::FilePixel p =
            internal::FilePixelOfUpright(orientation, spec.width, spec.height, u, v);
        const float* src = image.pixels.data() + image.Index(p.x, p.y, 0);
        std::copy(src, src + nc, dst);
      }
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

  // One code path for whole-image and streamed writes: format choice, float conversion and the
  // temporary + rename live in ImageWriter.
  ImageWriterOptions writer_options;
  writer_options.format = options.format;
  writer_options.jpeg_quality = options.jpeg_quality;
  writer_options.metadata = options.metadata;
  ImageWriter::OpenResult opened = ImageWriter::Open(
      path, image.width_px, image.height_px, image.channels, image.source_format, writer_options);
  if (!opened.ok()) return SaveFailure(opened.status, std::move(opened.message));
  std::string message;
  Status status = opened.writer->WriteRows(0, image, &message);
  if (status == Status::kOk) status = opened.writer->Finish(&message);
  if (status != Status::kOk) return SaveFailure(status, std::move(message));

  SaveImageResult result;
  result.status = Status::kOk;
  result.message = "ok";
  result.written_format = opened.writer->written_format();
  return result;
}

}  // namespace convexstitch
