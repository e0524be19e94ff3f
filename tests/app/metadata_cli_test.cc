// End-to-end: the metadata and colour profile of a panorama's reference image reach its
// output files, different profiles are reported, and messy inputs (CMYK JPEGs, palette and
// grey PNGs) stitch. Runs the real binary on synthetic views (support/synthetic_panorama.h);
// outputs are read back with OpenImageIO.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/cli_runner.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_attribute.h"
#include "convexstitch/io/image_io.h"
#include "support/metadata_files.h"
#include "support/synthetic_panorama.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// As in stitch_cli_test.cc: views that neighbours match with a clear margin.
constexpr int kViewWidth = 480;
constexpr int kViewHeight = 360;
constexpr double kViewOverlap = 0.6;
constexpr double kPairOverlap = 0.65;
// EXIF rationals: OpenImageIO's encoder rounds floats to a fraction.
constexpr float kRationalTolerance = 1e-5f;

using RunResult = test::CliRun;
using test::Contains;

std::string ReadFile(const fs::path& path) { return test::ReadFileBytes(path); }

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

template <typename T>
ImageAttribute Typed(std::string name, std::string type, const std::vector<T>& values) {
  ImageAttribute a{std::move(name), std::move(type), {}};
  a.value.resize(values.size() * sizeof(T));
  std::memcpy(a.value.data(), values.data(), a.value.size());
  return a;
}

ImageAttribute IccAttribute(const std::vector<unsigned char>& icc) {
  return {kIccProfileAttribute, "uint8[" + std::to_string(icc.size()) + "]", icc};
}

// The view turned by 180 degrees: stored so, with EXIF orientation 3, it shows upright.
Image Rotated180(const Image& view) {
  Image out = Image::Zeros(view.width_px, view.height_px, view.channels, view.source_format);
  for (int y = 0; y < view.height_px; ++y)
    for (int x = 0; x < view.width_px; ++x)
      for (int c = 0; c < view.channels; ++c) {
        out.at(x, y, c) = view.at(view.width_px - 1 - x, view.height_px - 1 - y, c);
      }
  return out;
}

// A camera's metadata for view i: distinct per view, so the output shows whose it carries.
std::vector<ImageAttribute> CameraAttributes(int i, const std::vector<unsigned char>& icc) {
  std::vector<ImageAttribute> a = {
      StringAttribute("Make", "Cam" + std::to_string(i)),
      StringAttribute("Model", "Model " + std::to_string(i)),
      Typed<std::uint16_t>("Orientation", "uint16", {3}),
      StringAttribute("Exif:DateTimeOriginal", "2024:01:0" + std::to_string(i + 1) + " 10:00:00"),
      Typed<float>("Exif:FocalLength", "float", {20.0f + static_cast<float>(i)}),
      Typed<std::uint32_t>("Exif:PixelXDimension", "uint", {kViewWidth}),
      Typed<std::uint32_t>("Exif:PixelYDimension", "uint", {kViewHeight}),
      StringAttribute("GPS:LatitudeRef", "N"),
      Typed<float>("GPS:Latitude", "float[3]", {45.0f, 10.0f + static_cast<float>(i), 0.0f}),
      StringAttribute("IPTC:City", "City " + std::to_string(i))};
  if (!icc.empty()) a.push_back(IccAttribute(icc));
  return a;
}

class MetadataCliTest : public test::CliTest {
 protected:
  MetadataCliTest() : CliTest("convexstitch_metadata_cli_test_") {}
  // Stitches in_ into out_/name with a report; returns the report's first panorama.
  nlohmann::json Stitch(const std::string& name, RunResult* run, const std::string& extra = "") {
    const std::string report = (dir_ / "report.json").string();
    *run =
        Run("stitch " + in_.string() + " -o " + Output(name) + " --report " + report + " " + extra);
    EXPECT_EQ(run->exit_code, 0) << run->err;
    const nlohmann::json j = nlohmann::json::parse(ReadFile(report), nullptr, false);
    if (j.is_discarded() || !j.contains("panoramas") || j["panoramas"].empty()) {
      ADD_FAILURE() << "no panorama in the report";
      return nlohmann::json::object();
    }
    return j["panoramas"][0];
  }

