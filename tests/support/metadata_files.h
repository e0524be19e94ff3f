// Test inputs that OpenImageIO cannot write: ICC profiles made from scratch, CMYK JPEGs,
// palette PNGs and files with a zero resolution, written with libjpeg and libpng directly.
// Header-only; the tests that include it link JPEG::JPEG and PNG::PNG.
#pragma once

// <cstdio> first: jpeglib.h uses FILE and size_t without including them.
#include <jpeglib.h>
#include <png.h>
#include <algorithm>
#include <csetjmp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"

namespace convexstitch::test {

inline void PutU32(std::vector<unsigned char>* data, std::size_t offset, std::uint32_t v) {
  (*data)[offset] = static_cast<unsigned char>(v >> 24);
  (*data)[offset + 1] = static_cast<unsigned char>(v >> 16);
  (*data)[offset + 2] = static_cast<unsigned char>(v >> 8);
  (*data)[offset + 3] = static_cast<unsigned char>(v);
}

// A well-formed ICC profile (as libpng checks them: D50 illuminant, XYZ connection space, tag
// table inside the profile) of display class with one 'desc' tag: v2 textDescriptionType, or
// v4 multiLocalizedUnicodeType (UTF-16BE, en-US) when `v4`. `colour_space` is the 4-character
// signature, e.g. "RGB ", "GRAY", "CMYK".
inline std::vector<unsigned char> MakeIccProfile(const std::string& colour_space,
                                                 const std::string& description,
                                                 bool v4 = false) {
  std::vector<unsigned char> tag;
  if (!v4) {
    // 'desc', reserved, ASCII count (with NUL), ASCII, NUL, Unicode code + count (0),
    // ScriptCode code (2) + count (1) + 67 bytes.
    tag.resize(12 + description.size() + 1 + 8 + 3 + 67, 0);
    tag[0] = 'd', tag[1] = 'e', tag[2] = 's', tag[3] = 'c';
    PutU32(&tag, 8, static_cast<std::uint32_t>(description.size() + 1));
    std::copy(description.begin(), description.end(), tag.begin() + 12);
  } else {
    tag.resize(16 + 12 + 2 * description.size(), 0);
    tag[0] = 'm', tag[1] = 'l', tag[2] = 'u', tag[3] = 'c';
    PutU32(&tag, 8, 1);
    PutU32(&tag, 12, 12);
    tag[16] = 'e', tag[17] = 'n', tag[18] = 'U', tag[19] = 'S';
    PutU32(&tag, 20, static_cast<std::uint32_t>(2 * description.size()));
    PutU32(&tag, 24, 28);
    for (std::size_t i = 0; i < description.size(); ++i) {
      tag[28 + 2 * i + 1] = static_cast<unsigned char>(description[i]);
    }
  }
  while (tag.size() % 4 != 0) tag.push_back(0);
  const std::size_t tag_offset = 128 + 4 + 12;
  std::vector<unsigned char> icc(tag_offset + tag.size(), 0);
  PutU32(&icc, 0, static_cast<std::uint32_t>(icc.size()));
  PutU32(&icc, 8, v4 ? 0x04300000u : 0x02100000u);
  const char* mntr = "mntr";
  std::copy(mntr, mntr + 4, icc.begin() + 12);
  std::copy(colour_space.begin(), colour_space.begin() + 4, icc.begin() + 16);
  const char* xyz = "XYZ ";
  std::copy(xyz, xyz + 4, icc.begin() + 20);
  const char* acsp = "acsp";
  std::copy(acsp, acsp + 4, icc.begin() + 36);
  // D50 in s15Fixed16: X 0.9642, Y 1.0, Z 0.8249.
  PutU32(&icc, 68, 0x0000F6D6u);
  PutU32(&icc, 72, 0x00010000u);
  PutU32(&icc, 76, 0x0000D32Du);
  PutU32(&icc, 128, 1);
  const char* desc = "desc";
  std::copy(desc, desc + 4, icc.begin() + 132);
  PutU32(&icc, 136, static_cast<std::uint32_t>(tag_offset));
  PutU32(&icc, 140, static_cast<std::uint32_t>(tag.size()));
  std::copy(tag.begin(), tag.end(), icc.begin() + tag_offset);
  return icc;
}

inline unsigned char Code8(float v) {
  return static_cast<unsigned char>(std::min(255.0f, std::max(0.0f, v * 255.0f + 0.5f)));
}

// A CMYK JPEG (quality 100, no colour transform, Adobe marker) whose samples are stored as
// Adobe applications store them (inverted: 255 = no ink) so that OpenImageIO, which decodes
// R = C * K / 255, returns the RGB of `rgb` (3 channels) with K = 255. `icc` (if not empty)
// is embedded. False on failure.
inline bool WriteCmykJpeg(const std::string& path,
                          const Image& rgb,
                          const std::vector<unsigned char>& icc = {}) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return false;
  jpeg_compress_struct c{};
  jpeg_error_mgr error{};
  c.err = jpeg_std_error(&error);
  jpeg_create_compress(&c);
  jpeg_stdio_dest(&c, file);
  c.image_width = static_cast<JDIMENSION>(rgb.width_px);
  c.image_height = static_cast<JDIMENSION>(rgb.height_px);
  c.input_components = 4;
  c.in_color_space = JCS_CMYK;
  jpeg_set_defaults(&c);
  jpeg_set_colorspace(&c, JCS_CMYK);
  jpeg_set_quality(&c, 100, TRUE);
  jpeg_start_compress(&c, TRUE);
  if (!icc.empty()) jpeg_write_icc_profile(&c, icc.data(), static_cast<unsigned>(icc.size()));
  std::vector<unsigned char> row(static_cast<std::size_t>(rgb.width_px) * 4);
  for (int y = 0; y < rgb.height_px; ++y) {
    for (int x = 0; x < rgb.width_px; ++x) {
      for (int k = 0; k < 3; ++k) {
        row[static_cast<std::size_t>(x) * 4 + k] = Code8(rgb.at(x, y, k));
      }
      row[static_cast<std::size_t>(x) * 4 + 3] = 255;
    }
    JSAMPROW rows[1] = {row.data()};
    jpeg_write_scanlines(&c, rows, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  return std::fclose(file) == 0;
}

// An 8-bit RGB JPEG whose JFIF header declares a resolution of 0 x 0 dots per inch.
inline bool WriteJpegWithZeroDensity(const std::string& path, const Image& rgb) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return false;
  jpeg_compress_struct c{};
  jpeg_error_mgr error{};
  c.err = jpeg_std_error(&error);
  jpeg_create_compress(&c);
  jpeg_stdio_dest(&c, file);
  c.image_width = static_cast<JDIMENSION>(rgb.width_px);
  c.image_height = static_cast<JDIMENSION>(rgb.height_px);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  c.density_unit = 1;  // Dots per inch ...
  c.X_density = 0;     // ... zero of them.
  c.Y_density = 0;
  jpeg_start_compress(&c, TRUE);
  std::vector<unsigned char> row(static_cast<std::size_t>(rgb.width_px) * 3);
  for (int y = 0; y < rgb.height_px; ++y) {
    for (int x = 0; x < rgb.width_px; ++x) {
      for (int k = 0; k < 3; ++k) row[static_cast<std::size_t>(x) * 3 + k] = Code8(rgb.at(x, y, k));
    }
    JSAMPROW rows[1] = {row.data()};
    jpeg_write_scanlines(&c, rows, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  return std::fclose(file) == 0;
}

// The palette of WritePalettePng: 256 warm tones, entry i = (i, 0.8 i, 0.6 i).
inline void PaletteColour(int i, unsigned char rgb[3]) {
  rgb[0] = static_cast<unsigned char>(i);
  rgb[1] = static_cast<unsigned char>(i * 4 / 5);
  rgb[2] = static_cast<unsigned char>(i * 3 / 5);
}

// An 8-bit palette PNG of `image`'s luminance (channel 0 if grey), entry i = PaletteColour(i).
// `phys_zero`: a pHYs chunk of 0 x 0 pixels per metre; otherwise none (no resolution).
inline bool WritePalettePng(const std::string& path, const Image& image, bool phys_zero = false) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return false;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {  // NOLINT(cert-err52-cpp): libpng's error protocol.
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width_px),
               static_cast<png_uint_32>(image.height_px), 8, PNG_COLOR_TYPE_PALETTE,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  std::vector<png_color> palette(256);
  for (int i = 0; i < 256; ++i) {
    unsigned char rgb[3];
    PaletteColour(i, rgb);
    palette[static_cast<std::size_t>(i)] = {rgb[0], rgb[1], rgb[2]};
  }
  png_set_PLTE(png, info, palette.data(), 256);
  if (phys_zero) png_set_pHYs(png, info, 0, 0, PNG_RESOLUTION_METER);
  png_write_info(png, info);
  std::vector<unsigned char> row(static_cast<std::size_t>(image.width_px));
  for (int y = 0; y < image.height_px; ++y) {
    for (int x = 0; x < image.width_px; ++x) {
      const float luminance =
          image.channels >= 3
              ? 0.299f * image.at(x, y, 0) + 0.587f * image.at(x, y, 1) + 0.114f * image.at(x, y, 2)
              : image.at(x, y, 0);
      row[static_cast<std::size_t>(x)] = Code8(luminance);
    }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return std::fclose(file) == 0;
}

}  // namespace convexstitch::test
