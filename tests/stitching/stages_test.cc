// The pipeline's stages (stitching/stages.h), each alone on synthetic data, and called by hand
// in Stitch's order: the same result as Stitch.
#include "convexstitch/stitching/stages.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/core/thread_pool.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/stitching/pipeline.h"
#include "support/synthetic_panorama.h"
#include "support/temp_dir_test.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;
using Pairs = std::vector<std::pair<int, int>>;

class StagesTest : public test::TempDirTest {};

StitchPairReport Accepted(int a, int b) {
  StitchPairReport report;
  report.image_a = a;
  report.image_b = b;
  report.accepted = true;
  return report;
}

// ---------------------------------------------------------------------------------------
// Options.

TEST(StageOptions, StitchDefaultsAreTheStagesDefaults) {
  const StitchOptions options;
  const StitchStageOptions stages = ToStageOptions(options);
  const LoadOptions load;
  EXPECT_EQ(stages.load.work_megapixels, load.work_megapixels);
  EXPECT_EQ(stages.load.max_input_megapixels, load.max_input_megapixels);
  EXPECT_EQ(stages.load.features.max_features, load.features.max_features);
  EXPECT_TRUE(stages.load.mask_paths.empty());
  const PairSelectionOptions pairs;
  EXPECT_EQ(stages.pairs.match_neighbors, pairs.match_neighbors);
  ASSERT_TRUE(stages.pairs.candidates.has_value());
  EXPECT_EQ(stages.pairs.candidates->num_candidates, pairs.candidates->num_candidates);
  // The candidate selection's seed is derived from StitchOptions::seed (not the default).
  EXPECT_NE(stages.pairs.candidates->kd_forest.seed, pairs.candidates->kd_forest.seed);
  const MatchPairsOptions match;
  EXPECT_EQ(stages.match.matching.matcher, match.matching.matcher);
  EXPECT_EQ(stages.match.matching.kd_forest.checks, match.matching.kd_forest.checks);
  EXPECT_EQ(stages.match.min_pair_confidence, match.min_pair_confidence);
  EXPECT_EQ(stages.match.seed, match.seed);
  // The pairs' ratios go to the estimator (PROSAC), and its final refit is off in both.
  EXPECT_TRUE(stages.match.use_match_quality);
  EXPECT_EQ(stages.match.use_match_quality, match.use_match_quality);
  EXPECT_EQ(stages.match.estimation.refit_iterations, 0);
  EXPECT_EQ(match.estimation.refit_iterations, 0);
  const PlanPanoramaOptions plan;
  EXPECT_EQ(stages.plan.max_megapixels, plan.max_megapixels);
  EXPECT_FALSE(stages.plan.projection.has_value());
  std::string why;
  EXPECT_TRUE(stages.load.Validate(&why)) << why;
  EXPECT_TRUE(stages.pairs.Validate(&why)) << why;
  EXPECT_TRUE(stages.match.Validate(&why)) << why;
  EXPECT_TRUE(stages.plan.Validate(&why)) << why;

  StitchOptions no_candidates;
  no_candidates.match_candidates = 0;
  EXPECT_FALSE(ToStageOptions(no_candidates).pairs.candidates.has_value());
  no_candidates.match_candidates = 3;
  EXPECT_EQ(ToStageOptions(no_candidates).pairs.candidates->num_candidates, 3);
}

// Every nested field that Stitch derives is rejected when set, naming the StitchOptions field
// that controls it.
TEST(StageOptions, StitchRejectsDerivedNestedFieldsNamingTheirSource) {
  const auto rejects = [](const StitchOptions& options, const std::string& field,
                          const std::string& source) {
    std::string why;
    EXPECT_FALSE(options.Validate(&why)) << field;
    EXPECT_NE(why.find("StitchOptions::" + field + " "), std::string::npos) << why;
    EXPECT_NE(why.find("StitchOptions::" + source), std::string::npos) << why;
  };
  StitchOptions o;
  o.candidate_pairs.num_candidates = 3;
  rejects(o, "candidate_pairs.num_candidates", "match_candidates");
  o = {};
  o.candidate_pairs.kd_forest.seed = 1;
  rejects(o, "candidate_pairs.kd_forest.seed", "seed");
  o = {};
  o.matching.kd_forest.seed = 1;
  rejects(o, "matching.kd_forest.seed", "seed");
  o = {};
  o.estimation.lo_ransac.seed = 1;
  rejects(o, "estimation.lo_ransac.seed", "seed");
  o = {};
  o.estimation.image1 = ImageSize{10, 10};
  rejects(o, "estimation.image1", "the image sizes");
  // The stage's own options reject them too.
  MatchPairsOptions match;
  match.estimation.image1 = ImageSize{10, 10};
  std::string why;
  EXPECT_FALSE(match.Validate(&why));
  EXPECT_NE(why.find("MatchPairsOptions::estimation.image1"), std::string::npos) << why;
  EXPECT_TRUE(StitchOptions{}.Validate(&why)) << why;
}

