// Tests of SIFT detection and matching on a procedural image and its warp by a known
// homography (ground truth), including determinism across OpenCV thread counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <opencv2/core.hpp>
#include <set>
#include <utility>

#include "convexstitch/core/rng.h"
#include "convexstitch/features/features.h"
#include "convexstitch/geometry/homography.h"
#include "features/synthetic_image.h"

namespace convexstitch {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
// A match is "correct" if the ground-truth H maps its image-1 point within this distance of
// its image-2 point: SIFT localisation on a blurred, bilinearly resampled image is sub-pixel,
// 3 px leaves room for large-scale keypoints.
constexpr double kCorrectMatchPx = 3.0;
// Lowe's ratio test at 0.8 on this synthetic pair; the measured rate is printed.
constexpr double kMinCorrectFraction = 0.8;
// The bound: with its default trees and checks the kd-forest finds at least this
// fraction of the brute-force ratio-test matches (the measured recall is printed).
constexpr double kMinKdForestRecall = 0.9;
// More checks than any test set has features: the kd-forest search is then exact.
constexpr int kUnlimitedChecks = 1 << 30;
// Masks: keypoints this far from the mask's edge are unaffected by it (SIFT's descriptor
// window is computed on the unmasked image; the margin covers keypoint refinement).
constexpr double kMaskMarginPx = 20.0;

// Restores OpenCV's global thread count when a test changes it.
class ScopedNumThreads {
 public:
  explicit ScopedNumThreads(int n) : saved_(cv::getNumThreads()) { cv::setNumThreads(n); }
  ~ScopedNumThreads() { cv::setNumThreads(saved_); }

 private:
  int saved_;
};

class FeaturesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    image1_ = new Image(test::MakeTexturedImage(kWidth, kHeight, 11));
    image2_ = new Image(test::WarpImage(*image1_, test::ModerateHomography(), kWidth, kHeight));
  }
  static void TearDownTestSuite() {
    delete image1_;
    delete image2_;
  }
  static Image* image1_;
  static Image* image2_;
};
Image* FeaturesTest::image1_ = nullptr;
Image* FeaturesTest::image2_ = nullptr;

ImageFeatures Detect(const Image& image, const FeatureOptions& options = {}) {
  DetectFeaturesResult result = DetectFeatures(image, options);
  EXPECT_TRUE(result.ok()) << result.message;
  EXPECT_TRUE(result.features.IsConsistent());
  return std::move(result.features);
}

void ExpectSameMatches(const std::vector<FeatureMatch>& a, const std::vector<FeatureMatch>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].index1, b[i].index1) << i;
    EXPECT_EQ(a[i].index2, b[i].index2) << i;
    EXPECT_EQ(a[i].distance, b[i].distance) << i;  // Bit-identical, not just close.
  }
}

MatchOptions KdForestOptionsWith(int checks = KdForestOptions{}.checks) {
  MatchOptions options;
  options.matcher = MatcherKind::kKdForest;
  options.kd_forest.checks = checks;
  return options;
}

void ExpectBitIdentical(const ImageFeatures& a, const ImageFeatures& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < a.size(); ++i) {
    // Exact comparisons on purpose: determinism means bit-identical.
    ASSERT_EQ(a.keypoints_px[i].x(), b.keypoints_px[i].x()) << i;
    ASSERT_EQ(a.keypoints_px[i].y(), b.keypoints_px[i].y()) << i;
  }
  EXPECT_EQ(a.sizes_px, b.sizes_px);
  EXPECT_EQ(a.orientations_deg, b.orientations_deg);
  EXPECT_EQ(a.responses, b.responses);
  EXPECT_EQ(a.descriptors, b.descriptors);
}

