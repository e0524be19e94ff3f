#include "support/hostile_files.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"

namespace convexstitch::test {
namespace {

std::vector<unsigned char> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in),
                                    std::istreambuf_iterator<char>());
}

bool WriteBytes(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  return out.good();
}

// The PNG chunk CRC (ISO 3309 / ITU-T V.42 CRC-32, polynomial 0xEDB88320), bitwise: these files
// are tiny.
std::uint32_t Crc32(const unsigned char* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

void PutBigEndian32(std::uint32_t value, unsigned char* out) {
  out[0] = static_cast<unsigned char>(value >> 24);
  out[1] = static_cast<unsigned char>(value >> 16);
  out[2] = static_cast<unsigned char>(value >> 8);
  out[3] = static_cast<unsigned char>(value);
}

// A small textured image to start from.
bool WriteSeed(const std::string& path) {
  Image seed = Image::Zeros(16, 16, 3, PixelFormat::kUInt8);
  for (std::size_t i = 0; i < seed.pixels.size(); ++i) {
    seed.pixels[i] = static_cast<float>((i * 37) % 256) / 255.0f;
  }
  return SaveImage(path, seed).ok();
}

}  // namespace

bool WritePngBomb(const std::string& path, int width, int height) {
  const std::string seed_path = path + ".seed.png";
  if (!WriteSeed(seed_path)) return false;
  std::vector<unsigned char> png = ReadBytes(seed_path);
  std::filesystem::remove(seed_path);
  // Signature (8 bytes), then IHDR: length (4), "IHDR" (4), width (4), height (4), 5 bytes of
  // depth/colour/compression/filter/interlace, CRC over type + data (4).
  constexpr std::size_t kIhdrType = 12, kIhdrData = 16, kIhdrCrc = 29;
  if (png.size() < kIhdrCrc + 4 || png[kIhdrType] != 'I' || png[kIhdrType + 1] != 'H') return false;
  PutBigEndian32(static_cast<std::uint32_t>(width), &png[kIhdrData]);
  PutBigEndian32(static_cast<std::uint32_t>(height), &png[kIhdrData + 4]);
  PutBigEndian32(Crc32(&png[kIhdrType], 4 + 13), &png[kIhdrCrc]);
  return WriteBytes(path, png);
}

bool WriteJpegBomb(const std::string& path, int width, int height) {
  if (width < 1 || width > 65535 || height < 1 || height > 65535) return false;
  const std::string seed_path = path + ".seed.jpg";
  if (!WriteSeed(seed_path)) return false;
  std::vector<unsigned char> jpeg = ReadBytes(seed_path);
  std::filesystem::remove(seed_path);
  // SOF0: FF C0, length (2), precision (1), height (2), width (2), ...
  for (std::size_t i = 0; i + 9 < jpeg.size(); ++i) {
    if (jpeg[i] != 0xFF || jpeg[i + 1] != 0xC0) continue;
    jpeg[i + 5] = static_cast<unsigned char>(height >> 8);
    jpeg[i + 6] = static_cast<unsigned char>(height);
    jpeg[i + 7] = static_cast<unsigned char>(width >> 8);
    jpeg[i + 8] = static_cast<unsigned char>(width);
    return WriteBytes(path, jpeg);
  }
  return false;
}

}  // namespace convexstitch::test
