// Compositing against synthetic ground truth: views cut from a procedural "world" image with
// known homographies are composed back onto the world's own frame, so the panorama, its
// canvas and its coverage can be compared with the world pixel by pixel.
#include "convexstitch/stitching/compose.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/core/thread_pool.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/camera.h"
#include "io/io_test_util.h"

namespace convexstitch {
namespace {

// Two bilinear resamplings (world -> view when rendering, view -> canvas when composing) of a
// texture whose finest sinusoid has a 23 px period and whose edges are ~2 px wide: the error is
// a few 1e-3 on the texture and up to ~0.02 on the edges, i.e. PSNR in the mid 40s dB. 35 dB
// leaves room for the blending and still fails on any misregistration by a pixel.
constexpr double kMinPsnrDb = 35.0;
// ComputeCanvas rounds the analytic bounds to pixel centres: at most one pixel apart.
constexpr int kCanvasTolerancePx = 1;
// Coverage is compared with the analytic union of the footprints except in a band this wide
// around each footprint border (bilinear footprints and rounding of the border pixel).
constexpr double kCoverageBandPx = 2.0;
// With the prior relaxed (gain_sigma_gain = 1) the B&L gains leave ~0.2 % of a mismatch; 3 %
// is the requirement, with margin for the texture differences inside overlap cells.
constexpr double kGainRatioTolerance = 0.03;
// With the standard prior (sigma_g = 0.1, sigma_N = 10/255) B&L leave about
// 1 / (1 + 4 I^2 sigma_g^2 / sigma_N^2) ~ 20 % of a pairwise mismatch at I ~ 0.4 (see
// compose.h), and the chain 0-1-2 accumulates it: the 25 % step 0-1 comes out ~6 % off, the
// 50 % span 0-2 ~11 %. Asserted: under-corrected by at most this fraction of the mismatch.
constexpr double kDefaultPriorResidualFraction = 0.3;
// cv::remap quantizes bilinear weights to 1/32 of a source pixel: a position error of up to
// 1/64 source px, times the slope of the linear test signal.
constexpr double kRemapPositionErrorSourcePx = 1.0 / 64.0;
// Float32 rounding of pyramid sums and products, values in [0, 1].
constexpr float kFloatSumTolerance = 1e-5f;
// Tiled vs single-tile rendering: float rounding of pyramid sums at different offsets only.
constexpr float kTiledTolerance = 1e-5f;
// Different fine/coarse splits (K levels per tile): the same sums in another order.
constexpr float kFineSplitTolerance = 1e-5f;
// The decoded-pixel cache's eviction is not exactly least-recently-used: the pipeline's slack
// over ComposeRowBandMegabytes (kCacheSlack in stitching/memory_plan.h).
constexpr double kRowBandCacheSlack = 1.25;
// Passes that read every input: seam images, pass 1 (coarse Gaussians), pass 2 (rendering).
constexpr double kInputReadingPasses = 3.0;
// Seam images from a half-resolution preview instead of the source: both are area means per
// cell, over slightly different areas; the gains move by this much at most.
constexpr double kPreviewGainTolerance = 0.01;
// The ghost disc is 1.0, the world at most 0.8 (+ bilinear blur at the disc's edge).
constexpr float kGhostBrightThreshold = 0.9f;
// A seam "keeps the disc whole" when at most this fraction of it is on the other side.
constexpr double kGhostWholeFraction = 0.05;

struct Scene {
  Image world;  // RGB, float, surface frame = world pixels.
  std::vector<Eigen::Matrix3d> world_from_view;
  std::vector<Image> views;
  PanoramaMapping mapping;

