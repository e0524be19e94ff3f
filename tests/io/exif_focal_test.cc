// The focal length in pixels from EXIF tags (io/exif_focal.h): each rule against values
// computed by hand, implausible tags ignored with their reason, and the tags read back from
// JPEG files written with them.
#include "convexstitch/io/exif_focal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/io/image_io.h"
#include "support/temp_dir_test.h"

namespace convexstitch {
namespace {

// The rules are closed formulas: only rounding.
constexpr double kExactRelative = 1e-12;
// EXIF stores FocalLength and FocalPlaneXResolution as rationals, which OpenImageIO's encoder
// rounds to a fraction.
constexpr double kRationalRelative = 1e-5;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

ExifFocalTags Equivalent35mm(double f35, double focal_mm = kNaN) {
  ExifFocalTags tags;
  tags.focal_length_35mm = f35;
  tags.focal_length_mm = focal_mm;
  return tags;
}

ExifFocalTags FocalPlane(double focal_mm, double resolution, int unit) {
  ExifFocalTags tags;
  tags.focal_length_mm = focal_mm;
  tags.focal_plane_x_resolution = resolution;
  tags.focal_plane_resolution_unit = unit;
  return tags;
}

TEST(ExifFocal, Equivalent35mmUsesTheDiagonalInEitherOrientation) {
  // 3:2: 50 mm equivalent = 50 / 36 of the long side.
  const ExifFocal landscape = FocalFromExif(Equivalent35mm(50.0, 33.3), ImageSize{6000, 4000});
  ASSERT_TRUE(landscape.found()) << landscape.note;
  EXPECT_NEAR(landscape.focal_px, 50.0 * 6000.0 / 36.0, kExactRelative * landscape.focal_px);
  EXPECT_NEAR(landscape.equivalent_35mm, 50.0, 1e-9);
  EXPECT_TRUE(Contains(landscape.note, "35 mm equivalent 50 mm")) << landscape.note;
  EXPECT_TRUE(Contains(landscape.note, "crop factor 1.502")) << landscape.note;
  const ExifFocal portrait = FocalFromExif(Equivalent35mm(50.0), ImageSize{4000, 6000});
  EXPECT_NEAR(portrait.focal_px, landscape.focal_px, kExactRelative * landscape.focal_px);
  // 4:3 (a Four Thirds sensor, 17.3 x 13 mm, crop factor 2 by the diagonal): 12 mm at 2x is
  // 24 mm equivalent, and the pixel pitch is 17.3 mm / 4000 px.
  const ExifFocal four_thirds = FocalFromExif(Equivalent35mm(24.0, 12.0), ImageSize{4000, 3000});
  EXPECT_NEAR(four_thirds.focal_px, 24.0 * 5000.0 / kFullFrameDiagonalMm,
              kExactRelative * four_thirds.focal_px);
  EXPECT_NEAR(four_thirds.focal_px, 12.0 * 4000.0 / 17.3, 0.01 * four_thirds.focal_px);
}

TEST(ExifFocal, FocalPlaneResolutionInEveryUnit) {
  // 35 mm at 4.2 um pixels (238.1 px/mm): 8333.3 px, whatever the unit says it in.
  const double px_per_mm = 1000.0 / 4.2;
  const double expected = 35.0 * px_per_mm;
  struct Case {
    int unit;
    double mm_per_unit;
  };
  for (const Case& c : {Case{0, 25.4}, Case{2, 25.4}, Case{3, 10.0}, Case{4, 1.0}, Case{5, 1e-3}}) {
    SCOPED_TRACE("unit " + std::to_string(c.unit));
    const ExifFocal focal =
        FocalFromExif(FocalPlane(35.0, px_per_mm * c.mm_per_unit, c.unit), ImageSize{6000, 4000});
    ASSERT_TRUE(focal.found()) << focal.note;
    EXPECT_NEAR(focal.focal_px, expected, kExactRelative * expected);
    EXPECT_TRUE(Contains(focal.note, "focal plane")) << focal.note;
  }
  // A copy resized to a quarter that kept the camera's tags: a quarter of the focal, in either
  // orientation of the copy.
  ExifFocalTags resized = FocalPlane(35.0, px_per_mm, 4);
  resized.pixel_x_dimension = 6000;
  resized.pixel_y_dimension = 4000;
  for (const ImageSize size : {ImageSize{1500, 1000}, ImageSize{1000, 1500}}) {
    const ExifFocal focal = FocalFromExif(resized, size);
    ASSERT_TRUE(focal.found()) << focal.note;
    EXPECT_NEAR(focal.focal_px, expected / 4.0, kExactRelative * expected);
    EXPECT_TRUE(Contains(focal.note, "scaled from 6000 px")) << focal.note;
  }
}

TEST(ExifFocal, TheEquivalentComesFirstAndImplausibleTagsFallThrough) {
  ExifFocalTags both = FocalPlane(35.0, 238.0, 4);
  both.focal_length_35mm = 52.0;
  const ImageSize size{6000, 4000};
  const ExifFocal first = FocalFromExif(both, size);
  EXPECT_NEAR(first.focal_px, 52.0 * 6000.0 / 36.0, kExactRelative * first.focal_px);
  both.focal_length_35mm = 4.0;  // Below 5 mm: the focal plane rule then applies.
  const ExifFocal second = FocalFromExif(both, size);
  ASSERT_TRUE(second.found()) << second.note;
  EXPECT_NEAR(second.focal_px, 35.0 * 238.0, kExactRelative * second.focal_px);
  EXPECT_TRUE(Contains(second.note, "FocalLengthIn35mmFilm 4 mm ignored")) << second.note;
}

TEST(ExifFocal, ImplausibleOrIncompleteTagsAreIgnoredWithTheReason) {
  const ImageSize size{6000, 4000};
  struct Case {
    const char* name;
    ExifFocalTags tags;
    ImageSize size;
    const char* reason;
  };
  const Case cases[] = {
      {"zero equivalent (EXIF: unknown)", Equivalent35mm(0.0), size,
       "FocalLengthIn35mmFilm 0 mm is unusable"},
      {"negative equivalent", Equivalent35mm(-50.0), size, "is unusable"},
      {"infinite equivalent", Equivalent35mm(std::numeric_limits<double>::infinity()), size,
       "is unusable"},
      {"equivalent below 5 mm", Equivalent35mm(4.0), size, "outside [5, 5000] mm"},
      {"equivalent above 5000 mm", Equivalent35mm(6000.0), size, "outside [5, 5000] mm"},
      // 1000 mm on a 1:10 strip: 0.25 deg across it.
      {"field of view below 1 deg", Equivalent35mm(1000.0), ImageSize{100, 1000},
       "field of view of 0.2"},
      {"focal length alone", Equivalent35mm(kNaN, 35.0), size, "the sensor size is unknown"},
      {"negative focal length", FocalPlane(-35.0, 238.0, 4), size, "FocalLength -35 mm"},
      {"NaN focal length", FocalPlane(kNaN, 238.0, 4), size, "without a usable FocalLength"},
      {"zero resolution", FocalPlane(35.0, 0.0, 4), size, "FocalPlaneXResolution 0 is unusable"},
      {"unit without a length", FocalPlane(35.0, 238.0, 1), size,
       "FocalPlaneResolutionUnit 1 is not a length"},
      {"unknown unit", FocalPlane(35.0, 238.0, 7), size, "FocalPlaneResolutionUnit 7"},
      // 1 px per mm: a 35 mm lens would be 35 px for a 6000 px wide image.
      {"resolution implying 4 mm", FocalPlane(35.0, 1.0, 4), size, "ignored: a 35 mm equivalent"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const ExifFocal focal = FocalFromExif(c.tags, c.size);
    EXPECT_FALSE(focal.found());
    EXPECT_EQ(focal.focal_px, 0.0);
    EXPECT_TRUE(Contains(focal.note, "no EXIF focal: ")) << focal.note;
    EXPECT_TRUE(Contains(focal.note, c.reason)) << focal.note;
  }
  const ExifFocal none = FocalFromExif(ExifFocalTags{}, size);
  EXPECT_FALSE(none.found());
  EXPECT_EQ(none.note, "");
  EXPECT_THROW(FocalFromExif(Equivalent35mm(50.0), ImageSize{0, 10}), PreconditionError);
}

template <typename T>
ImageAttribute Typed(const std::string& name, const std::string& type, std::vector<T> values) {
  ImageAttribute a{name, type, {}};
  a.value.resize(values.size() * sizeof(T));
  std::memcpy(a.value.data(), values.data(), a.value.size());
  return a;
}

TEST(ExifFocal, TagsOfAttributesOfAnyNumericType) {
  const std::vector<ImageAttribute> attributes = {
      Typed<std::int32_t>("Exif:FocalLength", "rational", {71, 2}),
      Typed<std::uint16_t>("Exif:FocalLengthIn35mmFilm", "uint16", {53}),
      Typed<float>("Exif:FocalPlaneXResolution", "float", {1234.5f}),
      Typed<std::int32_t>("Exif:FocalPlaneResolutionUnit", "int", {3}),
      StringAttribute("Exif:PixelXDimension", "6000"),  // A string: not a number.
      Typed<std::uint32_t>("Exif:PixelYDimension", "uint", {4000})};
  const ExifFocalTags tags = ExifFocalTagsOf(attributes);
  EXPECT_EQ(tags.focal_length_mm, 35.5);
  EXPECT_EQ(tags.focal_length_35mm, 53.0);
  EXPECT_EQ(tags.focal_plane_x_resolution, 1234.5);
  EXPECT_EQ(tags.focal_plane_resolution_unit, 3);
  EXPECT_EQ(tags.pixel_x_dimension, 0);
  EXPECT_EQ(tags.pixel_y_dimension, 4000);
  const ExifFocalTags none = ExifFocalTagsOf({});
  EXPECT_TRUE(std::isnan(none.focal_length_mm));
  EXPECT_TRUE(std::isnan(none.focal_length_35mm));
  EXPECT_TRUE(std::isnan(none.focal_plane_x_resolution));
  EXPECT_EQ(none.focal_plane_resolution_unit, 0);
  // A zero denominator is read as a non-finite number, which the rules ignore.
  const ExifFocalTags bad =
      ExifFocalTagsOf({Typed<std::int32_t>("Exif:FocalLength", "rational", {35, 0})});
  EXPECT_FALSE(std::isfinite(bad.focal_length_mm));
}

class ExifFocalFileTest : public test::TempDirTest {};

// JPEGs written with the tags (OpenImageIO's EXIF encoder), read back by LoadImage.
TEST_F(ExifFocalFileTest, LoadImageReadsTheFocalOfJpegFiles) {
  const Image image = Image::Zeros(300, 200, 3);
  const std::string equivalent = (dir_ / "equivalent.jpg").string();
  SaveImageOptions with_35mm;
  with_35mm.attributes = {Typed<float>("Exif:FocalLength", "float", {24.0f}),
                          Typed<std::uint16_t>("Exif:FocalLengthIn35mmFilm", "uint16", {36})};
  ASSERT_TRUE(SaveImage(equivalent, image, with_35mm).ok());
  const LoadImageResult a = LoadImage(equivalent);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_TRUE(a.exif_focal.found()) << a.exif_focal.note;
  EXPECT_NEAR(a.exif_focal.focal_px, 36.0 * 300.0 / 36.0, kExactRelative * 300.0);

  const std::string plane = (dir_ / "plane.jpg").string();
  SaveImageOptions with_plane;
  with_plane.attributes = {Typed<float>("Exif:FocalLength", "float", {5.0f}),
                           Typed<float>("Exif:FocalPlaneXResolution", "float", {60.0f}),
                           Typed<std::uint16_t>("Exif:FocalPlaneResolutionUnit", "uint16", {4})};
  ASSERT_TRUE(SaveImage(plane, image, with_plane).ok());
  const LoadImageResult b = LoadImage(plane);
  ASSERT_TRUE(b.ok()) << b.message;
  ASSERT_TRUE(b.exif_focal.found()) << b.exif_focal.note;
  EXPECT_NEAR(b.exif_focal.focal_px, 300.0, kRationalRelative * 300.0);

  const std::string bare = (dir_ / "bare.jpg").string();
  ASSERT_TRUE(SaveImage(bare, image).ok());
  const LoadImageResult c = LoadImage(bare);
  ASSERT_TRUE(c.ok()) << c.message;
  EXPECT_FALSE(c.exif_focal.found());
  EXPECT_EQ(c.exif_focal.note, "");
}

}  // namespace
}  // namespace convexstitch