// ---------------------------------------------------------------------------------------
// FindComponents.

TEST(FindComponents, AcceptedPairsOfLoadedImagesFormComponentsOrderedByLowestIndex) {
  // 0-2-1 and 3-6 accepted; (1, 3) rejected; 4 loaded but alone; 5 not loaded.
  std::vector<StitchPairReport> pairs = {Accepted(3, 6), Accepted(0, 2), Accepted(1, 2),
                                         Accepted(1, 3)};
  pairs[3].accepted = false;
  const std::vector<bool> loaded = {true, true, true, true, true, false, true};
  const ComponentsResult result = FindComponents(loaded, pairs);
  EXPECT_EQ(result.components, (std::vector<std::vector<int>>{{0, 1, 2}, {3, 6}}));
  ASSERT_EQ(result.isolated.size(), 1u);
  EXPECT_EQ(result.isolated[0].image, 4);
  EXPECT_EQ(result.isolated[0].reason, "no accepted overlap with any other image");

  // No accepted pair: no component, every loaded image alone.
  pairs = {Accepted(0, 1)};
  pairs[0].accepted = false;
  const ComponentsResult none = FindComponents({true, true, false}, pairs);
  EXPECT_TRUE(none.components.empty());
  EXPECT_EQ(none.isolated.size(), 2u);
  EXPECT_THROW(FindComponents({true, true}, {Accepted(0, 2)}), PreconditionError);
}

// ---------------------------------------------------------------------------------------
// AlignPanorama.

constexpr int kW = 320, kH = 240;

// Pair (a, b) with exact matches x_b = H_b_from_a x_a on a grid of image a's columns
// [x_min, x_max] (chosen so that they land inside image b).
void AddPair(int a,
             int b,
             const Eigen::Matrix3d& H_b_from_a,
             double x_min,
             double x_max,
             MatchPairsResult* matched) {
  PairMatches pm;
  pm.image_a = a;
  pm.image_b = b;
  pm.H_b_from_a = H_b_from_a;
  for (double x = x_min; x <= x_max; x += 15.0) {
    for (double y = 20.0; y <= kH - 20.0; y += 15.0) {
      pm.inliers_a.emplace_back(x, y);
      pm.inliers_b.push_back((H_b_from_a * Eigen::Vector3d(x, y, 1.0)).hnormalized());
    }
  }
  pm.num_matches = static_cast<int>(pm.inliers_a.size());
  pm.confidence = pm.num_matches / (8.0 + 0.3 * pm.num_matches);
  StitchPairReport report = Accepted(a, b);
  report.num_matches = report.num_inliers = pm.num_matches;
  report.confidence = pm.confidence;
  matched->reports.push_back(report);
  matched->matches.push_back(std::move(pm));
}

Eigen::Matrix3d Shift(double tx) {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = tx;
  return T;
}
// x_b = kW - x_a: a mirror image, which no plausible warp produces.
Eigen::Matrix3d Mirror() {
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  M(0, 0) = -1.0;
  M(0, 2) = kW;
  return M;
}

AlignmentOptions Planar() {
  AlignmentOptions options;
  options.auto_model = false;
  options.model = MotionModel::kPlanar;
  return options;
}

