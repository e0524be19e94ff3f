// End-to-end stitching against synthetic ground truth (known homographies / rotations).
#include "convexstitch/stitching/pipeline.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <set>
#include <utility>

#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"
#include "support/temp_dir_test.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// Alignment: the recovered per-image transform must transfer the image's own frame within
// 1 px RMS of the truth (the bound), after removing the gauge (the reference frame).
constexpr double kMaxFrameRmsPx = 1.0;
// Rendering: the panorama reproduces the source texture over the covered area. Bilinear
// resampling twice (views from the world, panorama from the views) and blending limit the
// PSNR; 25 dB still fails on any misalignment of more than ~1 px on this texture.
constexpr double kMinPanoramaPsnrDb = 25.0;
// Compositing the same inputs with a different multiband split (levels per tile): float
// rounding of the same pyramid sums in another order.
constexpr float kFineSplitTolerance = 1e-5f;

class PipelineTest : public test::TempDirTest {};

double FrameRms(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B, int w, int h) {
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i <= 10; ++i) {
    for (int j = 0; j <= 10; ++j) {
      const Eigen::Vector3d x(w * i / 10.0, h * j / 10.0, 1.0);
      sum += ((A * x).hnormalized() - (B * x).hnormalized()).squaredNorm();
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

TEST_F(PipelineTest, PlanarViewsRecoverKnownHomographies) {
  const test::PlanarViews truth = test::MakePlanarViews(4, 480, 360, 0.45, 11);
  const std::vector<std::string> paths = WriteViews(truth.views);
  StitchOptions options;
  options.alignment.auto_model = false;
  options.alignment.model = MotionModel::kPlanar;
  const StitchResult result = Stitch(paths, options);
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.panoramas.size(), 1u);
  const StitchPanorama& pano = result.panoramas[0];
  ASSERT_TRUE(pano.rendered) << pano.status_message;
  ASSERT_EQ(pano.images.size(), 4u);
  const int ref = pano.images[pano.alignment.reference_image];
  const Eigen::Matrix3d H_ref_from_world = truth.H_world_from_view[ref].inverse();
  // Remove the global gauge: the homography G that best maps the recovered reference plane
  // onto the true one over all frames (a DLT on grid points of every image), so that the error
  // of the reference image itself is not pushed onto the others.
  Points2 recovered_points, true_points;
  for (size_t k = 0; k < pano.images.size(); ++k) {
    const Eigen::Matrix3d expected = H_ref_from_world * truth.H_world_from_view[pano.images[k]];
    for (int i = 0; i <= 10; ++i) {
      for (int j = 0; j <= 10; ++j) {
        const Eigen::Vector3d x(480 * i / 10.0, 360 * j / 10.0, 1.0);
        recovered_points.push_back((pano.mapping.cameras[k].H_ref_from_image * x).hnormalized());
        true_points.push_back((expected * x).hnormalized());
      }
    }
  }
  const HomographySolverResult gauge = SolveHomographyDlt(recovered_points, true_points);
  ASSERT_TRUE(gauge.ok());
  for (size_t k = 0; k < pano.images.size(); ++k) {
    const int i = pano.images[k];
    SCOPED_TRACE("image " + std::to_string(i));
    const Eigen::Matrix3d expected = H_ref_from_world * truth.H_world_from_view[i];
    EXPECT_LT(FrameRms(gauge.H_dst_from_src * pano.mapping.cameras[k].H_ref_from_image, expected,
                       480, 360),
              kMaxFrameRmsPx);
  }
  // The panorama against the world texture over the covered area (alpha = 1, 3 px inside).
  const Image& out = pano.composed.panorama;
  const CanvasBounds& canvas = pano.composed.canvas;
  const int channels = out.channels - 1;
  double sum_sq = 0.0;
  long long count = 0;
  for (int y = 3; y < out.height_px - 3; ++y) {
    for (int x = 3; x < out.width_px - 3; ++x) {
      if (out.at(x, y, channels) < 1.0f || out.at(x - 3, y, channels) < 1.0f ||
          out.at(x + 3, y, channels) < 1.0f || out.at(x, y - 3, channels) < 1.0f ||
          out.at(x, y + 3, channels) < 1.0f) {
        continue;
      }
      const Eigen::Vector3d w =
          truth.H_world_from_view[ref] * Eigen::Vector3d(canvas.x0 + x, canvas.y0 + y, 1.0);
      for (int c = 0; c < channels; ++c) {
        const double d =
            out.at(x, y, c) - test::SampleBilinear(truth.world, w.x() / w.z(), w.y() / w.z(), c);
        sum_sq += d * d;
        ++count;
      }
    }
  }
  ASSERT_GT(count, 100000);
  const double psnr = 10.0 * std::log10(static_cast<double>(count) / sum_sq);
  EXPECT_GT(psnr, kMinPanoramaPsnrDb);
}

// Every camera's focal within `max_focal_relative_error` of the truth, and the relative
// rotation of each consecutive pair of the panorama's images within `max_relative_rotation_deg`.
void ExpectCamerasNearTheTruth(const StitchPanorama& pano,
                               const test::RotationViews& truth,
                               double max_focal_relative_error,
                               double max_relative_rotation_deg) {
  for (size_t k = 0; k < pano.images.size(); ++k) {
    EXPECT_NEAR(pano.mapping.cameras[k].focal_px / truth.focal_px, 1.0, max_focal_relative_error);
  }
  for (size_t a = 0; a + 1 < pano.images.size(); ++a) {
    const int i = pano.images[a], j = pano.images[a + 1];
    const Eigen::Matrix3d rel_truth =
        truth.R_camera_from_world[j] * truth.R_camera_from_world[i].transpose();
    const Eigen::Matrix3d rel = pano.mapping.cameras[a + 1].R_camera_from_ref *
                                pano.mapping.cameras[a].R_camera_from_ref.transpose();
    const double angle_deg =
        Eigen::AngleAxisd(rel * rel_truth.transpose()).angle() * 180.0 / 3.14159265358979;
    EXPECT_LT(angle_deg, max_relative_rotation_deg) << "pair " << i << "-" << j;
  }
}

TEST_F(PipelineTest, RotatingCameraRecoversFocalAndRotations) {
  constexpr double kMaxFocalRelativeError = 0.02;
  constexpr double kMaxRelativeRotationDeg = 0.3;
  const test::RotationViews truth = test::MakeRotationViews(5, 480, 360, 50.0, 20.0, 2.0, 12);
  const std::vector<std::string> paths = WriteViews(truth.views);
  const StitchResult result = Stitch(paths);  // Default: auto model.
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.panoramas.size(), 1u);
  const StitchPanorama& pano = result.panoramas[0];
  ASSERT_TRUE(pano.rendered) << pano.status_message;
  EXPECT_EQ(pano.alignment.model, MotionModel::kRotation) << pano.alignment.model_reason;
  ASSERT_EQ(pano.images.size(), 5u);
  ExpectCamerasNearTheTruth(pano, truth, kMaxFocalRelativeError, kMaxRelativeRotationDeg);
  // The spherical panorama against the texture (through the recovered mapping and the true
  // cameras).
  const CanvasBounds& canvas = pano.composed.canvas;
  const test::TruthPsnr truth_psnr =
      test::RotationPanoramaPsnr(pano.composed.panorama, pano.mapping, pano.images,
                                 Eigen::Vector2d(canvas.x0, canvas.y0), truth);
  ASSERT_GT(truth_psnr.num_samples, 50000);
  EXPECT_GT(truth_psnr.psnr_db, kMinPanoramaPsnrDb);
}

