// Alignment of many images (issue 16, item 3): the sparse solver and the match budget of large
// sets still recover the truth within alignment_test's tolerances; auto's rotation fit of a
// planar set stops early; the model not chosen comes back as a request for it would return it.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "convexstitch/stitching/alignment.h"
#include "support/alignment_sets.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

// The tolerances of alignment_test: focal within 1 %, the relative rotation of every matched
// pair within 0.1 deg, the final RMS within 1.3 px (about twice the 0.5 px noise sigma).
constexpr double kFocalRelativeTolerance = 0.01;
constexpr double kMaxRelativeRotationDeg = 0.1;
constexpr double kMaxFinalRmsPx = 1.3;
// Planar: RMS over a view's frame of the recovered vs true homography into the reference.
constexpr double kMaxFrameRmsPx = 1.0;

AlignmentOptions Requested(MotionModel model) {
  AlignmentOptions options;
  options.auto_model = false;
  options.model = model;
  return options;
}

double AngleDeg(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle() * 180.0 / std::numbers::pi;
}

bool SameBits(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 9) == 0;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

void ExpectSameResult(const AlignmentResult& a, const AlignmentResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.model_reason, b.model_reason);
  EXPECT_EQ(a.reference_image, b.reference_image);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.wave_correction_applied, b.wave_correction_applied);
  EXPECT_EQ(a.focal_sources, b.focal_sources);
  EXPECT_TRUE(SameBits(a.rms_error_initial_px, b.rms_error_initial_px));
  EXPECT_TRUE(SameBits(a.rms_error_final_px, b.rms_error_final_px));
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    EXPECT_TRUE(SameBits(a.cameras[i].H_ref_from_image, b.cameras[i].H_ref_from_image)) << i;
    EXPECT_TRUE(SameBits(a.cameras[i].R_camera_from_ref, b.cameras[i].R_camera_from_ref)) << i;
    EXPECT_TRUE(SameBits(a.cameras[i].focal_px, b.cameras[i].focal_px)) << i;
  }
}

// 30 small views of a rotating camera (two and a half rings, 91 pairs: the match budget
// applies, and the sparse solver).
test::AlignmentSet RotatingSet(int num_images, std::uint64_t seed) {
  test::AlignmentSetOptions options;
  options.num_images = num_images;
  options.width_px = 320;
  options.height_px = 240;
  options.matches_per_full_overlap = 400;
  return test::MakeRotatingCameraSet(options, seed);
}

TEST(AlignManyImages, ThirtyRotatingViewsRecoverTheTruth) {
  const std::uint64_t seed = test::CaseSeed(4601, 0);
  SCOPED_TRACE(test::SeedTrace(seed));
  const test::AlignmentSet set = RotatingSet(30, seed);
  ASSERT_GT(set.pairs.size(), 30u);  // Beyond 30 pairs: fewer than 200 matches per pair.
  const AlignmentResult result = AlignImages(set.sizes, set.pairs);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.model, MotionModel::kRotation) << result.model_reason;
  EXPECT_EQ(result.bundle_adjustments, 3);  // Auto: the three models (no weak pairs).
  EXPECT_LT(result.rms_error_final_px, kMaxFinalRmsPx);
  for (size_t i = 0; i < set.sizes.size(); ++i) {
    EXPECT_NEAR(result.cameras[i].focal_px, set.focal_px, kFocalRelativeTolerance * set.focal_px)
        << "image " << i;
  }
  for (const PairMatches& p : set.pairs) {
    const Eigen::Matrix3d estimated = result.cameras[p.image_b].R_camera_from_ref *
                                      result.cameras[p.image_a].R_camera_from_ref.transpose();
    const Eigen::Matrix3d truth =
        set.R_camera_from_world[p.image_b] * set.R_camera_from_world[p.image_a].transpose();
    EXPECT_LT(AngleDeg(estimated * truth.transpose()), kMaxRelativeRotationDeg)
        << "pair " << p.image_a << "-" << p.image_b;
  }
  // Bit-identical run to run (one thread, a fixed sparse solver).
  ExpectSameResult(result, AlignImages(set.sizes, set.pairs));
}

