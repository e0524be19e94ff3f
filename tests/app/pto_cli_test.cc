// End-to-end tests of `convexstitch pto`: a synthetic rotating set of known rotations,
// `stitch --model rotation --project P.json --align-only`, then `pto P.json -o X.pto`, checked
// against the truth (the i lines' rotations), by nona's rendering (layers agree in their
// overlaps) and for its control points; and its clear errors.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli_runner.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/stitching/hugin.h"
#include "support/hugin_check.h"
#include "support/synthetic_panorama.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Contains;

constexpr double kMaxRelativeRotationDeg = 0.05;  // The bound.
constexpr double kMaxLayerOffsetPx = 1.0;         // Median feature offset between nona's layers.
constexpr int kViewWidth = 400, kViewHeight = 300;

// A c line of a .pto.
struct ControlPoint {
  int image_a = -1, image_b = -1;
  double xa = 0, ya = 0, xb = 0, yb = 0;
};

std::vector<ControlPoint> ParseControlPoints(const std::string& pto) {
  std::vector<ControlPoint> points;
  for (std::map<char, double>& f : test::ParsePtoLineFields(pto, 'c')) {
    points.push_back({.image_a = static_cast<int>(f.count('n') ? f['n'] : -1),
                      .image_b = static_cast<int>(f.count('N') ? f['N'] : -1),
                      .xa = f['x'],
                      .ya = f['y'],
                      .xb = f['X'],
                      .yb = f['Y']});
  }
  return points;
}

// The n"..." names of the i lines.
std::vector<std::string> ParseImageNames(const std::string& pto) {
  std::vector<std::string> names;
  std::istringstream lines(pto);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("i ", 0) != 0) continue;
    const std::size_t start = line.find(" n\"");
    names.push_back(start == std::string::npos
                        ? ""
                        : line.substr(start + 3, line.find('"', start + 3) - start - 3));
  }
  return names;
}

// The view as a file stores it under EXIF orientation `o` (3, 6 or 8), so that a viewer (and
// the loader) shows it upright: stored pixel FilePixelOfUpright(o, u, v) holds upright (u, v).
Image StoredForOrientation(const Image& upright, int o) {
  const int w = upright.width_px, h = upright.height_px;
  const bool swap = o == 6 || o == 8;
  Image out = Image::Zeros(swap ? h : w, swap ? w : h, upright.channels, upright.source_format);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int x = o == 3 ? w - 1 - u : o == 6 ? v : h - 1 - v;
      const int y = o == 3 ? h - 1 - v : o == 6 ? w - 1 - u : u;
      for (int c = 0; c < upright.channels; ++c) out.at(x, y, c) = upright.at(u, v, c);
    }
  }
  return out;
}

ImageAttribute OrientationAttribute(std::uint16_t orientation) {
  ImageAttribute a{"Orientation", "uint16", {}};
  a.value.resize(sizeof orientation);
  std::memcpy(a.value.data(), &orientation, sizeof orientation);
  return a;
}

class PtoCliTest : public test::CliTest {
 protected:
  PtoCliTest() : CliTest("convexstitch_pto_cli_test_") {}

  // Writes the rotating set into in/ (view i stored under orientations[i], 1 = no tag) and
  // stitches it with `flags` into out/P.json (--align-only); returns the truth.
  test::RotationViews StitchProject(const std::vector<int>& orientations = {1, 1, 1},
                                    const std::string& flags = "--model rotation") {
    // A 70 deg field of view, as tests/stitching/hugin_test.cc: the focal length, hence the
    // relative rotations, are recovered within 0.05 deg.
    test::RotationViews truth =
        test::MakeRotationViews(3, kViewWidth, kViewHeight, 70.0, 20.0, 2.0, 14);
    for (std::size_t i = 0; i < truth.views.size(); ++i) {
      const std::string path = (in_ / ("view" + std::to_string(i) + ".tif")).string();
      SaveImageOptions save;
      Image stored = truth.views[i];
      if (orientations[i] != 1) {
        stored = StoredForOrientation(truth.views[i], orientations[i]);
        save.attributes.push_back(
            OrientationAttribute(static_cast<std::uint16_t>(orientations[i])));
      }
      EXPECT_TRUE(SaveImage(path, stored, save).ok());
    }
    const test::CliRun run = Run("stitch " + in_.string() + " --quiet --align-only -o " +
                                 Out("pano.png") + " --project " + Out("P.json") + " " + flags);
    EXPECT_EQ(run.exit_code, 0) << run.err;
    return truth;
  }
  std::string Out(const std::string& name) const { return (out_ / name).string(); }
};