TEST_F(PipelineTest, OutputIsBitIdenticalAcrossRunsAndThreadCounts) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 21);
  const std::vector<std::string> paths = WriteViews(truth.views);
  StitchOptions one;
  one.num_threads = 1;
  StitchOptions two = one;
  two.num_threads = 2;
  const StitchResult a = Stitch(paths, one);
  const StitchResult b = Stitch(paths, one);
  const StitchResult c = Stitch(paths, two);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_TRUE(a.panoramas[0].rendered);
  EXPECT_EQ(a.panoramas[0].composed.panorama.pixels, b.panoramas[0].composed.panorama.pixels);
  EXPECT_EQ(a.panoramas[0].composed.panorama.pixels, c.panoramas[0].composed.panorama.pixels);
}

// The full-resolution inputs are kept from loading when their codes fit an eighth of the
// budget, else read again through a cache of the busiest row of tiles (at least 16 MB, at most
// a quarter of the budget); the panorama does not depend on which.
TEST_F(PipelineTest, KeptAndCachedInputsGiveTheSamePanorama) {
  constexpr int kW = 1024, kH = 960;  // 3 x 2.95 MB of 8-bit RGB codes: 8.85 MB.
  const test::PlanarViews truth = test::MakePlanarViews(3, kW, kH, 0.5, 31);
  const std::vector<std::string> paths = WriteViews(truth.views);
  const double codes_mb = 3.0 * kW * kH * 3 / 1e6;
  StitchOptions roomy;
  roomy.memory_budget_mb = 1024.0;  // An eighth: 128 MB.
  StitchOptions tight = roomy;
  tight.memory_budget_mb = 64.0;  // An eighth: 8 MB; a quarter: 16 MB.
  const StitchResult kept = Stitch(paths, roomy);
  const StitchResult cached = Stitch(paths, tight);
  ASSERT_TRUE(kept.ok() && cached.ok()) << kept.message << " / " << cached.message;
  const StitchPanorama& a = kept.panoramas[0];
  const StitchPanorama& b = cached.panoramas[0];
  ASSERT_TRUE(a.rendered && b.rendered) << a.status_message << " / " << b.status_message;
  EXPECT_TRUE(a.inputs_kept);
  EXPECT_DOUBLE_EQ(a.inputs_mb, codes_mb);
  EXPECT_FALSE(b.inputs_kept);
  EXPECT_DOUBLE_EQ(b.inputs_mb, 16.0);
  // Kept inputs are not decoded again. The 16 MB cache holds all three views (8.85 MB): each
  // strip is decoded exactly once, by the first pass that reads it.
  EXPECT_EQ(a.inputs_decoded_mb, 0.0);
  EXPECT_DOUBLE_EQ(b.inputs_decoded_mb, codes_mb);
  // The smaller budget also moves the multiband split (K = 3 instead of 2 levels per tile):
  // the same sums in another order (compose_test: FineLevelSplitFollowsTheBudgetNotTheResult).
  EXPECT_NE(a.composed.fine_levels, b.composed.fine_levels);
  const std::vector<float>& pa = a.composed.panorama.pixels;
  const std::vector<float>& pb = b.composed.panorama.pixels;
  ASSERT_EQ(pa.size(), pb.size());
  float max_error = 0.0f;
  for (std::size_t k = 0; k < pa.size(); ++k)
    max_error = std::max(max_error, std::abs(pa[k] - pb[k]));
  EXPECT_LE(max_error, kFineSplitTolerance);
}

