// Private helpers shared by the io module's OpenImageIO code (image_io.cc, image_stream.cc).
// Not installed: OpenImageIO must not appear in the public headers.
#pragma once

#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <atomic>
#include <filesystem>
#include <string>

#include "convexstitch/io/image.h"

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

// A temporary name next to `path` (same directory, hence same file system, so the final rename
// is atomic). Unique per process and call: the pid separates concurrent processes, the counter
// concurrent writers of one process. (An inline function's static is one object program-wide.)
inline std::filesystem::path TemporaryPathFor(const std::filesystem::path& path) {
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

}  // namespace convexstitch::internal
