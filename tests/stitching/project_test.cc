// StitchProject and ComposeAlignment: a run's alignment renders again, in memory, to the same
// pixels; a compose option changes the render without aligning again.
#include "convexstitch/stitching/project.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"
#include "support/temp_dir_test.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// --scale 0.5 against the 2 x 2 box average of the full render (the bound): the same
// geometry resampled once instead of twice, and blended at another resolution.
constexpr double kMinScaledPsnrDb = 30.0;
constexpr int kMaxScaledSizeErrorPx = 2;

class ProjectTest : public test::TempDirTest {};

// PSNR (peak 1) of the colour channels of `half` (rendered on `half_canvas` at half the surface
// scale of `full`) against `full` averaged over the 2 x 2 full-resolution pixels under each of
// its pixels, where both are covered (2 px margin).
double PsnrAgainstDownsampled(const ComposeResult& half, const ComposeResult& full) {
  const Image& h = half.panorama;
  const Image& f = full.panorama;
  const int alpha = h.channels - 1;
  double sum_sq = 0.0;
  long long count = 0;
  for (int y = 2; y < h.height_px - 2; ++y) {
    for (int x = 2; x < h.width_px - 2; ++x) {
      // The half pixel's surface point at full scale, in full-render pixels.
      const double fx = 2.0 * (half.canvas.x0 + x) - full.canvas.x0;
      const double fy = 2.0 * (half.canvas.y0 + y) - full.canvas.y0;
      bool covered = h.at(x - 2, y, alpha) == 1.0f && h.at(x + 2, y, alpha) == 1.0f &&
                     h.at(x, y - 2, alpha) == 1.0f && h.at(x, y + 2, alpha) == 1.0f;
      for (const double dx : {-2.0, 2.0}) {
        for (const double dy : {-2.0, 2.0}) {
          covered = covered && test::SampleBilinear(f, fx + dx, fy + dy, alpha) == 1.0f;
        }
      }
      if (!covered) continue;
      for (int c = 0; c < alpha; ++c) {
        double box = 0.0;
        for (const double dx : {-0.5, 0.5}) {
          for (const double dy : {-0.5, 0.5}) box += test::SampleBilinear(f, fx + dx, fy + dy, c);
        }
        const double diff = h.at(x, y, c) - box / 4.0;
        sum_sq += diff * diff;
        ++count;
      }
    }
  }
  EXPECT_GT(count, 20000);
  return 10.0 * std::log10(static_cast<double>(count) / sum_sq);
}