TEST_F(PipelineTest, DisjointGroupsBecomeSeparatePanoramas) {
  const test::PlanarViews first = test::MakePlanarViews(2, 320, 240, 0.5, 31);
  const test::PlanarViews second = test::MakePlanarViews(2, 320, 240, 0.5, 32);
  std::vector<Image> views = first.views;
  views.insert(views.end(), second.views.begin(), second.views.end());
  const StitchResult result = Stitch(WriteViews(views));
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.panoramas.size(), 2u);
  EXPECT_EQ(result.panoramas[0].images, (std::vector<int>{0, 1}));
  EXPECT_EQ(result.panoramas[1].images, (std::vector<int>{2, 3}));
  EXPECT_EQ(result.panoramas[1].name, ".1");
}

TEST_F(PipelineTest, CanvasOverBudgetIsNotRendered) {
  const test::PlanarViews truth = test::MakePlanarViews(2, 320, 240, 0.5, 41);
  StitchOptions options;
  options.max_megapixels = 0.05;  // The canvas is about 0.1 MP.
  const StitchResult result = Stitch(WriteViews(truth.views), options);
  EXPECT_FALSE(result.ok());
  ASSERT_EQ(result.panoramas.size(), 1u);
  EXPECT_FALSE(result.panoramas[0].rendered);
  EXPECT_NE(result.panoramas[0].status_message.find("budget"), std::string::npos);
  // Issue 16: a budget status, not no_consensus; the other model was tried and both attempts
  // are named; every image of the panorama says why it was left out.
  EXPECT_EQ(result.status, Status::kOverBudget) << result.message;
  EXPECT_NE(result.message.find("planar model"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find("then the rotation model"), std::string::npos) << result.message;
  for (const StitchInputReport& in : result.inputs) {
    EXPECT_FALSE(in.used);
    EXPECT_NE(in.reason.find("was not rendered"), std::string::npos) << in.reason;
    EXPECT_NE(in.reason.find("budget"), std::string::npos) << in.reason;
  }
}

// Views of MakeRotationViews (480 x 360, principal point at the centre) cut out of views
// rendered larger, at their top-left corner: the principal point is then `offset_px` (and
// 0.75 of it vertically) right of and below the image centre, which the rotation model
// assumes; the planar model's homographies absorb it.
std::vector<Image> OffCentreRotationViews(
    int num_views, double yaw_step_deg, int offset_px, std::uint64_t seed, double* focal_px) {
  const int offset_y = offset_px * 3 / 4;
  const test::RotationViews rendered = test::MakeRotationViews(
      num_views, 480 + 2 * offset_px, 360 + 2 * offset_y, 60.0, yaw_step_deg, 1.0, seed);
  *focal_px = rendered.focal_px;
  std::vector<Image> views;
  for (const Image& big : rendered.views) {
    Image view = Image::Zeros(480, 360, big.channels, big.source_format);
    for (int y = 0; y < 360; ++y) {
      for (int x = 0; x < 480; ++x) {
        for (int c = 0; c < big.channels; ++c) view.at(x, y, c) = big.at(x, y, c);
      }
    }
    views.push_back(std::move(view));
  }
  return views;
}

// The spherical canvas of a yaw sweep: (span + hfov) f wide, about vfov f high.
void ExpectSphericalCanvas(const StitchPanorama& pano,
                           int num_views,
                           double yaw_step_deg,
                           double focal_px) {
  // The off-centre principal point biases the focal by up to 6 %; the views' pitch jitter of
  // +-1 deg adds up to 2 deg of height.
  constexpr double kMaxCanvasRelativeError = 0.1;
  const double pitch_slack_px = 2.0 * focal_px * M_PI / 180.0;
  const double hfov = 2.0 * std::atan(240.0 / focal_px);
  const double vfov = 2.0 * std::atan(180.0 / focal_px);
  const double width = focal_px * ((num_views - 1) * yaw_step_deg * M_PI / 180.0 + hfov);
  EXPECT_NEAR(pano.composed.canvas.width_px, width, kMaxCanvasRelativeError * width);
  EXPECT_NEAR(pano.composed.canvas.height_px, focal_px * vfov,
              kMaxCanvasRelativeError * focal_px * vfov + pitch_slack_px);
}

// Issue 16: rotating sets whose principal point is off the centre (the planar model fits them
// better: cut-out views, as handheld photos' lenses are never quite centred), of 5 and 2
// images, and one whose planar canvas is strongly distorted: auto picks rotation and renders,
// with a canvas of the true sweep's size and an alignment error small next to the image.
TEST_F(PipelineTest, RotatingSetsPickRotation) {
  struct Case {
    int num_views;
    double yaw_step_deg;
    int offset_px;
    const char* reason;  // In the model reason.
  };
  // The third: the rotation RMS is over 1.5 x the planar one + 0.5 px, but the planar canvas
  // is 2.35 x the inputs' area with a stretch of 2.72.
  for (const Case& c :
       {Case{5, 30.0, 12, "auto: rotation (RMS"}, Case{2, 30.0, 12, "auto: rotation (RMS"},
        Case{5, 20.0, 48, "planar model distorts strongly"}}) {
    const int num_views = c.num_views;
    SCOPED_TRACE(std::to_string(num_views) + " views");
    double focal_px = 0.0;
    const std::vector<Image> views =
        OffCentreRotationViews(num_views, c.yaw_step_deg, c.offset_px, 61, &focal_px);
    const StitchResult result = Stitch(WriteViews(views));
    ASSERT_TRUE(result.ok()) << result.message;
    const StitchPanorama& pano = result.panoramas[0];
    ASSERT_TRUE(pano.rendered) << pano.status_message;
    EXPECT_EQ(pano.images.size(), static_cast<size_t>(num_views));
    EXPECT_EQ(pano.alignment.model, MotionModel::kRotation) << pano.alignment.model_reason;
    EXPECT_NE(pano.alignment.model_reason.find(c.reason), std::string::npos)
        << pano.alignment.model_reason;
    EXPECT_LT(pano.alignment.rms_error_final_px, 0.005 * 600.0);
    ExpectSphericalCanvas(pano, num_views, c.yaw_step_deg, focal_px);
    std::printf("[ reason   ] %s; canvas %d x %d, RMS %.2f px\n",
                pano.alignment.model_reason.c_str(), pano.composed.canvas.width_px,
                pano.composed.canvas.height_px, pano.alignment.rms_error_final_px);
  }
}

// Issue 16: a rotating set of six views with an object that moves on its own (a boat crossing
// the bay: the same textured patch, drifting 50 px per view in the image, so in the world it
// moves against the sweep). Its matches agree with no camera motion; auto still picks rotation,
// places every view, recovers the focal and the relative rotations, and the canvas is the
// true sweep's.
TEST_F(PipelineTest, MovingObjectsLeaveTheRotationModelAndItsCanvasIntact) {
  constexpr double kMaxFocalRelativeError = 0.02;
  constexpr double kMaxRelativeRotationDeg = 0.3;
  constexpr int kNumViews = 6;
  constexpr double kYawStepDeg = 20.0;
  test::RotationViews truth =
      test::MakeRotationViews(kNumViews, 480, 360, 50.0, kYawStepDeg, 1.0, 64);
  const Image boat = test::MakeTexture(120, 70, 65);
  for (int k = 0; k < kNumViews; ++k) {
    Image& view = truth.views[k];
    const int x0 = 60 + 50 * k, y0 = 230;
    for (int y = 0; y < boat.height_px; ++y) {
      for (int x = 0; x < boat.width_px; ++x) {
        for (int c = 0; c < view.channels; ++c) view.at(x0 + x, y0 + y, c) = boat.at(x, y, c);
      }
    }
  }
  const StitchResult result = Stitch(WriteViews(truth.views));
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.panoramas.size(), 1u);
  const StitchPanorama& pano = result.panoramas[0];
  ASSERT_TRUE(pano.rendered) << pano.status_message;
  ASSERT_EQ(pano.images.size(), static_cast<size_t>(kNumViews));
  EXPECT_EQ(pano.alignment.model, MotionModel::kRotation) << pano.alignment.model_reason;
  ExpectCamerasNearTheTruth(pano, truth, kMaxFocalRelativeError, kMaxRelativeRotationDeg);
  // Centred principal point: the canvas bound of ExpectSphericalCanvas holds with room.
  ExpectSphericalCanvas(pano, kNumViews, kYawStepDeg, truth.focal_px);
  std::printf("[ moving   ] %s; canvas %d x %d, RMS %.2f px\n", pano.alignment.model_reason.c_str(),
              pano.composed.canvas.width_px, pano.composed.canvas.height_px,
              pano.alignment.rms_error_final_px);
}