  std::vector<const Image*> ViewPointers() const {
    std::vector<const Image*> pointers;
    for (const Image& view : views) pointers.push_back(&view);
    return pointers;
  }
};

// Smooth RGB texture (sinusoids with 23-79 px periods) plus soft straight edges, in [0.1, 0.8]
// so that gains up to 1.2 never saturate.
float WorldValue(double x, double y, int channel) {
  constexpr double kTwoPi = 6.283185307179586;
  const double phase = 1.7 * channel;
  double value = 0.45;
  value += 0.12 * std::sin(kTwoPi * (x / 37.0 + y / 53.0) + phase);
  value += 0.08 * std::sin(kTwoPi * (x / 23.0 - y / 41.0) + 2.0 * phase);
  value += 0.05 * std::cos(kTwoPi * (x / 79.0) + y / 61.0 * kTwoPi + 0.5 * phase);
  // Edges about 2 px wide: a bright band and a diagonal step.
  value += 0.04 * std::tanh((x * 0.8 + y * 0.6 - 151.0) / 1.0);
  value += 0.04 * std::tanh((std::fmod(x + 2.0 * y, 97.0) - 48.5) / 1.0) * (channel == 1 ? 1 : -1);
  return static_cast<float>(value);
}

float Bilinear(const Image& image, double x, double y, int channel) {
  const int ix = std::clamp(static_cast<int>(std::floor(x)), 0, image.width_px - 2);
  const int iy = std::clamp(static_cast<int>(std::floor(y)), 0, image.height_px - 2);
  const double fx = x - ix, fy = y - iy;
  const double v =
      (1 - fy) * ((1 - fx) * image.at(ix, iy, channel) + fx * image.at(ix + 1, iy, channel)) +
      fy * ((1 - fx) * image.at(ix, iy + 1, channel) + fx * image.at(ix + 1, iy + 1, channel));
  return static_cast<float>(v);
}

Point2 Apply(const Eigen::Matrix3d& H, const Point2& p) {
  return (H * p.homogeneous()).hnormalized();
}

// Three overlapping views (rotation, scale, perspective), side by side: 0-1 and 1-2 overlap by
// ~30 % of a view, 0-2 do not. `scale` enlarges everything (1 = 160 x 120 px views).
Scene MakeScene(double scale, const std::vector<double>& view_gains = {1.0, 1.0, 1.0}) {
  Scene scene;
  const int view_w = static_cast<int>(160 * scale), view_h = static_cast<int>(120 * scale);
  const int world_w = static_cast<int>(440 * scale), world_h = static_cast<int>(200 * scale);
  scene.world = Image::Zeros(world_w, world_h, 3);
  for (int y = 0; y < world_h; ++y) {
    for (int x = 0; x < world_w; ++x) {
      for (int c = 0; c < 3; ++c) scene.world.at(x, y, c) = WorldValue(x, y, c);
    }
  }
  struct Pose {
    double tx, ty, angle, zoom, px, py;
  };
  const Pose poses[3] = {{20, 20, 0.0, 1.0, 0.0, 0.0},
                         {130, 35, 0.05, 1.05, 0.0, 0.0},
                         {245, 25, -0.04, 0.95, 1.5e-4, -1.0e-4}};
  for (int i = 0; i < 3; ++i) {
    const Pose& p = poses[i];
    Eigen::Matrix3d H;
    H << p.zoom * std::cos(p.angle), -p.zoom * std::sin(p.angle), p.tx * scale,
        p.zoom * std::sin(p.angle), p.zoom * std::cos(p.angle), p.ty * scale, p.px / scale,
        p.py / scale, 1.0;
    scene.world_from_view.push_back(H);
    Image view = Image::Zeros(view_w, view_h, 3);
    for (int y = 0; y < view_h; ++y) {
      for (int x = 0; x < view_w; ++x) {
        const Point2 w = Apply(H, Point2(x, y));
        EXPECT_TRUE(w.x() >= 0 && w.y() >= 0 && w.x() <= world_w - 1 && w.y() <= world_h - 1);
        for (int c = 0; c < 3; ++c) {
          view.at(x, y, c) =
              static_cast<float>(view_gains[i]) * Bilinear(scene.world, w.x(), w.y(), c);
        }
      }
    }
    scene.views.push_back(std::move(view));
    ImageCamera camera;
    camera.H_ref_from_image = H;
    scene.mapping.cameras.push_back(camera);
    scene.mapping.image_sizes.push_back({view_w, view_h});
  }
  scene.mapping.model = MotionModel::kPlanar;
  scene.mapping.projection = ProjectionKind::kPlane;
  scene.mapping.scale = 1.0;
  return scene;
}

// Signed distance of an image point to the image's pixel-area border (positive inside).
double InsideDistance(const Point2& p, int width, int height) {
  return std::min({p.x() + 0.5, width - 0.5 - p.x(), p.y() + 0.5, height - 0.5 - p.y()});
}

// Analytic coverage of canvas pixel (u, v): +1 surely covered, -1 surely not, 0 in the band.
int AnalyticCoverage(const Scene& scene, const CanvasBounds& canvas, int u, int v) {
  const Point2 s(canvas.x0 + u, canvas.y0 + v);
  bool inner = false, outer = false;
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    const Point2 p = Apply(scene.world_from_view[i].inverse(), s);
    const double d = InsideDistance(p, scene.views[i].width_px, scene.views[i].height_px);
    inner = inner || d >= kCoverageBandPx;
    outer = outer || d > -kCoverageBandPx;
  }
  return inner ? 1 : (outer ? 0 : -1);
}

// PSNR (peak 1) of the colour channels against the world over surely covered pixels.
double PsnrAgainstWorld(const Scene& scene, const ComposeResult& composed) {
  const Image& pano = composed.panorama;
  double squared = 0.0;
  long long count = 0;
  for (int v = 0; v < pano.height_px; ++v) {
    for (int u = 0; u < pano.width_px; ++u) {
      if (AnalyticCoverage(scene, composed.canvas, u, v) != 1) continue;
      const int wx = static_cast<int>(composed.canvas.x0) + u;
      const int wy = static_cast<int>(composed.canvas.y0) + v;
      for (int c = 0; c < 3; ++c) {
        const double e = pano.at(u, v, c) - scene.world.at(wx, wy, c);
        squared += e * e;
        ++count;
      }
    }
  }
  EXPECT_GT(count, 0);
  return 10.0 * std::log10(1.0 / (squared / static_cast<double>(count)));
}

// Largest |a - b| over the samples of two images of one shape.
float MaxAbsDifference(const Image& a, const Image& b) {
  float max_error = 0.0f;
  for (std::size_t k = 0; k < a.pixels.size(); ++k) {
    max_error = std::max(max_error, std::abs(a.pixels[k] - b.pixels[k]));
  }
  return max_error;
}

ComposeResult ComposeScene(const Scene& scene,
                           const ComposeOptions& options,
                           const ComposeResources& resources = {}) {
  const CanvasResult canvas = ComputeCanvas(scene.mapping);
  EXPECT_TRUE(canvas.ok()) << canvas.message;
  return Compose(scene.ViewPointers(), scene.mapping, canvas.bounds, options, resources);
}

TEST(ComposeOptions, DefaultsAreValidAndBadValuesAreRejected) {
  std::string why;
  EXPECT_TRUE(ComposeOptions{}.Validate(&why)) << why;
  EXPECT_EQ(ComposeOptions{}.blend, BlendMode::kMultiband);
  EXPECT_EQ(ComposeOptions{}.seam_megapixels, 0.1);
  ComposeOptions bad;
  bad.num_bands = -1;
  EXPECT_FALSE(bad.Validate(&why));
  EXPECT_NE(why.find("num_bands"), std::string::npos);
  bad = {};
  bad.seam_megapixels = 0.0;
  EXPECT_FALSE(bad.Validate(&why));
  EXPECT_TRUE(ComposeResources{}.Validate(&why)) << why;
  ComposeResources bad_resources;
  bad_resources.memory_budget_mb = 0.0;
  EXPECT_FALSE(bad_resources.Validate(&why));
  EXPECT_NE(why.find("memory_budget_mb"), std::string::npos);
  EXPECT_EQ(ComposeScene(MakeScene(0.5), ComposeOptions{}, bad_resources).status,
            Status::kInvalidOptions);
  bad = {};
  bad.gain_sigma_gain = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(bad.Validate(&why));
  const Scene scene = MakeScene(0.5);
  const ComposeResult result = ComposeScene(scene, bad);
  EXPECT_EQ(result.status, Status::kInvalidOptions);
}

TEST(ComputeCanvas, IdentityMappingGivesTheImageFrame) {
  PanoramaMapping mapping;
  mapping.cameras.resize(1);
  mapping.image_sizes = {{37, 21}};
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  EXPECT_EQ(canvas.bounds.x0, 0.0);
  EXPECT_EQ(canvas.bounds.y0, 0.0);
  EXPECT_EQ(canvas.bounds.width_px, 37);
  EXPECT_EQ(canvas.bounds.height_px, 21);
}

TEST(ComputeCanvas, MatchesTheAnalyticBoundsOfTheWarpedFrames) {
  const Scene scene = MakeScene(1.0);
  double x_min = 1e300, y_min = 1e300, x_max = -1e300, y_max = -1e300;
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    const double w = scene.views[i].width_px - 0.5, h = scene.views[i].height_px - 0.5;
    for (const Point2& corner :
         {Point2(-0.5, -0.5), Point2(w, -0.5), Point2(w, h), Point2(-0.5, h)}) {
      const Point2 s =
          Apply(scene.world_from_view[i], corner);  // Homographies: extremes at corners.
      x_min = std::min(x_min, s.x());
      y_min = std::min(y_min, s.y());
      x_max = std::max(x_max, s.x());
      y_max = std::max(y_max, s.y());
    }
  }
  const CanvasResult canvas = ComputeCanvas(scene.mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  EXPECT_NEAR(canvas.bounds.x0, x_min, kCanvasTolerancePx);
  EXPECT_NEAR(canvas.bounds.y0, y_min, kCanvasTolerancePx);
  EXPECT_NEAR(canvas.bounds.width_px, x_max - x_min, kCanvasTolerancePx);
  EXPECT_NEAR(canvas.bounds.height_px, y_max - y_min, kCanvasTolerancePx);
}

TEST(ComputeCanvas, ReportsBordersBeyondTheHorizon) {
  PanoramaMapping mapping;
  mapping.cameras.resize(1);
  // The line x = 50 of the image maps to infinity: the image crosses the reference horizon.
  mapping.cameras[0].H_ref_from_image << 1, 0, 0, 0, 1, 0, -0.02, 0, 1;
  mapping.image_sizes = {{100, 10}};
  const CanvasResult canvas = ComputeCanvas(mapping);
  EXPECT_EQ(canvas.status, Status::kImplausibleWarp);
  EXPECT_NE(canvas.message.find("image 0"), std::string::npos) << canvas.message;

  PanoramaMapping empty;
  EXPECT_EQ(ComputeCanvas(empty).status, Status::kInvalidInput);
}

class ComposeBlendTest : public ::testing::TestWithParam<BlendMode> {};

TEST_P(ComposeBlendTest, ReproducesTheWorldWithExactCoverage) {
  const Scene scene = MakeScene(1.0);
  ComposeOptions options;
  options.blend = GetParam();
  const ComposeResult result = ComposeScene(scene, options);
  ASSERT_TRUE(result.ok()) << result.message;
  const Image& pano = result.panorama;
  ASSERT_EQ(pano.channels, 4);
  EXPECT_EQ(pano.source_format, PixelFormat::kFloat32);
  const double psnr = PsnrAgainstWorld(scene, result);
  std::printf("PSNR against the world: %.2f dB\n", psnr);
  EXPECT_GT(psnr, kMinPsnrDb);
  // Alpha is exactly 0 or 1, 1 on the analytic union, 0 outside it (up to the border band),
  // and the colour is 0 wherever alpha is.
  for (int v = 0; v < pano.height_px; ++v) {
    for (int u = 0; u < pano.width_px; ++u) {
      const float alpha = pano.at(u, v, 3);
      ASSERT_TRUE(alpha == 0.0f || alpha == 1.0f);
      const int expected = AnalyticCoverage(scene, result.canvas, u, v);
      if (expected == 1) {
        ASSERT_EQ(alpha, 1.0f) << u << ", " << v;
      }
      if (expected == -1) {
        ASSERT_EQ(alpha, 0.0f) << u << ", " << v;
      }
      if (alpha == 0.0f) {
        ASSERT_EQ(pano.at(u, v, 0), 0.0f);
      }
    }
  }
  for (const std::vector<double>& gains : result.gains) {
    for (double g : gains) EXPECT_NEAR(g, 1.0, 0.01);  // Equal exposures: nothing to correct.
  }
  if (GetParam() == BlendMode::kMultiband) {
    EXPECT_GE(result.num_bands, 1);
  } else {
    EXPECT_EQ(result.num_bands, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(AllModes,
                         ComposeBlendTest,
                         ::testing::Values(BlendMode::kMultiband,
                                           BlendMode::kFeather,
                                           BlendMode::kNone));

// Compensated exposure of view i relative to view 0, channel c: 1 when the gains undo the
// exposure differences exactly.
double RelativeExposure(const ComposeResult& result,
                        const std::vector<double>& view_gains,
                        int i,
                        int c) {
  return result.gains[i][c] * view_gains[i] / (result.gains[0][c] * view_gains[0]);
}

TEST(ComposeGains, RecoverExposureRatiosAndRaisePsnr) {
  const std::vector<double> view_gains = {0.8, 1.0, 1.2};
  const Scene scene = MakeScene(1.0, view_gains);
  ComposeOptions trusting;  // A weak gain prior: the data decide.
  trusting.gain_sigma_gain = 1.0;
  const ComposeResult trusted = ComposeScene(scene, trusting);
  ASSERT_TRUE(trusted.ok()) << trusted.message;
  ComposeOptions standard;  // Brown & Lowe's prior.
  const ComposeResult compensated = ComposeScene(scene, standard);
  ASSERT_TRUE(compensated.ok()) << compensated.message;
  ComposeOptions off;
  off.gain_compensation = false;
  const ComposeResult uncompensated = ComposeScene(scene, off);
  ASSERT_TRUE(uncompensated.ok()) << uncompensated.message;
  for (int i = 1; i < 3; ++i) {
    for (int c = 0; c < 3; ++c) {
      SCOPED_TRACE("view " + std::to_string(i) + " channel " + std::to_string(c));
      EXPECT_NEAR(RelativeExposure(trusted, view_gains, i, c), 1.0, kGainRatioTolerance);
      const double mismatch = view_gains[i] / view_gains[0] - 1.0;
      const double residual = RelativeExposure(compensated, view_gains, i, c) - 1.0;
      EXPECT_GT(residual / mismatch, 0.0);  // Same direction: under-corrected, not overshot.
      EXPECT_LT(residual / mismatch, kDefaultPriorResidualFraction);
      EXPECT_EQ(uncompensated.gains[i][c], 1.0);
    }
  }
  const double psnr_trusted = PsnrAgainstWorld(scene, trusted);
  const double psnr_standard = PsnrAgainstWorld(scene, compensated);
  const double psnr_off = PsnrAgainstWorld(scene, uncompensated);
  std::printf("PSNR: no compensation %.2f dB, B&L prior %.2f dB, weak prior %.2f dB\n", psnr_off,
              psnr_standard, psnr_trusted);
  EXPECT_GT(psnr_standard, psnr_off + 3.0);
  EXPECT_GT(psnr_trusted, psnr_standard);
}

TEST(ComposeFormats, SixteenBitPrecisionSurvives) {
  // Two 16-bit gray views side by side on an identity-scaled surface, each a ramp with steps
  // of one 16-bit code value: 8 bits would quantize the ramp to 1/255 steps.
  constexpr int kW = 120, kH = 40, kShift = 80;
  constexpr float kStep = 1.0f / 65535.0f;
  std::vector<Image> views;
  PanoramaMapping mapping;
  for (int i = 0; i < 2; ++i) {
    Image view = Image::Zeros(kW, kH, 1, PixelFormat::kUInt16);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x)
        view.at(x, y) = 0.5f + kStep * static_cast<float>(x + kShift * i);
    }
    views.push_back(view);
    ImageCamera camera;
    camera.H_ref_from_image(0, 2) = kShift * i;
    mapping.cameras.push_back(camera);
    mapping.image_sizes.push_back({kW, kH});
  }
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  ASSERT_EQ(canvas.bounds.width_px, kW + kShift);
  for (BlendMode mode : {BlendMode::kMultiband, BlendMode::kFeather, BlendMode::kNone}) {
    ComposeOptions options;
    options.blend = mode;
    options.gain_compensation = false;  // Keep the code values exact.
    const ComposeResult result = Compose({&views[0], &views[1]}, mapping, canvas.bounds, options);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_EQ(result.panorama.source_format, PixelFormat::kUInt16);
    ASSERT_EQ(result.panorama.channels, 2);
    for (int u = 0; u < result.panorama.width_px; ++u) {
      const float expected = 0.5f + kStep * static_cast<float>(u);
      ASSERT_NEAR(result.panorama.at(u, kH / 2, 0), expected, kStep / 10) << u;
      ASSERT_EQ(result.panorama.at(u, kH / 2, 1), 1.0f);
    }
  }
}

TEST(ComposeFormats, DropsAlphaAndPromotesGrayToRgb) {
  Image rgba = Image::Zeros(30, 20, 4, PixelFormat::kUInt8);
  Image gray = Image::Zeros(30, 20, 1, PixelFormat::kUInt16);
  for (std::size_t k = 0; k < rgba.pixels.size(); k += 4) {
    rgba.pixels[k] = 0.2f, rgba.pixels[k + 1] = 0.4f, rgba.pixels[k + 2] = 0.6f;
    rgba.pixels[k + 3] = 0.1f;  // An input alpha that must not leak into the colour.
  }
  std::fill(gray.pixels.begin(), gray.pixels.end(), 0.7f);
  PanoramaMapping mapping;
  mapping.cameras.resize(2);
  mapping.cameras[1].H_ref_from_image(0, 2) = 100.0;  // No overlap.
  mapping.image_sizes = {{30, 20}, {30, 20}};
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok());
  const ComposeResult result = Compose({&rgba, &gray}, mapping, canvas.bounds);
  ASSERT_TRUE(result.ok()) << result.message;
  const Image& pano = result.panorama;
  ASSERT_EQ(pano.channels, 4);
  EXPECT_EQ(pano.source_format, PixelFormat::kUInt16);  // The highest of uint8 and uint16.
  EXPECT_NEAR(pano.at(10, 10, 0), 0.2f, kFloatSumTolerance);
  EXPECT_NEAR(pano.at(10, 10, 2), 0.6f, kFloatSumTolerance);
  EXPECT_EQ(pano.at(10, 10, 3), 1.0f);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(pano.at(110, 10, c), 0.7f, kFloatSumTolerance);
  EXPECT_EQ(pano.at(60, 10, 3), 0.0f);  // The gap between the images.
  // Incompatible channel counts are an input error, not a crash.
  Image two_channel = Image::Zeros(30, 20, 5);
  const ComposeResult bad = Compose({&rgba, &two_channel}, mapping, canvas.bounds);
  EXPECT_EQ(bad.status, Status::kInvalidInput);
}

TEST(ComposeLarge, OutputWiderThanRemapLimit) {
  // Two 20 x 4 px images stretched 2000x horizontally: each covers a 40000 px wide warp ROI
  // (beyond cv::remap's 32767 px limit) and the canvas is ~70000 x 4 px (~1 MB per channel).
  constexpr int kW = 20, kH = 4;
  constexpr double kStretch = 2000.0, kShift = 30000.0;
  const auto signal = [](double surface_x) { return 0.2 + 0.6 * surface_x / 70000.0; };
  std::vector<Image> views;
  PanoramaMapping mapping;
  for (int i = 0; i < 2; ++i) {
    Image view = Image::Zeros(kW, kH, 1);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        view.at(x, y) = static_cast<float>(signal(kStretch * x + kShift * i));
      }
    }
    views.push_back(view);
    ImageCamera camera;
    camera.H_ref_from_image << kStretch, 0, kShift * i, 0, 1, 0, 0, 0, 1;
    mapping.cameras.push_back(camera);
    mapping.image_sizes.push_back({kW, kH});
  }
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  EXPECT_GT(canvas.bounds.width_px, 32767 * 2);
  EXPECT_EQ(canvas.bounds.height_px, kH);
  // Bilinear interpolation of a linear signal is exact between the first and last pixel
  // centres of each image; only remap's weight quantization remains.
  const double tolerance = 0.6 / 70000.0 * kStretch * kRemapPositionErrorSourcePx + 1e-6;
  for (BlendMode mode : {BlendMode::kMultiband, BlendMode::kFeather, BlendMode::kNone}) {
    ComposeOptions options;
    options.blend = mode;
    // The valid half-pixel band at each image's end is 1000 surface px wide here and holds the
    // replicated edge value, so the overlap means (and the gains) differ slightly from 1.
    options.gain_compensation = false;
    const ComposeResult result = Compose({&views[0], &views[1]}, mapping, canvas.bounds, options);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_EQ(result.num_bands, 0);  // 4 px high: no pyramid level fits.
    const Image& pano = result.panorama;
    for (int u = 0; u < pano.width_px; ++u) {
      const double x = canvas.bounds.x0 + u;
      // Exact where every covering image samples between its first and last pixel centre
      // (beyond them BORDER_REPLICATE holds the edge value, which feathering may mix in).
      bool interior = true;
      for (int i = 0; i < 2; ++i) {
        const double source_x = (x - kShift * i) / kStretch;
        const bool covers = source_x >= -0.5 && source_x <= kW - 0.5;
        if (covers && (source_x < 0.0 || source_x > kW - 1.0)) interior = false;
      }
      for (int v = 0; v < kH; ++v) {
        ASSERT_EQ(pano.at(u, v, 1), 1.0f) << u;  // The two images leave no gap.
        if (interior) {
          ASSERT_NEAR(pano.at(u, v, 0), signal(x), tolerance) << u;
        }
      }
    }
  }
}

