// Metadata and colour profiles from input files to output files (LoadImageResult::attributes,
// SaveImageOptions::attributes, ImageWriterOptions::attributes), ICC profile parsing, and
// lenient loading of messy inputs (CMYK JPEGs, palette and grey PNGs, zero resolutions).
// Outputs are read back with OpenImageIO directly.
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_attribute.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "io_test_util.h"
#include "support/metadata_files.h"

namespace convexstitch {
namespace {

// EXIF stores FocalLength, ExposureTime and GPS coordinates as rationals; OpenImageIO's
// encoder rounds a float to one (0.0013587 s became 0.001358 s).
constexpr float kRationalTolerance = 1e-5f;
// A quality-100 JPEG of a smooth image, and OpenImageIO's CMYK -> RGB conversion: codes within
// this many of the originals.
constexpr int kJpegCodeTolerance = 4;
// Codes k / 255 read back as k * 257 / 65535 from 16-bit files: equal up to float rounding.
constexpr float kCodeRoundingTolerance = 1e-6f;

class MetadataTest : public test::ScratchDirTest {
 protected:
  MetadataTest() : ScratchDirTest("convexstitch_metadata_test_") {}
};

// The header of `path` as OpenImageIO reads it (empty spec if unreadable).
OIIO::ImageSpec ReadSpec(const std::string& path) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) {
    ADD_FAILURE() << path << ": " << OIIO::geterror();
    return {};
  }
  return in->spec();
}

std::vector<unsigned char> IccOf(const OIIO::ImageSpec& spec) {
  const OIIO::ParamValue* p = spec.find_attribute("ICCProfile");
  if (p == nullptr) return {};
  const auto* bytes = static_cast<const unsigned char*>(p->data());
  return std::vector<unsigned char>(bytes, bytes + p->type().size());
}

std::string StringOf(const std::vector<ImageAttribute>& attributes, const std::string& name) {
  const ImageAttribute* a = FindAttribute(attributes, name);
  if (a == nullptr || a->type != "string") return "<absent>";
  return std::string(a->value.begin(), a->value.end());
}

// Writes `pixels` (uint8, width x height x channels) with OpenImageIO and `spec`'s metadata.
void WriteWithOiio(const std::string& path, OIIO::ImageSpec spec) {
  const std::vector<unsigned char> pixels(spec.image_bytes(), 128);
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, spec)) << OIIO::geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data())) << out->geterror();
  ASSERT_TRUE(out->close());
}

// A camera JPEG as phones write them: EXIF (with the pixel size and an orientation), GPS,
// IPTC and an ICC profile.
struct CameraFile {
  std::vector<unsigned char> icc = test::MakeIccProfile("RGB ", "Camera RGB test profile");
  float latitude[3] = {45.0f, 25.97f, 0.0f};
};

void WriteCameraJpeg(const std::string& path, const CameraFile& camera, int orientation) {
  OIIO::ImageSpec spec(40, 30, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("Make", "TestCam");
  spec.attribute("Model", "X-1");
  spec.attribute("Orientation", orientation);
  spec.attribute("Exif:DateTimeOriginal", "2024:05:06 07:08:09");
  spec.attribute("Exif:FocalLength", 35.0f);
  spec.attribute("ExposureTime", 0.004f);
  spec.attribute("Exif:Flash", OIIO::TypeDesc::UINT16, std::vector<std::uint16_t>{16}.data());
  spec.attribute("Exif:PixelXDimension", 40);
  spec.attribute("Exif:PixelYDimension", 30);
  spec.attribute("GPS:LatitudeRef", "N");
  spec.attribute("GPS:Latitude", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 3), camera.latitude);
  spec.attribute("IPTC:City", "Lyon");
  spec.attribute("ICCProfile", OIIO::TypeDesc(OIIO::TypeDesc::UINT8, int(camera.icc.size())),
                 camera.icc.data());
  WriteWithOiio(path, spec);
}