// Issue 16, item 2: a two-image set of JPEGs whose EXIF tags give the true focal (35 mm
// equivalent, rounded to whole mm as EXIF stores it, or focal length and focal plane
// resolution), or one 15 % too long but plausible: focal_sources says exif, auto picks
// rotation, the bundle adjustment ends within 1 % of the true focal and the canvas is the
// true sweep's.
TEST_F(PipelineTest, TwoImageSetStartsFromTheExifFocal) {
  constexpr double kMaxFocalRelativeError = 0.01;
  constexpr double kYawStepDeg = 25.0;
  const test::RotationViews truth =
      test::MakeRotationViews(2, 480, 360, 50.0, kYawStepDeg, 1.0, 63);
  const double diagonal_px = std::hypot(480.0, 360.0);
  struct Case {
    const char* name;
    double factor;     // EXIF focal / true focal.
    bool focal_plane;  // Else the 35 mm equivalent.
  };
  for (const Case& c :
       {Case{"35 mm equivalent", 1.0, false}, Case{"focal plane resolution", 1.0, true},
        Case{"15 % too long", 1.15, true}}) {
    SCOPED_TRACE(c.name);
    double exif_px = c.factor * truth.focal_px;
    SaveImageOptions save;
    if (c.focal_plane) {
      const float focal_mm = 5.0f;
      const float px_per_mm = static_cast<float>(exif_px / focal_mm);
      const std::uint16_t mm_unit = 4;
      save.attributes = {
          {"Exif:FocalLength", "float", std::vector<unsigned char>(4)},
          {"Exif:FocalPlaneXResolution", "float", std::vector<unsigned char>(4)},
          {"Exif:FocalPlaneResolutionUnit", "uint16", std::vector<unsigned char>(2)}};
      std::memcpy(save.attributes[0].value.data(), &focal_mm, 4);
      std::memcpy(save.attributes[1].value.data(), &px_per_mm, 4);
      std::memcpy(save.attributes[2].value.data(), &mm_unit, 2);
    } else {
      const auto f35 =
          static_cast<std::uint16_t>(std::lround(exif_px * kFullFrameDiagonalMm / diagonal_px));
      exif_px = f35 * diagonal_px / kFullFrameDiagonalMm;
      save.attributes = {{"Exif:FocalLengthIn35mmFilm", "uint16", std::vector<unsigned char>(2)}};
      std::memcpy(save.attributes[0].value.data(), &f35, 2);
    }
    std::vector<std::string> paths;
    for (size_t i = 0; i < truth.views.size(); ++i) {
      paths.push_back((dir_ / (std::string(c.focal_plane ? "plane" : "equivalent") +
                               std::to_string(static_cast<int>(100 * c.factor)) + "_" +
                               std::to_string(i) + ".jpg"))
                          .string());
      ASSERT_TRUE(SaveImage(paths.back(), truth.views[i], save).ok());
    }
    const StitchResult result = Stitch(paths);
    ASSERT_TRUE(result.ok()) << result.message;
    for (const StitchInputReport& in : result.inputs) {
      EXPECT_NEAR(in.exif_focal_px, exif_px, 1e-4 * exif_px) << in.exif_focal_note;
    }
    ASSERT_EQ(result.panoramas.size(), 1u);
    const StitchPanorama& pano = result.panoramas[0];
    ASSERT_TRUE(pano.rendered) << pano.status_message;
    EXPECT_EQ(pano.alignment.model, MotionModel::kRotation) << pano.alignment.model_reason;
    EXPECT_EQ(pano.alignment.focal_sources,
              (std::vector<FocalSource>{FocalSource::kExif, FocalSource::kExif}));
    for (const ImageCamera& cam : pano.mapping.cameras) {
      EXPECT_NEAR(cam.focal_px / truth.focal_px, 1.0, kMaxFocalRelativeError);
    }
    ExpectSphericalCanvas(pano, 2, kYawStepDeg, truth.focal_px);
    std::printf("[ exif     ] %s: EXIF %.1f px, final %.1f px (truth %.1f); %s; canvas %d x %d\n",
                c.name, exif_px, pano.mapping.cameras[0].focal_px, truth.focal_px,
                pano.alignment.model_reason.c_str(), pano.composed.canvas.width_px,
                pano.composed.canvas.height_px);
  }
}

