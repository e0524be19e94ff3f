// Files that declare more than they hold: decompression bombs whose headers claim gigapixels in
// a few kilobytes, to test that readers refuse them before allocating.
#pragma once

#include <string>

namespace convexstitch::test {

// A valid 8-bit RGB PNG whose IHDR declares width x height pixels (CRC fixed up) and whose data
// is that of a 16 x 16 image: a decoder that trusts the header allocates width x height x 3
// bytes before it finds the data short. Returns false if the file could not be written.
bool WritePngBomb(const std::string& path, int width, int height);

// A baseline JPEG whose SOF0 declares width x height (<= 65535) pixels, made from a small
// image: libjpeg allocates for the declared size and fills the missing rows with grey.
bool WriteJpegBomb(const std::string& path, int width, int height);

}  // namespace convexstitch::test
