// End-to-end tests of the project file: `stitch --project`, `--align-only` and `compose`
// (byte-identical re-render, other compositing options, malformed and newer projects).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/cli_runner.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/stitching/camera.h"
#include "support/synthetic_panorama.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Contains;

// Rig reuse: the panorama of new frames through the saved alignment against the truth of the
// new scene. Bilinear resampling twice (the views from the texture, the panorama from the
// views) and blending limit it (the bound; a misalignment of ~1 px gives < 25 dB).
constexpr double kMinRigPsnrDb = 30.0;
// --scale 0.5 against the 2 x 2 box average of the full render (the bound).
constexpr int kMaxScaledSizeErrorPx = 2;

// The rig of these tests: three 480 x 360 views of a camera turning 20 degrees a step.
test::RotationViews MakeRig(std::uint64_t seed) {
  return test::MakeRotationViews(3, 480, 360, 50.0, 20.0, 2.0, seed);
}

// The mapping of a report's rotation panorama (its transforms into output pixels): surface
// point = output pixel + surface_origin.
PanoramaMapping ReportMapping(const json& pano) {
  PanoramaMapping mapping;
  mapping.model = MotionModel::kRotation;
  EXPECT_TRUE(ProjectionKindFromString(pano["projection"].get<std::string>(), &mapping.projection));
  for (const json& t : pano["transforms"]) {
    const Eigen::Matrix3d K = test::ParseMatrix(t["K"]);
    ImageCamera camera;
    camera.focal_px = K(0, 0);
    camera.principal_point_px = Point2(K(0, 2), K(1, 2));
    camera.R_camera_from_ref = test::ParseMatrix(t["R_camera_from_ref"]);
    mapping.cameras.push_back(camera);
    mapping.image_sizes.push_back({480, 360});
    mapping.scale = t["surface_scale"].get<double>();
  }
  return mapping;
}

// The PSNR of `out` (a rotation panorama, as its report `pano` describes it) against the
// texture of `truth` (test::RotationPanoramaPsnr).
double PsnrAgainstTruth(const Image& out, const json& pano, const test::RotationViews& truth) {
  const json& transforms = pano["transforms"];
  std::vector<int> images;
  for (const json& t : transforms) images.push_back(t["image"].get<int>());
  const Eigen::Vector2d origin(transforms[0]["surface_origin"][0].get<double>(),
                               transforms[0]["surface_origin"][1].get<double>());
  const test::TruthPsnr psnr =
      test::RotationPanoramaPsnr(out, ReportMapping(pano), images, origin, truth);
  EXPECT_GT(psnr.num_samples, 50000);
  return psnr.psnr_db;
}

class ProjectCliTest : public test::CliTest {
 protected:
  ProjectCliTest() : CliTest("convexstitch_project_cli_test_") {}