TEST_F(FeaturesTest, RatioTestMatchesAgreeWithTheKnownHomography) {
  const ImageFeatures f1 = Detect(*image1_);
  const ImageFeatures f2 = Detect(*image2_);
  EXPECT_GT(f1.size(), 500);
  EXPECT_GT(f2.size(), 500);
  EXPECT_EQ(f1.descriptor_size, 128);
  EXPECT_EQ(f1.image_width_px, kWidth);
  for (const Point2& p : f1.keypoints_px) {
    EXPECT_TRUE(p.x() >= -0.5 && p.x() <= kWidth - 0.5 && p.y() >= -0.5 && p.y() <= kHeight - 0.5)
        << p.transpose();
  }
  const std::vector<FeatureMatch> matches = MatchFeatures(f1, f2);
  ASSERT_GT(matches.size(), 200u);
  const Eigen::Matrix3d H = test::ModerateHomography();
  int correct = 0;
  for (const FeatureMatch& m : matches) {
    if (ForwardTransferError(H, f1.keypoints_px[m.index1], f2.keypoints_px[m.index2]) <
        kCorrectMatchPx) {
      ++correct;
    }
  }
  const double fraction = static_cast<double>(correct) / static_cast<double>(matches.size());
  std::cout << "[ measured ] features " << f1.size() << " / " << f2.size() << ", matches "
            << matches.size() << ", within " << kCorrectMatchPx << " px of H: " << correct << " ("
            << 100.0 * fraction << " %)\n";
  EXPECT_GE(fraction, kMinCorrectFraction);
}

TEST_F(FeaturesTest, DeterministicAcrossRunsAndOpenCvThreadCounts) {
  // OpenCV here runs on TBB, which never uses more threads than cores (2 on the CI machine),
  // so 1 vs 2 is the meaningful comparison.
  ImageFeatures one_thread, two_threads, two_threads_again;
  {
    ScopedNumThreads threads(1);
    one_thread = Detect(*image1_);
  }
  {
    ScopedNumThreads threads(2);
    two_threads = Detect(*image1_);
    two_threads_again = Detect(*image1_);
  }
  ExpectBitIdentical(one_thread, two_threads);
  ExpectBitIdentical(two_threads, two_threads_again);

  // The cap must not depend on the thread count either.
  FeatureOptions capped;
  capped.max_features = 300;
  ImageFeatures capped1, capped2;
  {
    ScopedNumThreads threads(1);
    capped1 = Detect(*image2_, capped);
  }
  {
    ScopedNumThreads threads(2);
    capped2 = Detect(*image2_, capped);
  }
  ExpectBitIdentical(capped1, capped2);

  const ImageFeatures other = Detect(*image2_);
  std::vector<FeatureMatch> m1, m2;
  {
    ScopedNumThreads threads(1);
    m1 = MatchFeatures(one_thread, other);
  }
  {
    ScopedNumThreads threads(2);
    m2 = MatchFeatures(two_threads, other);
  }
  ASSERT_EQ(m1.size(), m2.size());
  for (std::size_t i = 0; i < m1.size(); ++i) {
    EXPECT_EQ(m1[i].index1, m2[i].index1);
    EXPECT_EQ(m1[i].index2, m2[i].index2);
    EXPECT_EQ(m1[i].distance, m2[i].distance);
  }
}

TEST_F(FeaturesTest, MaxFeaturesKeepsTheStrongestInRankOrder) {
  FeatureOptions uncapped;
  uncapped.max_features = 1000000;
  const DetectFeaturesResult all = DetectFeatures(*image1_, uncapped);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all.features.size(), all.num_detected);
  for (int i = 1; i < all.features.size(); ++i) {
    EXPECT_GE(all.features.responses[i - 1], all.features.responses[i]);
  }
  constexpr int kCap = 150;
  ASSERT_GT(all.num_detected, kCap);
  FeatureOptions capped;
  capped.max_features = kCap;
  const DetectFeaturesResult few = DetectFeatures(*image1_, capped);
  ASSERT_TRUE(few.ok());
  EXPECT_EQ(few.features.size(), kCap);
  // Detection caps before describing (ties at the cut-off kept), so it reports at least the
  // cap and at most everything.
  EXPECT_GE(few.num_detected, kCap);
  EXPECT_LE(few.num_detected, all.num_detected);
  // The capped set is exactly the strongest prefix of the uncapped ranking.
  for (int i = 0; i < kCap; ++i) {
    EXPECT_EQ(few.features.keypoints_px[i], all.features.keypoints_px[i]);
    EXPECT_EQ(few.features.responses[i], all.features.responses[i]);
  }
  EXPECT_TRUE(std::equal(few.features.descriptors.begin(), few.features.descriptors.end(),
                         all.features.descriptors.begin()));
}

