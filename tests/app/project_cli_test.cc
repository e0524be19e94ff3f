// End-to-end tests of the project file: `stitch --project`, `--align-only` and `compose`
// (byte-identical re-render, other compositing options, malformed and newer projects).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/cli_runner.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Contains;

class ProjectCliTest : public test::CliTest {
 protected:
  ProjectCliTest() : CliTest("convexstitch_project_cli_test_") {}

  void WriteViews(const std::vector<Image>& views) const {
    for (size_t i = 0; i < views.size(); ++i) {
      const std::string path = (in_ / ("view" + std::to_string(i) + ".png")).string();
      ASSERT_TRUE(SaveImage(path, views[i]).ok());
    }
  }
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

}  // namespace
}  // namespace convexstitch