  void WriteViews(const std::vector<Image>& views, const fs::path& folder) const {
    fs::create_directories(folder);
    for (size_t i = 0; i < views.size(); ++i) {
      const std::string path = (folder / ("view" + std::to_string(i) + ".png")).string();
      ASSERT_TRUE(SaveImage(path, views[i]).ok());
    }
  }
  void WriteViews(const std::vector<Image>& views) const { WriteViews(views, in_); }
  void WritePlanarViews() const { WriteViews(test::MakePlanarViews(3, 480, 360, 0.6, 23).views); }
  void WriteRotationViews() const {
    WriteViews(test::MakeRotationViews(3, 480, 360, 50.0, 20.0, 2.0, 12).views);
  }
  std::string Out(const std::string& name) const { return (out_ / name).string(); }
  // Stitches in/ into out/NAME with out/project.json; asserts success.
  void StitchWithProject(const std::string& name, const std::string& flags = "") const {
    const test::CliRun run = Run("stitch " + in_.string() + " --quiet -o " + Out(name) +
                                 " --project " + Out("project.json") + flags);
    ASSERT_EQ(run.exit_code, 0) << run.err;
    ASSERT_TRUE(fs::exists(Out("project.json")));
  }
  json ReadProject() const { return json::parse(test::ReadFileBytes(Out("project.json"))); }
  json ReadJson(const std::string& name) const {
    return json::parse(test::ReadFileBytes(Out(name)));
  }
  Image ReadImage(const std::string& name) const {
    LoadImageResult loaded = LoadImage(Out(name));
    EXPECT_TRUE(loaded.ok()) << loaded.message;
    return std::move(loaded.image);
  }
  // `compose out/project.json ARGS --quiet`; asserts exit 0.
  void Compose(const std::string& args) const {
    const test::CliRun run = Run("compose " + Out("project.json") + " " + args + " --quiet");
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  bool SameFiles(const std::string& a, const std::string& b) const {
    const std::string bytes = test::ReadFileBytes(Out(a));
    return !bytes.empty() && bytes == test::ReadFileBytes(Out(b));
  }
  void WriteProject(const json& j, const std::string& name) const {
    std::ofstream(Out(name)) << j.dump(2);
  }
};

// Stitch -> project -> compose gives the same file, for a planar and a rotation set, PNG and
// JPEG.
TEST_F(ProjectCliTest, ComposeReproducesTheStitchOutputByteForByte) {
  for (const bool rotation : {false, true}) {
    fs::remove_all(in_);
    fs::create_directories(in_);
    rotation ? WriteRotationViews() : WritePlanarViews();
    for (const std::string ext : {".png", ".jpg"}) {
      SCOPED_TRACE(std::string(rotation ? "rotation" : "planar") + ext);
      StitchWithProject("stitched" + ext, rotation ? " --model rotation" : "");
      const json project = ReadProject();
      EXPECT_EQ(project["panoramas"][0]["model"], rotation ? "rotation" : "planar");
      const test::CliRun run =
          Run("compose " + Out("project.json") + " --quiet -o " + Out("composed" + ext));
      ASSERT_EQ(run.exit_code, 0) << run.err;
      const std::string stitched = test::ReadFileBytes(Out("stitched" + ext));
      ASSERT_GT(stitched.size(), 1000u);
      EXPECT_TRUE(stitched == test::ReadFileBytes(Out("composed" + ext))) << "files differ";
    }
  }
}

// Another blend from the same project: a valid panorama of the same canvas, not the same one.
TEST_F(ProjectCliTest, AnotherBlendGivesADifferentPanoramaOfTheSameCanvas) {
  WritePlanarViews();
  StitchWithProject("multiband.png");
  const test::CliRun run =
      Run("compose " + Out("project.json") + " --quiet --blend feather -o " + Out("feather.png"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const LoadImageResult a = LoadImage(Out("multiband.png"));
  const LoadImageResult b = LoadImage(Out("feather.png"));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.image.width_px, b.image.width_px);
  EXPECT_EQ(a.image.height_px, b.image.height_px);
  EXPECT_EQ(a.image.channels, b.image.channels);
  EXPECT_FALSE(test::ReadFileBytes(Out("multiband.png")) ==
               test::ReadFileBytes(Out("feather.png")));
  // Feathering and multi-band agree closely where both are smooth.
  EXPECT_EQ(Run("compare " + Out("multiband.png") + " " + Out("feather.png") +
                " --fail 0.2 --failpercent 5")
                .exit_code,
            0);
}

// --align-only: no image, a project that compose renders as stitch would have.
TEST_F(ProjectCliTest, AlignOnlyWritesTheProjectAndNoImage) {
  WritePlanarViews();
  const test::CliRun aligned =
      Run("stitch " + in_.string() + " --quiet --align-only --project " + Out("project.json"));
  ASSERT_EQ(aligned.exit_code, 0) << aligned.err;
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(out_)) {
    names.push_back(entry.path().filename().string());
  }
  EXPECT_EQ(names, std::vector<std::string>{"project.json"});
  const json project = ReadProject();
  EXPECT_TRUE(project["panoramas"][0]["planned"].get<bool>());
  EXPECT_TRUE(project["panoramas"][0]["gains"].empty());
  ASSERT_EQ(Run("stitch " + in_.string() + " --quiet -o " + Out("stitched.png")).exit_code, 0);
  ASSERT_EQ(Run("compose " + Out("project.json") + " --quiet -o " + Out("composed.png")).exit_code,
            0);
  EXPECT_TRUE(test::ReadFileBytes(Out("stitched.png")) == test::ReadFileBytes(Out("composed.png")));
  // --align-only needs somewhere to write the alignment.
  EXPECT_EQ(Run("stitch " + in_.string() + " --quiet --align-only").exit_code, 2);
}

TEST_F(ProjectCliTest, ProjectRecordsVersionInputsPairsAndRelativePaths) {
  WritePlanarViews();
  StitchWithProject("pano.png");
  const json p = ReadProject();
  EXPECT_EQ(p["format"], "convexstitch-project");
  EXPECT_EQ(p["format_version"], 1);
  EXPECT_FALSE(p["program_version"].get<std::string>().empty());
  ASSERT_EQ(p["inputs"].size(), 3u);
  EXPECT_EQ(p["inputs"][0]["path"], "../in/view0.png");
  EXPECT_EQ(p["inputs"][0]["width_px"], 480);
  EXPECT_EQ(p["inputs"][0]["content_hash"].get<std::string>().size(), 16u);
  EXPECT_GE(p["pairs"].size(), 2u);
  EXPECT_GT(p["pairs"][0]["num_inliers"].get<int>(), 8);
  EXPECT_EQ(p["panoramas"][0]["cameras"].size(), 3u);
  EXPECT_EQ(p["panoramas"][0]["gains"].size(), 3u);
}

TEST_F(ProjectCliTest, ANewerFormatVersionIsRefused) {
  WritePlanarViews();
  StitchWithProject("pano.png");
  json p = ReadProject();
  p["format_version"] = 2;
  WriteProject(p, "newer.json");
  const test::CliRun run = Run("compose " + Out("newer.json") + " -o " + Out("c.png"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err,
                       "project format 2 is newer than this convexstitch (reads 1); "
                       "upgrade"))
      << run.err;
  EXPECT_FALSE(fs::exists(Out("c.png")));
}

// Each malformed project: exit 4, a message naming the field, no output.
TEST_F(ProjectCliTest, MalformedProjectsAreInvalidInputNamingTheField) {
  WritePlanarViews();
  StitchWithProject("pano.png");
  const json good = ReadProject();
  struct Case {
    std::string field;  // Expected in the message.
    std::function<void(json&)> edit;
  };
  const std::vector<Case> cases = {
      {"inputs: missing", [](json& p) { p.erase("inputs"); }},
      {"options.seed: missing", [](json& p) { p["options"].erase("seed"); }},
      {"panoramas[0].cameras[2].H_ref_from_image: expected a 3x3 array",
       [](json& p) {
         p["panoramas"][0]["cameras"][2]["H_ref_from_image"] = {{1, 0}, {0, 1}};
       }},
      {"panoramas[0].cameras[1].R_camera_from_ref: expected a 3x3 array",
       [](json& p) { p["panoramas"][0]["cameras"][1]["R_camera_from_ref"][1][1] = "x"; }},
      {"panoramas[0].images[1]: expected an increasing input index",
       [](json& p) { p["panoramas"][0]["images"][1] = 7; }},
      {"panoramas[0].canvas.width_px: expected an integer",
       [](json& p) { p["panoramas"][0]["canvas"]["width_px"] = 1.5; }},
      {"panoramas[0].scale: expected a number",
       [](json& p) { p["panoramas"][0]["scale"] = "big"; }},
      {"options.blend: unknown 'blurry'", [](json& p) { p["options"]["blend"] = "blurry"; }},
      {"inputs[1].width_px: expected an integer in",
       [](json& p) { p["inputs"][1]["width_px"] = -3; }},
      {"pairs[0].image_b: expected an integer in", [](json& p) { p["pairs"][0]["image_b"] = 3; }},
      {"panoramas[0].cameras: expected one camera per image",
       [](json& p) { p["panoramas"][0]["cameras"].erase(0); }},
      {"panoramas[0].gains[0][0]: expected a number",
       [](json& p) { p["panoramas"][0]["gains"][0][0] = nullptr; }},
      {"options.memory_budget_mb", [](json& p) { p["options"]["memory_budget_mb"] = 1.0; }},
      {"panoramas: expected an array", [](json& p) { p["panoramas"] = json::object(); }},
      {"(top level): expected an object", [](json& p) { p = json::array(); }},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(cases[k].field);
    json p = good;
    cases[k].edit(p);
    WriteProject(p, "bad.json");
    const test::CliRun run = Run("compose " + Out("bad.json") + " --quiet -o " + Out("c.png"));
    EXPECT_EQ(run.exit_code, 4) << run.err;
    EXPECT_TRUE(Contains(run.err, cases[k].field)) << run.err;
    EXPECT_FALSE(fs::exists(Out("c.png")));
  }
  // Not JSON at all, and a non-finite number (JSON has none: an overflowing literal, refused by
  // the parser, which cannot name the field but quotes the literal).
  std::ofstream(Out("bad.json")) << "{\"format\": \"convexstitch-project\", \"format_";
  EXPECT_EQ(Run("compose " + Out("bad.json") + " -o " + Out("c.png")).exit_code, 4);
  std::string text = good.dump();
  const std::string scale = "\"scale\":";
  text.insert(text.find(scale) + scale.size(), "1e999,\"was\":");
  std::ofstream(Out("bad.json")) << text;
  const test::CliRun inf = Run("compose " + Out("bad.json") + " -o " + Out("c.png"));
  EXPECT_EQ(inf.exit_code, 4);
  EXPECT_TRUE(Contains(inf.err, "not valid JSON") && Contains(inf.err, "1e999")) << inf.err;
}

// An input that changed since the stitch run: exit 4 before any work.
TEST_F(ProjectCliTest, AChangedInputIsRefusedBeforeWork) {
  WritePlanarViews();
  StitchWithProject("pano.png");
  const std::vector<Image> other = test::MakePlanarViews(3, 480, 360, 0.6, 99).views;
  ASSERT_TRUE(SaveImage((in_ / "view1.png").string(), other[1]).ok());
  const test::CliRun run = Run("compose " + Out("project.json") + " -o " + Out("c.png"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "inputs[1]")) << run.err;
  EXPECT_TRUE(Contains(run.err, "content hash")) << run.err;
  EXPECT_FALSE(fs::exists(Out("c.png")));
}

// Rig reuse: scene A stitched once, then scene B seen by the same cameras rendered through the
// saved alignment: the truth of scene B, without matching B (which could not change it).
TEST_F(ProjectCliTest, RigReuseRendersNewFramesThroughTheSavedAlignment) {
  WriteViews(MakeRig(12).views);
  StitchWithProject("a.png", " --model rotation");
  const test::RotationViews scene_b = MakeRig(77);
  const fs::path rig = dir_ / "rig";
  WriteViews(scene_b.views, rig);
  Compose("--inputs " + rig.string() + " -o " + Out("b.png") + " --report " + Out("b.json"));
  const json report = ReadJson("b.json");
  ASSERT_EQ(report["panoramas"].size(), 1u);
  const json& pano = report["panoramas"][0];
  // The saved canvas, the new content.
  EXPECT_EQ(pano["width"], ReadProject()["panoramas"][0]["canvas"]["width_px"]);
  const double psnr = PsnrAgainstTruth(ReadImage("b.png"), pano, scene_b);
  std::printf("rig reuse: PSNR against scene B %.2f dB\n", psnr);
  EXPECT_GE(psnr, kMinRigPsnrDb);
  EXPECT_FALSE(SameFiles("a.png", "b.png"));

  // The matching rule: every project input's file name is among the new frames, so they are
  // matched by name, in any order; without the names, in order (a folder sorted by name).
  Compose("--inputs " + (rig / "view2.png").string() + " " + (rig / "view0.png").string() + " " +
          (rig / "view1.png").string() + " -o " + Out("by_name.png"));
  EXPECT_TRUE(SameFiles("b.png", "by_name.png"));
  const fs::path renamed = dir_ / "renamed";
  fs::create_directories(renamed);
  for (const char* name : {"a", "b", "c"}) {  // a.png = view0, b.png = view1, c.png = view2.
    fs::copy_file(rig / ("view" + std::to_string(name[0] - 'a') + ".png"),
                  renamed / (std::string(name) + ".png"));
  }
  Compose("--inputs " + renamed.string() + " -o " + Out("in_order.png"));
  EXPECT_TRUE(SameFiles("b.png", "in_order.png"));
}

// New frames of another count or size: exit 4 before any work, naming what differs.
TEST_F(ProjectCliTest, RigFramesOfAnotherCountOrSizeAreRefusedBeforeWork) {
  WriteViews(MakeRig(12).views);
  StitchWithProject("a.png", " --model rotation");
  const fs::path rig = dir_ / "rig";
  std::vector<Image> frames = MakeRig(77).views;
  WriteViews({frames[0], frames[1]}, rig);
  test::CliRun run =
      Run("compose " + Out("project.json") + " --inputs " + rig.string() + " -o " + Out("b.png"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "2 images for the project's 3 inputs")) << run.err;
  EXPECT_FALSE(fs::exists(Out("b.png")));

  Image narrow = Image::Zeros(479, 360, 3, PixelFormat::kUInt8);
  ASSERT_TRUE(SaveImage((rig / "view2.png").string(), narrow).ok());
  run = Run("compose " + Out("project.json") + " --inputs " + rig.string() + " -o " + Out("b.png"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "view2.png is 479x360 px, the project's inputs[2]")) << run.err;
  EXPECT_FALSE(fs::exists(Out("b.png")));
  // A frame that is not there: I/O.
  run = Run("compose " + Out("project.json") + " --inputs " + (rig / "none.png").string() + " -o " +
            Out("b.png"));
  EXPECT_EQ(run.exit_code, 3) << run.err;
}

// New frames with another exposure: compositing estimates their gains again, unless
// --keep-gains applies the project's.
TEST_F(ProjectCliTest, KeepGainsAppliesTheSavedGainsInsteadOfNewOnes) {
  constexpr float kExposure = 0.75f;  // Of the new frames' middle view.
  constexpr double kGainTolerance = 1e-12;
  test::RotationViews frames = MakeRig(12);
  WriteViews(frames.views);
  StitchWithProject("a.png", " --model rotation");
  for (float& v : frames.views[1].pixels) v = std::round(v * kExposure * 255.0f) / 255.0f;
  const fs::path rig = dir_ / "rig";
  WriteViews(frames.views, rig);
  Compose("--inputs " + rig.string() + " --keep-gains -o " + Out("kept.png") + " --report " +
          Out("kept.json"));
  Compose("--inputs " + rig.string() + " -o " + Out("new.png") + " --report " + Out("new.json"));
  const json saved = ReadProject()["panoramas"][0]["gains"];
  const json kept = ReadJson("kept.json")["panoramas"][0]["transforms"];
  const json estimated = ReadJson("new.json")["panoramas"][0]["transforms"];
  ASSERT_EQ(saved.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_NEAR(kept[k]["gains"][c].get<double>(), saved[k][c].get<double>(), kGainTolerance);
    }
  }
  // Re-estimated: the darker middle view is raised relative to its neighbours (the prior
  // leaves part of the step, compose.h), which the saved gains of the stitch run do not do.
  const auto relative = [](const json& gains) {
    return gains[1][0].get<double>() / gains[0][0].get<double>();
  };
  json estimated_gains = json::array(), kept_gains = json::array();
  for (std::size_t k = 0; k < 3; ++k) {
    estimated_gains.push_back(estimated[k]["gains"]);
    kept_gains.push_back(kept[k]["gains"]);
  }
  EXPECT_GT(relative(estimated_gains), relative(kept_gains) * 1.1);
  EXPECT_FALSE(SameFiles("kept.png", "new.png"));
}