TEST_F(FeaturesTest, MutualAndStricterRatioGiveSubsetsInIndexOrder) {
  const ImageFeatures f1 = Detect(*image1_);
  const ImageFeatures f2 = Detect(*image2_);
  const std::vector<FeatureMatch> plain = MatchFeatures(f1, f2);
  MatchOptions mutual_options;
  mutual_options.mutual = true;
  MatchOptions strict_options;
  strict_options.ratio = 0.6;
  const std::vector<FeatureMatch> mutual = MatchFeatures(f1, f2, mutual_options);
  const std::vector<FeatureMatch> strict = MatchFeatures(f1, f2, strict_options);
  EXPECT_LE(mutual.size(), plain.size());
  EXPECT_LT(strict.size(), plain.size());
  EXPECT_GT(mutual.size(), plain.size() / 2);
  auto contains = [&plain](const FeatureMatch& m) {
    const auto it =
        std::lower_bound(plain.begin(), plain.end(), m.index1,
                         [](const FeatureMatch& a, int index1) { return a.index1 < index1; });
    return it != plain.end() && it->index1 == m.index1 && it->index2 == m.index2 &&
           it->distance == m.distance;
  };
  for (const auto* list : {&plain, &mutual, &strict}) {
    for (std::size_t i = 1; i < list->size(); ++i) {
      EXPECT_LT((*list)[i - 1].index1, (*list)[i].index1);
    }
    for (const FeatureMatch& m : *list) EXPECT_TRUE(contains(m));
  }
  // Mutual: no image-2 feature is used twice.
  std::vector<int> used;
  for (const FeatureMatch& m : mutual) used.push_back(m.index2);
  std::sort(used.begin(), used.end());
  EXPECT_EQ(std::adjacent_find(used.begin(), used.end()), used.end());
}

TEST_F(FeaturesTest, KdForestWithUnlimitedChecksEqualsBruteForce) {
  const ImageFeatures f1 = Detect(*image1_);
  const ImageFeatures f2 = Detect(*image2_);
  for (const bool mutual : {false, true}) {
    MatchOptions brute;
    brute.mutual = mutual;
    MatchOptions kd = KdForestOptionsWith(kUnlimitedChecks);
    kd.mutual = mutual;
    const std::vector<FeatureMatch> expected = MatchFeatures(f1, f2, brute);
    ASSERT_GT(expected.size(), 200u);
    ExpectSameMatches(MatchFeatures(f1, f2, kd), expected);
    // Whatever the trees (seed, count), an exhaustive search finds the same neighbours.
    kd.kd_forest.seed = 12345;
    kd.kd_forest.trees = 1;
    ExpectSameMatches(MatchFeatures(f1, f2, kd), expected);
  }
}