// Issue 16, item 1: when the model auto chooses cannot be rendered within the budget, the
// other one is: a rotating set with a principal point far off the centre (rotation RMS beyond
// 0.5 % of the diagonal, so auto picks planar) whose planar canvas (1498 x 621 px) exceeds
// the budget that the rotation model's (about 970 x 370 px) fits.
TEST_F(PipelineTest, FallsBackToTheOtherModelWhenTheCanvasExceedsTheBudget) {
  double focal_px = 0.0;
  const std::vector<Image> views = OffCentreRotationViews(5, 30.0, 48, 62, &focal_px);
  StitchOptions options;
  options.max_megapixels = 0.7;
  const StitchResult result = Stitch(WriteViews(views), options);
  ASSERT_TRUE(result.ok()) << result.message;
  const StitchPanorama& pano = result.panoramas[0];
  ASSERT_TRUE(pano.rendered) << pano.status_message;
  // Three consecutive views overlap enough to be matched (the cut-outs narrow the overlaps).
  ASSERT_EQ(pano.images.size(), 3u);
  EXPECT_EQ(pano.images[2] - pano.images[0], 2);
  EXPECT_EQ(pano.alignment.model, MotionModel::kRotation) << pano.alignment.model_reason;
  EXPECT_NE(pano.alignment.model_reason.find("because the planar model cannot be rendered"),
            std::string::npos)
      << pano.alignment.model_reason;
  EXPECT_NE(pano.alignment.model_reason.find("budget"), std::string::npos);
  // The rotation fit comes from the auto run (AlignmentResult::other_model): one alignment run
  // per panorama (the two views left over form another), none for the fallback.
  EXPECT_EQ(std::count_if(result.timings.begin(), result.timings.end(),
                          [](const StitchStageTiming& t) { return t.stage == "align"; }),
            static_cast<std::ptrdiff_t>(result.panoramas.size()));
  ExpectSphericalCanvas(pano, 3, 30.0, focal_px);
  std::printf("[ reason   ] %s; canvas %d x %d, RMS %.2f px\n", pano.alignment.model_reason.c_str(),
              pano.composed.canvas.width_px, pano.composed.canvas.height_px,
              pano.alignment.rms_error_final_px);
}

