// The parts of compositing one by one (lib/src/stitching/compose/): the blenders on known
// tiles, the distance seam labels, the crop's largest rectangle and the gains.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "stitching/compose/blender.h"
#include "stitching/compose/canvas.h"
#include "stitching/compose/exposure_compensator.h"
#include "stitching/compose/seam_finder.h"
#include "stitching/compose/seam_grid.h"
#include "stitching/compose/tile.h"
#include "stitching/seam_graphcut.h"

namespace convexstitch::internal::compose {
namespace {

constexpr int kW = 20, kH = 10;

// Two images on a kW x kH canvas at seam scale 1 (one cell per pixel): image 0 over columns
// [0, 12), image 1 over [8, 20), full height, with their seam images (masks and distances).
struct TwoImages {
  PanoramaMapping mapping;
  CanvasBounds canvas{0.0, 0.0, kW, kH};
  SeamGrid grid;
  std::vector<ImagePlan> plans;

  TwoImages() {
    mapping.cameras.resize(2);
    mapping.image_sizes = {{12, kH}, {12, kH}};
    grid = MakeSeamGrid(canvas, 1.0);  // 200 px: scale 1.
    const cv::Rect rois[2] = {cv::Rect(0, 0, 12, kH), cv::Rect(8, 0, 12, kH)};
    for (const cv::Rect& roi : rois) {
      ImagePlan plan{
          WarpSource{nullptr, ImageSize{12, kH}, InverseMap(mapping, 0), 1, 1, roi}, {}, {1.0f}};
      plan.seam.cells = roi;
      plan.seam.mask = cv::Mat(roi.size(), CV_8U, cv::Scalar(255));
      plan.seam.distance = DistanceInside(plan.seam.mask);
      plan.seam.full.assign(static_cast<std::size_t>(roi.area()), 1);
      plans.push_back(std::move(plan));
    }
  }

