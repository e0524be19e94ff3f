// Hugin export: a synthetic rotating-camera set of known rotations, stitched, exported as .pto,
// read back (rotations) and rendered by Hugin's nona (layers must agree in their overlaps).
#include "convexstitch/stitching/hugin.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "convexstitch/io/image_io.h"
#include "convexstitch/stitching/pipeline.h"
#include "support/hugin_check.h"
#include "support/synthetic_panorama.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using test::AngleDeg;
using test::MedianFeatureOffsetPx;
using test::NonaAvailable;
using test::ParseImageAngles;

constexpr double kMaxRelativeRotationDeg = 0.05;  // The bound.
constexpr double kMaxLayerOffsetPx = 1.0;         // Median feature offset between layers.

// Control points of a pair from the mapping itself (a grid of image a mapped into image b):
// nona does not read them, and the test needs no matching stage.
PairMatches GridPair(const PanoramaMapping& mapping, int a, int b) {
  PairMatches pair{.image_a = a, .image_b = b};
  const ImageSize& size = mapping.image_sizes[a];
  for (int y = 10; y < size.height_px; y += 20) {
    for (int x = 10; x < size.width_px; x += 20) {
      const auto s = mapping.ImageToSurface(a, Point2(x, y));
      const auto p = s ? mapping.SurfaceToImage(b, *s) : std::nullopt;
      if (!p || p->x() < 0 || p->y() < 0 || p->x() > mapping.image_sizes[b].width_px - 1 ||
          p->y() > mapping.image_sizes[b].height_px - 1) {
        continue;
      }
      pair.inliers_a.push_back(Point2(x, y));
      pair.inliers_b.push_back(*p);
    }
  }
  return pair;
}

class HuginTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("convexstitch_hugin_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes the .pto and renders it with nona; returns the layers (RGBA), one per image.
  std::vector<Image> RenderWithNona(const std::string& pto, const std::string& name, int n) {
    const fs::path file = dir_ / (name + ".pto");
    std::ofstream(file) << pto;
    return test::RenderWithNona(file, (dir_ / name).string(), n);
  }

  fs::path dir_;
};

struct Stitched {
  test::RotationViews truth;
  std::vector<std::string> paths = {};
  StitchResult result = {};
};

Stitched StitchRotationViews(const fs::path& dir) {
  // A 70 deg field of view: wide enough that the focal length, hence the relative rotations,
  // are recovered within 0.05 deg (at 50 deg the alignment is off by 0.1-0.4 deg).
  Stitched s{.truth = test::MakeRotationViews(3, 400, 300, 70.0, 20.0, 2.0, 14)};
  for (size_t i = 0; i < s.truth.views.size(); ++i) {
    s.paths.push_back((dir / ("view" + std::to_string(i) + ".png")).string());
    EXPECT_TRUE(SaveImage(s.paths.back(), s.truth.views[i]).ok());
  }
  StitchOptions options;
  options.alignment.auto_model = false;
  options.alignment.model = MotionModel::kRotation;
  s.result = Stitch(s.paths, options);
  return s;
}

std::vector<PairMatches> AllGridPairs(const PanoramaMapping& mapping) {
  std::vector<PairMatches> pairs;
  const int n = static_cast<int>(mapping.cameras.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) pairs.push_back(GridPair(mapping, a, b));
  }
  return pairs;
}

TEST_F(HuginTest, PlanarMappingIsAClearError) {
  PanoramaMapping mapping;
  mapping.cameras.resize(2);
  mapping.image_sizes = {{10, 10}, {10, 10}};
  const HuginProjectResult r =
      WriteHuginProject(mapping, {.width_px = 10, .height_px = 10}, {"a", "b"}, {});
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.message,
            "Hugin export needs the rotation model (this panorama is planar: use --model "
            "rotation)");
  EXPECT_EQ(WriteHuginProject(mapping, {}, {}, {}, {.max_control_points_per_pair = 0}).status,
            Status::kInvalidOptions);
}

TEST_F(HuginTest, AnglesRoundTrip) {
  const HuginAngles a{.yaw_deg = 30.0, .pitch_deg = -12.0, .roll_deg = 7.0};
  const HuginAngles b = HuginAnglesFromRotation(RotationFromHuginAngles(a));
  EXPECT_NEAR(b.yaw_deg, a.yaw_deg, 1e-9);
  EXPECT_NEAR(b.pitch_deg, a.pitch_deg, 1e-9);
  EXPECT_NEAR(b.roll_deg, a.roll_deg, 1e-9);
  // Looking right (yaw > 0): the optical axis has d_x > 0; looking up (pitch > 0): d_y < 0.
  const Eigen::Vector3d axis = RotationFromHuginAngles(a).transpose().col(2);
  EXPECT_GT(axis.x(), 0.0);
  EXPECT_GT(axis.y(), 0.0);
}