TEST_F(PipelineTest, FeatureMasksLimitDetectionAndBadMasksLeaveTheirImageOut) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 21);
  const std::vector<std::string> paths = WriteViews(truth.views);
  const StitchResult unmasked = Stitch(paths);
  ASSERT_TRUE(unmasked.ok()) << unmasked.message;

  // View 0: features only on its right three quarters (a grey 3-channel file: channel 0
  // counts). View 2: a mask of the wrong size.
  Image quarter = Image::Zeros(320, 240, 3, PixelFormat::kUInt8);
  for (int y = 0; y < 240; ++y) {
    for (int x = 80; x < 320; ++x) {
      for (int c = 0; c < 3; ++c) quarter.at(x, y, c) = 1.0f;
    }
  }
  const std::string quarter_path = (dir_ / "mask0.png").string();
  ASSERT_TRUE(SaveImage(quarter_path, quarter).ok());
  const std::string small_path = (dir_ / "mask2.png").string();
  ASSERT_TRUE(SaveImage(small_path, Image::Zeros(100, 80, 1, PixelFormat::kUInt8)).ok());
  StitchOptions options;
  options.mask_paths = {quarter_path, "", small_path};
  const StitchResult masked = Stitch(paths, options);
  ASSERT_TRUE(masked.ok()) << masked.message;
  EXPECT_LT(masked.inputs[0].num_features, unmasked.inputs[0].num_features);
  EXPECT_GT(masked.inputs[0].num_features, unmasked.inputs[0].num_features / 2);
  EXPECT_EQ(masked.inputs[1].num_features, unmasked.inputs[1].num_features);
  EXPECT_FALSE(masked.inputs[2].used);
  EXPECT_EQ(masked.inputs[2].reason,
            "mask " + small_path + " is 100x80 px but the image is 320x240 px");
  ASSERT_EQ(masked.panoramas.size(), 1u);
  EXPECT_EQ(masked.panoramas[0].images, (std::vector<int>{0, 1}));

  // An unreadable mask also leaves its image out, with the loader's reason.
  options.mask_paths = {"", "", (dir_ / "missing.png").string()};
  const StitchResult missing = Stitch(paths, options);
  ASSERT_TRUE(missing.ok()) << missing.message;
  EXPECT_EQ(missing.inputs[2].reason.rfind("mask " + options.mask_paths[2] + ": ", 0), 0u)
      << missing.inputs[2].reason;
  // A list of the wrong length is a programmer error.
  options.mask_paths = {""};
  EXPECT_THROW(Stitch(paths, options), PreconditionError);
}