TEST_F(MetadataTest, LoadImageKeepsWhatStillHoldsAndFixesOrientation) {
  const CameraFile camera;
  WriteCameraJpeg(Path("camera.jpg"), camera, 3);
  const LoadImageResult loaded = LoadImage(Path("camera.jpg"));
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  const ImageAttribute* icc = FindAttribute(loaded.attributes, "ICCProfile");
  ASSERT_NE(icc, nullptr);
  EXPECT_EQ(icc->value, camera.icc);
  EXPECT_EQ(icc->type, "uint8[" + std::to_string(camera.icc.size()) + "]");
  EXPECT_EQ(StringOf(loaded.attributes, "Make"), "TestCam");
  EXPECT_EQ(StringOf(loaded.attributes, "Exif:DateTimeOriginal"), "2024:05:06 07:08:09");
  EXPECT_EQ(StringOf(loaded.attributes, "IPTC:City"), "Lyon");
  const ImageAttribute* focal = FindAttribute(loaded.attributes, "Exif:FocalLength");
  ASSERT_NE(focal, nullptr);
  ASSERT_EQ(focal->type, "float");
  float focal_mm = 0.0f;
  std::memcpy(&focal_mm, focal->value.data(), sizeof(focal_mm));
  EXPECT_NEAR(focal_mm, 35.0f, kRationalTolerance);
  // The pixels were turned upright: the tag says so now.
  const ImageAttribute* orientation = FindAttribute(loaded.attributes, "Orientation");
  ASSERT_NE(orientation, nullptr);
  ASSERT_EQ(orientation->type, "uint16");
  std::uint16_t value = 0;
  std::memcpy(&value, orientation->value.data(), sizeof(value));
  EXPECT_EQ(value, 1);
  // In file order, without what describes the file rather than the picture.
  for (const ImageAttribute& a : loaded.attributes) {
    SCOPED_TRACE(a.name);
    EXPECT_NE(a.name.rfind("oiio:", 0), 0u);
    EXPECT_NE(a.name.rfind("jpeg:", 0), 0u);
    EXPECT_NE(a.name.rfind("ICCProfile:", 0), 0u);
    EXPECT_NE(a.name.rfind("thumbnail", 0), 0u);
    EXPECT_NE(a.name, "Exif:PixelXDimension");
    EXPECT_NE(a.name, "Exif:PixelYDimension");
    EXPECT_NE(a.name, "XResolution");
    EXPECT_NE(a.name, "ResolutionUnit");
  }
  // Without apply_orientation the pixels stay in file order, and so does the tag.
  LoadImageOptions as_stored;
  as_stored.apply_orientation = false;
  const LoadImageResult stored = LoadImage(Path("camera.jpg"), as_stored);
  ASSERT_TRUE(stored.ok());
  const ImageAttribute* stored_orientation = FindAttribute(stored.attributes, "Orientation");
  ASSERT_NE(stored_orientation, nullptr);
  std::memcpy(&value, stored_orientation->value.data(), sizeof(value));
  EXPECT_EQ(value, 3);
}