TEST(ComposeLarge, SourceWiderThanRemapLimit) {
  constexpr int kW = 40000, kH = 3;
  Image wide = Image::Zeros(kW, kH, 1, PixelFormat::kUInt16);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) wide.at(x, y) = static_cast<float>(x % 1000) / 1000.0f;
  }
  PanoramaMapping mapping;
  mapping.cameras.resize(1);
  mapping.image_sizes = {{kW, kH}};
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  const ComposeResult result = Compose({&wide}, mapping, canvas.bounds);
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.panorama.width_px, kW);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) ASSERT_EQ(result.panorama.at(x, y, 0), wide.at(x, y)) << x;
  }
}

TEST(ComposeDeterminism, ThreadCountDoesNotChangeAnyBit) {
  const Scene scene = MakeScene(1.0, {0.9, 1.0, 1.1});
  for (BlendMode mode : {BlendMode::kMultiband, BlendMode::kFeather, BlendMode::kNone}) {
    ComposeOptions options;
    options.blend = mode;
    ThreadPool pool1(1), pool2(2), pool5(5);
    const ComposeResult one = ComposeScene(scene, options, {&pool1});
    const ComposeResult two = ComposeScene(scene, options, {&pool2});
    const ComposeResult five = ComposeScene(scene, options, {&pool5});
    ASSERT_TRUE(one.ok() && two.ok() && five.ok());
    ASSERT_EQ(one.panorama.pixels.size(), two.panorama.pixels.size());
    EXPECT_EQ(std::memcmp(one.panorama.pixels.data(), two.panorama.pixels.data(),
                          one.panorama.pixels.size() * sizeof(float)),
              0);
    EXPECT_EQ(std::memcmp(one.panorama.pixels.data(), five.panorama.pixels.data(),
                          one.panorama.pixels.size() * sizeof(float)),
              0);
    EXPECT_EQ(one.gains, two.gains);
  }
}