TEST_F(HuginTest, NonaRendersTheExportInAlignment) {
  if (!NonaAvailable()) GTEST_SKIP() << "nona (hugin-tools) is not on PATH";
  const Stitched s = StitchRotationViews(dir_);
  ASSERT_TRUE(s.result.ok()) << s.result.message;
  const StitchPanorama& pano = s.result.panoramas.at(0);
  ASSERT_TRUE(pano.rendered) << pano.status_message;
  ASSERT_EQ(pano.images.size(), 3u);

  const PanoramaMapping& mapping = pano.mapping;
  const HuginProjectResult exported =
      WriteHuginProject(mapping, pano.composed.canvas, s.paths, AllGridPairs(mapping));
  ASSERT_TRUE(exported.ok()) << exported.message;
  EXPECT_GT(exported.num_control_points, 0);
  EXPECT_LE(exported.num_control_points, 3 * 50);

  // (a) The relative rotations read back from the .pto against the truth.
  const std::vector<HuginAngles> angles = ParseImageAngles(exported.pto);
  ASSERT_EQ(angles.size(), 3u);
  EXPECT_LT(test::MaxRelativeRotationErrorDeg(angles, s.truth.R_camera_from_world),
            kMaxRelativeRotationDeg);
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const Eigen::Matrix3d rel =
          RotationFromHuginAngles(angles[j]) * RotationFromHuginAngles(angles[i]).transpose();
      // The export itself is exact: the angles give back the mapping's rotations.
      const Eigen::Matrix3d rel_mapping =
          mapping.cameras[j].R_camera_from_ref * mapping.cameras[i].R_camera_from_ref.transpose();
      EXPECT_LT(AngleDeg(rel * rel_mapping.transpose()), 1e-6) << i << "-" << j;
    }
  }

  // (b) nona's layers agree in their overlaps, and land where our compositor puts the images.
  const std::vector<Image> layers = RenderWithNona(exported.pto, "pano", 3);
  ASSERT_EQ(layers.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(layers[k].width_px, pano.composed.canvas.width_px);
    EXPECT_EQ(layers[k].height_px, pano.composed.canvas.height_px);
  }
  test::ExpectNeighbouringLayersAgree(layers, kMaxLayerOffsetPx);
  Image composed_rgba = pano.composed.panorama;
  for (int k = 0; k < 3; ++k) {
    const double offset = MedianFeatureOffsetPx(layers[k], composed_rgba, true);
    EXPECT_GE(offset, 0.0) << "too few matches " << k;
    EXPECT_LT(offset, kMaxLayerOffsetPx) << "layer " << k << " vs the compositor";
  }
}

// The same panorama in a tilted and rolled reference frame (d_ref' = G d_ref), cylindrical (f1):
// the layers must still agree, which they do only if yaw, pitch and roll follow Hugin's
// conventions.
TEST_F(HuginTest, NonaAgreesInATiltedFrame) {
  if (!NonaAvailable()) GTEST_SKIP() << "nona (hugin-tools) is not on PATH";
  const Stitched s = StitchRotationViews(dir_);
  ASSERT_TRUE(s.result.ok()) << s.result.message;
  PanoramaMapping mapping = s.result.panoramas.at(0).mapping;
  mapping.projection = ProjectionKind::kCylindrical;
  const Eigen::Matrix3d G = (Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  for (ImageCamera& camera : mapping.cameras) {
    camera.R_camera_from_ref = camera.R_camera_from_ref * G.transpose();
  }
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  const HuginProjectResult exported =
      WriteHuginProject(mapping, canvas.bounds, s.paths, AllGridPairs(mapping));
  ASSERT_TRUE(exported.ok()) << exported.message;
  const std::vector<Image> layers = RenderWithNona(exported.pto, "tilted", 3);
  ASSERT_EQ(layers.size(), 3u);
  test::ExpectNeighbouringLayersAgree(layers, kMaxLayerOffsetPx);
}

}  // namespace
}  // namespace convexstitch