TEST_F(FeaturesTest, FeatureIndexGivesTheMatchesOfAForestBuiltPerCall) {
  // A FeatureIndex is the forest MatchFeatures would build from the same trees and seed, so
  // reusing it (the pipeline builds one per image) returns bit-identical matches, whatever
  // the checks, and with unlimited checks exactly the brute-force matches.
  const ImageFeatures f1 = Detect(*image1_);
  const ImageFeatures f2 = Detect(*image2_);
  KdForestOptions trees;
  trees.seed = 987;
  trees.trees = 3;
  const FeatureIndex index2(f2, trees);
  EXPECT_EQ(&index2.features(), &f2);
  for (const int checks : {16, KdForestOptions{}.checks}) {
    for (const bool mutual : {false, true}) {
      MatchOptions per_call = KdForestOptionsWith(checks);
      per_call.kd_forest.seed = trees.seed;
      per_call.kd_forest.trees = trees.trees;
      per_call.mutual = mutual;
      const std::vector<FeatureMatch> expected = MatchFeatures(f1, f2, per_call);
      ASSERT_GT(expected.size(), 100u);
      ExpectSameMatches(MatchFeatures(f1, index2, per_call), expected);
      // The index's trees apply, not those of the options (the checks do).
      MatchOptions other_trees = per_call;
      other_trees.kd_forest.seed = 1;
      other_trees.kd_forest.trees = 1;
      if (!mutual) ExpectSameMatches(MatchFeatures(f1, index2, other_trees), expected);
    }
  }
  MatchOptions brute;
  ExpectSameMatches(MatchFeatures(f1, index2, KdForestOptionsWith(kUnlimitedChecks)),
                    MatchFeatures(f1, f2, brute));
  EXPECT_THROW(MatchFeatures(f1, index2, brute), PreconditionError);  // Needs kKdForest.
  EXPECT_TRUE(MatchFeatures(ImageFeatures{}, index2, KdForestOptionsWith()).empty());
}

TEST(FeaturesKdForest, TiesAndDuplicatesResolveLikeBruteForce) {
  // Coarsely quantised random descriptors with many exact duplicates: equal distances are
  // frequent, and the exact kd-forest must break them by the lower index as BFMatcher does.
  Rng rng(7);
  const auto make = [&rng](int n, int distinct) {
    ImageFeatures f;
    f.descriptor_size = 8;
    std::vector<std::vector<float>> pool(static_cast<std::size_t>(distinct));
    for (auto& d : pool) {
      for (int k = 0; k < f.descriptor_size; ++k) d.push_back(float(rng.UniformInt(4)) * 64.0f);
    }
    for (int i = 0; i < n; ++i) {
      const auto& d = pool[rng.UniformInt(static_cast<std::uint32_t>(distinct))];
      f.descriptors.insert(f.descriptors.end(), d.begin(), d.end());
      f.keypoints_px.emplace_back(i, 0.0);
      f.sizes_px.push_back(1.0f);
      f.orientations_deg.push_back(0.0f);
      f.responses.push_back(1.0f);
    }
    return f;
  };
  const ImageFeatures f1 = make(300, 150);
  const ImageFeatures f2 = make(400, 120);
  for (const double ratio : {0.8, 1.0}) {
    for (const bool mutual : {false, true}) {
      MatchOptions brute;
      brute.ratio = ratio;
      brute.mutual = mutual;
      MatchOptions kd = KdForestOptionsWith(kUnlimitedChecks);
      kd.ratio = ratio;
      kd.mutual = mutual;
      const std::vector<FeatureMatch> expected = MatchFeatures(f1, f2, brute);
      ASSERT_FALSE(expected.empty());
      ExpectSameMatches(MatchFeatures(f1, f2, kd), expected);
    }
  }
  // A single candidate is never matched, with either matcher.
  ImageFeatures one = make(1, 1);
  EXPECT_TRUE(MatchFeatures(f1, one, KdForestOptionsWith()).empty());
  EXPECT_FALSE(MatchFeatures(one, f2, KdForestOptionsWith(kUnlimitedChecks)).size() > 1u);
}

