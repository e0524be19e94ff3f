#include "oiio_attributes.h"

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/tiffutils.h>

#include <climits>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace convexstitch::internal {
namespace {

bool StartsWithNoCase(std::string_view text, std::string_view prefix) {
  return OIIO::Strutil::istarts_with(text, prefix);
}

bool EqualsNoCase(std::string_view a, std::string_view b) { return OIIO::Strutil::iequals(a, b); }

bool IsNumeric(OIIO::TypeDesc::BASETYPE base) {
  return base >= OIIO::TypeDesc::UINT8 && base <= OIIO::TypeDesc::DOUBLE;
}

// Names left out of LoadImageResult::attributes besides the format controls: each describes
// the input file's pixels, encoding or identity, which a new image made from them does not
// share (see CollectCarriedAttributes).
constexpr const char* kStaleNames[] = {
    // The file's size, resolution and layout.
    "XResolution", "YResolution", "ResolutionUnit", "PixelAspectRatio", "Exif:PixelXDimension",
    "Exif:PixelYDimension", "Exif:CompressedBitsPerPixel",
    // Pixel coordinates in the input.
    "Exif:SubjectArea", "Exif:SubjectLocation",
    // The identity of the input document (XMP media management; a new image needs new IDs).
    "Exif:ImageUniqueID", "IPTC:DocumentID", "IPTC:InstanceID", "IPTC:OriginalDocumentID",
    // TIFF/texture layout.
    "textureformat", "wrapmodes", "fovcot", "worldtocamera", "worldtoscreen", "worldtoNDC"};
constexpr const char* kStalePrefixes[] = {
    "ICCProfile:",  // Derived by OpenImageIO from the profile, which is carried itself.
    "thumbnail_",   // A small copy of the input's pixels.
    "crs:",         // Camera Raw development and crop settings of the input.
    "GPano:",       // The input's place in a photo sphere.
    "stEvt:",       // The input document's edit history ...
    "stRef:"};      // ... and derivation.

bool IsStale(std::string_view name) {
  for (const char* stale : kStaleNames) {
    if (EqualsNoCase(name, stale)) return true;
  }
  for (const char* prefix : kStalePrefixes) {
    if (StartsWithNoCase(name, prefix)) return true;
  }
  return false;
}

// EXIF values that OpenImageIO's PNG support reads from a "Raw profile type exif" block.
bool IsExifValueName(std::string_view name) {
  return StartsWithNoCase(name, "Exif:") || StartsWithNoCase(name, "GPS:") ||
         name == "ExposureTime" || name == "FNumber";
}

// The ImageMagick / exiftool text encoding of an EXIF block in PNG: "\nexif\n", the byte
// count right-aligned in 8 columns, then the bytes as lowercase hex, 72 digits a line.
std::string RawProfileText(const std::vector<char>& blob) {
  static constexpr char kHex[] = "0123456789abcdef";
  static constexpr std::size_t kBytesPerLine = 36;
  std::string count = std::to_string(blob.size());
  std::string text =
      "\nexif\n" + std::string(count.size() < 8 ? 8 - count.size() : 0, ' ') + count + "\n";
  for (std::size_t i = 0; i < blob.size(); ++i) {
    const auto byte = static_cast<unsigned char>(blob[i]);
    text.push_back(kHex[byte >> 4]);
    text.push_back(kHex[byte & 15]);
    if (i % kBytesPerLine == kBytesPerLine - 1 || i + 1 == blob.size()) text.push_back('\n');
  }
  return text;
}

// True if OpenImageIO 2.4's EXR writer stores a value of this type (it prints a debug message
// for the others and drops them).
bool ExrStores(OIIO::TypeDesc type) {
  const auto base = static_cast<OIIO::TypeDesc::BASETYPE>(type.basetype);
  if (base == OIIO::TypeDesc::STRING) return type.aggregate == OIIO::TypeDesc::SCALAR;
  const bool integer = base == OIIO::TypeDesc::INT || base == OIIO::TypeDesc::UINT;
  const bool real = base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::DOUBLE;
  if (type.arraylen == 0) {
    switch (type.aggregate) {
      case OIIO::TypeDesc::SCALAR:
        return integer || real || base == OIIO::TypeDesc::INT16 || base == OIIO::TypeDesc::UINT16 ||
               base == OIIO::TypeDesc::HALF;
      case OIIO::TypeDesc::VEC2:
      case OIIO::TypeDesc::VEC3:
        return integer || real;
      case OIIO::TypeDesc::MATRIX33:
      case OIIO::TypeDesc::MATRIX44:
        return real;
      default:
        return false;
    }
  }
  if (type.aggregate != OIIO::TypeDesc::SCALAR) return false;
  if (type.arraylen == 2 || type.arraylen == 3) return integer || real;
  if (type.arraylen == 9 || type.arraylen == 16) return real;
  return false;
}

}  // namespace

