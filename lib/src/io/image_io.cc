#include "convexstitch/io/image_io.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "area_reducer.h"
#include "convexstitch/io/image_stream.h"
#include "oiio_attributes.h"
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

// Decodes the file of `in` in bands of rows (whole rows of tiles for tiled files) of about half
// of max_decode_mb and area-averages them (AreaReducer: what cv::resize(INTER_AREA) gives on
// the whole image, bit for bit) into *reduced, whose size and type (the file's codes or float,
// as `type`) are set by the caller. Stops at the first band that does not decode (a truncated
// file fails there, before the rest is read).
bool DecodeReducedInStrips(OIIO::ImageInput* in,
                           const OIIO::ImageSpec& spec,
                           OIIO::TypeDesc type,
                           double max_decode_mb,
                           cv::Mat* reduced,
                           std::string* message) {
  const int channels = spec.nchannels;
  const std::size_t row_samples = static_cast<std::size_t>(spec.width) * channels;
  const std::size_t row_bytes = row_samples * type.size();
  const bool tiled = spec.tile_width > 0 && spec.tile_height > 0;
  const int row_quantum = tiled ? spec.tile_height : 1;
  // Half the bound for the band; the rest covers the reduced image, one float row and the
  // decoder's own state.
  const double band_bytes = 0.5 * max_decode_mb * 1e6;
  const int quanta =
      std::max(1, static_cast<int>(band_bytes / (static_cast<double>(row_bytes) * row_quantum)));
  const int band_rows = static_cast<int>(std::min<long long>(
      static_cast<long long>(quanta) * row_quantum, static_cast<long long>(spec.height)));
  std::vector<unsigned char> band(static_cast<std::size_t>(band_rows) * row_bytes);
  std::vector<float> row_values(row_samples);
  std::vector<float> out(static_cast<std::size_t>(reduced->cols) * reduced->rows * channels);
  const PixelFormat format = PixelFormatFromTypeDesc(type);
  internal::AreaReducer reducer(spec.width, spec.height, reduced->cols, reduced->rows, channels,
                                format);
  for (int y0 = 0; y0 < spec.height; y0 += band_rows) {
    const int rows = std::min(band_rows, spec.height - y0);
    const bool read_ok =
        tiled ? in->read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y0 + rows,
                               spec.z, spec.z + 1, 0, channels, type, band.data())
              : in->read_scanlines(0, 0, spec.y + y0, spec.y + y0 + rows, spec.z, 0, channels, type,
                                   band.data());
    const std::string error = in->geterror();
    if (!read_ok || !error.empty()) {
      *message = WithDetail("cannot decode rows " + std::to_string(y0) + ".." +
                                std::to_string(y0 + rows - 1) + " (truncated or corrupt file?)",
                            error);
      return false;
    }
    // The reducer takes samples in the file's units: codes as they are, not scaled to [0, 1].
    for (int r = 0; r < rows; ++r) {
      const unsigned char* src = band.data() + static_cast<std::size_t>(r) * row_bytes;
      if (format == PixelFormat::kUInt8) {
        std::copy(src, src + row_samples, row_values.begin());
      } else if (format == PixelFormat::kUInt16) {
        const auto* codes = reinterpret_cast<const std::uint16_t*>(src);
        std::copy(codes, codes + row_samples, row_values.begin());
      } else {
        std::memcpy(row_values.data(), src, row_bytes);
      }
      reducer.AddRows(row_values.data(), 1, out.data());
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    if (format == PixelFormat::kUInt8) {
      reduced->data[k] = static_cast<unsigned char>(out[k]);
    } else if (format == PixelFormat::kUInt16) {
      reinterpret_cast<std::uint16_t*>(reduced->data)[k] = static_cast<std::uint16_t>(out[k]);
    } else {
      reinterpret_cast<float*>(reduced->data)[k] = out[k];
    }
  }
  return true;
}

SaveImageResult SaveFailure(Status status, std::string message) {
  SaveImageResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
}

}  // namespace

bool LoadImageOptions::Validate(std::string* why) const {
  const auto check = [why](double value, const char* name) {
    if (std::isfinite(value) && value >= 0.0) return true;
    if (why != nullptr) *why = std::string(name) + " must be finite and >= 0";
    return false;
  };
  if (!check(max_megapixels, "max_megapixels") ||
      !check(max_input_megapixels, "max_input_megapixels") ||
      !check(max_decode_megabytes, "max_decode_megabytes")) {
    return false;
  }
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
  if (deflate_level < 1 || deflate_level > 9) {
    if (why != nullptr) {
      *why = "deflate_level must be in [1, 9], got " + std::to_string(deflate_level);
    }
    return false;
  }
  for (const auto& [key, value] : metadata) {
    if (key.empty()) {
      if (why != nullptr) *why = "metadata keys must not be empty (value '" + value + "')";
      return false;
    }
  }
  for (const ImageAttribute& attribute : attributes) {
    if (std::string problem = internal::AttributeProblem(attribute); !problem.empty()) {
      if (why != nullptr) *why = std::move(problem);
      return false;
    }
  }
  if (why != nullptr) why->clear();
  return true;
}