TEST_F(FeaturesTest, KdForestDefaultsFindMostRatioTestMatchesDeterministically) {
  FeatureOptions pipeline_features;
  pipeline_features.max_features = 2000;  // StitchOptions' default.
  const ImageFeatures f1 = Detect(*image1_, pipeline_features);
  const ImageFeatures f2 = Detect(*image2_, pipeline_features);
  using Clock = std::chrono::steady_clock;
  auto start = Clock::now();
  const std::vector<FeatureMatch> brute = MatchFeatures(f1, f2);
  const double brute_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  start = Clock::now();
  const std::vector<FeatureMatch> kd = MatchFeatures(f1, f2, KdForestOptionsWith());
  const double kd_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  ASSERT_GT(brute.size(), 200u);
  std::set<std::pair<int, int>> found;
  for (const FeatureMatch& m : kd) found.insert({m.index1, m.index2});
  int recalled = 0;
  for (const FeatureMatch& m : brute) recalled += found.count({m.index1, m.index2}) > 0 ? 1 : 0;
  const double recall = static_cast<double>(recalled) / static_cast<double>(brute.size());
  std::cout << "[ measured ] features " << f1.size() << " / " << f2.size()
            << ", brute-force matches " << brute.size() << " in " << brute_ms
            << " ms, kd-forest (trees " << KdForestOptions{}.trees << ", checks "
            << KdForestOptions{}.checks << ") " << kd.size() << " in " << kd_ms << " ms, recall "
            << 100.0 * recall << " %\n";
  EXPECT_GE(recall, kMinKdForestRecall);
  // Index order, and each match also passed the ratio test against its own neighbours.
  for (std::size_t i = 1; i < kd.size(); ++i) EXPECT_LT(kd[i - 1].index1, kd[i].index1);

  // Deterministic: the same call again, and under other OpenCV thread counts.
  ExpectSameMatches(MatchFeatures(f1, f2, KdForestOptionsWith()), kd);
  {
    ScopedNumThreads threads(1);
    ExpectSameMatches(MatchFeatures(f1, f2, KdForestOptionsWith()), kd);
  }
  {
    ScopedNumThreads threads(2);
    ExpectSameMatches(MatchFeatures(f1, f2, KdForestOptionsWith()), kd);
  }
  // Another seed builds other trees; the recall bound holds for it too.
  MatchOptions reseeded = KdForestOptionsWith();
  reseeded.kd_forest.seed = 99;
  found.clear();
  for (const FeatureMatch& m : MatchFeatures(f1, f2, reseeded)) found.insert({m.index1, m.index2});
  recalled = 0;
  for (const FeatureMatch& m : brute) recalled += found.count({m.index1, m.index2}) > 0 ? 1 : 0;
  EXPECT_GE(static_cast<double>(recalled) / static_cast<double>(brute.size()), kMinKdForestRecall);
}

TEST_F(FeaturesTest, MaskKeepsKeypointsOnlyWhereItIsSet) {
  FeatureOptions uncapped;
  uncapped.max_features = 1000000;
  // Left half blanked (0), right half set (1); a 3-channel mask uses channel 0 only.
  Image mask = Image::Zeros(kWidth, kHeight, 3);
  const int edge = kWidth / 2;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = edge; x < kWidth; ++x) mask.at(x, y, 0) = 1.0f;
    for (int x = 0; x < edge; ++x) mask.at(x, y, 1) = 1.0f;  // Ignored.
  }
  const DetectFeaturesResult masked = DetectFeatures(*image1_, mask, uncapped);
  ASSERT_TRUE(masked.ok()) << masked.message;
  const ImageFeatures all = Detect(*image1_, uncapped);
  ASSERT_GT(masked.features.size(), 100);
  EXPECT_LT(masked.features.size(), all.size());
  // Keypoints are tested at their nearest pixel, so none lies left of edge - 0.5.
  for (const Point2& p : masked.features.keypoints_px) EXPECT_GE(p.x(), edge - 0.5) << p;
  // Away from the edge, exactly the unmasked keypoints (with identical descriptors).
  const auto far_right = [&](const ImageFeatures& f) {
    std::vector<std::pair<std::pair<double, double>, std::vector<float>>> kept;
    for (int i = 0; i < f.size(); ++i) {
      if (f.keypoints_px[i].x() < edge + kMaskMarginPx) continue;
      kept.push_back({{f.keypoints_px[i].x(), f.keypoints_px[i].y()},
                      std::vector<float>(f.descriptor(i), f.descriptor(i) + f.descriptor_size)});
    }
    std::sort(kept.begin(), kept.end());
    return kept;
  };
  const auto expected = far_right(all);
  EXPECT_GT(expected.size(), 100u);
  EXPECT_EQ(far_right(masked.features), expected);

  // An empty mask is no mask; a mask of another size is invalid input with the sizes.
  const DetectFeaturesResult unmasked = DetectFeatures(*image1_, Image{}, uncapped);
  ASSERT_TRUE(unmasked.ok());
  ExpectBitIdentical(unmasked.features, all);
  const DetectFeaturesResult wrong = DetectFeatures(*image1_, Image::Zeros(kWidth, 10, 1));
  EXPECT_EQ(wrong.status, Status::kInvalidInput);
  EXPECT_NE(wrong.message.find("640x10"), std::string::npos) << wrong.message;
  // An all-zero mask gives no keypoints, without error.
  const DetectFeaturesResult none = DetectFeatures(*image1_, Image::Zeros(kWidth, kHeight, 1));
  ASSERT_TRUE(none.ok()) << none.message;
  EXPECT_EQ(none.features.size(), 0);
}