TEST(AlignPanorama, AlignsTheComponentWithItsOwnAcceptedPairsOnly) {
  const std::vector<ImageSize> sizes(4, ImageSize{kW, kH});
  MatchPairsResult matched;
  AddPair(0, 2, Shift(-100.0), 120.0, 300.0, &matched);
  AddPair(0, 1, Mirror(), 20.0, 300.0, &matched);  // Image 1 is not in the component.
  AddPair(2, 3, Mirror(), 20.0, 300.0, &matched);  // Not accepted.
  matched.reports.back().accepted = false;
  const AlignPanoramaResult result = AlignPanorama({0, 2, 3}, sizes, matched, Planar());
  // Image 3 has no accepted pair: the component is not connected.
  EXPECT_FALSE(result.ok());
  EXPECT_EQ(result.message.rfind("alignment failed: ", 0), 0u) << result.message;
  EXPECT_EQ(result.images, (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(result.attempt_seconds.size(), 1u);

  const AlignPanoramaResult pair = AlignPanorama({0, 2}, sizes, matched, Planar());
  ASSERT_TRUE(pair.ok()) << pair.message;
  EXPECT_EQ(pair.images, (std::vector<int>{0, 2}));
  EXPECT_TRUE(pair.dropped.empty());
  ASSERT_EQ(pair.alignment.cameras.size(), 2u);
  // The reference (image 0) and image 2, 100 px to its right.
  const Eigen::Matrix3d H =
      pair.alignment.cameras[1].H_ref_from_image / pair.alignment.cameras[1].H_ref_from_image(2, 2);
  EXPECT_LT((H - Shift(100.0)).norm(), 1e-6) << H;
}

TEST(AlignPanorama, DropsImagesWhoseWarpIsFlippedAndAlignsTheRestAgain) {
  const std::vector<ImageSize> sizes(3, ImageSize{kW, kH});
  MatchPairsResult matched;
  AddPair(0, 1, Shift(-100.0), 120.0, 300.0, &matched);
  AddPair(1, 2, Mirror(), 20.0, 300.0, &matched);
  // Image 1 is the centre of the chain: image 2 is its mirror image, dropped; 0 and 1 remain.
  const AlignPanoramaResult result = AlignPanorama({0, 1, 2}, sizes, matched, Planar());
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.images, (std::vector<int>{0, 1}));
  ASSERT_EQ(result.dropped.size(), 1u);
  EXPECT_EQ(result.dropped[0].image, 2);
  EXPECT_EQ(result.dropped[0].reason,
            "dropped: its global warp maps its frame to a non-convex or flipped region");
  EXPECT_EQ(result.attempt_seconds.size(), 2u);
  EXPECT_EQ(result.alignment.cameras.size(), 2u);

  // Two images, one the mirror of the other: one is left, not a panorama.
  MatchPairsResult mirrored;
  AddPair(0, 1, Mirror(), 20.0, 300.0, &mirrored);
  const AlignPanoramaResult alone = AlignPanorama({0, 1}, sizes, mirrored, Planar());
  EXPECT_FALSE(alone.ok());
  EXPECT_EQ(alone.message, "fewer than 2 images left after the guard");
  EXPECT_EQ(alone.images, (std::vector<int>{0}));
}

// ---------------------------------------------------------------------------------------
// PlanPanorama.

AlignmentResult PlanarAlignment(const std::vector<Eigen::Matrix3d>& H_ref_from_image) {
  AlignmentResult alignment;
  alignment.status = Status::kOk;
  alignment.model = MotionModel::kPlanar;
  for (const Eigen::Matrix3d& H : H_ref_from_image) {
    ImageCamera camera;
    camera.H_ref_from_image = H;
    alignment.cameras.push_back(camera);
  }
  return alignment;
}

TEST(PlanPanorama, PlanarCanvasCoversTheShiftedFrames) {
  const AlignmentResult alignment = PlanarAlignment({Shift(0.0), Shift(200.0)});
  const std::vector<ImageSize> sizes(2, ImageSize{kW, kH});
  const PlanPanoramaResult plan = PlanPanorama(alignment, sizes, {});
  ASSERT_TRUE(plan.ok) << plan.message;
  EXPECT_EQ(plan.mapping.projection, ProjectionKind::kPlane);
  EXPECT_EQ(plan.mapping.scale, 1.0);
  EXPECT_EQ(plan.mapping.image_sizes.size(), 2u);
  // The frames' outer edges span [-0.5, 519.5] x [-0.5, 239.5]: pixel centres 0 .. 519, 0 .. 239.
  EXPECT_EQ(plan.canvas.x0, 0.0);
  EXPECT_EQ(plan.canvas.y0, 0.0);
  EXPECT_EQ(plan.canvas.width_px, kW + 200);
  EXPECT_EQ(plan.canvas.height_px, kH);

  // Over the canvas budget (0.1248 MP): mapped, not planned.
  PlanPanoramaOptions small;
  small.max_megapixels = 0.1;
  const PlanPanoramaResult over = PlanPanorama(alignment, sizes, small);
  EXPECT_FALSE(over.ok);
  EXPECT_EQ(over.message, "canvas of 520 x 240 px (0.124800 MP) exceeds the budget of 0.100000 MP");
  EXPECT_EQ(over.mapping.cameras.size(), 2u);
  // The planar model is drawn on the plane only.
  PlanPanoramaOptions cylinder;
  cylinder.projection = ProjectionKind::kCylindrical;
  const PlanPanoramaResult curved = PlanPanorama(alignment, sizes, cylinder);
  EXPECT_FALSE(curved.ok);
  EXPECT_EQ(curved.message, "the planar model supports only the plane projection");
}

TEST(PlanPanorama, RotationScaleIsTheMedianFocalAndTheProjectionDefaultsToSpherical) {
  AlignmentResult alignment;
  alignment.status = Status::kOk;
  alignment.model = MotionModel::kRotation;
  for (const double focal : {700.0, 500.0, 600.0}) {
    ImageCamera camera;
    camera.focal_px = focal;
    camera.principal_point_px = Point2((kW - 1) / 2.0, (kH - 1) / 2.0);
    alignment.cameras.push_back(camera);
  }
  const std::vector<ImageSize> sizes(3, ImageSize{kW, kH});
  const PlanPanoramaResult plan = PlanPanorama(alignment, sizes, {});
  ASSERT_TRUE(plan.ok) << plan.message;
  EXPECT_EQ(plan.mapping.projection, ProjectionKind::kSpherical);
  EXPECT_EQ(plan.mapping.scale, 600.0);
  const CanvasResult canvas = ComputeCanvas(plan.mapping);
  ASSERT_TRUE(canvas.ok());
  EXPECT_EQ(plan.canvas.width_px, canvas.bounds.width_px);
  EXPECT_EQ(plan.canvas.height_px, canvas.bounds.height_px);
  PlanPanoramaOptions cylinder;
  cylinder.projection = ProjectionKind::kCylindrical;
  EXPECT_EQ(PlanPanorama(alignment, sizes, cylinder).mapping.projection,
            ProjectionKind::kCylindrical);
}

// ---------------------------------------------------------------------------------------
// MakePanoramaMetadata.

TEST(MakePanoramaMetadata, TheReferenceImagesMetadataWithOurSoftware) {
  std::vector<LoadedInput> inputs(3);
  for (int i = 0; i < 3; ++i) {
    inputs[i].path = "in" + std::to_string(i);
    inputs[i].channels = 3;
    inputs[i].metadata = {{"Make", "Cam" + std::to_string(i)}, {"Software", "Other"}};
  }
  const PanoramaMetadata meta = MakePanoramaMetadata({0, 2}, 1, inputs);
  EXPECT_EQ(meta.metadata, (std::vector<std::pair<std::string, std::string>>{
                               {"Make", "Cam2"}, {"Software", "convexstitch"}}));
  EXPECT_EQ(meta.icc_profile_image, -1);
  EXPECT_FALSE(meta.icc_profiles_differ);
  EXPECT_TRUE(meta.warnings.empty());
  // A reference index out of range falls back to the first image.
  EXPECT_EQ(MakePanoramaMetadata({0, 2}, 7, inputs).metadata.front().second, "Cam0");
}

// ---------------------------------------------------------------------------------------
// LoadAndDetect and MatchPairs.

TEST_F(StagesTest, LoadReportsEveryInputAndMatchingDoesNotDependOnOrderOrThreads) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 21);
  std::vector<std::string> paths = WriteViews(truth.views);
  paths.push_back((dir_ / "missing.png").string());
  ThreadPool one(1), three(3);
  OpenedInputs files = OpenInputs(paths);
  const std::vector<InputHeader> headers = files.Headers();
  ASSERT_EQ(headers.size(), 4u);
  EXPECT_TRUE(headers[0].opened);
  EXPECT_EQ(headers[0].size.width_px, 320);
  EXPECT_EQ(headers[0].channels, 3);
  EXPECT_FALSE(headers[3].opened);
  const MemoryPlan plan = PlanMemory(headers, 1024.0, 0.6, 0.0, 3);
  EXPECT_TRUE(plan.keep_codes);
  std::vector<std::pair<std::string, int>> progress;
  const LoadResult load = LoadAndDetect(
      std::move(files), plan, {}, three,
      [&progress](const std::string& stage, int done, int) { progress.emplace_back(stage, done); });
  // One call per input (the missing one too), done rising by one from 0 to 4.
  EXPECT_EQ(progress, (std::vector<std::pair<std::string, int>>{{"load+features", 0},
                                                                {"load+features", 1},
                                                                {"load+features", 2},
                                                                {"load+features", 3},
                                                                {"load+features", 4}}));
  ASSERT_EQ(load.inputs.size(), 4u);
  EXPECT_EQ(load.NumLoaded(), 3);
  EXPECT_EQ(load.Loaded(), (std::vector<bool>{true, true, true, false}));
  EXPECT_FALSE(load.inputs[3].error.empty());
  EXPECT_EQ(load.Features()[3], nullptr);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(load.inputs[i].path, paths[i]);
    EXPECT_EQ(load.inputs[i].size.width_px, 320);
    EXPECT_GT(load.inputs[i].features.size(), 20);
    EXPECT_NE(load.inputs[i].codes, nullptr);    // Kept: the plan says so.
    EXPECT_NE(load.inputs[i].preview, nullptr);  // 160 x 120.
    EXPECT_EQ(load.inputs[i].preview->width_px(), 160);
  }

  const Pairs forward = {{0, 1}, {0, 2}, {1, 2}};
  const Pairs backward = {{1, 2}, {0, 2}, {0, 1}};
  const MatchPairsResult a = MatchPairs(load.inputs, forward, {}, one);
  const MatchPairsResult b = MatchPairs(load.inputs, backward, {}, three);
  ASSERT_EQ(a.reports.size(), 3u);
  EXPECT_TRUE(a.reports[0].accepted) << a.reports[0].reason;
  for (int k = 0; k < 3; ++k) {
    const StitchPairReport& x = a.reports[k];
    const StitchPairReport& y = b.reports[2 - k];
    EXPECT_EQ(x.image_a, y.image_a);
    EXPECT_EQ(x.image_b, y.image_b);
    EXPECT_EQ(x.num_matches, y.num_matches);
    EXPECT_EQ(x.num_inliers, y.num_inliers);
    EXPECT_EQ(x.confidence, y.confidence);
    EXPECT_EQ(x.accepted, y.accepted);
    EXPECT_EQ(x.reason, y.reason);
    EXPECT_EQ(a.matches[k].H_b_from_a, b.matches[2 - k].H_b_from_a);
    EXPECT_EQ(a.matches[k].inliers_a, b.matches[2 - k].inliers_a);
    if (x.accepted) {
      EXPECT_EQ(a.matches[k].image_a, x.image_a);
    }
  }
  // A pair with an input that was not loaded is a programmer error.
  EXPECT_THROW(MatchPairs(load.inputs, {{0, 3}}, {}, one), PreconditionError);
  EXPECT_THROW(MatchPairs(load.inputs, {{1, 1}}, {}, one), PreconditionError);
}