TEST_F(PipelineTest, PanoramaMetadataIsTheFirstImagesPlusSoftware) {
  const test::PlanarViews truth = test::MakePlanarViews(2, 320, 240, 0.5, 31);
  std::vector<std::string> paths;
  for (size_t i = 0; i < truth.views.size(); ++i) {
    SaveImageOptions save;
    save.metadata = {{"Make", "Cam" + std::to_string(i)},
                     {"Model", "M" + std::to_string(i)},
                     {"Software", "OtherTool"}};  // Replaced by ours.
    paths.push_back((dir_ / ("view" + std::to_string(i) + ".jpg")).string());
    ASSERT_TRUE(SaveImage(paths.back(), truth.views[i], save).ok());
  }
  const StitchResult result = Stitch(paths);
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_TRUE(result.panoramas[0].rendered);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"Make", "Cam0"}, {"Model", "M0"}, {"Software", "convexstitch"}};
  EXPECT_EQ(result.panoramas[0].metadata, expected);
}

TEST_F(PipelineTest, ManyImagesMatchOnlyCandidatePairsAndStillConnect) {
  // 8 views in a row, each overlapping its neighbours by 60 % (at 400 x 300 px: smaller or
  // less overlapping views of this texture have too few features to connect the row even when
  // all pairs are matched). With 2 candidates per image all 28 pairs would exceed 8 x 2, so
  // Brown & Lowe's candidates are matched instead, and they still chain the row into one
  // panorama.
  constexpr int kViews = 8, kCandidates = 2;
  const test::PlanarViews truth = test::MakePlanarViews(kViews, 400, 300, 0.6, 51);
  const std::vector<std::string> paths = WriteViews(truth.views);
  StitchOptions options;
  options.match_candidates = kCandidates;
  const StitchResult result = Stitch(paths, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.pair_selection, PairSelection::kCandidates);
  EXPECT_LE(result.pairs.size(), static_cast<std::size_t>(kViews * kCandidates));
  std::set<std::pair<int, int>> matched;
  for (const StitchPairReport& pair : result.pairs) matched.insert({pair.image_a, pair.image_b});
  for (int i = 0; i + 1 < kViews; ++i) EXPECT_TRUE(matched.count({i, i + 1})) << i;
  EXPECT_TRUE(std::any_of(result.timings.begin(), result.timings.end(),
                          [](const StitchStageTiming& t) { return t.stage == "candidate-pairs"; }));
  ASSERT_EQ(result.panoramas.size(), 1u);
  EXPECT_TRUE(result.panoramas[0].rendered) << result.panoramas[0].status_message;
  EXPECT_EQ(result.panoramas[0].images.size(), static_cast<std::size_t>(kViews));

  // Up to 2 x 6 + 1 = 13 images the default matches every pair, as before; so does 0. (A tiny
  // canvas budget skips compositing: only the pairs are looked at.)
  StitchOptions defaults;
  defaults.max_megapixels = 1e-6;
  for (const int candidates : {StitchOptions{}.match_candidates, 0}) {
    defaults.match_candidates = candidates;
    const StitchResult all = Stitch(paths, defaults);
    EXPECT_EQ(all.pair_selection, PairSelection::kAllPairs);
    EXPECT_EQ(all.pairs.size(), static_cast<std::size_t>(kViews * (kViews - 1) / 2));
  }
  StitchOptions bad;
  bad.match_candidates = -1;
  EXPECT_FALSE(bad.Validate(nullptr));
}

}  // namespace
}  // namespace convexstitch