namespace {

// Why `path` cannot be an image file ("" if it may be). OpenImageIO's message for a missing
// file or a directory is a generic "could not open"; say what is wrong.
std::string PathProblem(const std::string& path) {
  std::error_code ec;
  const fs::file_status file_status = fs::status(path, ec);
  if (file_status.type() == fs::file_type::not_found) {
    return path + ": cannot read image: no such file";
  }
  if (ec) return path + ": cannot read image: " + ec.message();
  if (fs::is_directory(file_status)) return path + ": cannot read image: is a directory";
  return internal::DeclaredLengthPastEnd(path);
}

// Why the image that `spec` declares cannot be loaded ("" if it can).
std::string ShapeProblem(const OIIO::ImageSpec& spec, const std::string& path) {
  if (spec.deep || spec.depth > 1) {
    return path + ": cannot read image: deep and volume images are not supported";
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    return path + ": cannot read image: empty image (" + std::to_string(spec.width) + "x" +
           std::to_string(spec.height) + "x" + std::to_string(spec.nchannels) + ")";
  }
  return "";
}

// `stored` (the file's frame) into `upright` (allocated, the upright frame) for an EXIF
// orientation. An explicit index map (the one ReadRegion uses), not
// OIIO::ImageBufAlgo::reorient, which in OpenImageIO 2.4 swaps orientations 5 and 7 with
// respect to the EXIF standard.
void CopyUpright(const cv::Mat& stored, int orientation, cv::Mat* upright) {
  const std::size_t pixel_bytes = stored.elemSize();
  for (int v = 0; v < upright->rows; ++v) {
    unsigned char* dst = upright->ptr<unsigned char>(v);
    for (int u = 0; u < upright->cols; ++u, dst += pixel_bytes) {
      const internal::FilePixel p =
          internal::FilePixelOfUpright(orientation, stored.cols, stored.rows, u, v);
      const unsigned char* src = stored.ptr<unsigned char>(p.y) + p.x * pixel_bytes;
      std::copy(src, src + pixel_bytes, dst);
    }
  }
}

}  // namespace

