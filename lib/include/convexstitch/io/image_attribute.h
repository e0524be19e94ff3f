// Typed metadata attributes of image files (EXIF, GPS, IPTC, XMP fields, the ICC colour
// profile) in standard types, as OpenImageIO names and types them, so that they can travel from
// an input file to an output file without OpenImageIO in the public headers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace convexstitch {

// One attribute. Strings hold their characters (no terminator); every other type holds its
// values in native byte order, exactly `type`'s size in bytes. Examples:
//   {"Make", "string", "Canon"}
//   {"Exif:FocalLength", "float", 4 bytes}
//   {"GPS:Latitude", "float[3]", 12 bytes} (degrees, minutes, seconds)
//   {"ICCProfile", "uint8[588]", the 588 bytes of the profile}
struct ImageAttribute {
  std::string name;  // OpenImageIO attribute name, e.g. "Exif:DateTimeOriginal".
  // OpenImageIO type description (TypeDesc string): "string", "float", "uint16", "int",
  // "rational", "float[3]", "uint8[588]", ...
  std::string type;
  std::vector<unsigned char> value;

  bool operator==(const ImageAttribute&) const = default;
};

// A string attribute ({name, "string", the characters of `text`}).
ImageAttribute StringAttribute(std::string name, std::string_view text);

// The first attribute called `name` (exact, case-sensitive), or nullptr.
const ImageAttribute* FindAttribute(const std::vector<ImageAttribute>& attributes,
                                    std::string_view name);

// The name of the ICC profile attribute ("uint8[N]", the profile's bytes).
inline constexpr const char* kIccProfileAttribute = "ICCProfile";

// What an ICC profile's header and 'desc' tag say. Every offset and length is checked against
// the data: a truncated or hostile profile gives valid = false (or an empty description),
// never a read out of bounds.
struct IccProfileInfo {
  // True if the data are at least a 128-byte header whose declared size does not exceed them
  // and whose signature at byte 36 is 'acsp'.
  bool valid = false;
  // The data colour space signature (header bytes 16..19) without trailing spaces, e.g. "RGB",
  // "GRAY", "CMYK"; empty when !valid.
  std::string colour_space;
  // The profile description ('desc' tag: ICC v2 textDescriptionType or v4
  // multiLocalizedUnicodeType, first record), as UTF-8 with control characters removed, at most
  // kMaxIccDescriptionChars bytes; empty when absent or unreadable.
  std::string description;
};
inline constexpr std::size_t kMaxIccDescriptionChars = 256;
IccProfileInfo DescribeIccProfile(const std::vector<unsigned char>& profile);

}  // namespace convexstitch