  // The tile over the whole canvas with both images and their full masks (labels not set).
  TileInputs Tile() const {
    TileInputs tile;
    tile.context = cv::Rect(0, 0, kW, kH);
    for (int i = 0; i < 2; ++i) {
      const cv::Rect& roi = plans[static_cast<std::size_t>(i)].ws.roi;
      tile.images.push_back(i);
      tile.regions.push_back(roi);
      tile.masks.push_back(cv::Mat(roi.size(), CV_8U, cv::Scalar(255)));
    }
    return tile;
  }
};

TEST(ComposeSeamFinder, DistanceLabelsGoToTheImageFarthestFromItsBorder) {
  TwoImages scene;
  std::vector<SeamImage> seams = {scene.plans[0].seam, scene.plans[1].seam};
  MakeSeamFinder(SeamMode::kDistance)->Find(&seams, 1);
  for (std::size_t i = 0; i < 2; ++i) scene.plans[i].seam = seams[i];
  TileInputs tile = scene.Tile();
  LabelTile(scene.plans, scene.grid, scene.canvas, &tile);
  // Middle row: distances to the borders (chamfer, 1 per pixel horizontally) are 12 - u for
  // image 0 and u - 7 for image 1 in the overlap [8, 12), 5 to the top and bottom.
  const int v = kH / 2;
  for (int u = 0; u < kW; ++u) {
    EXPECT_EQ(tile.labels.at<Label>(v, u), u < 10 ? 0 : 1) << u;
  }
  // Every pixel is covered; outside the overlap the only covering image.
  for (int r = 0; r < kH; ++r) {
    for (int u = 0; u < kW; ++u) {
      const Label label = tile.labels.at<Label>(r, u);
      ASSERT_NE(label, kNoImage);
      if (u < 8) {
        EXPECT_EQ(label, 0);
      }
      if (u >= 12) {
        EXPECT_EQ(label, 1);
      }
    }
  }
}

// Labels: columns [0, 10) image 0, [10, 20) image 1; pixels: 0.2 and 0.8 everywhere.
void FeedConstantTiles(const TwoImages& scene, BlendMode mode, cv::Mat* out) {
  TileInputs tile = scene.Tile();
  tile.labels.create(kH, kW, CV_16U);
  for (int r = 0; r < kH; ++r) {
    for (int u = 0; u < kW; ++u) tile.labels.at<Label>(r, u) = u < 10 ? 0 : 1;
  }
  Layout layout;
  layout.blend = mode;
  layout.domain = cv::Rect(0, 0, kW, kH);
  const ComposeInputs inputs{scene.plans, scene.canvas, scene.grid, 1};
  const std::unique_ptr<Blender> blender =
      MakeBlender(BlenderSetup{inputs, layout, /*clamp=*/true});
  const cv::Rect core(0, 0, kW, kH);
  const std::unique_ptr<TileBlender> blend = blender->StartTile(core);
  const TileRequest request = blend->Request();
  EXPECT_EQ(request.context, core);
  const float values[2] = {0.2f, 0.8f};
  for (std::size_t e = 0; e < 2; ++e) {
    request.consume(tile, e, cv::Mat(tile.regions[e].size(), CV_32FC1, cv::Scalar(values[e])));
  }
  blend->Finish(tile, core, out);
  ASSERT_EQ(out->size(), core.size());
  ASSERT_EQ(out->type(), CV_32FC2);
}

TEST(ComposeBlender, HardSeamsTakeEachPixelFromItsLabel) {
  const TwoImages scene;
  cv::Mat out;
  FeedConstantTiles(scene, BlendMode::kNone, &out);
  for (int r = 0; r < kH; ++r) {
    for (int u = 0; u < kW; ++u) {
      const cv::Vec2f px = out.at<cv::Vec2f>(r, u);
      EXPECT_FLOAT_EQ(px[0], u < 10 ? 0.2f : 0.8f) << u;
      EXPECT_EQ(px[1], 1.0f);
    }
  }
}

TEST(ComposeBlender, FeatherWeighsByTheDistanceToEachBorder) {
  TwoImages scene;
  // Known weights: image 0 one cell, image 1 three cells from its border everywhere.
  scene.plans[0].seam.distance.setTo(1.0f);
  scene.plans[1].seam.distance.setTo(3.0f);
  cv::Mat out;
  FeedConstantTiles(scene, BlendMode::kFeather, &out);
  for (int r = 0; r < kH; ++r) {
    for (int u = 0; u < kW; ++u) {
      const float expected = u < 8 ? 0.2f : u >= 12 ? 0.8f : (0.2f * 1 + 0.8f * 3) / 4;
      EXPECT_NEAR(out.at<cv::Vec2f>(r, u)[0], expected, 1e-6) << u;
      EXPECT_EQ(out.at<cv::Vec2f>(r, u)[1], 1.0f);
    }
  }
}

TEST(ComposeCanvas, LargestRectangleOfAKnownCoverage) {
  // 8 x 5 coverage ('#' covered): the largest covered rectangle is columns 1..5 of rows 1..3.
  const char* rows[] = {
      "##......", "######..", ".######.", ".#####..", "...#....",
  };
  LargestRectangle largest(8);
  for (int v = 0; v < 5; ++v) {
    std::vector<std::uint8_t> bits(1, 0);
    for (int u = 0; u < 8; ++u) {
      if (rows[v][u] == '#') bits[0] |= static_cast<std::uint8_t>(1u << u);
    }
    largest.AddRow(v, bits);
  }
  EXPECT_EQ(largest.best(), cv::Rect(1, 1, 5, 3));
}

TEST(ComposeExposure, GainsRecoverAKnownExposureRatio) {
  TwoImages scene;
  std::vector<SeamImage> seams = {scene.plans[0].seam, scene.plans[1].seam};
  // The same scene, image 1 exposed 1.25 x brighter: 0.4 and 0.5 on the overlap.
  seams[0].mean.assign(static_cast<std::size_t>(seams[0].cells.area()), 0.4);
  seams[1].mean.assign(static_cast<std::size_t>(seams[1].cells.area()), 0.5);
  // A weak gain prior: the data decide.
  const std::vector<std::vector<double>> gains =
      MakeGainCompensator(10.0 / 255.0, 1e3)->Gains(seams, 1);
  ASSERT_EQ(gains.size(), 2u);
  EXPECT_NEAR(gains[0][0] * 0.4, gains[1][0] * 0.5, 1e-6);
  EXPECT_NEAR(gains[0][0] + gains[1][0], 2.0, 0.25);  // Around 1, not collapsed.
  const std::vector<std::vector<double>> none = MakeNoExposureCompensator()->Gains(seams, 1);
  EXPECT_EQ(none, (std::vector<std::vector<double>>{{1.0}, {1.0}}));
}

}  // namespace
}  // namespace convexstitch::internal::compose