// --keep-gains needs saved gains: a project written by --align-only has none.
TEST_F(ProjectCliTest, KeepGainsWithoutSavedGainsIsInvalidInput) {
  WritePlanarViews();
  ASSERT_EQ(Run("stitch " + in_.string() + " --quiet --align-only --project " + Out("project.json"))
                .exit_code,
            0);
  const test::CliRun run =
      Run("compose " + Out("project.json") + " --keep-gains --quiet -o " + Out("c.png"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "no saved gains for panoramas[0]")) << run.err;
  EXPECT_FALSE(fs::exists(Out("c.png")));
}

// --keep-gains with frames of another channel count than the saved gains (grey frames for an
// RGB rig): exit 4 before any work, saying so; without --keep-gains the grey frames render.
TEST_F(ProjectCliTest, KeepGainsWithFramesOfOtherChannelsIsRefusedBeforeWork) {
  test::RotationViews frames = MakeRig(12);
  WriteViews(frames.views);
  StitchWithProject("a.png", " --model rotation");
  std::vector<Image> grey;
  for (const Image& view : frames.views) {
    Image g = Image::Zeros(view.width_px, view.height_px, 1, PixelFormat::kUInt8);
    for (int y = 0; y < view.height_px; ++y) {
      for (int x = 0; x < view.width_px; ++x) g.at(x, y, 0) = view.at(x, y, 1);
    }
    grey.push_back(std::move(g));
  }
  const fs::path rig = dir_ / "rig";
  WriteViews(grey, rig);
  const test::CliRun run = Run("compose " + Out("project.json") + " --inputs " + rig.string() +
                               " --keep-gains -o " + Out("b.png"));
  EXPECT_EQ(run.exit_code, 4) << run.err;
  EXPECT_TRUE(Contains(run.err, "1 colour channel(s), the saved gains 3")) << run.err;
  EXPECT_FALSE(fs::exists(Out("b.png")));
  Compose("--inputs " + rig.string() + " -o " + Out("b.png"));
  EXPECT_EQ(ReadImage("b.png").channels, 2);  // Grey + alpha.
}

