#include "convexstitch/io/image_attribute.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace convexstitch {
namespace {

// ICC.1:2010 (v4) and ICC.1:2001-04 (v2): the header is 128 bytes, then a tag count and
// 12-byte tag entries {signature, offset, size}; all numbers big-endian.
constexpr std::size_t kIccHeaderBytes = 128;
constexpr std::size_t kIccTagEntryBytes = 12;
constexpr std::uint32_t Signature(const char (&s)[5]) {
  return std::uint32_t(std::uint8_t(s[0])) << 24 | std::uint32_t(std::uint8_t(s[1])) << 16 |
         std::uint32_t(std::uint8_t(s[2])) << 8 | std::uint32_t(std::uint8_t(s[3]));
}
constexpr std::uint32_t kAcsp = Signature("acsp");
constexpr std::uint32_t kDescTag = Signature("desc");
constexpr std::uint32_t kTextDescriptionType = Signature("desc");
constexpr std::uint32_t kMultiLocalizedUnicodeType = Signature("mluc");

// Bounds-checked big-endian reads from a span of `size` bytes.
class Reader {
 public:
  Reader(const unsigned char* data, std::size_t size) : data_(data), size_(size) {}
  bool Has(std::size_t offset, std::size_t count) const {
    return offset <= size_ && count <= size_ - offset;
  }
  // 0 when out of bounds (callers check Has first where 0 would be taken for data).
  std::uint32_t U32(std::size_t offset) const {
    if (!Has(offset, 4)) return 0;
    const unsigned char* p = data_ + offset;
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 |
           std::uint32_t(p[3]);
  }
  std::uint16_t U16(std::size_t offset) const {
    if (!Has(offset, 2)) return 0;
    return static_cast<std::uint16_t>(data_[offset] << 8 | data_[offset + 1]);
  }
  unsigned char Byte(std::size_t offset) const { return Has(offset, 1) ? data_[offset] : 0; }

 private:
  const unsigned char* data_;
  std::size_t size_;
};

// Appends code point `c` as UTF-8 unless it is a control character.
void AppendUtf8(char32_t c, std::string* out) {
  if (c < 0x20 || (c >= 0x7f && c < 0xa0)) return;
  if (c < 0x80) {
    out->push_back(static_cast<char>(c));
  } else if (c < 0x800) {
    out->push_back(static_cast<char>(0xc0 | (c >> 6)));
    out->push_back(static_cast<char>(0x80 | (c & 0x3f)));
  } else if (c < 0x10000) {
    out->push_back(static_cast<char>(0xe0 | (c >> 12)));
    out->push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (c & 0x3f)));
  } else {
    out->push_back(static_cast<char>(0xf0 | (c >> 18)));
    out->push_back(static_cast<char>(0x80 | ((c >> 12) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (c & 0x3f)));
  }
}

// Appends `c` if the text stays within kMaxIccDescriptionChars bytes; false when full.
bool AppendLimited(char32_t c, std::string* out) {
  std::string encoded;
  AppendUtf8(c, &encoded);
  if (out->size() + encoded.size() > kMaxIccDescriptionChars) return false;
  *out += encoded;
  return true;
}

std::string TrimSpaces(std::string text) {
  while (!text.empty() && text.back() == ' ') text.pop_back();
  while (!text.empty() && text.front() == ' ') text.erase(text.begin());
  return text;
}