// (a) rotations within 0.05 deg of the truth, (d) control points per pair inside the images,
// relative image paths, (b) nona's layers agree in their overlaps.
TEST_F(PtoCliTest, ExportOfARotationProjectIsAlignedAndRendersWithNona) {
  const test::RotationViews truth = StitchProject();
  const test::CliRun run = Run("pto " + Out("P.json") + " -o " + Out("X.pto"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err, "");
  const std::string pto = test::ReadFileBytes(Out("X.pto"));

  const std::vector<HuginAngles> angles = test::ParseImageAngles(pto);
  ASSERT_EQ(angles.size(), 3u);
  EXPECT_LT(test::MaxRelativeRotationErrorDeg(angles, truth.R_camera_from_world),
            kMaxRelativeRotationDeg);
  // Relative to the .pto's folder (out/), so the set can move with its project.
  EXPECT_EQ(ParseImageNames(pto),
            (std::vector<std::string>{"../in/view0.tif", "../in/view1.tif", "../in/view2.tif"}));

  // (d) Every accepted pair has control points (at most --max-control-points' default 50),
  // inside both images.
  const json project = json::parse(test::ReadFileBytes(Out("P.json")));
  ASSERT_GE(project["pairs"].size(), 2u);
  const std::vector<ControlPoint> points = ParseControlPoints(pto);
  for (const json& pair : project["pairs"]) {
    const int a = pair["image_a"], b = pair["image_b"];
    int count = 0;
    for (const ControlPoint& c : points) count += c.image_a == a && c.image_b == b;
    EXPECT_GT(count, 0) << a << "-" << b;
    EXPECT_LE(count, 50) << a << "-" << b;
    // The stored inliers: distinct, at most 100, and enough for Hugin's optimizer.
    const json& inliers = pair["inliers"];
    EXPECT_LE(inliers.size(), std::min<std::size_t>(100, pair["num_inliers"]));
    EXPECT_GE(inliers.size(), 20u);
    std::set<std::vector<double>> distinct;
    for (const json& c : inliers) distinct.insert(c.get<std::vector<double>>());
    EXPECT_EQ(distinct.size(), inliers.size());
  }
  for (const ControlPoint& c : points) {
    for (const auto& [x, y] : {std::pair{c.xa, c.ya}, std::pair{c.xb, c.yb}}) {
      EXPECT_TRUE(x >= 0 && x <= kViewWidth - 1 && y >= 0 && y <= kViewHeight - 1)
          << x << ", " << y;
    }
  }
  // A smaller cap.
  ASSERT_EQ(
      Run("pto " + Out("P.json") + " -o " + Out("Y.pto") + " --max-control-points 7").exit_code, 0);
  EXPECT_EQ(ParseControlPoints(test::ReadFileBytes(Out("Y.pto"))).size(),
            7 * project["pairs"].size());

  if (!test::NonaAvailable()) GTEST_SKIP() << "nona (hugin-tools) is not on PATH";
  const std::vector<Image> layers = test::RenderWithNona(Out("X.pto"), Out("layer"), 3);
  ASSERT_EQ(layers.size(), 3u);
  test::ExpectNeighbouringLayersAgree(layers, kMaxLayerOffsetPx);
}

// The project records each file's EXIF orientation; Hugin reads the stored pixels, so the
// export turns each camera (roll) and its control points into the stored frame: nona's
// layers still agree.
TEST_F(PtoCliTest, RotatedExifOrientationsAreRecordedAndExported) {
  StitchProject({8, 6, 3});
  const json project = json::parse(test::ReadFileBytes(Out("P.json")));
  std::vector<int> orientations;
  for (const json& in : project["inputs"]) orientations.push_back(in["orientation"]);
  EXPECT_EQ(orientations, (std::vector<int>{8, 6, 3}));
  EXPECT_EQ(project["inputs"][0]["width_px"], kViewWidth);  // Upright.

  const test::CliRun run = Run("pto " + Out("P.json") + " -o " + Out("X.pto"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string pto = test::ReadFileBytes(Out("X.pto"));
  // Stored sizes: 300 x 400 for 8 and 6.
  EXPECT_TRUE(Contains(pto, "i w300 h400 ")) << pto;
  for (const ControlPoint& c : ParseControlPoints(pto)) {
    const int wa = c.image_a == 2 ? kViewWidth : kViewHeight;
    const int ha = c.image_a == 2 ? kViewHeight : kViewWidth;
    EXPECT_TRUE(c.xa >= 0 && c.xa <= wa - 1 && c.ya >= 0 && c.ya <= ha - 1);
  }
  if (!test::NonaAvailable()) GTEST_SKIP() << "nona (hugin-tools) is not on PATH";
  const std::vector<Image> layers = test::RenderWithNona(Out("X.pto"), Out("layer"), 3);
  ASSERT_EQ(layers.size(), 3u);
  test::ExpectNeighbouringLayersAgree(layers, kMaxLayerOffsetPx);
}

// (c) A planar project: exit 4, the message says Hugin needs the rotation model, no file.
TEST_F(PtoCliTest, PlanarProjectIsAClearError) {
  StitchProject({1, 1, 1}, "--model planar");
  const test::CliRun run = Run("pto " + Out("P.json") + " -o " + Out("X.pto"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "panoramas[0]: Hugin export needs the rotation model")) << run.err;
  EXPECT_TRUE(Contains(run.err, "--model rotation")) << run.err;
  EXPECT_FALSE(fs::exists(Out("X.pto")));
}

// What the .pto cannot hold, and the command line's and the files' errors, on a small rotation
// project (the fuzz seed; its images need not exist for an export).
TEST_F(PtoCliTest, ClearErrorsAndNoPartialOutput) {
  fs::copy_file(
      fs::path(CONVEXSTITCH_SOURCE_DIR) / "tests/fuzz/corpus/project/rotation_inliers.json",
      Out("P.json"));
  json project = json::parse(test::ReadFileBytes(Out("P.json")));
  const auto write = [&](const json& j) { std::ofstream(Out("Q.json")) << j.dump(2); };

  // A '"' ends Hugin's n"..." name (no escape exists): refused, naming the image.
  json quoted = project;
  quoted["inputs"][1]["path"] = "in/a\"b.tif";
  write(quoted);
  test::CliRun run = Run("pto " + Out("Q.json") + " -o " + Out("X.pto"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "inputs[1] (in/a\"b.tif): its path contains '\"'")) << run.err;
  // A mirrored orientation has no camera rotation.
  json mirrored = project;
  mirrored["inputs"][0]["orientation"] = 5;
  write(mirrored);
  run = Run("pto " + Out("Q.json") + " -o " + Out("X.pto"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "inputs[0] (in/view0.png): EXIF orientation 5 mirrors")) << run.err;
  // A component that was not planned (alignment failed, canvas over budget): nothing to export.
  json unplanned = project;
  unplanned["panoramas"][0]["planned"] = false;
  unplanned["panoramas"][0]["status_message"] = "canvas over budget";
  write(unplanned);
  run = Run("pto " + Out("Q.json") + " -o " + Out("X.pto"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "panoramas[0] has no planned alignment (canvas over budget)"))
      << run.err;
  // A malformed inlier: exit 4 naming the field.
  json bad = project;
  bad["pairs"][0]["inliers"][0] = {1, 2, 3};
  write(bad);
  run = Run("pto " + Out("Q.json") + " -o " + Out("X.pto"));
  EXPECT_EQ(run.exit_code, 4);
  EXPECT_TRUE(Contains(run.err, "pairs[0].inliers[0]: expected [xa, ya, xb, yb]")) << run.err;
  EXPECT_FALSE(fs::exists(Out("X.pto")));
  // A project without inliers (written before they were stored): exported, with a warning.
  json old = project;
  for (json& pair : old["pairs"]) pair.erase("inliers");
  write(old);
  run = Run("pto " + Out("Q.json") + " -o " + Out("X.pto"));
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(Contains(run.err, "no control points")) << run.err;
  EXPECT_TRUE(ParseControlPoints(test::ReadFileBytes(Out("X.pto"))).empty());

  EXPECT_EQ(Run("pto " + Out("P.json") + " -o " + Out("X.pto") + " --panorama 1").exit_code, 2);
  EXPECT_EQ(Run("pto " + Out("P.json")).exit_code, 2);
  EXPECT_EQ(
      Run("pto " + Out("P.json") + " -o " + Out("Z.pto") + " --max-control-points 0").exit_code, 2);
  EXPECT_EQ(Run("pto " + Out("missing.json") + " -o " + Out("Z.pto")).exit_code, 3);
  EXPECT_EQ(Run("pto " + Out("P.json") + " -o " + (dir_ / "no" / "Z.pto").string()).exit_code, 3);
  EXPECT_FALSE(fs::exists(Out("Z.pto")));
  run = Run("pto --version");
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_TRUE(Contains(run.out, "convexstitch ")) << run.out;
  run = Run("pto --help");
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_TRUE(Contains(run.out, "--max-control-points")) << run.out;
}

}  // namespace
}  // namespace convexstitch
