// Private: conversions between OpenImageIO attributes and ImageAttribute, which attributes of
// an input file still hold for an image made from its pixels, and what each of OpenImageIO
// 2.4's writers needs to store them. Not installed (OpenImageIO types).
#pragma once

#include <OpenImageIO/imageio.h>

#include <string>
#include <string_view>
#include <vector>

#include "convexstitch/io/image_attribute.h"

namespace convexstitch::internal {

// `type` as ImageAttribute::type: OpenImageIO's TypeDesc string, except rationals, which
// OpenImageIO 2.4 prints as "rational2i" but cannot parse back: "rational" / "urational"
// (with "[N]" for arrays).
std::string AttributeTypeString(OIIO::TypeDesc type);
// The inverse; TypeDesc::UNKNOWN for text that names no type.
OIIO::TypeDesc ParseAttributeType(std::string_view type);

// Names that OpenImageIO's writers read as instructions for encoding the file rather than as
// metadata: "oiio:*", "<format name>:*" ("jpeg:", "png:", "tiff:", "openexr:", ...),
// "compression", "planarconfig" (case-insensitive). Never carried from an input, and refused in
// ImageWriterOptions::attributes.
bool IsFormatControlName(std::string_view name);

// Why `attribute` cannot be written ("" if it can): an empty name, a format control name, a
// type that does not parse, or a value whose size is not the type's.
std::string AttributeProblem(const ImageAttribute& attribute);

// Appends to `out`, in the file's order, the attributes of `spec` that still hold for the
// image LoadImage returns (nchannels channels; upright when `upright`): EXIF, GPS, IPTC, the
// XMP fields OpenImageIO decodes and the ICC profile. Left out: format controls
// (IsFormatControlName), what OpenImageIO derives from the ICC profile ("ICCProfile:*"),
// thumbnails, the file's pixel size, resolution and compression, pixel coordinates of the
// input (Exif:SubjectArea/SubjectLocation), the identity and edit history of the input
// document (Exif:ImageUniqueID, XMP media management IDs, stEvt:/stRef:), the input's raw
// development and crop settings (crs:) and its place in a photo sphere (GPano:). Orientation
// becomes 1 when `upright`. An ICC profile whose colour space does not describe the returned
// channels (e.g. the CMYK profile of a CMYK JPEG, which OpenImageIO decodes to RGB) is left
// out with a warning.
void CollectCarriedAttributes(const OIIO::ImageSpec& spec,
                              bool upright,
                              const std::string& path,
                              std::vector<ImageAttribute>* out,
                              std::vector<std::string>* warnings);

// Sets `attribute` on `spec` (AttributeProblem must be "").
void SetAttribute(OIIO::ImageSpec* spec, const ImageAttribute& attribute);

// Adapts the metadata in `spec` to what OpenImageIO 2.4's writer for `format_name` stores:
//  - png: the writer stores only strings (as tEXt chunks); EXIF and GPS values ("Exif:*",
//    "GPS:*", "ExposureTime", "FNumber") move into one "Raw profile type exif" text chunk
//    (the ImageMagick / exiftool convention, which OpenImageIO's PNG reader decodes).
//  - tiff: the writer stores EXIF integers only when typed int or int16: unsigned and 8-bit
//    ones are converted to int. IPTC fields ("IPTC:*", "Keywords") are written
//    (tiff:write_iptc).
//  - openexr: attributes of types the EXR writer cannot store (byte arrays such as the ICC
//    profile, arrays of more than 3 numbers other than matrices) are removed, instead of
//    having OpenImageIO report them on stderr.
void AdaptAttributesToFormat(OIIO::ImageSpec* spec, const std::string& format_name);

}  // namespace convexstitch::internal