// ---------------------------------------------------------------------------------------
// The stages by hand, in Stitch's order.

struct ByHand {
  MemoryPlan plan;
  PairSelection selection = PairSelection::kAllPairs;
  MatchPairsResult matched;
  std::vector<PanoramaAlignment> panoramas;
  std::vector<PanoramaMemoryPlan> memory;
  std::vector<ComposePanoramaResult> composed;
};

ByHand RunByHand(const std::vector<std::string>& paths, const StitchOptions& options) {
  const StitchStageOptions stages = ToStageOptions(options);
  ThreadPool pool(options.num_threads);
  ByHand out;
  OpenedInputs files = OpenInputs(paths);
  out.plan = PlanMemory(files.Headers(), options.memory_budget_mb, options.work_megapixels,
                        options.max_input_megapixels, pool.num_threads());
  LoadResult load = LoadAndDetect(std::move(files), out.plan, stages.load, pool);
  const std::vector<const ImageFeatures*> features = load.Features();
  out.selection = ChoosePairSelection(features, stages.pairs);
  const Pairs pairs = MakePairGenerator(out.selection, stages.pairs)->Generate(features, pool);
  out.matched = MatchPairs(load.inputs, pairs, stages.match, pool);
  const ComponentsResult components = FindComponents(load.Loaded(), out.matched.reports);
  for (std::size_t c = 0; c < components.components.size(); ++c) {
    const AlignPanoramaResult aligned =
        AlignPanorama(components.components[c], load.Sizes(), out.matched, stages.alignment);
    PanoramaAlignment pano;
    pano.name = c == 0 ? "" : "." + std::to_string(c);
    pano.images = aligned.images;
    pano.alignment = aligned.alignment;
    if (!pano.images.empty()) {
      pano.metadata =
          MakePanoramaMetadata(pano.images, pano.alignment.reference_image, load.inputs);
    }
    if (aligned.ok()) {
      std::vector<ImageSize> sizes;
      for (int i : pano.images) sizes.push_back(load.inputs[i].size);
      const PlanPanoramaResult planned = PlanPanorama(pano.alignment, sizes, stages.plan);
      pano.mapping = planned.mapping;
      pano.canvas = planned.canvas;
      pano.planned = planned.ok;
    }
    if (pano.planned) {
      const ComposeInputs inputs = GatherComposeInputs(load, pano.images);
      EXPECT_TRUE(inputs.ok()) << inputs.error;
      out.memory.push_back(PlanPanoramaMemory(out.plan, inputs, pano, stages.compose));
      out.composed.push_back(
          ComposePanorama(inputs, pano, out.memory.back(), stages.compose, pool, nullptr));
    }
    out.panoramas.push_back(std::move(pano));
  }
  return out;
}

