// StitchProject and ComposeAlignment: a run's alignment renders again, in memory, to the same
// pixels; a compose option changes the render without aligning again.
#include "convexstitch/stitching/project.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"
#include "support/temp_dir_test.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

class ProjectTest : public test::TempDirTest {};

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

}  // namespace
}  // namespace convexstitch
