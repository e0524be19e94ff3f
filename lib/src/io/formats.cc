#include "convexstitch/io/formats.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <memory>
#include <sstream>

#include "oiio_helpers.h"

namespace convexstitch {
namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

bool HasImageFileExtension(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext.empty()) return false;
  // "format:ext,ext;format:ext..." as OIIO documents the attribute.
  const std::string list = OIIO::get_string_attribute("extension_list");
  std::stringstream formats(list);
  std::string format;
  while (std::getline(formats, format, ';')) {
    const size_t colon = format.find(':');
    std::stringstream exts(colon == std::string::npos ? "" : format.substr(colon + 1));
    std::string e;
    while (std::getline(exts, e, ',')) {
      if (e == ext) return true;
    }
  }
  return false;
}

bool CanWriteImageFile(const std::string& path, std::string* why) {
  const std::string ext = LowerExtension(path);
  if (ext.empty()) {
    if (why != nullptr) *why = path + ": no file extension to choose an image format";
    return false;
  }
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
  if (!out) {
    OIIO::geterror();  // Clear the thread's error state.
    if (why != nullptr) *why = path + ": no image writer for extension '." + ext + "'";
    return false;
  }
  return true;
}

std::string ImageFileSoftware(const std::string& path) {
  std::string error;
  std::unique_ptr<OIIO::ImageInput> in = internal::OpenImageInput(path, &error);
  if (!in) return "";
  std::string software = in->spec().get_string_attribute("Software");
  in->close();
  return software;
}

}  // namespace convexstitch