std::string AttributeTypeString(OIIO::TypeDesc type) {
  if (type.vecsemantics == OIIO::TypeDesc::RATIONAL && type.aggregate == OIIO::TypeDesc::VEC2 &&
      (type.basetype == OIIO::TypeDesc::INT || type.basetype == OIIO::TypeDesc::UINT)) {
    std::string text = type.basetype == OIIO::TypeDesc::INT ? "rational" : "urational";
    if (type.arraylen > 0) {
      // Built with += : GCC 12 gives a false -Wrestrict for "literal" + std::string&& (PR 105329).
      text += '[';
      text += std::to_string(type.arraylen);
      text += ']';
    }
    return text;
  }
  return type.c_str();
}

OIIO::TypeDesc ParseAttributeType(std::string_view type) {
  for (const auto& [name, base] :
       {std::pair<std::string_view, OIIO::TypeDesc::BASETYPE>{"rational", OIIO::TypeDesc::INT},
        {"urational", OIIO::TypeDesc::UINT}}) {
    if (type.substr(0, name.size()) != name) continue;
    std::string_view rest = type.substr(name.size());
    int arraylen = 0;
    if (!rest.empty()) {
      if (rest.size() < 3 || rest.front() != '[' || rest.back() != ']') break;
      rest = rest.substr(1, rest.size() - 2);
      const std::string digits(rest);
      if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) {
        break;
      }
      arraylen = std::stoi(digits);
      if (arraylen <= 0) break;
    }
    return OIIO::TypeDesc(base, OIIO::TypeDesc::VEC2, OIIO::TypeDesc::RATIONAL, arraylen);
  }
  const OIIO::TypeDesc parsed{OIIO::string_view(type.data(), type.size())};
  // The parser accepts unsized arrays ("float[]"); an attribute's value has a size.
  if (parsed.arraylen < 0) return OIIO::TypeDesc::UNKNOWN;
  return parsed;
}

bool IsFormatControlName(std::string_view name) {
  if (EqualsNoCase(name, "compression") || EqualsNoCase(name, "planarconfig") ||
      StartsWithNoCase(name, "oiio:")) {
    return true;
  }
  const std::size_t colon = name.find(':');
  return colon != std::string_view::npos && colon > 0 &&
         OIIO::is_imageio_format_name(OIIO::string_view(name.data(), colon));
}

std::string AttributeProblem(const ImageAttribute& attribute) {
  if (attribute.name.empty()) return "attribute names must not be empty";
  if (IsFormatControlName(attribute.name)) {
    return "attribute '" + attribute.name +
           "' controls how the file is encoded (oiio:, format-name prefixes, compression, "
           "planarconfig are not metadata)";
  }
  const OIIO::TypeDesc type = ParseAttributeType(attribute.type);
  if (type == OIIO::TypeDesc::STRING) return "";
  if (!IsNumeric(static_cast<OIIO::TypeDesc::BASETYPE>(type.basetype))) {
    return "attribute '" + attribute.name + "' has the type '" + attribute.type +
           "', which is neither a number type nor \"string\"";
  }
  if (type.size() != attribute.value.size()) {
    return "attribute '" + attribute.name + "' of type '" + attribute.type + "' needs " +
           std::to_string(type.size()) + " bytes, got " + std::to_string(attribute.value.size());
  }
  return "";
}