TEST(AlignManyImages, PlanarMosaicRecoversTheTruthAndStopsTheRotationFitEarly) {
  const std::uint64_t seed = test::CaseSeed(4602, 0);
  SCOPED_TRACE(test::SeedTrace(seed));
  test::AlignmentSetOptions options;
  options.num_images = 16;  // 4 x 4 views of a tilted plane.
  options.width_px = 320;
  options.height_px = 240;
  options.matches_per_full_overlap = 400;
  const test::AlignmentSet set = test::MakePlanarMosaicSet(options, seed);
  ASSERT_GT(set.pairs.size(), 30u);
  const AlignmentResult result = AlignImages(set.sizes, set.pairs);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.model, MotionModel::kPlanar) << result.model_reason;
  EXPECT_LT(result.rms_error_final_px, kMaxFinalRmsPx);
  const int ref = result.reference_image;
  for (size_t i = 0; i < set.sizes.size(); ++i) {
    const Eigen::Matrix3d truth = set.H_world_from_image[ref].inverse() * set.H_world_from_image[i];
    EXPECT_LT(test::RmsGridTransferDifference(result.cameras[i].H_ref_from_image, truth,
                                              set.sizes[i].width_px, set.sizes[i].height_px),
              kMaxFrameRmsPx)
        << "image " << i;
  }
  // The rotation model cannot explain a translating camera: its fit stopped early, so it is
  // not offered as the other model (a request would run it to the end).
  EXPECT_EQ(result.bundle_adjustments, 3);
  EXPECT_NE(result.model_reason.find("stopped early"), std::string::npos) << result.model_reason;
  EXPECT_EQ(result.other_model, nullptr);
  // A request runs the rotation model to the iteration limit (a few iterations here).
  AlignmentOptions rotation_only = Requested(MotionModel::kRotation);
  rotation_only.max_iterations = 12;
  const AlignmentResult rotation = AlignImages(set.sizes, set.pairs, rotation_only);
  EXPECT_GE(rotation.iterations, rotation_only.max_iterations) << rotation.message;
  EXPECT_EQ(rotation.message.find("stopped early"), std::string::npos) << rotation.message;
}

TEST(AlignManyImages, TheModelNotChosenIsWhatARequestReturns) {
  const std::uint64_t seed = test::CaseSeed(4603, 0);
  SCOPED_TRACE(test::SeedTrace(seed));
  for (int n : {5, 30}) {
    SCOPED_TRACE(std::to_string(n) + " images");
    const test::AlignmentSet set = RotatingSet(n, DeriveSeed(seed, n));
    const AlignmentResult chosen = AlignImages(set.sizes, set.pairs);
    ASSERT_TRUE(chosen.ok()) << chosen.message;
    ASSERT_EQ(chosen.model, MotionModel::kRotation) << chosen.model_reason;
    ASSERT_NE(chosen.other_model, nullptr);
    const AlignmentResult planar =
        AlignImages(set.sizes, set.pairs, Requested(MotionModel::kPlanar));
    EXPECT_EQ(planar.bundle_adjustments, 1);
    EXPECT_EQ(planar.other_model, nullptr);
    ExpectSameResult(*chosen.other_model, planar);
    EXPECT_EQ(chosen.other_model->bundle_adjustments, 1);
  }
  // Without bundle adjustment nothing is adjusted.
  const test::AlignmentSet set = RotatingSet(5, seed);
  AlignmentOptions chained;
  chained.bundle_adjust = false;
  EXPECT_EQ(AlignImages(set.sizes, set.pairs, chained).bundle_adjustments, 0);
}

}  // namespace
}  // namespace convexstitch
