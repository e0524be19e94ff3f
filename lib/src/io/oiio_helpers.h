// Private helpers shared by the io module's OpenImageIO code (image_io.cc, image_stream.cc).
// Not installed: OpenImageIO must not appear in the public headers.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"

namespace convexstitch::internal {

// OpenImageIO error text ends with a newline and may span lines; make it one clean clause.
inline std::string CleanOiioError(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

// Appends ": <oiio error>" when OpenImageIO has something to say.
inline std::string WithDetail(const std::string& what, const std::string& detail) {
  const std::string d = CleanOiioError(detail);
  return d.empty() ? what : what + ": " + d;
}

inline PixelFormat PixelFormatFromTypeDesc(OIIO::TypeDesc type) {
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

inline OIIO::TypeDesc TypeDescFromPixelFormat(PixelFormat format) {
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

// Stored (file) pixel shown at upright pixel (u, v) under EXIF / TIFF Orientation 1..8, for a
// file stored as file_w x file_h pixels (the upright image is file_h x file_w for 5..8). The
// standard defines where stored row 0 and column 0 appear when displayed; written as forward
// maps, stored (x, y) is displayed at
//   1: (x, y)                      identity
//   2: (W - 1 - x, y)              mirror horizontally
//   3: (W - 1 - x, H - 1 - y)      rotate 180 degrees
//   4: (x, H - 1 - y)              mirror vertically
//   5: (y, x)                      transpose (row 0 = visual left, column 0 = visual top)
//   6: (H - 1 - y, x)              rotate 90 degrees clockwise
//   7: (H - 1 - y, W - 1 - x)      transverse (row 0 = visual right, column 0 = visual bottom)
//   8: (y, W - 1 - x)              rotate 90 degrees counter-clockwise
// and this function is their inverse. LoadImage and FileImageSource::ReadRegion both use it,
// so whole-image loads and regions agree bit for bit. (Not OIIO::ImageBufAlgo::reorient: in
// OpenImageIO 2.4 it swaps 5 and 7, OpenImageIO issue #4661.) Any other value is treated as 1.
struct FilePixel {
  int x;
  int y;
};
inline FilePixel FilePixelOfUpright(int orientation, int file_w, int file_h, int u, int v) {
  switch (orientation) {
    case 2:
      return {file_w - 1 - u, v};
    case 3:
      return {file_w - 1 - u, file_h - 1 - v};
    case 4:
      return {u, file_h - 1 - v};
    case 5:
      return {v, u};
    case 6:
      return {v, file_h - 1 - u};
    case 7:
      return {file_w - 1 - v, file_h - 1 - u};
    case 8:
      return {file_w - 1 - v, u};
    default:
      return {u, v};
  }
}

// True if the orientation exchanges width and height (5..8).
inline bool OrientationSwapsAxes(int orientation) { return orientation >= 5 && orientation <= 8; }

// The EXIF orientation to apply: the file's "Orientation" in 1..8, else 1 (upright). Common
// photo software writes 0, and viewers (and cv::Stitcher) show such files as stored; refusing
// them would lose a photo over a tag. A value other than 1..8 (or absent) adds a warning when
// it is present.
inline int UsableOrientation(const OIIO::ImageSpec& spec,
                             const std::string& path,
                             std::vector<std::string>* warnings) {
  const OIIO::ParamValue* p = spec.find_attribute("Orientation");
  if (p == nullptr) return 1;
  const int orientation = spec.get_int_attribute("Orientation", 1);
  if (orientation >= 1 && orientation <= 8) return orientation;
  if (warnings != nullptr) {
    warnings->push_back(path + ": EXIF orientation " + std::to_string(orientation) +
                        " is not in 1..8; the image is used as stored (orientation 1)");
  }
  return 1;
}

// Why a file with this header must not be decoded ("" if it may): more pixels than
// max_input_megapixels (0 = no limit) or more channels than kMaxChannels. Checked on the header
// alone, before any pixel is decoded.
inline std::string InputLimitViolation(const OIIO::ImageSpec& spec,
                                       const std::string& path,
                                       double max_input_megapixels) {
  const double megapixels =
      static_cast<double>(spec.width) * static_cast<double>(spec.height) / 1e6;
  if (max_input_megapixels > 0.0 && megapixels > max_input_megapixels) {
    char mp[32];
    std::snprintf(mp, sizeof(mp), "%.0f", megapixels);
    char limit[32];
    std::snprintf(limit, sizeof(limit), "%g", max_input_megapixels);
    return path + ": the file declares " + std::to_string(spec.width) + " x " +
           std::to_string(spec.height) + " px (" + mp + " MP), more than the input limit of " +
           limit + " MP (max_input_megapixels, --max-input-megapixels); not decoded";
  }
  if (spec.nchannels > kMaxChannels) {
    return path + ": the file declares " + std::to_string(spec.nchannels) +
           " channels, more than " + std::to_string(kMaxChannels) + "; not decoded";
  }
  return "";
}

// The format that a file's first bytes name, for the common formats (OpenImageIO format names),
// or "" when they name none of them. Only to say what a mislabelled file really is.
inline std::string SniffedFormat(const std::string& path) {
  unsigned char b[12] = {};
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return "";
  const std::size_t n = std::fread(b, 1, sizeof(b), f);
  std::fclose(f);
  const auto starts = [&](std::initializer_list<unsigned char> magic) {
    return n >= magic.size() && std::equal(magic.begin(), magic.end(), b);
  };
  if (starts({0xFF, 0xD8, 0xFF})) return "jpeg";
  if (starts({0x89, 'P', 'N', 'G'})) return "png";
  if (starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42}) || starts({'I', 'I', 43, 0}) ||
      starts({'M', 'M', 0, 43})) {
    return "tiff";
  }
  if (starts({0x76, 0x2F, 0x31, 0x01})) return "openexr";
  if (starts({'B', 'M'})) return "bmp";
  if (starts({'G', 'I', 'F', '8'})) return "gif";
  if (n >= 12 && starts({'R', 'I', 'F', 'F'}) && b[8] == 'W' && b[9] == 'E' && b[10] == 'B' &&
      b[11] == 'P') {
    return "webp";
  }
  return "";
}

// Opens `path` for reading with the reader of its extension only. OpenImageIO's
// ImageInput::open and create(path) hand a file that this reader refuses to every other reader
// in turn, and some of those abort the process on data they do not expect (the RLA reader,
// RLA having no magic number, asserts on a corrupt DPX: found by tests/fuzz, image_load); an
// abort cannot be caught, and one hostile file would end a whole batch. Creating the reader by
// its format name opens no file. A file whose extension has no reader, or that its reader
// refuses, gives nullptr and *error says why (naming the format its bytes are, if known:
// mislabelled files are refused, not guessed).
inline std::unique_ptr<OIIO::ImageInput> OpenImageInput(const std::string& path,
                                                        std::string* error) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::unique_ptr<OIIO::ImageInput> in;
  if (!ext.empty()) in = OIIO::ImageInput::create(ext, /*do_open=*/false);
  if (!in) {
    (void)OIIO::geterror();
    *error = path + ": cannot read image: no image reader for the extension '." + ext + "'";
    return nullptr;
  }
  OIIO::ImageSpec spec;
  if (in->open(path, spec)) return in;
  std::string detail = CleanOiioError(in->geterror());
  (void)OIIO::geterror();
  const std::string sniffed = SniffedFormat(path);
  if (!sniffed.empty() && sniffed != in->format_name()) {
    detail += (detail.empty() ? "" : "; ") + std::string("the file is ") + sniffed + ", not " +
              in->format_name() + ": rename it";
  }
  *error = WithDetail(path + ": cannot read image", detail);
  return nullptr;
}

// Why a file must not be handed to OpenImageIO ("" if it may): a length field in its header
// that runs past the end of the file, for the formats whose readers allocate and zero-fill
// such a length before reading the data, so that a tiny file makes them touch gigabytes (and
// take seconds) before they fail on the missing bytes. Found by tests/fuzz (image_load);
// OpenImageIO offers no limit for these allocations:
//   PNG: a chunk's declared length (libpng zero-fills it; a 493-byte file with a tEXt chunk of
//        1.6 GB);
//   DPX: the user-data size (generic header, offset 32; OpenImageIO's reader resizes a vector
//        to it; a 3 KB file declaring 4.3 GB);
//   OpenEXR: a header attribute's size (OpenEXR resizes a string to it; a 1 KB file took 9 s
//        and 1.2 GB);
//   JPEG: the IPTC block of a Photoshop APP13 segment (OpenImageIO 2.4 parses it by the size
//        the block declares, not the segment's, and read past libjpeg's buffer: an ASan
//        heap-buffer-overflow in decode_iptc_iim).
// Only the headers are read (pread of a few bytes), never the data.
inline std::string DeclaredLengthPastEnd(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "";  // The reader reports why it cannot open the file.
  const auto read_at = [fd](std::uint64_t offset, unsigned char* out, std::size_t n) {
    return ::pread(fd, out, n, static_cast<off_t>(offset)) == static_cast<ssize_t>(n);
  };
  const auto u32 = [](const unsigned char* b, bool big_endian) {
    return big_endian ? (std::uint64_t{b[0]} << 24) | (std::uint64_t{b[1]} << 16) |
                            (std::uint64_t{b[2]} << 8) | std::uint64_t{b[3]}
                      : (std::uint64_t{b[3]} << 24) | (std::uint64_t{b[2]} << 16) |
                            (std::uint64_t{b[1]} << 8) | std::uint64_t{b[0]};
  };
  static constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char header[8];
  std::string why;
  const off_t file_size = ::lseek(fd, 0, SEEK_END);
  const auto size = static_cast<std::uint64_t>(file_size > 0 ? file_size : 0);
  const std::string file = " past the end of the " + std::to_string(size) + "-byte file)";
  if (size >= 8 && read_at(0, header, 8) && std::equal(header, header + 8, kPngSignature)) {
    // Chunk: 4-byte big-endian length, 4-byte type, the data, 4-byte CRC.
    for (std::uint64_t pos = 8; pos + 8 <= size && read_at(pos, header, 8);) {
      const std::uint64_t length = u32(header, true);
      const std::string type(reinterpret_cast<const char*>(header + 4), 4);
      if (pos + 12 + length > size) {
        why = path + ": cannot read image: truncated or corrupt PNG (chunk '" + type +
              "' at byte " + std::to_string(pos) + " declares " + std::to_string(length) +
              " bytes," + file;
        break;
      }
      if (type == "IEND") break;
      pos += 12 + length;
    }
  } else if (size >= 36 && read_at(0, header, 4) &&
             (std::equal(header, header + 4, "SDPX") || std::equal(header, header + 4, "XPDS"))) {
    const bool big_endian = header[0] == 'S';  // The magic number's byte order is the file's.
    unsigned char field[4];
    // 0xFFFFFFFF means "undefined" in DPX; the reader skips the user data then.
    if (read_at(32, field, 4)) {
      const std::uint64_t user_size = u32(field, big_endian);
      if (user_size != 0xFFFFFFFF && user_size > size) {
        why = path + ": cannot read image: corrupt DPX (user data of " + std::to_string(user_size) +
              " bytes," + file;
      }
    }
  } else if (size >= 8 && read_at(0, header, 8) && u32(header, false) == 20000630) {
    // OpenEXR: magic 20000630, version (bit 12: multi-part), then per part a header of
    // attributes "name\0type\0" + int32 size + value, ended by an empty name; multi-part files
    // end the list of headers with an empty header. Names are at most 255 characters.
    const bool multipart = (u32(header + 4, false) & 0x1000) != 0;
    unsigned char buffer[520];
    std::uint64_t pos = 8;
    bool done = false;
    while (!done && why.empty() && pos < size) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(520, size - pos));
      if (!read_at(pos, buffer, n)) break;
      const unsigned char* begin = buffer;
      const unsigned char* end = buffer + n;
      const auto* name_end = std::find(begin, end, 0);
      if (name_end == end) break;  // Not a header the reader will accept; it says why.
      if (name_end == begin) {     // An empty name: the end of a header (or of the headers).
        pos += 1;
        done = !multipart || (read_at(pos, buffer, 1) && buffer[0] == 0);
        continue;
      }
      const auto* type_end = std::find(name_end + 1, end, 0);
      if (type_end == end || end - type_end < 5) break;
      const std::uint64_t length = u32(type_end + 1, false);
      pos += static_cast<std::uint64_t>(type_end + 5 - begin);
      if (length > size - pos) {
        why = path + ": cannot read image: corrupt OpenEXR (attribute '" +
              std::string(reinterpret_cast<const char*>(buffer)) + "' declares " +
              std::to_string(length) + " bytes," + file;
      }
      pos += length;
    }
  } else if (size >= 4 && read_at(0, header, 2) && header[0] == 0xFF && header[1] == 0xD8) {
    // The segments before the first SOS (libjpeg keeps no markers after it), found as libjpeg
    // finds them: bytes between segments are skipped up to the next 0xFF (at most 1 MB of
    // them here; the check then gives up rather than read a hostile file byte by byte).
    std::uint64_t pos = 2, skipped = 0;
    unsigned char segment[26];
    while (why.empty() && pos + 4 <= size && skipped < (1u << 20) && read_at(pos, header, 4)) {
      const unsigned char marker = header[1];
      if (header[0] != 0xFF || marker == 0xFF) {  // Not a marker yet, or a fill byte.
        ++pos;
        ++skipped;
        continue;
      }
      if (marker == 0x00 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {
        pos += 2;  // No length field: stuffed zero, TEM, RSTn, SOI.
        continue;
      }
      if (marker == 0xD9 || marker == 0xDA) break;              // EOI, SOS.
      const std::uint64_t length = u32(header, true) & 0xFFFF;  // Includes its own 2 bytes.
      if (marker == 0xED && length >= 2) {
        const std::uint64_t available = std::min(length - 2, size - (pos + 4));
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(available, 26));
        // "Photoshop 3.0\0", "8BIM", resource 0x0404 (IPTC), 4 bytes, the block's size.
        if (read_at(pos + 4, segment, n) && n >= 14 &&
            std::equal(segment, segment + 14, "Photoshop 3.0")) {
          const bool iptc = n == 26 && std::equal(segment + 14, segment + 18, "8BIM") &&
                            segment[18] == 0x04 && segment[19] == 0x04;
          const std::uint64_t block = n == 26 ? (std::uint64_t{segment[24]} << 8) | segment[25] : 0;
          if (n < 26 || (iptc && 26 + block > available)) {
            why = path + ": cannot read image: corrupt JPEG (Photoshop APP13 segment at byte " +
                  std::to_string(pos) + " of " + std::to_string(available) +
                  " bytes with an IPTC block of " + std::to_string(block) + " bytes)";
          }
        }
      }
      pos += 2 + length;
    }
  }
  ::close(fd);
  return why;
}

}  // namespace convexstitch::internal