  std::string Output(const std::string& name) const { return (out_ / name).string(); }
};

TEST_F(MetadataCliTest, ReferenceImagesMetadataAndProfileReachJpegPngAndTiff) {
  const test::PlanarViews truth =
      test::MakePlanarViews(3, kViewWidth, kViewHeight, kViewOverlap, 5);
  const std::vector<unsigned char> icc = test::MakeIccProfile("RGB ", "Shared test RGB");
  for (int i = 0; i < 3; ++i) {
    SaveImageOptions save;
    save.attributes = CameraAttributes(i, icc);
    const std::string path = (in_ / ("view" + std::to_string(i) + ".jpg")).string();
    ASSERT_TRUE(SaveImage(path, Rotated180(truth.views[static_cast<std::size_t>(i)]), save).ok());
  }
  for (const std::string name : {"pano.jpg", "pano.png", "pano.tif"}) {
    SCOPED_TRACE(name);
    RunResult run;
    const nlohmann::json pano = Stitch(name, &run);
    ASSERT_TRUE(pano.value("rendered", false)) << run.err;
    const int k = pano["reference_image"].get<int>();
    ASSERT_GE(k, 0);
    const OIIO::ImageSpec spec = ReadSpec(Output(name));
    EXPECT_EQ(IccOf(spec), icc);
    EXPECT_EQ(spec.get_string_attribute("Make"), "Cam" + std::to_string(k));
    EXPECT_EQ(spec.get_string_attribute("Model"), "Model " + std::to_string(k));
    EXPECT_EQ(spec.get_string_attribute("Software"), "convexstitch");
    EXPECT_EQ(spec.get_string_attribute("Exif:DateTimeOriginal"),
              "2024:01:0" + std::to_string(k + 1) + " 10:00:00");
    EXPECT_NEAR(spec.get_float_attribute("Exif:FocalLength"), 20.0f + static_cast<float>(k),
                kRationalTolerance);
    EXPECT_EQ(spec.get_string_attribute("IPTC:City"), "City " + std::to_string(k));
    // The panorama is upright, and of its own size.
    EXPECT_EQ(spec.get_int_attribute("Orientation", 1), 1);
    for (const auto& [tag, size] : {std::pair<const char*, int>{"Exif:PixelXDimension", spec.width},
                                    {"Exif:PixelYDimension", spec.height}}) {
      if (spec.find_attribute(tag) != nullptr) {
        EXPECT_EQ(spec.get_int_attribute(tag), size) << tag;
      }
    }
    for (const OIIO::ParamValue& p : spec.extra_attribs) {
      EXPECT_NE(p.name().string().rfind("thumbnail", 0), 0u) << p.name();
    }
    if (name != "pano.tif") {  // OpenImageIO 2.4's TIFF writer has no GPS directory.
      const OIIO::ParamValue* latitude = spec.find_attribute("GPS:Latitude");
      ASSERT_NE(latitude, nullptr);
      EXPECT_NEAR(static_cast<const float*>(latitude->data())[1], 10.0f + static_cast<float>(k),
                  kRationalTolerance);
    }
    // The report names the profile; the images agree on it.
    ASSERT_TRUE(pano["icc_profile"].is_object()) << pano.dump();
    EXPECT_EQ(pano["icc_profile"]["from_image"].get<int>(), k);
    EXPECT_EQ(pano["icc_profile"]["bytes"].get<std::size_t>(), icc.size());
    EXPECT_EQ(pano["icc_profile"]["description"].get<std::string>(), "Shared test RGB");
    EXPECT_FALSE(pano["icc_profiles_differ"].get<bool>());
    EXPECT_FALSE(Contains(run.err, "colour profile")) << run.err;
  }
  // Byte-identical across runs and thread counts.
  RunResult run;
  Stitch("pano.jpg", &run, "--threads 1");
  const std::string first = ReadFile(Output("pano.jpg"));
  Stitch("pano.jpg", &run, "--threads 2");
  EXPECT_EQ(ReadFile(Output("pano.jpg")), first);
}