// --projection: the saved cameras planned again on the other surface give what stitch
// --projection renders from the same inputs (the alignment does not depend on the
// projection), byte for byte.
TEST_F(ProjectCliTest, AnotherProjectionEqualsStitchWithThatProjection) {
  WriteRotationViews();
  StitchWithProject("spherical.png", " --model rotation");
  Compose("--projection cylindrical -o " + Out("composed.png"));
  const test::CliRun run =
      Run("stitch " + in_.string() + " --quiet --model rotation --projection cylindrical -o " +
          Out("stitched.png"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(SameFiles("composed.png", "stitched.png"));
  EXPECT_FALSE(SameFiles("composed.png", "spherical.png"));
}

TEST_F(ProjectCliTest, AProjectionForAPlanarProjectIsInvalidInput) {
  WritePlanarViews();
  StitchWithProject("pano.png", " --model planar");
  const test::CliRun run =
      Run("compose " + Out("project.json") + " --projection spherical -o " + Out("c.png"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "planar model")) << run.err;
  EXPECT_FALSE(fs::exists(Out("c.png")));
  // The plane is the planar model's own projection: the same render.
  Compose("--projection plane -o " + Out("plane.png"));
  EXPECT_TRUE(SameFiles("pano.png", "plane.png"));
}

// --scale: about S times the size (the geometry: stitching/project_test.cc); S must be > 0.
TEST_F(ProjectCliTest, ScaleRendersAProportionalCanvas) {
  WritePlanarViews();
  StitchWithProject("full.png");
  Compose("--scale 0.5 -o " + Out("half.png"));
  const Image full = ReadImage("full.png");
  const Image half = ReadImage("half.png");
  EXPECT_NEAR(half.width_px, full.width_px / 2.0, kMaxScaledSizeErrorPx);
  EXPECT_NEAR(half.height_px, full.height_px / 2.0, kMaxScaledSizeErrorPx);
  EXPECT_EQ(Run("compose " + Out("project.json") + " --scale 0 -o " + Out("c.png")).exit_code, 2);
  EXPECT_FALSE(fs::exists(Out("c.png")));
}

// Each on/off option saved in the project can be switched either way; the last one wins.
TEST_F(ProjectCliTest, SavedSwitchesCanBeTurnedEitherWay) {
  WritePlanarViews();
  StitchWithProject("cropped.png", " --crop --no-gain");
  const json canvas = ReadProject()["panoramas"][0]["canvas"];
  // Saved on, switched off: the whole canvas.
  Compose("--no-crop -o " + Out("uncropped.png"));
  const Image uncropped = ReadImage("uncropped.png");
  EXPECT_EQ(uncropped.width_px, canvas["width_px"].get<int>());
  EXPECT_EQ(uncropped.height_px, canvas["height_px"].get<int>());
  EXPECT_LT(ReadImage("cropped.png").width_px, uncropped.width_px);
  Compose("--no-crop --crop -o " + Out("recropped.png"));
  EXPECT_TRUE(SameFiles("cropped.png", "recropped.png"));
  // Saved off, switched on: gains estimated (not all 1).
  Compose("--gain -o " + Out("gain.png") + " --report " + Out("gain.json"));
  bool all_one = true;
  const json report = ReadJson("gain.json");
  for (const json& t : report["panoramas"][0]["transforms"]) {
    for (const json& g : t["gains"]) all_one = all_one && g.get<double>() == 1.0;
  }
  EXPECT_FALSE(all_one);
}

}  // namespace
}  // namespace convexstitch