void ExpectSamePlan(const MemoryPlan& a, const MemoryPlan& b) {
  EXPECT_EQ(a.budget_mb, b.budget_mb);
  EXPECT_EQ(a.load_share_mb, b.load_share_mb);
  EXPECT_EQ(a.largest_image_mb, b.largest_image_mb);
  EXPECT_EQ(a.images_in_flight, b.images_in_flight);
  EXPECT_EQ(a.decode_bound_mb, b.decode_bound_mb);
  EXPECT_EQ(a.all_codes_mb, b.all_codes_mb);
  EXPECT_EQ(a.keep_codes, b.keep_codes);
  EXPECT_EQ(a.all_previews_mb, b.all_previews_mb);
  EXPECT_EQ(a.keep_previews, b.keep_previews);
  EXPECT_EQ(a.max_cache_mb, b.max_cache_mb);
}

void ExpectStitchIsTheStagesByHand(const std::vector<std::string>& paths,
                                   const StitchOptions& options) {
  const StitchResult stitched = Stitch(paths, options);
  const ByHand hand = RunByHand(paths, options);
  ASSERT_TRUE(stitched.ok()) << stitched.message;
  ExpectSamePlan(stitched.memory_plan, hand.plan);
  EXPECT_EQ(stitched.pair_selection, hand.selection);
  ASSERT_EQ(stitched.pairs.size(), hand.matched.reports.size());
  for (std::size_t k = 0; k < stitched.pairs.size(); ++k) {
    EXPECT_EQ(stitched.pairs[k].image_a, hand.matched.reports[k].image_a);
    EXPECT_EQ(stitched.pairs[k].image_b, hand.matched.reports[k].image_b);
    EXPECT_EQ(stitched.pairs[k].num_inliers, hand.matched.reports[k].num_inliers);
    EXPECT_EQ(stitched.pairs[k].accepted, hand.matched.reports[k].accepted);
  }
  ASSERT_EQ(stitched.panoramas.size(), hand.panoramas.size());
  ASSERT_EQ(stitched.alignment.panoramas.size(), hand.panoramas.size());
  ASSERT_EQ(stitched.alignment.inputs.size(), paths.size());
  std::size_t composed = 0;
  for (std::size_t p = 0; p < hand.panoramas.size(); ++p) {
    SCOPED_TRACE("panorama " + std::to_string(p));
    const StitchPanorama& s = stitched.panoramas[p];
    const PanoramaAlignment& saved = stitched.alignment.panoramas[p];
    const PanoramaAlignment& h = hand.panoramas[p];
    EXPECT_EQ(s.name, h.name);
    EXPECT_EQ(s.images, h.images);
    EXPECT_EQ(saved.images, h.images);
    EXPECT_EQ(s.metadata, h.metadata.metadata);
    ASSERT_EQ(s.mapping.cameras.size(), h.mapping.cameras.size());
    for (std::size_t i = 0; i < h.mapping.cameras.size(); ++i) {
      EXPECT_EQ(s.mapping.cameras[i].H_ref_from_image, h.mapping.cameras[i].H_ref_from_image);
      EXPECT_EQ(saved.mapping.cameras[i].H_ref_from_image, h.mapping.cameras[i].H_ref_from_image);
    }
    EXPECT_EQ(s.mapping.scale, h.mapping.scale);
    EXPECT_EQ(saved.canvas.x0, h.canvas.x0);
    EXPECT_EQ(saved.canvas.width_px, h.canvas.width_px);
    EXPECT_EQ(saved.planned, h.planned);
    if (!h.planned) continue;
    const ComposePanoramaResult& c = hand.composed[composed];
    const PanoramaMemoryPlan& memory = hand.memory[composed++];
    ASSERT_TRUE(s.rendered) << s.status_message;
    ASSERT_TRUE(c.rendered) << c.status_message;
    EXPECT_EQ(s.inputs_kept, memory.inputs_kept);
    EXPECT_EQ(s.inputs_mb, memory.inputs_mb);
    EXPECT_EQ(s.memory.compose_mb, memory.compose_mb);
    EXPECT_EQ(s.memory.row_band_mb, memory.row_band_mb);
    EXPECT_EQ(s.inputs_decoded_mb, c.inputs_decoded_mb);
    EXPECT_EQ(s.composed.canvas.width_px, c.composed.canvas.width_px);
    EXPECT_EQ(s.composed.panorama.pixels, c.composed.panorama.pixels);
    EXPECT_FALSE(c.composed.panorama.pixels.empty());
  }
}