TEST_F(ProjectTest, ComposeAlignmentRendersTheStitchedPixelsAgain) {
  const std::vector<std::string> paths =
      WriteViews(test::MakeRotationViews(3, 480, 360, 50.0, 20.0, 2.0, 12).views);
  StitchOptions options;
  options.alignment.auto_model = false;
  options.alignment.model = MotionModel::kRotation;
  const StitchResult stitched = Stitch(paths, options);
  ASSERT_TRUE(stitched.ok()) << stitched.message;
  const StitchProject project = MakeStitchProject(stitched, options);
  EXPECT_EQ(project.format_version, kProjectFormatVersion);
  EXPECT_FALSE(project.program_version.empty());
  ASSERT_EQ(project.inputs.size(), 3u);
  EXPECT_EQ(project.inputs[1].size.width_px, 480);
  ASSERT_EQ(project.panoramas.size(), 1u);
  EXPECT_EQ(project.panoramas[0].gains.size(), 3u);
  for (const StitchPairReport& pair : project.pairs) EXPECT_TRUE(pair.accepted);
  // Files without an orientation tag: 1 (upright). Per pair its inliers, capped, each a match
  // of the run's verified ones (the same points in full-resolution pixels).
  for (const ProjectInput& in : project.inputs) EXPECT_EQ(in.orientation, 1);
  ASSERT_EQ(project.pair_inliers.size(), project.pairs.size());
  ASSERT_EQ(stitched.pair_matches.size(), stitched.pairs.size());
  for (std::size_t k = 0; k < project.pairs.size(); ++k) {
    const ProjectPairInliers& kept = project.pair_inliers[k];
    ASSERT_EQ(kept.points_a.size(), kept.points_b.size());
    EXPECT_GT(kept.points_a.size(), 0u);
    EXPECT_LE(kept.points_a.size(), static_cast<std::size_t>(kProjectMaxInliersPerPair));
    EXPECT_LE(static_cast<int>(kept.points_a.size()), project.pairs[k].num_inliers);
    const PairMatches* run = nullptr;
    for (const PairMatches& m : stitched.pair_matches) {
      if (m.image_a == project.pairs[k].image_a && m.image_b == project.pairs[k].image_b &&
          !m.inliers_a.empty()) {
        run = &m;
      }
    }
    ASSERT_NE(run, nullptr);
    for (std::size_t i = 0; i < kept.points_a.size(); ++i) {
      bool found = false;
      for (std::size_t j = 0; j < run->inliers_a.size() && !found; ++j) {
        found = run->inliers_a[j] == kept.points_a[i] && run->inliers_b[j] == kept.points_b[i];
      }
      EXPECT_TRUE(found) << k << ": " << i;
    }
  }

  const StitchAlignment alignment = ToStitchAlignment(project, paths);
  const StitchResult composed = ComposeAlignment(alignment, options);
  ASSERT_TRUE(composed.ok()) << composed.message;
  ASSERT_EQ(composed.panoramas.size(), 1u);
  const Image& a = stitched.panoramas[0].composed.panorama;
  const Image& b = composed.panoramas[0].composed.panorama;
  EXPECT_EQ(a.width_px, b.width_px);
  EXPECT_EQ(a.height_px, b.height_px);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(composed.panoramas[0].composed.gains, stitched.panoramas[0].composed.gains);
  // The metadata is made again from the reference image.
  EXPECT_EQ(composed.panoramas[0].metadata, stitched.panoramas[0].metadata);

  // Another blend: the same canvas, other pixels.
  StitchOptions feather = options;
  feather.compose.blend = BlendMode::kFeather;
  const StitchResult feathered = ComposeAlignment(alignment, feather);
  ASSERT_TRUE(feathered.ok()) << feathered.message;
  const Image& c = feathered.panoramas[0].composed.panorama;
  EXPECT_EQ(c.width_px, a.width_px);
  EXPECT_EQ(c.height_px, a.height_px);
  EXPECT_NE(c.pixels, a.pixels);
}

TEST_F(ProjectTest, AlignOnlyPlansWithoutComposing) {
  const std::vector<std::string> paths =
      WriteViews(test::MakePlanarViews(2, 480, 360, 0.65, 23).views);
  StitchOptions options;
  options.align_only = true;
  const StitchResult result = Stitch(paths, options);
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_EQ(result.alignment.panoramas.size(), 1u);
  EXPECT_TRUE(result.alignment.panoramas[0].planned);
  EXPECT_FALSE(result.panoramas[0].rendered);
  EXPECT_TRUE(result.panoramas[0].composed.panorama.empty());
  EXPECT_TRUE(MakeStitchProject(result, options).panoramas[0].gains.empty());
}

TEST_F(ProjectTest, AnInputOfAnotherSizeIsNotRendered) {
  const std::vector<std::string> paths =
      WriteViews(test::MakePlanarViews(2, 480, 360, 0.65, 23).views);
  StitchOptions options;
  options.align_only = true;
  const StitchResult result = Stitch(paths, options);
  ASSERT_TRUE(result.ok()) << result.message;
  StitchAlignment alignment = result.alignment;
  alignment.inputs[1].size.width_px = 479;
  options.align_only = false;
  const StitchResult composed = ComposeAlignment(alignment, options);
  EXPECT_FALSE(composed.ok());
  EXPECT_FALSE(composed.panoramas[0].rendered);
  EXPECT_NE(composed.panoramas[0].status_message.find("479x360"), std::string::npos)
      << composed.panoramas[0].status_message;
}