TEST_F(MetadataTest, IccExifGpsIptcAndXmpReachJpegPngAndTiff) {
  const CameraFile camera;
  WriteCameraJpeg(Path("camera.jpg"), camera, 3);
  const LoadImageResult loaded = LoadImage(Path("camera.jpg"));
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  SaveImageOptions save;
  save.attributes = loaded.attributes;
  save.metadata = {{"Software", "convexstitch"}};
  for (const std::string name : {"out.jpg", "out.png", "out.tif"}) {
    SCOPED_TRACE(name);
    const SaveImageResult saved = SaveImage(Path(name), loaded.image, save);
    ASSERT_TRUE(saved.ok()) << saved.message;
    const OIIO::ImageSpec spec = ReadSpec(Path(name));
    EXPECT_EQ(IccOf(spec), camera.icc);
    EXPECT_EQ(spec.get_string_attribute("Make"), "TestCam");
    EXPECT_EQ(spec.get_string_attribute("Model"), "X-1");
    EXPECT_EQ(spec.get_string_attribute("Exif:DateTimeOriginal"), "2024:05:06 07:08:09");
    EXPECT_NEAR(spec.get_float_attribute("Exif:FocalLength"), 35.0f, kRationalTolerance);
    EXPECT_NEAR(spec.get_float_attribute("ExposureTime"), 0.004f, kRationalTolerance);
    EXPECT_EQ(spec.get_int_attribute("Exif:Flash", -1), 16);
    EXPECT_EQ(spec.get_string_attribute("IPTC:City"), "Lyon");
    // The text metadata win on equal names.
    EXPECT_EQ(spec.get_string_attribute("Software"), "convexstitch");
    EXPECT_EQ(spec.get_int_attribute("Orientation", 1), 1);
    EXPECT_EQ(spec.find_attribute("Exif:PixelXDimension"), nullptr);
    EXPECT_EQ(spec.find_attribute("Exif:PixelYDimension"), nullptr);
    if (name != "out.tif") {
      // OpenImageIO 2.4's TIFF writer has no GPS directory.
      EXPECT_EQ(spec.get_string_attribute("GPS:LatitudeRef"), "N");
      const OIIO::ParamValue* latitude = spec.find_attribute("GPS:Latitude");
      ASSERT_NE(latitude, nullptr);
      ASSERT_EQ(latitude->type().size(), sizeof(camera.latitude));
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(static_cast<const float*>(latitude->data())[k], camera.latitude[k],
                    kRationalTolerance);
      }
    }
  }
  // The same attributes give the same bytes.
  for (const std::string name : {"out.jpg", "out.png", "out.tif"}) {
    const std::string first = ReadBytes(Path(name));
    ASSERT_TRUE(SaveImage(Path(name), loaded.image, save).ok());
    EXPECT_EQ(ReadBytes(Path(name)), first) << name;
  }
}