void CollectCarriedAttributes(const OIIO::ImageSpec& spec,
                              bool upright,
                              const std::string& path,
                              std::vector<ImageAttribute>* out,
                              std::vector<std::string>* warnings) {
  const std::string jpeg_colour_space = spec.get_string_attribute("jpeg:ColorSpace");
  if (jpeg_colour_space == "CMYK" || jpeg_colour_space == "YCbCrK") {
    warnings->push_back(path + ": a " + jpeg_colour_space +
                        " JPEG, decoded to RGB by OpenImageIO's uncalibrated conversion "
                        "(no colour management): colours may differ from a "
                        "colour-managed viewer's");
  }
  for (const OIIO::ParamValue& p : spec.extra_attribs) {
    const std::string name = p.name().string();
    if (name.empty() || IsFormatControlName(name) || IsStale(name)) continue;
    const OIIO::TypeDesc type = p.type();
    ImageAttribute attribute;
    attribute.name = name;
    if (type == OIIO::TypeDesc::STRING) {
      attribute.type = "string";
      const std::string text = p.get_string();
      attribute.value.assign(text.begin(), text.end());
    } else if (IsNumeric(static_cast<OIIO::TypeDesc::BASETYPE>(type.basetype)) &&
               type.arraylen >= 0 && ParseAttributeType(AttributeTypeString(type)) == type) {
      attribute.type = AttributeTypeString(type);
      const auto* bytes = static_cast<const unsigned char*>(p.data());
      attribute.value.assign(bytes, bytes + type.size());
    } else {
      continue;  // String arrays, pointers, unsized arrays: nothing a writer stores.
    }
    if (name == "Orientation" && upright) {
      // The returned pixels are upright: the tag now says so, in the file's type.
      if (type == OIIO::TypeDesc::UINT16) {
        const std::uint16_t one = 1;
        std::memcpy(attribute.value.data(), &one, sizeof(one));
      } else if (type == OIIO::TypeDesc::INT || type == OIIO::TypeDesc::UINT) {
        const std::int32_t one = 1;
        std::memcpy(attribute.value.data(), &one, sizeof(one));
      } else {
        continue;
      }
    }
    if (name == kIccProfileAttribute) {
      const IccProfileInfo icc = DescribeIccProfile(attribute.value);
      // What the returned samples are: 1-2 channels grey (+ alpha), 3-4 RGB (+ alpha).
      const char* expected = spec.nchannels <= 2 ? "GRAY" : spec.nchannels <= 4 ? "RGB" : "";
      if (!icc.valid) {
        warnings->push_back(path + ": the embedded ICC colour profile is malformed (" +
                            std::to_string(attribute.value.size()) +
                            " bytes without a valid header); it is left out");
        continue;
      }
      if (*expected != '\0' && icc.colour_space != expected) {
        warnings->push_back(path + ": the embedded ICC colour profile is for " + icc.colour_space +
                            " data but the image is decoded as " + std::to_string(spec.nchannels) +
                            "-channel " + (spec.nchannels <= 2 ? "grey" : "RGB") +
                            "; the profile is left out");
        continue;
      }
    }
    out->push_back(std::move(attribute));
  }
}

void SetAttribute(OIIO::ImageSpec* spec, const ImageAttribute& attribute) {
  const OIIO::TypeDesc type = ParseAttributeType(attribute.type);
  if (type == OIIO::TypeDesc::STRING) {
    spec->attribute(attribute.name, std::string(attribute.value.begin(), attribute.value.end()));
  } else {
    spec->attribute(attribute.name, type, attribute.value.data());
  }
}

void AdaptAttributesToFormat(OIIO::ImageSpec* spec, const std::string& format_name) {
  OIIO::ParamValueList kept;
  if (format_name == "png") {
    OIIO::ImageSpec exif;
    for (const OIIO::ParamValue& p : spec->extra_attribs) {
      if (IsExifValueName(p.name().string())) {
        exif.extra_attribs.push_back(p);
      } else {
        kept.push_back(p);
      }
    }
    if (!exif.extra_attribs.empty()) {
      // "Exif\0\0" then a little-endian TIFF structure (fixed byte order: the same file on
      // every machine).
      std::vector<char> blob = {'E', 'x', 'i', 'f', '\0', '\0'};
      OIIO::encode_exif(exif, blob, OIIO::endian::little);
      kept.push_back(OIIO::ParamValue("Raw profile type exif", RawProfileText(blob)));
    }
  } else if (format_name == "tiff") {
    bool iptc = false;
    for (const OIIO::ParamValue& p : spec->extra_attribs) {
      const std::string name = p.name().string();
      iptc = iptc || StartsWithNoCase(name, "IPTC:") || name == "Keywords";
      const OIIO::TypeDesc type = p.type();
      const bool small_integer = type == OIIO::TypeDesc::UINT8 || type == OIIO::TypeDesc::INT8 ||
                                 type == OIIO::TypeDesc::UINT16 || type == OIIO::TypeDesc::UINT;
      // (A uint above INT_MAX stays as it is: not stored, rather than stored wrong.)
      if (StartsWithNoCase(name, "Exif:") && small_integer &&
          (type != OIIO::TypeDesc::UINT || p.get<unsigned>() <= static_cast<unsigned>(INT_MAX))) {
        const int as_int = p.get_int();
        kept.push_back(OIIO::ParamValue(name, OIIO::TypeDesc::INT, 1, &as_int));
        continue;
      }
      kept.push_back(p);
    }
    // OpenImageIO 2.4 writes IPTC into TIFF only when asked (an old size bug, since fixed,
    // made it opt-in); it reads the block back.
    if (iptc) kept.push_back(OIIO::ParamValue("tiff:write_iptc", 1));
  } else if (format_name == "openexr") {
    for (const OIIO::ParamValue& p : spec->extra_attribs) {
      if (ExrStores(p.type())) kept.push_back(p);
    }
  } else {
    return;
  }
  spec->extra_attribs.swap(kept);
}

}  // namespace convexstitch::internal