// A "moving object": a bright disc that only view 0 shows, centred on the distance seam
// between views 0 and 1. Graph-cut seams keep it whole or drop it whole; distance seams cut it.
TEST(ComposeSeams, GraphCutDoesNotCutThroughAGhost) {
  Scene scene = MakeScene(2.0);
  // View 0 is the world shifted by (40, 40) px; views 0 and 1 overlap in world x ~ [260, 360].
  const double cx = 310.0 - 40.0, cy = 150.0 - 40.0, radius = 22.0;
  Image& view = scene.views[0];
  for (int y = 0; y < view.height_px; ++y) {
    for (int x = 0; x < view.width_px; ++x) {
      if (std::hypot(x - cx, y - cy) > radius) continue;
      for (int c = 0; c < 3; ++c) view.at(x, y, c) = 1.0f;
    }
  }
  // Fraction of the disc's interior (1 px inside its edge) that shows the disc.
  const auto disc_fraction = [&](const ComposeResult& r) {
    int bright = 0, total = 0;
    for (int v = 0; v < r.panorama.height_px; ++v) {
      for (int u = 0; u < r.panorama.width_px; ++u) {
        const double wx = r.canvas.x0 + u - 40.0, wy = r.canvas.y0 + v - 40.0;
        if (std::hypot(wx - cx, wy - cy) > radius - 2.0) continue;
        ++total;
        bright += r.panorama.at(u, v, 0) > kGhostBrightThreshold ? 1 : 0;
      }
    }
    EXPECT_GT(total, 1000);
    return static_cast<double>(bright) / std::max(total, 1);
  };
  ComposeOptions options;
  options.blend = BlendMode::kNone;
  options.gain_compensation = false;
  options.seam = SeamMode::kDistance;
  const ComposeResult distance = ComposeScene(scene, options);
  options.seam = SeamMode::kGraphCut;
  const ComposeResult graph_cut = ComposeScene(scene, options);
  ASSERT_TRUE(distance.ok() && graph_cut.ok()) << graph_cut.message;
  const double cut = disc_fraction(distance), kept = disc_fraction(graph_cut);
  std::printf("disc shown: distance seams %.3f, graph cut %.3f\n", cut, kept);
  EXPECT_GT(cut, kGhostWholeFraction);  // The test can fail: distance seams do cut it.
  EXPECT_LT(cut, 1.0 - kGhostWholeFraction);
  EXPECT_TRUE(kept <= kGhostWholeFraction || kept >= 1.0 - kGhostWholeFraction) << kept;
  // Outside the disc the graph-cut panorama still reproduces the world.
  EXPECT_GT(PsnrAgainstWorld(scene, graph_cut), kMinPsnrDb - 25.0);
}