// ReplanPanorama at half the scale: about half the canvas, of the same geometry (the full
// render box-averaged), for both models (planar: H_pano_from_image times diag(S, S, 1)).
TEST_F(ProjectTest, HalfScaleRendersTheSameGeometryAtHalfSize) {
  for (const bool rotation : {false, true}) {
    SCOPED_TRACE(rotation ? "rotation" : "planar");
    const std::vector<std::string> paths =
        WriteViews(rotation ? test::MakeRotationViews(3, 480, 360, 50.0, 20.0, 2.0, 12).views
                            : test::MakePlanarViews(3, 480, 360, 0.6, 23).views);
    StitchOptions options;
    options.alignment.auto_model = false;
    options.alignment.model = rotation ? MotionModel::kRotation : MotionModel::kPlanar;
    const StitchResult full = Stitch(paths, options);
    ASSERT_TRUE(full.ok()) << full.message;
    StitchAlignment alignment = full.alignment;
    PanoramaAlignment& pano = alignment.panoramas[0];
    pano = ReplanPanorama(pano, {.projection = pano.mapping.projection, .scale = 0.5});
    ASSERT_TRUE(pano.planned) << pano.status_message;
    EXPECT_DOUBLE_EQ(pano.mapping.scale, 0.5 * full.alignment.panoramas[0].mapping.scale);
    const StitchResult half = ComposeAlignment(alignment, options);
    ASSERT_TRUE(half.ok()) << half.message;
    const ComposeResult& h = half.panoramas[0].composed;
    const ComposeResult& f = full.panoramas[0].composed;
    EXPECT_NEAR(h.canvas.width_px, f.canvas.width_px / 2.0, kMaxScaledSizeErrorPx);
    EXPECT_NEAR(h.canvas.height_px, f.canvas.height_px / 2.0, kMaxScaledSizeErrorPx);
    const double psnr = PsnrAgainstDownsampled(h, f);
    std::printf("half scale against the downsampled full render: %.2f dB\n", psnr);
    EXPECT_GE(psnr, kMinScaledPsnrDb);
  }
}

// PanoramaAlignment::fixed_gains replace the estimated gains; a count that does not fit the
// panorama is an expected failure, and StitchOptions refuses canvas-wide fixed gains.
TEST_F(ProjectTest, FixedGainsAreAppliedInsteadOfEstimated) {
  const std::vector<std::string> paths =
      WriteViews(test::MakePlanarViews(2, 480, 360, 0.65, 23).views);
  StitchOptions options;
  const StitchResult stitched = Stitch(paths, options);
  ASSERT_TRUE(stitched.ok()) << stitched.message;
  StitchAlignment alignment = stitched.alignment;
  const std::vector<std::vector<double>> gains = {{1.25, 1.0, 0.8}, {0.9, 1.1, 1.0}};
  alignment.panoramas[0].fixed_gains = gains;
  const StitchResult fixed = ComposeAlignment(alignment, options);
  ASSERT_TRUE(fixed.ok()) << fixed.message;
  EXPECT_EQ(fixed.panoramas[0].composed.gains, gains);
  EXPECT_NE(stitched.panoramas[0].composed.gains, gains);

  alignment.panoramas[0].fixed_gains = {{1.0, 1.0, 1.0}};
  const StitchResult wrong = ComposeAlignment(alignment, options);
  EXPECT_FALSE(wrong.ok());
  EXPECT_NE(wrong.panoramas[0].status_message.find("fixed_gains has 1 images' gains for 2"),
            std::string::npos)
      << wrong.panoramas[0].status_message;

  options.compose.fixed_gains = gains;
  std::string why;
  EXPECT_FALSE(options.Validate(&why));
  EXPECT_NE(why.find("PanoramaAlignment::fixed_gains"), std::string::npos) << why;
  ComposeOptions compose;
  compose.fixed_gains = {{1.0, -1.0, 1.0}};
  EXPECT_FALSE(compose.Validate(&why));
  EXPECT_NE(why.find("fixed_gains[0] must be positive"), std::string::npos) << why;
}

}  // namespace
}  // namespace convexstitch