// OpenImageIO 2.4 decodes an XMP packet into attributes (the IPTC Core fields as IPTC:*) and
// re-encodes few of them as XMP (photoshop:Urgency, crs:*, GPano:*, tiff:*), in a form its own
// reader skips (self-closing rdf:Description). What reaches an output is the decoded fields:
// IPTC:* as IPTC in JPEG and TIFF, string fields as PNG text chunks.
TEST_F(MetadataTest, XmpPacketFieldsOfAPngReachTheOutputs) {
  // An XMP packet as photo software embeds it in PNG (OpenImageIO decodes it on reading).
  OIIO::ImageSpec spec(32, 24, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("XML:com.adobe.xmp",
                 "<?xpacket begin=\"\" id=\"W5M0MpCehiHzreSzNTczkc9d\"?>"
                 "<x:xmpmeta xmlns:x=\"adobe:ns:meta/\"><rdf:RDF "
                 "xmlns:rdf=\"http://www.w3.org/1999/02/22-rdf-syntax-ns#\">"
                 "<rdf:Description rdf:about=\"\" "
                 "xmlns:photoshop=\"http://ns.adobe.com/photoshop/1.0/\" "
                 "xmlns:xmpMM=\"http://ns.adobe.com/xap/1.0/mm/\" "
                 "photoshop:City=\"Grenoble\" photoshop:Headline=\"Alps at dawn\" "
                 "xmpMM:InstanceID=\"xmp.iid:input-1\"></rdf:Description>"
                 "</rdf:RDF></x:xmpmeta><?xpacket end=\"w\"?>");
  WriteWithOiio(Path("xmp.png"), spec);
  const LoadImageResult loaded = LoadImage(Path("xmp.png"));
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  EXPECT_EQ(StringOf(loaded.attributes, "IPTC:City"), "Grenoble");
  EXPECT_EQ(StringOf(loaded.attributes, "IPTC:Headline"), "Alps at dawn");
  // The input document's identity is not the output's.
  EXPECT_EQ(FindAttribute(loaded.attributes, "IPTC:InstanceID"), nullptr);
  SaveImageOptions save;
  save.attributes = loaded.attributes;
  for (const std::string name : {"out.jpg", "out.png", "out.tif"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(SaveImage(Path(name), loaded.image, save).ok());
    const OIIO::ImageSpec out = ReadSpec(Path(name));
    EXPECT_EQ(out.get_string_attribute("IPTC:City"), "Grenoble");
    EXPECT_EQ(out.get_string_attribute("IPTC:Headline"), "Alps at dawn");
  }
}

TEST_F(MetadataTest, FileStructureAndThumbnailsAreNotCarried) {
  // A tiled, compressed TIFF with a resolution ...
  OIIO::ImageSpec tiff(64, 64, 3, OIIO::TypeDesc::UINT8);
  tiff.tile_width = tiff.tile_height = 16;
  tiff.attribute("Compression", "lzw");
  tiff.attribute("XResolution", 300.0f);
  tiff.attribute("YResolution", 300.0f);
  tiff.attribute("ResolutionUnit", "in");
  tiff.attribute("Make", "Scanner");
  WriteWithOiio(Path("tiled.tif"), tiff);
  // ... and a Targa file with a thumbnail (OpenImageIO's reader announces it as thumbnail_*
  // attributes; its writer writes one from them).
  OIIO::ImageSpec tga(32, 32, 3, OIIO::TypeDesc::UINT8);
  const std::vector<unsigned char> thumb(8 * 8 * 3, 200);
  tga.attribute("thumbnail_width", 8);
  tga.attribute("thumbnail_height", 8);
  tga.attribute("thumbnail_nchannels", 3);
  tga.attribute("thumbnail_image", OIIO::TypeDesc(OIIO::TypeDesc::UINT8, int(thumb.size())),
                thumb.data());
  WriteWithOiio(Path("thumb.tga"), tga);
  ASSERT_NE(ReadSpec(Path("thumb.tga")).find_attribute("thumbnail_width"), nullptr)
      << "the input must have a thumbnail for this test to mean anything";
  for (const std::string name : {"tiled.tif", "thumb.tga"}) {
    SCOPED_TRACE(name);
    const LoadImageResult loaded = LoadImage(Path(name));
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    for (const ImageAttribute& a : loaded.attributes) {
      SCOPED_TRACE(a.name);
      EXPECT_NE(a.name.rfind("tiff:", 0), 0u);
      EXPECT_NE(a.name.rfind("targa:", 0), 0u);
      EXPECT_NE(a.name.rfind("oiio:", 0), 0u);
      EXPECT_NE(a.name.rfind("thumbnail", 0), 0u);
      EXPECT_NE(a.name, "compression");
      EXPECT_NE(a.name, "planarconfig");
      EXPECT_NE(a.name, "XResolution");
      EXPECT_NE(a.name, "ResolutionUnit");
    }
    SaveImageOptions save;
    save.attributes = loaded.attributes;
    ASSERT_TRUE(SaveImage(Path("copy_" + name), loaded.image, save).ok());
    const OIIO::ImageSpec copy = ReadSpec(Path("copy_" + name));
    EXPECT_EQ(copy.find_attribute("thumbnail_width"), nullptr);
    EXPECT_EQ(copy.tile_width, 0);
  }
  EXPECT_EQ(StringOf(LoadImage(Path("tiled.tif")).attributes, "Make"), "Scanner");
}

TEST_F(MetadataTest, InvalidAttributesAreInvalidOptions) {
  const Image image = test::QuantizedImage(8, 8, 3, 255, PixelFormat::kUInt8, 1);
  const std::vector<ImageAttribute> bad = {
      {"", "string", {'x'}},
      {"tiff:RowsPerStrip", "int", std::vector<unsigned char>(4, 0)},
      {"oiio:UnassociatedAlpha", "int", std::vector<unsigned char>(4, 0)},
      {"Compression", "string", {'n', 'o', 'n', 'e'}},
      {"Exif:FocalLength", "floot", std::vector<unsigned char>(4, 0)},
      {"Exif:FocalLength", "float", std::vector<unsigned char>(3, 0)},
      {"ICCProfile", "uint8[10]", std::vector<unsigned char>(9, 0)}};
  for (const ImageAttribute& attribute : bad) {
    SCOPED_TRACE(attribute.name + " " + attribute.type);
    SaveImageOptions save;
    save.attributes = {attribute};
    std::string why;
    EXPECT_FALSE(save.Validate(&why));
    EXPECT_FALSE(why.empty());
    const SaveImageResult saved = SaveImage(Path("bad.png"), image, save);
    EXPECT_EQ(saved.status, Status::kInvalidOptions);
    ImageWriterOptions writer;
    writer.attributes = {attribute};
    EXPECT_FALSE(writer.Validate(&why));
  }
  EXPECT_TRUE(DirEntries().empty());
  // Rationals and arrays round-trip through the type text.
  SaveImageOptions good;
  std::vector<unsigned char> rational(8);
  const std::int32_t ratio[2] = {1, 250};
  std::memcpy(rational.data(), ratio, sizeof(ratio));
  good.attributes = {{"Exif:ExposureTime", "rational", rational}, StringAttribute("Make", "M")};
  std::string why;
  EXPECT_TRUE(good.Validate(&why)) << why;
}

TEST_F(MetadataTest, ExrKeepsWhatItCanAndPrintsNothing) {
  const CameraFile camera;
  WriteCameraJpeg(Path("camera.jpg"), camera, 1);
  const LoadImageResult loaded = LoadImage(Path("camera.jpg"));
  ASSERT_TRUE(loaded.ok());
  ASSERT_NE(FindAttribute(loaded.attributes, "ICCProfile"), nullptr);
  SaveImageOptions save;
  save.attributes = loaded.attributes;
  // OpenImageIO reports attributes its EXR writer cannot store on stderr: none may reach it.
  std::fflush(stderr);
  const int saved_stderr = ::dup(STDERR_FILENO);
  const int capture = ::open(Path("stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(capture, 0);
  ::dup2(capture, STDERR_FILENO);
  const SaveImageResult saved = SaveImage(Path("out.exr"), loaded.image, save);
  std::fflush(stderr);
  ::dup2(saved_stderr, STDERR_FILENO);
  ::close(capture);
  ::close(saved_stderr);
  ASSERT_TRUE(saved.ok()) << saved.message;
  EXPECT_EQ(ReadBytes(Path("stderr.txt")), "");
  const OIIO::ImageSpec spec = ReadSpec(Path("out.exr"));
  EXPECT_EQ(spec.get_string_attribute("Make"), "TestCam");
  EXPECT_EQ(spec.get_string_attribute("Exif:DateTimeOriginal"), "2024:05:06 07:08:09");
  EXPECT_NE(spec.find_attribute("GPS:Latitude"), nullptr);
}

TEST_F(MetadataTest, PyramidTiffsKeepTheProfileAndTiffTagsButNoExif) {
  const CameraFile camera;
  WriteCameraJpeg(Path("camera.jpg"), camera, 1);
  const LoadImageResult loaded = LoadImage(Path("camera.jpg"));
  ASSERT_TRUE(loaded.ok());
  ImageWriterOptions options;
  options.tiled = true;
  options.tile_px = 16;
  options.pyramid = true;
  options.attributes = loaded.attributes;
  ImageWriter::OpenResult opened =
      ImageWriter::Open(Path("pyramid.tif"), loaded.image.width_px, loaded.image.height_px, 3,
                        PixelFormat::kUInt8, options);
  ASSERT_TRUE(opened.ok()) << opened.message;
  std::string message;
  ASSERT_EQ(opened.writer->WriteRows(0, loaded.image, &message), Status::kOk) << message;
  ASSERT_EQ(opened.writer->Finish(&message), Status::kOk) << message;
  const OIIO::ImageSpec spec = ReadSpec(Path("pyramid.tif"));
  EXPECT_EQ(IccOf(spec), camera.icc);
  EXPECT_EQ(spec.get_string_attribute("Make"), "TestCam");
  EXPECT_EQ(spec.get_string_attribute("IPTC:City"), "Lyon");
  // OpenImageIO 2.4 cannot write an EXIF directory into a multi-directory TIFF.
  EXPECT_EQ(spec.find_attribute("Exif:DateTimeOriginal"), nullptr);
}

TEST(IccProfileTest, DescribesV2AndV4Profiles) {
  const IccProfileInfo v2 = DescribeIccProfile(test::MakeIccProfile("RGB ", "sRGB test v2"));
  EXPECT_TRUE(v2.valid);
  EXPECT_EQ(v2.colour_space, "RGB");
  EXPECT_EQ(v2.description, "sRGB test v2");
  const IccProfileInfo v4 =
      DescribeIccProfile(test::MakeIccProfile("GRAY", "Grey test v4", /*v4=*/true));
  EXPECT_TRUE(v4.valid);
  EXPECT_EQ(v4.colour_space, "GRAY");
  EXPECT_EQ(v4.description, "Grey test v4");
  // Long descriptions are cut to the bound.
  const IccProfileInfo long_text =
      DescribeIccProfile(test::MakeIccProfile("RGB ", std::string(1000, 'x')));
  EXPECT_EQ(long_text.description.size(), kMaxIccDescriptionChars);
}

TEST(IccProfileTest, TruncatedAndHostileProfilesAreSafe) {
  const std::vector<unsigned char> good = test::MakeIccProfile("RGB ", "Test profile");
  // Every truncation: never a read out of bounds (run under ASan in CI builds), never valid
  // with a declared size beyond the data.
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<unsigned char> cut(good.begin(), good.begin() + static_cast<long>(n));
    EXPECT_FALSE(DescribeIccProfile(cut).valid) << n;
  }
  // Tag offsets and counts pointing anywhere.
  for (const std::uint32_t bad : {0u, 1u, 140u, 0x7fffffffu, 0xffffffffu}) {
    for (const std::size_t field : {std::size_t{128}, std::size_t{136}, std::size_t{140}}) {
      std::vector<unsigned char> hostile = good;
      test::PutU32(&hostile, field, bad);
      const IccProfileInfo info = DescribeIccProfile(hostile);
      EXPECT_TRUE(info.valid);
      EXPECT_LE(info.description.size(), kMaxIccDescriptionChars);
    }
    std::vector<unsigned char> count = good;
    test::PutU32(&count, 144 + 8, bad);  // The ASCII count of the 'desc' tag.
    EXPECT_LE(DescribeIccProfile(count).description.size(), std::string("Test profile").size());
  }
  std::vector<unsigned char> no_signature = good;
  no_signature[36] = 'x';
  EXPECT_FALSE(DescribeIccProfile(no_signature).valid);
}

// ---------------------------------------------------------------------------------------------
// Lenient loading.

TEST_F(MetadataTest, CmykJpegLoadsAsRgbWithoutItsCmykProfile) {
  const Image rgb = test::QuantizedImage(24, 16, 3, 4, PixelFormat::kUInt8, 3);
  ASSERT_TRUE(test::WriteCmykJpeg(Path("cmyk.jpg"), rgb, test::MakeIccProfile("CMYK", "Press")));
  // What OpenImageIO 2.4 does by itself: 3 channels.
  EXPECT_EQ(ReadSpec(Path("cmyk.jpg")).nchannels, 3);
  const LoadImageResult loaded = LoadImage(Path("cmyk.jpg"));
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  ASSERT_EQ(loaded.image.channels, 3);
  for (std::size_t i = 0; i < rgb.pixels.size(); ++i) {
    EXPECT_NEAR(loaded.image.pixels[i] * 255.0f, rgb.pixels[i] * 255.0f, kJpegCodeTolerance) << i;
  }
  EXPECT_EQ(FindAttribute(loaded.attributes, "ICCProfile"), nullptr);
  ASSERT_EQ(loaded.warnings.size(), 2u) << ::testing::PrintToString(loaded.warnings);
  EXPECT_NE(loaded.warnings[0].find("CMYK JPEG"), std::string::npos) << loaded.warnings[0];
  EXPECT_NE(loaded.warnings[1].find("for CMYK data"), std::string::npos) << loaded.warnings[1];
}

TEST_F(MetadataTest, PaletteAndGreyPngsLoad) {
  const Image grey = test::QuantizedImage(20, 10, 1, 255, PixelFormat::kUInt8, 4);
  ASSERT_TRUE(test::WritePalettePng(Path("palette.png"), grey));
  const LoadImageResult palette = LoadImage(Path("palette.png"));
  ASSERT_TRUE(palette.ok()) << palette.message;
  ASSERT_EQ(palette.image.channels, 3);  // Expanded to RGB by OpenImageIO.
  for (int y = 0; y < grey.height_px; ++y) {
    for (int x = 0; x < grey.width_px; ++x) {
      unsigned char colour[3];
      test::PaletteColour(test::Code8(grey.at(x, y, 0)), colour);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(test::Code8(palette.image.at(x, y, k)), colour[k]) << x << "," << y;
      }
    }
  }
  for (const PixelFormat format : {PixelFormat::kUInt8, PixelFormat::kUInt16}) {
    for (const int channels : {1, 2}) {
      SCOPED_TRACE(std::string(PixelFormatToString(format)) + " x" + std::to_string(channels));
      Image image = test::QuantizedImage(20, 10, channels, 255, format, 5);
      // Opaque: OpenImageIO premultiplies PNG alpha on reading.
      for (std::size_t i = 1; channels == 2 && i < image.pixels.size(); i += 2) {
        image.pixels[i] = 1.0f;
      }
      ASSERT_TRUE(SaveImage(Path("grey.png"), image).ok());
      const LoadImageResult loaded = LoadImage(Path("grey.png"));
      ASSERT_TRUE(loaded.ok()) << loaded.message;
      EXPECT_EQ(loaded.image.channels, channels);
      EXPECT_EQ(loaded.image.source_format, format);
      ASSERT_EQ(loaded.image.pixels.size(), image.pixels.size());
      for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        EXPECT_NEAR(loaded.image.pixels[i], image.pixels[i], kCodeRoundingTolerance) << i;
      }
    }
  }
}

TEST_F(MetadataTest, MissingOrZeroResolutionLoads) {
  const Image image = test::QuantizedImage(16, 12, 3, 255, PixelFormat::kUInt8, 6);
  ASSERT_TRUE(test::WritePalettePng(Path("no_phys.png"), image));
  ASSERT_TRUE(test::WritePalettePng(Path("zero_phys.png"), image, /*phys_zero=*/true));
  ASSERT_TRUE(test::WriteJpegWithZeroDensity(Path("zero_density.jpg"), image));
  OIIO::ImageSpec exif_zero(16, 12, 3, OIIO::TypeDesc::UINT8);
  exif_zero.attribute("XResolution", 0.0f);
  exif_zero.attribute("YResolution", 0.0f);
  exif_zero.attribute("ResolutionUnit", "in");
  WriteWithOiio(Path("exif_zero.jpg"), exif_zero);
  for (const std::string name :
       {"no_phys.png", "zero_phys.png", "zero_density.jpg", "exif_zero.jpg"}) {
    SCOPED_TRACE(name);
    const LoadImageResult loaded = LoadImage(Path(name));
    ASSERT_TRUE(loaded.ok()) << loaded.message;
    EXPECT_EQ(loaded.image.width_px, 16);
    EXPECT_TRUE(loaded.warnings.empty()) << ::testing::PrintToString(loaded.warnings);
    // And it can be written again with its attributes.
    SaveImageOptions save;
    save.attributes = loaded.attributes;
    EXPECT_TRUE(SaveImage(Path("copy.jpg"), loaded.image, save).ok());
  }
}

}  // namespace
}  // namespace convexstitch