TEST_F(MetadataCliTest, DifferentProfilesGiveAWarningAndAReportField) {
  const test::PlanarViews truth =
      test::MakePlanarViews(2, kViewWidth, kViewHeight, kPairOverlap, 17);
  const std::vector<std::vector<unsigned char>> profiles = {
      test::MakeIccProfile("RGB ", "Profile A"), test::MakeIccProfile("RGB ", "Profile B", true)};
  for (int i = 0; i < 2; ++i) {
    SaveImageOptions save;
    save.attributes = {IccAttribute(profiles[static_cast<std::size_t>(i)])};
    const std::string path = (in_ / ("view" + std::to_string(i) + ".jpg")).string();
    ASSERT_TRUE(SaveImage(path, truth.views[static_cast<std::size_t>(i)], save).ok());
  }
  RunResult run;
  const nlohmann::json pano = Stitch("pano.png", &run);
  const int k = pano["reference_image"].get<int>();
  ASSERT_TRUE(k == 0 || k == 1);
  EXPECT_TRUE(Contains(run.err, "convexstitch: warning: ")) << run.err;
  EXPECT_TRUE(Contains(run.err, "different colour profiles")) << run.err;
  EXPECT_TRUE(Contains(run.err, "'Profile A'") && Contains(run.err, "'Profile B'")) << run.err;
  EXPECT_TRUE(pano["icc_profiles_differ"].get<bool>());
  ASSERT_TRUE(pano["icc_profile"].is_object()) << pano.dump();
  EXPECT_EQ(pano["icc_profile"]["from_image"].get<int>(), k);
  EXPECT_EQ(pano["icc_profile"]["description"].get<std::string>(),
            k == 0 ? "Profile A" : "Profile B");
  EXPECT_EQ(IccOf(ReadSpec(Output("pano.png"))), profiles[static_cast<std::size_t>(k)]);
  ASSERT_FALSE(pano["warnings"].empty());
  // Without profiles: null, and nothing to warn about.
  for (int i = 0; i < 2; ++i) {
    const std::string path = (in_ / ("view" + std::to_string(i) + ".jpg")).string();
    ASSERT_TRUE(SaveImage(path, truth.views[static_cast<std::size_t>(i)]).ok());
  }
  const nlohmann::json plain = Stitch("plain.png", &run);
  EXPECT_TRUE(plain["icc_profile"].is_null()) << plain.dump();
  EXPECT_FALSE(plain["icc_profiles_differ"].get<bool>());
  EXPECT_FALSE(Contains(run.err, "warning")) << run.err;
}