// Rendering in 128 px tiles must give the panorama of one canvas-sized tile: the tile margin
// covers the reach of the per-tile pyramid levels, so only float rounding may differ.
TEST(ComposeTiles, TiledRenderingMatchesOneTile) {
  const Scene scene = MakeScene(2.0, {0.9, 1.0, 1.1});
  for (BlendMode mode : {BlendMode::kMultiband, BlendMode::kFeather, BlendMode::kNone}) {
    for (int bands : {0, 7}) {
      if (mode != BlendMode::kMultiband && bands != 0) continue;
      ComposeOptions options;
      options.blend = mode;
      options.num_bands = bands;
      options.tile_px = 8192;
      const ComposeResult whole = ComposeScene(scene, options);
      options.tile_px = 128;
      ThreadPool pool(2);
      const ComposeResult tiled = ComposeScene(scene, options, {&pool});
      ASSERT_TRUE(whole.ok() && tiled.ok()) << tiled.message;
      EXPECT_EQ(whole.num_tiles, 1);
      EXPECT_GT(tiled.num_tiles, 10);
      ASSERT_EQ(whole.panorama.pixels.size(), tiled.panorama.pixels.size());
      const float max_error = MaxAbsDifference(whole.panorama, tiled.panorama);
      std::printf("blend %d bands %d (used %d): max |tiled - whole| = %g\n", static_cast<int>(mode),
                  bands, whole.num_bands, max_error);
      EXPECT_LE(max_error, kTiledTolerance);
    }
  }
}

