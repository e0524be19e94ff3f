// Which files are images, and which output paths OpenImageIO can write.
#pragma once

#include <string>

namespace convexstitch {

// True if the file name's extension is one that OpenImageIO reads (case-insensitive).
bool HasImageFileExtension(const std::string& path);

// True if OpenImageIO has a writer for the path's extension; otherwise *why says so.
bool CanWriteImageFile(const std::string& path, std::string* why);

// The "Software" attribute of an image file's header ("" when absent or unreadable), read
// without decoding any pixel: a panorama that convexstitch wrote says "convexstitch".
std::string ImageFileSoftware(const std::string& path);

}  // namespace convexstitch