// A function-try-block: OpenImageIO's readers throw on some corrupt files (std::length_error
// from the GIF reader's open(), found by tests/fuzz, image_load). Bad bytes are an expected
// failure (kIoError), not a programmer error; PreconditionError, a bug of ours, propagates.
LoadImageResult LoadImage(const std::string& path, const LoadImageOptions& options) try {
  std::string why;
  if (!options.Validate(&why)) return LoadFailure(Status::kInvalidOptions, why);

  if (std::string why_not = PathProblem(path); !why_not.empty()) {
    return LoadFailure(Status::kIoError, std::move(why_not));
  }
  std::string open_error;
  std::unique_ptr<OIIO::ImageInput> in = internal::OpenImageInput(path, &open_error);
  if (!in) return LoadFailure(Status::kIoError, std::move(open_error));
  const OIIO::ImageSpec spec = in->spec();
  LoadImageResult result;
  result.format_name = in->format_name();
  result.file_width_px = spec.width;
  result.file_height_px = spec.height;
  result.file_orientation = internal::UsableOrientation(spec, path, &result.warnings);
  for (const char* name : kCopiedMetadataNames) {
    const OIIO::ParamValue* p = spec.find_attribute(name);
    if (p != nullptr) result.metadata.emplace_back(name, AttributeText(*p));
  }
  internal::CollectCarriedAttributes(spec, options.apply_orientation, path, &result.attributes,
                                     &result.warnings);
  if (std::string why_not = ShapeProblem(spec, path); !why_not.empty()) {
    return LoadFailure(Status::kIoError, std::move(why_not));
  }
  // The header is all that has been read so far: refuse what would be unreasonable to decode
  // before allocating for it (decompression bombs declare gigapixels in a few kilobytes).
  if (std::string limit = internal::InputLimitViolation(spec, path, options.max_input_megapixels);
      !limit.empty()) {
    return LoadFailure(Status::kInvalidInput, std::move(limit));
  }

  const PixelFormat source_format = PixelFormatFromTypeDesc(spec.format);
  // Decoded in the file's type when it is downscaled before the float conversion (8/16-bit
  // files); otherwise as float, which scales integer samples to [0, 1] (OpenImageIO convention).
  const bool native = options.max_megapixels > 0.0 && (spec.format == OIIO::TypeDesc::UINT8 ||
                                                       spec.format == OIIO::TypeDesc::UINT16);
  const OIIO::TypeDesc read_type = native ? spec.format : OIIO::TypeDesc::FLOAT;
  const int depth = !native ? CV_32F : spec.format == OIIO::TypeDesc::UINT8 ? CV_8U : CV_16U;
  const int orientation = options.apply_orientation ? result.file_orientation : 1;
  const bool swapped = internal::OrientationSwapsAxes(orientation);
  result.full_size =
      ImageSize{swapped ? spec.height : spec.width, swapped ? spec.width : spec.height};
  const ImageSize size = options.max_megapixels > 0.0
                             ? SizeForMegapixels(result.full_size.width_px,
                                                 result.full_size.height_px, options.max_megapixels)
                             : result.full_size;
  ExifFocalTags focal_tags = ExifFocalTagsOf(result.attributes);
  // Not among the carried attributes (they describe the input file), but the focal plane
  // resolution refers to them.
  focal_tags.pixel_x_dimension = std::max(0, spec.get_int_attribute("Exif:PixelXDimension", 0));
  focal_tags.pixel_y_dimension = std::max(0, spec.get_int_attribute("Exif:PixelYDimension", 0));
  result.exif_focal = FocalFromExif(focal_tags, result.full_size);
  // The whole file at once: its samples, and as much again for the reoriented copy.
  const double whole_decode_mb = static_cast<double>(spec.width) * spec.height * spec.nchannels *
                                 static_cast<double>(read_type.size()) *
                                 (orientation != 1 ? 2.0 : 1.0) / 1e6;
  const bool in_strips = options.max_megapixels > 0.0 && options.max_decode_megabytes > 0.0 &&
                         !options.keep_full_resolution &&
                         whole_decode_mb > options.max_decode_megabytes;

  // The samples: the file's codes in `codes` (native), else floats straight in `image`. The
  // cv::Mat headers below only view these buffers, which move (keeping their memory) into the
  // results: no copy of the full-resolution image is ever made.
  std::vector<unsigned char> codes;
  Image image;
  const auto view = [&](int width, int height, std::vector<unsigned char>* code_buffer,
                        Image* float_image) {
    if (native) {
      code_buffer->resize(static_cast<std::size_t>(width) * height * spec.nchannels *
                          spec.format.size());
      return cv::Mat(height, width, CV_MAKETYPE(depth, spec.nchannels), code_buffer->data());
    }
    *float_image = Image::Zeros(width, height, spec.nchannels, source_format);
    return cv::Mat(height, width, CV_32FC(spec.nchannels), float_image->pixels.data());
  };
  cv::Mat decoded;
  if (in_strips) {
    // Reduced in the file's frame (area averaging commutes with the flips and transposes of
    // the orientation), then reoriented below like a whole decode.
    const int reduced_w = swapped ? size.height_px : size.width_px;
    const int reduced_h = swapped ? size.width_px : size.height_px;
    decoded = view(reduced_w, reduced_h, &codes, &image);
    std::string message;
    if (!DecodeReducedInStrips(in.get(), spec, read_type, options.max_decode_megabytes, &decoded,
                               &message)) {
      return LoadFailure(Status::kIoError, path + ": " + message);
    }
  } else {
    decoded = view(spec.width, spec.height, &codes, &image);
    const bool read_ok = in->read_image(0, 0, 0, spec.nchannels, read_type, decoded.data);
    // Some readers (libjpeg, libpng) report truncation as an error but still return data;
    // treat any pending error as a failure rather than hand out a half-grey image.
    const std::string read_error = in->geterror();
    if (!read_ok || !read_error.empty()) {
      return LoadFailure(
          Status::kIoError,
          WithDetail(path + ": cannot decode image (truncated or corrupt file?)", read_error));
    }
  }
  if (!in->close()) {
    return LoadFailure(Status::kIoError,
                       WithDetail(path + ": error closing image", in->geterror()));
  }

  if (orientation != 1) {
    const int upright_w = swapped ? decoded.rows : decoded.cols;
    const int upright_h = swapped ? decoded.cols : decoded.rows;
    std::vector<unsigned char> rotated_codes;
    Image rotated_image;
    cv::Mat rotated = view(upright_w, upright_h, &rotated_codes, &rotated_image);
    CopyUpright(decoded, orientation, &rotated);
    codes.swap(rotated_codes);
    image = std::move(rotated_image);
    decoded = rotated;
  }

  cv::Mat small = decoded;
  if (size.width_px != decoded.cols || size.height_px != decoded.rows) {
    CONVEXSTITCH_CHECK(spec.nchannels <= CV_CN_MAX, "too many channels for cv::resize");
    cv::resize(decoded, small, cv::Size(size.width_px, size.height_px), 0.0, 0.0, cv::INTER_AREA);
  }
  if (small.data != reinterpret_cast<uchar*>(image.pixels.data())) {
    std::vector<float>().swap(image.pixels);  // Not referenced by `small` any more.
    image = Image::Zeros(size.width_px, size.height_px, spec.nchannels, source_format);
    cv::Mat as_float(size.height_px, size.width_px, CV_32FC(spec.nchannels), image.pixels.data());
    const double scale = depth == CV_8U ? 1.0 / 255.0 : depth == CV_16U ? 1.0 / 65535.0 : 1.0;
    small.convertTo(as_float, CV_32F, scale);
    CONVEXSTITCH_CHECK(as_float.data == reinterpret_cast<uchar*>(image.pixels.data()),
                       "cv::Mat::convertTo reallocated its output");
  }
  if (native && options.keep_full_resolution) {
    result.full_resolution =
        std::make_shared<CodedImageSource>(result.full_size.width_px, result.full_size.height_px,
                                           spec.nchannels, source_format, std::move(codes));
  }

  result.image = std::move(image);
  result.decoded_in_strips = in_strips;
  result.status = Status::kOk;
  result.message = "ok";
  return result;
} catch (const PreconditionError&) {
  throw;
} catch (const std::exception& e) {
  (void)OIIO::geterror();  // What the throwing reader left pending, so the next call starts clean.
  return LoadFailure(Status::kIoError, path + ": cannot read image: " + e.what());
}