// The fine/coarse split of multiband blending (K levels per tile) follows the budget; the
// blend is the same for every K up to float rounding (each image's pixels are extended over a
// domain that does not depend on K, so the coarse levels see the same padding).
TEST(ComposeTiles, FineLevelSplitFollowsTheBudgetNotTheResult) {
  const Scene scene = MakeScene(2.0, {0.9, 1.0, 1.1});
  ComposeOptions options;
  options.num_bands = 7;
  const ComposeResult roomy = ComposeScene(scene, options);
  ComposeResources tight_resources;
  tight_resources.memory_budget_mb = 1.0;  // The coarse buffers at 1/4 scale no longer fit.
  const ComposeResult tight = ComposeScene(scene, options, tight_resources);
  ASSERT_TRUE(roomy.ok() && tight.ok()) << tight.message;
  EXPECT_EQ(roomy.fine_levels, 2);
  EXPECT_EQ(tight.fine_levels, 4);
  ASSERT_EQ(roomy.panorama.pixels.size(), tight.panorama.pixels.size());
  const float max_error = MaxAbsDifference(roomy.panorama, tight.panorama);
  std::printf("max |K=2 - K=4| = %g\n", max_error);
  EXPECT_LE(max_error, kFineSplitTolerance);
}

// A sink that stores integer codes receives rows already rounded to them: k / 255 exactly,
// the nearest code of the float panorama, delivered top to bottom in order.
class QuantizingSink final : public PanoramaSink {
 public:
  explicit QuantizingSink(PixelFormat format) : format_(format) {}
  Status Begin(const CanvasBounds& canvas, int channels, PixelFormat, std::string*) override {
    image = Image::Zeros(canvas.width_px, canvas.height_px, channels);
    return Status::kOk;
  }
  Status WriteRows(int y0, const Image& rows, std::string*) override {
    EXPECT_EQ(y0, next_row_);
    next_row_ += rows.height_px;
    std::copy(rows.pixels.begin(), rows.pixels.end(),
              image.pixels.begin() + static_cast<std::ptrdiff_t>(image.Index(0, y0)));
    return Status::kOk;
  }
  std::optional<PixelFormat> quantized_format() const override { return format_; }
  Image image;

 private:
  PixelFormat format_;
  int next_row_ = 0;
};

TEST(ComposeSink, QuantizingSinkReceivesTheRoundedCodes) {
  Scene scene = MakeScene(1.5);
  for (Image& view : scene.views) view.source_format = PixelFormat::kUInt8;
  const CanvasResult canvas = ComputeCanvas(scene.mapping);
  ASSERT_TRUE(canvas.ok());
  ComposeOptions options;
  options.tile_px = 128;
  const ComposeResult exact = Compose(scene.ViewPointers(), scene.mapping, canvas.bounds, options);
  ASSERT_TRUE(exact.ok()) << exact.message;
  std::vector<MemoryImageSource> sources;
  for (const Image& view : scene.views) sources.emplace_back(view);
  std::vector<const ImageSource*> pointers;
  for (const MemoryImageSource& source : sources) pointers.push_back(&source);
  QuantizingSink sink(PixelFormat::kUInt8);
  const ComposeResult quantized =
      Compose(pointers, scene.mapping, canvas.bounds, options, {}, &sink);
  ASSERT_TRUE(quantized.ok()) << quantized.message;
  ASSERT_EQ(sink.image.pixels.size(), exact.panorama.pixels.size());
  int off_by_rounding = 0;
  for (std::size_t k = 0; k < exact.panorama.pixels.size(); ++k) {
    const float v = sink.image.pixels[k];
    const long code = std::lround(v * 255.0f);
    ASSERT_EQ(v, static_cast<float>(code) * (1.0f / 255.0f)) << k;
    // The nearest code, except where the float value sits on a rounding tie.
    const double distance = std::abs(exact.panorama.pixels[k] * 255.0 - static_cast<double>(code));
    ASSERT_LE(distance, 0.5 + kFloatSumTolerance * 255.0) << k;
    off_by_rounding += distance > 0.5 ? 1 : 0;
  }
  EXPECT_LE(off_by_rounding, 2);

  // A sink that takes the codes themselves (as the file writer does) gets exactly the codes of
  // those values, in order, in bands of whole rows.
  struct CodeSink final : PanoramaSink {
    Status Begin(const CanvasBounds&, int, PixelFormat, std::string*) override {
      return Status::kOk;
    }
    Status WriteRows(int, const Image&, std::string*) override {
      ADD_FAILURE() << "a code sink gets no float rows";
      return Status::kOk;
    }
    std::optional<PixelFormat> quantized_format() const override { return PixelFormat::kUInt8; }
    Status WriteCodeRows(int y0,
                         int width_px,
                         int rows,
                         int channels,
                         PixelFormat format,
                         const void* data,
                         std::string*) override {
      EXPECT_EQ(format, PixelFormat::kUInt8);
      EXPECT_EQ(y0 * width_px * channels, static_cast<int>(codes.size()));
      const auto* begin = static_cast<const std::uint8_t*>(data);
      codes.insert(codes.end(), begin,
                   begin + static_cast<std::size_t>(width_px) * channels * rows);
      return Status::kOk;
    }
    std::vector<std::uint8_t> codes;
  } code_sink;
  ASSERT_TRUE(Compose(pointers, scene.mapping, canvas.bounds, options, {}, &code_sink).ok());
  ASSERT_EQ(code_sink.codes.size(), sink.image.pixels.size());
  for (std::size_t k = 0; k < code_sink.codes.size(); ++k) {
    ASSERT_EQ(code_sink.codes[k], std::lround(sink.image.pixels[k] * 255.0f)) << k;
  }
}