// The 'desc' tag's text: tag data at [offset, offset + size), which lie inside `icc`.
std::string DescriptionText(const Reader& icc, std::size_t offset, std::size_t size) {
  const std::size_t end = offset + size;
  std::string text;
  const std::uint32_t type = icc.U32(offset);
  if (type == kTextDescriptionType && size >= 12) {
    // v2: {'desc', reserved, uint32 count (with the terminating NUL), 7-bit ASCII}.
    const std::size_t count = icc.U32(offset + 8);
    const std::size_t first = offset + 12;
    const std::size_t last = count <= end - first ? first + count : end;
    for (std::size_t i = first; i < last; ++i) {
      const unsigned char c = icc.Byte(i);
      if (c == 0) break;
      if (c >= 0x80) continue;  // Not ASCII: not valid here, and not valid UTF-8 alone.
      if (!AppendLimited(c, &text)) break;
    }
  } else if (type == kMultiLocalizedUnicodeType && size >= 16) {
    // v4: {'mluc', reserved, uint32 records, uint32 record size (12), records of
    // {language, country, uint32 length, uint32 offset from the tag}}: the first record,
    // UTF-16BE.
    const std::size_t records = icc.U32(offset + 8);
    const std::size_t record_size = icc.U32(offset + 12);
    if (records == 0 || record_size < 12 || size < 16 + record_size) return "";
    const std::size_t length = icc.U32(offset + 16 + 4);
    const std::size_t string_offset = icc.U32(offset + 16 + 8);
    if (string_offset > size || length > size - string_offset) return "";
    const std::size_t first = offset + string_offset;
    const std::size_t last = first + (length & ~std::size_t{1});
    for (std::size_t i = first; i + 2 <= last; i += 2) {
      char32_t c = icc.U16(i);
      if (c >= 0xd800 && c < 0xdc00 && i + 4 <= last) {
        const char32_t low = icc.U16(i + 2);
        if (low >= 0xdc00 && low < 0xe000) {
          c = 0x10000 + ((c - 0xd800) << 10) + (low - 0xdc00);
          i += 2;
        } else {
          c = 0xfffd;
        }
      } else if (c >= 0xd800 && c < 0xe000) {
        c = 0xfffd;  // An unpaired surrogate.
      }
      if (c == 0) break;
      if (!AppendLimited(c, &text)) break;
    }
  }
  return TrimSpaces(std::move(text));
}

}  // namespace

ImageAttribute StringAttribute(std::string name, std::string_view text) {
  return ImageAttribute{std::move(name), "string",
                        std::vector<unsigned char>(text.begin(), text.end())};
}

const ImageAttribute* FindAttribute(const std::vector<ImageAttribute>& attributes,
                                    std::string_view name) {
  for (const ImageAttribute& attribute : attributes) {
    if (attribute.name == name) return &attribute;
  }
  return nullptr;
}

IccProfileInfo DescribeIccProfile(const std::vector<unsigned char>& profile) {
  IccProfileInfo info;
  const Reader icc(profile.data(), profile.size());
  if (!icc.Has(0, kIccHeaderBytes)) return info;
  const std::size_t declared = icc.U32(0);
  if (declared < kIccHeaderBytes || declared > profile.size() || icc.U32(36) != kAcsp) {
    return info;
  }
  info.valid = true;
  for (std::size_t i = 16; i < 20; ++i) {
    const unsigned char c = icc.Byte(i);
    if (c >= 0x20 && c < 0x7f) info.colour_space.push_back(static_cast<char>(c));
  }
  info.colour_space = TrimSpaces(std::move(info.colour_space));
  // Only the declared bytes belong to the profile.
  const Reader bounded(profile.data(), declared);
  if (!bounded.Has(kIccHeaderBytes, 4)) return info;
  const std::size_t tags = bounded.U32(kIccHeaderBytes);
  const std::size_t table = kIccHeaderBytes + 4;
  const std::size_t max_tags = (declared - table) / kIccTagEntryBytes;
  for (std::size_t t = 0; t < tags && t < max_tags; ++t) {
    const std::size_t entry = table + t * kIccTagEntryBytes;
    if (bounded.U32(entry) != kDescTag) continue;
    const std::size_t offset = bounded.U32(entry + 4);
    const std::size_t size = bounded.U32(entry + 8);
    if (bounded.Has(offset, size)) info.description = DescriptionText(bounded, offset, size);
    break;
  }
  return info;
}

}  // namespace convexstitch