// The EXIF focal in the report: per input (exif_focal_px and how it was derived, or why not)
// and per panorama image (focal_sources "exif"), for two rotating views whose tags give a
// 35 mm equivalent, and a focal length without a sensor size that is noted and not used.
TEST_F(MetadataCliTest, ReportsTheExifFocal) {
  const test::RotationViews truth =
      test::MakeRotationViews(2, kViewWidth, kViewHeight, 50.0, 25.0, 1.0, 63);
  for (int i = 0; i < 2; ++i) {
    SaveImageOptions save;
    save.attributes = {Typed<float>("Exif:FocalLength", "float", {24.0f}),
                       Typed<std::uint16_t>("Exif:FocalLengthIn35mmFilm", "uint16", {37})};
    const std::string path = (in_ / ("view" + std::to_string(i) + ".jpg")).string();
    ASSERT_TRUE(SaveImage(path, truth.views[static_cast<std::size_t>(i)], save).ok());
  }
  const std::string report = (dir_ / "report.json").string();
  RunResult run =
      Run("stitch " + in_.string() + " -o " + Output("pano.jpg") + " --report " + report);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  nlohmann::json j = nlohmann::json::parse(ReadFile(report), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  const double expected_px = 37.0 * std::hypot(kViewWidth, kViewHeight) / kFullFrameDiagonalMm;
  for (const nlohmann::json& in : j["inputs"]) {
    EXPECT_NEAR(in["exif_focal_px"].get<double>(), expected_px, 1e-6 * expected_px) << in.dump();
    EXPECT_TRUE(Contains(in["exif_focal"].get<std::string>(), "35 mm equivalent 37 mm"))
        << in.dump();
  }
  ASSERT_EQ(j["panoramas"].size(), 1u);
  EXPECT_EQ(j["panoramas"][0]["model"], "rotation") << j["panoramas"][0].dump();
  EXPECT_EQ(j["panoramas"][0]["focal_sources"], nlohmann::json::array({"exif", "exif"}));

  for (int i = 0; i < 2; ++i) {
    SaveImageOptions save;
    save.attributes = {Typed<float>("Exif:FocalLength", "float", {24.0f})};
    const std::string path = (in_ / ("view" + std::to_string(i) + ".jpg")).string();
    ASSERT_TRUE(SaveImage(path, truth.views[static_cast<std::size_t>(i)], save).ok());
  }
  run = Run("stitch " + in_.string() + " -o " + Output("pano.jpg") + " --report " + report);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  j = nlohmann::json::parse(ReadFile(report), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  for (const nlohmann::json& in : j["inputs"]) {
    EXPECT_EQ(in["exif_focal_px"].get<double>(), 0.0) << in.dump();
    EXPECT_TRUE(Contains(in["exif_focal"].get<std::string>(), "the sensor size is unknown"))
        << in.dump();
  }
  ASSERT_EQ(j["panoramas"].size(), 1u);
  for (const nlohmann::json& source : j["panoramas"][0]["focal_sources"]) {
    EXPECT_NE(source, "exif");
  }
}

// Inputs OpenImageIO converts (CMYK JPEG -> RGB, palette PNG -> RGB) or keeps as grey (1 or 2
// channels, stitched as grey): each pair stitches, with the channels it should have.
TEST_F(MetadataCliTest, CmykPaletteAndGreyPairsStitch) {
  const test::PlanarViews truth =
      test::MakePlanarViews(2, kViewWidth, kViewHeight, kPairOverlap, 19);
  struct Kind {
    std::string name;
    int output_channels;  // Colour + alpha.
  };
  for (const Kind& kind : {Kind{"cmyk", 4}, Kind{"palette", 4}, Kind{"grey8", 2}, Kind{"grey16", 2},
                           Kind{"greyalpha16", 2}}) {
    SCOPED_TRACE(kind.name);
    fs::remove_all(in_);
    fs::create_directories(in_);
    for (int i = 0; i < 2; ++i) {
      const Image& view = truth.views[static_cast<std::size_t>(i)];
      const std::string base = (in_ / ("view" + std::to_string(i))).string();
      if (kind.name == "cmyk") {
        ASSERT_TRUE(test::WriteCmykJpeg(base + ".jpg", view));
      } else if (kind.name == "palette") {
        ASSERT_TRUE(test::WritePalettePng(base + ".png", view));
      } else {
        const PixelFormat format =
            kind.name == "grey8" ? PixelFormat::kUInt8 : PixelFormat::kUInt16;
        const int channels = kind.name == "greyalpha16" ? 2 : 1;
        Image grey = Image::Zeros(view.width_px, view.height_px, channels, format);
        const Image luminance = ToGray(view);
        for (int y = 0; y < view.height_px; ++y)
          for (int x = 0; x < view.width_px; ++x) {
            grey.at(x, y, 0) = luminance.at(x, y, 0);
            if (channels == 2) grey.at(x, y, 1) = 1.0f;
          }
        ASSERT_TRUE(SaveImage(base + ".png", grey).ok());
      }
    }
    RunResult run;
    const nlohmann::json pano = Stitch("pano.png", &run);
    EXPECT_TRUE(pano.value("rendered", false)) << run.err;
    EXPECT_EQ(pano["images"].size(), 2u) << run.err;
    EXPECT_EQ(ReadSpec(Output("pano.png")).nchannels, kind.output_channels);
    if (kind.name == "cmyk") {
      EXPECT_TRUE(Contains(run.err, "CMYK JPEG")) << run.err;
    }
  }
}

}  // namespace
}  // namespace convexstitch