TEST(ComposeCrop, GivesAFullyCoveredRectangle) {
  const Scene scene = MakeScene(1.0);
  ComposeOptions options;
  const ComposeResult full = ComposeScene(scene, options);
  options.crop = true;
  const ComposeResult cropped = ComposeScene(scene, options);
  ASSERT_TRUE(full.ok() && cropped.ok());
  const Image& pano = cropped.panorama;
  ASSERT_FALSE(pano.empty());
  EXPECT_EQ(pano.width_px, cropped.canvas.width_px);
  EXPECT_EQ(pano.height_px, cropped.canvas.height_px);
  const int dx = static_cast<int>(cropped.canvas.x0 - full.canvas.x0);
  const int dy = static_cast<int>(cropped.canvas.y0 - full.canvas.y0);
  ASSERT_GE(dx, 0);
  ASSERT_GE(dy, 0);
  for (int v = 0; v < pano.height_px; ++v) {
    for (int u = 0; u < pano.width_px; ++u) {
      ASSERT_EQ(pano.at(u, v, 3), 1.0f);
      ASSERT_EQ(pano.at(u, v, 0), full.panorama.at(u + dx, v + dy, 0));
    }
  }
  // The three views overlap along x: the rectangle spans most of the panorama's width.
  EXPECT_GT(pano.width_px, full.panorama.width_px * 3 / 4);
  // Maximal: widening it by one pixel on any side would include an uncovered pixel.
  const Image& f = full.panorama;
  const auto uncovered = [&f](int u, int v) {
    return u < 0 || v < 0 || u >= f.width_px || v >= f.height_px || f.at(u, v, 3) == 0.0f;
  };
  bool left = false, right = false, top = false, bottom = false;
  for (int v = dy; v < dy + pano.height_px; ++v) {
    left = left || uncovered(dx - 1, v);
    right = right || uncovered(dx + pano.width_px, v);
  }
  for (int u = dx; u < dx + pano.width_px; ++u) {
    top = top || uncovered(u, dy - 1);
    bottom = bottom || uncovered(u, dy + pano.height_px);
  }
  EXPECT_TRUE(left && right && top && bottom);
}