TEST(FeaturesEdgeCases, FlatAndTinyImagesGiveNoFeaturesWithoutError) {
  const Image flat = Image::Zeros(64, 64, 3);
  const DetectFeaturesResult r = DetectFeatures(flat);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.features.size(), 0);
  EXPECT_TRUE(r.features.IsConsistent());
  EXPECT_TRUE(MatchFeatures(r.features, r.features).empty());
  const DetectFeaturesResult tiny = DetectFeatures(test::MakeTexturedImage(3, 2, 1));
  EXPECT_TRUE(tiny.ok() || tiny.status == Status::kInvalidInput) << tiny.message;
  const DetectFeaturesResult empty = DetectFeatures(Image{});
  EXPECT_EQ(empty.status, Status::kInvalidInput);
}

TEST(FeaturesEdgeCases, InvalidOptionsAreReported) {
  std::string why;
  EXPECT_TRUE(FeatureOptions{}.Validate(&why));
  EXPECT_TRUE(why.empty());
  EXPECT_TRUE(MatchOptions{}.Validate(&why));
  const Image image = test::MakeTexturedImage(32, 32, 2);
  std::vector<FeatureOptions> bad_options(5);
  bad_options[0].max_features = 0;
  bad_options[1].num_octave_layers = 0;
  bad_options[2].contrast_threshold = -1.0;
  bad_options[3].edge_threshold = 0.0;
  bad_options[4].sigma = 0.0;
  for (const FeatureOptions& bad : bad_options) {
    EXPECT_FALSE(bad.Validate(&why));
    EXPECT_FALSE(why.empty());
    EXPECT_EQ(DetectFeatures(image, bad).status, Status::kInvalidOptions);
  }
  MatchOptions bad_match;
  bad_match.ratio = 0.0;
  EXPECT_FALSE(bad_match.Validate(&why));
  bad_match.ratio = 1.5;
  EXPECT_FALSE(bad_match.Validate(&why));
  MatchOptions bad_kd = KdForestOptionsWith(0);
  EXPECT_FALSE(bad_kd.Validate(&why));
  EXPECT_NE(why.find("checks"), std::string::npos) << why;
  bad_kd = KdForestOptionsWith();
  bad_kd.kd_forest.trees = 0;
  EXPECT_FALSE(bad_kd.Validate(&why));
  EXPECT_NE(why.find("trees"), std::string::npos) << why;
  // The kd-forest parameters are checked only when the kd-forest is used.
  bad_kd.matcher = MatcherKind::kBruteForce;
  EXPECT_TRUE(bad_kd.Validate(&why));
  ImageFeatures a, b;
  EXPECT_THROW(MatchFeatures(a, b, bad_match), PreconditionError);
  b.descriptor_size = 64;
  EXPECT_THROW(MatchFeatures(a, b), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