TEST_F(StagesTest, StitchIsTheStagesCalledByHand) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 320, 240, 0.5, 21);
  ExpectStitchIsTheStagesByHand(WriteViews(truth.views), StitchOptions{});
}

// Brown & Lowe's candidates (1 per image: 4 < 6 pairs), on two threads.
TEST_F(StagesTest, StitchIsTheStagesCalledByHandWithCandidatePairs) {
  const test::PlanarViews truth = test::MakePlanarViews(4, 320, 240, 0.5, 11);
  StitchOptions options;
  options.match_candidates = 1;
  options.num_threads = 2;
  const std::vector<std::string> paths = WriteViews(truth.views);
  ExpectStitchIsTheStagesByHand(paths, options);
  EXPECT_EQ(Stitch(paths, options).pair_selection, PairSelection::kCandidates);
}

// The smallest budget: the inputs are read again through the cache sized by the row band.
TEST_F(StagesTest, StitchIsTheStagesCalledByHandThroughTheCache) {
  const test::PlanarViews truth = test::MakePlanarViews(3, 1024, 960, 0.5, 31);
  StitchOptions options;
  options.memory_budget_mb = kMinMemoryBudgetMb;
  const std::vector<std::string> paths = WriteViews(truth.views);
  ExpectStitchIsTheStagesByHand(paths, options);
  const StitchResult result = Stitch(paths, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_FALSE(result.memory_plan.keep_codes);
  EXPECT_FALSE(result.panoramas[0].memory.inputs_kept);
  EXPECT_GT(result.panoramas[0].memory.row_band_mb, 0.0);
}

}  // namespace
}  // namespace convexstitch