// ComposeRowBandMegabytes on a geometry known exactly: one 320 x 1024 RGB 8-bit image mapped
// by the identity onto a canvas of its own size, 256 px tiles.
//  - Hard seams have no margins: the row of tiles over canvas rows [256 r, 256 r + 256) samples
//    source rows 256 r .. 256 r + 255 plus the bilinear row below, i.e. 64-row strips
//    4 r .. 4 r + 4: five full-width strips.
//  - Multiband derives 4 bands (5 % of sqrt(320 * 1024) = 28.6 px: ceil(log2) - 1) and renders
//    K = 2 of them per tile with 5 * 2^2 = 20 px margins: rows 236 .. 531 for r = 1, plus the
//    row below: strips 3 .. 8, six (pass 1's 8 px margins need no more).
TEST(ComposeRowBand, IdentityMappingReadsTheStripsUnderARowOfTiles) {
  constexpr int kW = 320, kH = 1024, kStrip = ImageSourceCache::kStripRows;
  const double kBudget = ComposeResources{}.memory_budget_mb;
  const Image image = Image::Zeros(kW, kH, 3, PixelFormat::kUInt8);
  const MemoryImageSource source(image);
  PanoramaMapping mapping;
  mapping.cameras.push_back(ImageCamera{});
  mapping.image_sizes.push_back({kW, kH});
  mapping.model = MotionModel::kPlanar;
  mapping.projection = ProjectionKind::kPlane;
  mapping.scale = 1.0;
  const CanvasResult canvas = ComputeCanvas(mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  ASSERT_EQ(canvas.bounds.width_px, kW);
  ASSERT_EQ(canvas.bounds.height_px, kH);
  const double strip_mb = 3.0 * kW * kStrip / 1e6;
  ComposeOptions options;
  options.tile_px = 256;
  options.blend = BlendMode::kNone;
  EXPECT_DOUBLE_EQ(
      ComposeRowBandMegabytes({&source}, mapping, canvas.bounds, options, kBudget, kStrip),
      5 * strip_mb);
  options.blend = BlendMode::kMultiband;
  EXPECT_DOUBLE_EQ(
      ComposeRowBandMegabytes({&source}, mapping, canvas.bounds, options, kBudget, kStrip),
      6 * strip_mb);
  // The sizes and sample types are all it reads: 16-bit samples take twice the bytes.
  const Image image16 = Image::Zeros(kW, kH, 3, PixelFormat::kUInt16);
  const MemoryImageSource source16(image16);
  EXPECT_DOUBLE_EQ(
      ComposeRowBandMegabytes({&source16}, mapping, canvas.bounds, options, kBudget, kStrip),
      12 * strip_mb);
  // Arguments Compose rejects give 0.
  options.tile_px = 100;
  EXPECT_EQ(ComposeRowBandMegabytes({&source}, mapping, canvas.bounds, options, kBudget, kStrip),
            0.0);
}

class ComposeCacheTest : public test::ScratchDirTest {
 protected:
  ComposeCacheTest() : ScratchDirTest("convexstitch_compose_cache_") {}
};

// Compositing files through a cache of the size ComposeRowBandMegabytes gives (with the
// pipeline's slack) decodes every input strip at most once per pass over the canvas; a cache
// of a quarter of it decodes strips again, and the panorama is the same either way.
TEST_F(ComposeCacheTest, RowBandCacheDecodesEachStripOncePerPass) {
  Scene scene = MakeScene(4.0);
  std::vector<std::string> paths;
  double all_inputs_mb = 0.0;
  for (std::size_t i = 0; i < scene.views.size(); ++i) {
    paths.push_back(Path("view" + std::to_string(i) + ".png"));
    Image& view = scene.views[i];
    view.source_format = PixelFormat::kUInt8;  // As the files store them.
    ASSERT_TRUE(SaveImage(paths.back(), view).ok());
    all_inputs_mb += 3.0 * view.width_px * view.height_px / 1e6;
  }
  const CanvasResult canvas = ComputeCanvas(scene.mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  ComposeOptions options;
  // One thread: the cache's eviction order, and so the bytes decoded, then do not depend on
  // thread timing.
  options.tile_px = 64;  // Rows of tiles much shorter than the 480-row views.
  const auto compose_through = [&](double cache_mb, double* decoded_mb) {
    ImageSourceCache cache(cache_mb);
    std::vector<ImageSourceCache::OpenResult> opened;
    std::vector<const ImageSource*> sources;
    for (const std::string& path : paths) {
      opened.push_back(cache.Open(path));
      EXPECT_TRUE(opened.back().ok()) << opened.back().message;
      sources.push_back(opened.back().source.get());
    }
    MemoryPanoramaSink sink;
    const ComposeResult composed =
        Compose(sources, scene.mapping, canvas.bounds, options, {}, &sink);
    EXPECT_TRUE(composed.ok()) << composed.message;
    *decoded_mb = cache.DecodedMegabytes();
    return std::move(sink.image);
  };
  std::vector<const ImageSource*> sizes;
  std::vector<MemoryImageSource> memory;
  for (const Image& view : scene.views) memory.emplace_back(view);
  for (const MemoryImageSource& source : memory) sizes.push_back(&source);
  const double row_band_mb =
      ComposeRowBandMegabytes(sizes, scene.mapping, canvas.bounds, options,
                              ComposeResources{}.memory_budget_mb, ImageSourceCache::kStripRows);
  // A row of tiles needs a few of each view's 8 strips.
  ASSERT_GT(row_band_mb, 0.0);
  ASSERT_LT(row_band_mb, all_inputs_mb);
  double decoded_mb = 0.0, decoded_small_mb = 0.0;
  const Image pano = compose_through(kRowBandCacheSlack * row_band_mb, &decoded_mb);
  const Image pano_small = compose_through(row_band_mb / 4.0, &decoded_small_mb);
  std::printf(
      "inputs %.2f MB, row band %.2f MB: decoded %.2f MB (cache %.2f MB), %.2f MB "
      "(cache %.2f MB)\n",
      all_inputs_mb, row_band_mb, decoded_mb, kRowBandCacheSlack * row_band_mb, decoded_small_mb,
      row_band_mb / 4.0);
  EXPECT_LE(decoded_mb, kInputReadingPasses * all_inputs_mb);
  EXPECT_GT(decoded_small_mb, kInputReadingPasses * all_inputs_mb);
  ASSERT_EQ(pano.pixels.size(), pano_small.pixels.size());
  EXPECT_EQ(MaxAbsDifference(pano, pano_small), 0.0f);
}

// A copy of `image` averaged over factor x factor blocks (floor of the size).
Image BoxReduced(const Image& image, int factor) {
  Image reduced = Image::Zeros(image.width_px / factor, image.height_px / factor, image.channels,
                               image.source_format);
  for (int y = 0; y < reduced.height_px; ++y) {
    for (int x = 0; x < reduced.width_px; ++x) {
      for (int c = 0; c < image.channels; ++c) {
        double sum = 0.0;
        for (int dy = 0; dy < factor; ++dy) {
          for (int dx = 0; dx < factor; ++dx) sum += image.at(factor * x + dx, factor * y + dy, c);
        }
        reduced.at(x, y, c) = static_cast<float>(sum / (factor * factor));
      }
    }
  }
  return reduced;
}

// Compose's previews: the seam images come from a reduced copy when it has a pixel per seam
// cell (here ~3.7 source px per cell, so a half-size preview qualifies and an eighth does
// not). The gains and the panorama's fidelity to the world stay those of the source; a preview
// too coarse for the cells is not used at all.
TEST(ComposeSeams, PreviewsGiveTheSeamImagesOfTheSource) {
  const Scene scene = MakeScene(4.0, {0.9, 1.0, 1.1});
  const CanvasResult canvas = ComputeCanvas(scene.mapping);
  ASSERT_TRUE(canvas.ok()) << canvas.message;
  std::vector<MemoryImageSource> sources;
  std::vector<Image> halves, eighths;
  for (const Image& view : scene.views) {
    sources.emplace_back(view);
    halves.push_back(BoxReduced(view, 2));
    eighths.push_back(BoxReduced(view, 8));
  }
  std::vector<MemoryImageSource> half_sources, eighth_sources;
  for (const Image& image : halves) half_sources.emplace_back(image);
  for (const Image& image : eighths) eighth_sources.emplace_back(image);
  const auto pointers = [](const std::vector<MemoryImageSource>& v) {
    std::vector<const ImageSource*> p;
    for (const MemoryImageSource& s : v) p.push_back(&s);
    return p;
  };
  ComposeOptions options;
  options.gain_sigma_gain = 1.0;  // Trust the data: the gains then show the seam images.
  const auto compose = [&](const std::vector<const ImageSource*>& previews) {
    MemoryPanoramaSink sink;
    ComposeResult result =
        Compose(pointers(sources), scene.mapping, canvas.bounds, options, {}, &sink, previews);
    EXPECT_TRUE(result.ok()) << result.message;
    result.panorama = std::move(sink.image);
    return result;
  };
  const ComposeResult plain = compose({});
  const ComposeResult half = compose(pointers(half_sources));
  const ComposeResult eighth = compose(pointers(eighth_sources));
  ASSERT_TRUE(plain.ok() && half.ok() && eighth.ok());
  ASSERT_EQ(plain.gains.size(), half.gains.size());
  for (std::size_t i = 0; i < plain.gains.size(); ++i) {
    for (std::size_t c = 0; c < plain.gains[i].size(); ++c) {
      EXPECT_NEAR(half.gains[i][c], plain.gains[i][c], kPreviewGainTolerance) << i << " " << c;
    }
  }
  EXPECT_NE(half.panorama.pixels, plain.panorama.pixels);  // The preview was used.
  EXPECT_GE(PsnrAgainstWorld(scene, half), kMinPsnrDb);
  EXPECT_EQ(eighth.panorama.pixels, plain.panorama.pixels);  // Too coarse: not used.
}

}  // namespace
}  // namespace convexstitch