LoadImageResult LoadImageView(const ImageView& view, const LoadImageOptions& options) {
  std::string why;
  if (!options.Validate(&why)) return LoadFailure(Status::kInvalidOptions, why);
  if (!view.Validate(&why)) return LoadFailure(Status::kInvalidInput, why);
  const double megapixels =
      static_cast<double>(view.width_px) * static_cast<double>(view.height_px) / 1e6;
  if (options.max_input_megapixels > 0.0 && megapixels > options.max_input_megapixels) {
    return LoadFailure(Status::kInvalidInput,
                       "the image is " + std::to_string(view.width_px) + " x " +
                           std::to_string(view.height_px) +
                           " px, more than the input limit (max_input_megapixels)");
  }
  ImageView stored = view;
  if (!options.apply_orientation) stored.orientation = 1;
  // Upright: in place for orientation 1, else one reoriented copy (as LoadImage's).
  const ImageViewSource upright_source(stored);
  const ImageView& upright = upright_source.upright();
  LoadImageResult result;
  result.format_name = "memory";
  result.file_width_px = view.width_px;
  result.file_height_px = view.height_px;
  result.file_orientation = view.orientation;
  result.full_size = ImageSize{upright.width_px, upright.height_px};
  const ImageSize size =
      options.max_megapixels > 0.0
          ? SizeForMegapixels(upright.width_px, upright.height_px, options.max_megapixels)
          : result.full_size;
  const int depth = upright.format == PixelFormat::kUInt8    ? CV_8U
                    : upright.format == PixelFormat::kUInt16 ? CV_16U
                                                             : CV_32F;
  // A header over the caller's rows (cv::Mat takes the stride): no copy.
  const cv::Mat whole(upright.height_px, upright.width_px, CV_MAKETYPE(depth, upright.channels),
                      const_cast<void*>(upright.data), upright.stride_bytes());
  Image image = Image::Zeros(size.width_px, size.height_px, upright.channels, upright.format);
  cv::Mat as_float(size.height_px, size.width_px, CV_32FC(upright.channels), image.pixels.data());
  const double scale = depth == CV_8U ? 1.0 / 255.0 : depth == CV_16U ? 1.0 / 65535.0 : 1.0;
  if (size.width_px != whole.cols || size.height_px != whole.rows) {
    // As LoadImage: averaged in the sample type (integer averages rounded to codes), then
    // scaled.
    cv::Mat small;
    cv::resize(whole, small, cv::Size(size.width_px, size.height_px), 0.0, 0.0, cv::INTER_AREA);
    small.convertTo(as_float, CV_32F, scale);
  } else if (depth == CV_32F) {
    whole.copyTo(as_float);
  } else {
    // Full resolution: the library's one code-to-value conversion (CodesToValues).
    for (int y = 0; y < whole.rows; ++y) {
      CodesToValues(upright.format, whole.ptr(y),
                    static_cast<std::size_t>(whole.cols) * upright.channels,
                    as_float.ptr<float>(y));
    }
  }
  CONVEXSTITCH_CHECK(as_float.data == reinterpret_cast<uchar*>(image.pixels.data()),
                     "cv::Mat::convertTo reallocated its output");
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
  writer_options.deflate_level = options.deflate_level;
  writer_options.attributes = options.attributes;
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
