// Tests of SelectCandidatePairs (Brown & Lowe 2007, Sec. 4) on synthetic feature sets with a
// known overlap graph, and of the kd-forest's k-nearest-neighbour search (k > 2, excluded
// ranges) against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core/hal/hal.hpp>
#include <set>
#include <utility>
#include <vector>

#include "convexstitch/core/rng.h"
#include "convexstitch/core/status.h"
#include "convexstitch/core/thread_pool.h"
#include "convexstitch/estimation/lo_ransac.h"
#include "convexstitch/features/features.h"
#include "features/kd_forest.h"

namespace convexstitch {
namespace {

using Pairs = std::vector<std::pair<int, int>>;

// More checks than any test set has features: the kd-forest search is then exact.
constexpr int kUnlimitedChecks = 1 << 30;

// The ring: kRingViews views, view v seeing the kRingArc consecutive world points from
// v * kRingStep on (modulo the kRingViews * kRingStep world points). Views at ring distance d
// share kRingArc - d kRingStep points: 750, 500, 250 for d = 1, 2, 3, none from d = 4 on. So
// every view overlaps exactly 6 others (= the default num_candidates) and the overlap graph
// closes the ring: (0, 29), (0, 28), (0, 27), (1, 29), ...
constexpr int kRingViews = 30;
constexpr int kRingArc = 1000;
constexpr int kRingStep = 250;
constexpr int kRingOverlappingViews = 6;
// (a) Pairs sharing at least this many world points (a quarter of a view: every overlapping
// pair of the ring) must be selected. The votes they get are about (shared points) x 1/2 x 1/2
// (each view votes with a random half of its points, the default 500 of 1000): >= 62 votes at
// 250 shared points, above the background of the approximate neighbours that fall in
// unrelated views (~2.5 of 4 per query, spread over 29 views: ~43 +- 7 votes).
constexpr int kMinSelectedOverlap = 250;
// Per-coordinate Gaussian noise added to each view's copy of a world descriptor before
// normalisation: copies of one world point are ~0.32 apart, unrelated descriptors ~1.41.
constexpr double kDescriptorNoise = 0.02;
constexpr int kDescriptorSize = 128;

std::vector<float> UnitDescriptor(Rng* rng, const std::vector<float>& base, double noise) {
  std::vector<float> d(kDescriptorSize);
  double norm_sq = 0.0;
  for (int c = 0; c < kDescriptorSize; ++c) {
    const double v =
        (base.empty() ? 0.0 : base[static_cast<std::size_t>(c)]) + noise * rng->Normal();
    d[static_cast<std::size_t>(c)] = static_cast<float>(v);
    norm_sq += v * v;
  }
  for (float& v : d) v = static_cast<float>(v / std::sqrt(norm_sq));
  return d;
}

void AddFeature(ImageFeatures* features, const std::vector<float>& descriptor, float response) {
  features->keypoints_px.emplace_back(0.0, 0.0);
  features->sizes_px.push_back(1.0f);
  features->orientations_deg.push_back(0.0f);
  features->responses.push_back(response);
  features->descriptors.insert(features->descriptors.end(), descriptor.begin(), descriptor.end());
}

// Views on a ring of world points (see kRingArc). Responses are uniform in [0, 1), or one of
// `response_levels` values if > 0 (many ties, resolved by index).
std::vector<ImageFeatures> MakeRing(
    int num_views, int arc, int step, std::uint64_t seed, int response_levels = 0) {
  Rng rng(seed);
  const int num_world = num_views * step;
  std::vector<std::vector<float>> world(static_cast<std::size_t>(num_world));
  for (std::vector<float>& w : world) w = UnitDescriptor(&rng, {}, 1.0);
  std::vector<ImageFeatures> views(static_cast<std::size_t>(num_views));
  for (int v = 0; v < num_views; ++v) {
    ImageFeatures& f = views[static_cast<std::size_t>(v)];
    f.descriptor_size = kDescriptorSize;
    for (int o = 0; o < arc; ++o) {
      const std::vector<float>& base = world[static_cast<std::size_t>((v * step + o) % num_world)];
      const float response =
          response_levels > 0
              ? static_cast<float>(rng.UniformInt(static_cast<std::uint32_t>(response_levels)))
              : static_cast<float>(rng.UniformDouble());
      AddFeature(&f, UnitDescriptor(&rng, base, kDescriptorNoise), response);
    }
  }
  return views;
}

// World points shared by ring views a and b.
int RingOverlap(int a, int b, int num_views, int arc, int step) {
  const int d = std::min(std::abs(a - b), num_views - std::abs(a - b));
  return std::max(0, arc - d * step);
}

std::vector<const ImageFeatures*> Pointers(const std::vector<ImageFeatures>& views) {
  std::vector<const ImageFeatures*> pointers;
  for (const ImageFeatures& f : views) pointers.push_back(&f);
  return pointers;
}

bool IsSortedUniqueOrdered(const Pairs& pairs) {
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (pairs[k].first >= pairs[k].second) return false;
    if (k > 0 && !(pairs[k - 1] < pairs[k])) return false;
  }
  return true;
}

class CandidatePairsRingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ring_ = new std::vector<ImageFeatures>(MakeRing(kRingViews, kRingArc, kRingStep, 2007));
  }
  static void TearDownTestSuite() {
    delete ring_;
    ring_ = nullptr;
  }
  static std::vector<ImageFeatures>* ring_;
};
std::vector<ImageFeatures>* CandidatePairsRingTest::ring_ = nullptr;

TEST_F(CandidatePairsRingTest, DefaultsSelectExactlyTheOverlappingPairsOfTheRing) {
  const CandidatePairOptions options;
  ASSERT_EQ(options.num_candidates, kRingOverlappingViews);
  const Pairs pairs = SelectCandidatePairs(Pointers(*ring_), options);
  EXPECT_TRUE(IsSortedUniqueOrdered(pairs));
  // (b) At most n x num_candidates pairs (each image chooses at most num_candidates).
  EXPECT_LE(pairs.size(), static_cast<std::size_t>(kRingViews * options.num_candidates));
  // (a) Every pair sharing >= kMinSelectedOverlap world points, the ring closure included.
  const std::set<std::pair<int, int>> selected(pairs.begin(), pairs.end());
  for (int a = 0; a < kRingViews; ++a) {
    for (int b = a + 1; b < kRingViews; ++b) {
      if (RingOverlap(a, b, kRingViews, kRingArc, kRingStep) >= kMinSelectedOverlap) {
        EXPECT_TRUE(selected.count({a, b})) << "overlapping pair (" << a << ", " << b << ")";
      }
    }
  }
  EXPECT_TRUE(selected.count({0, kRingViews - 1}));
  // (c) Each view overlaps exactly num_candidates others, and they outvote every view it
  // shares nothing with, so no pair of views without a common world point is selected: the
  // result is exactly the overlap graph (n x 6 / 2 pairs).
  for (const auto& [a, b] : pairs) {
    EXPECT_GT(RingOverlap(a, b, kRingViews, kRingArc, kRingStep), 0)
        << "pair (" << a << ", " << b << ") shares no world point";
  }
  EXPECT_EQ(pairs.size(), static_cast<std::size_t>(kRingViews * kRingOverlappingViews / 2));
}

TEST_F(CandidatePairsRingTest, MoreCandidatesThanOverlapsAddAtMostTheSurplusPerImage) {
  CandidatePairOptions options;
  options.num_candidates = kRingOverlappingViews + 2;
  const Pairs pairs = SelectCandidatePairs(Pointers(*ring_), options);
  EXPECT_TRUE(IsSortedUniqueOrdered(pairs));
  EXPECT_LE(pairs.size(), static_cast<std::size_t>(kRingViews * options.num_candidates));
  const std::set<std::pair<int, int>> selected(pairs.begin(), pairs.end());
  int overlapping = 0, unrelated = 0;
  for (int a = 0; a < kRingViews; ++a) {
    for (int b = a + 1; b < kRingViews; ++b) {
      const bool overlaps = RingOverlap(a, b, kRingViews, kRingArc, kRingStep) > 0;
      if (overlaps) {
        EXPECT_TRUE(selected.count({a, b})) << "(" << a << ", " << b << ")";
      }
      if (selected.count({a, b})) ++(overlaps ? overlapping : unrelated);
    }
  }
  EXPECT_EQ(overlapping, kRingViews * kRingOverlappingViews / 2);
  // (c) A view shares no world point with the rest; it can only fill its surplus slots (the
  // ones beyond its 6 overlapping views) with them: at most n x 2 such pairs. They would be
  // rejected later by ratio-test matching and the robust homography.
  EXPECT_LE(unrelated, kRingViews * (options.num_candidates - kRingOverlappingViews));
}

TEST_F(CandidatePairsRingTest, BitIdenticalAcrossRunsAndThreadCounts) {
  const std::vector<const ImageFeatures*> images = Pointers(*ring_);
  CandidatePairOptions options;
  const Pairs reference = SelectCandidatePairs(images, options);
  EXPECT_EQ(SelectCandidatePairs(images, options), reference);
  for (const int threads : {1, 2, 5}) {
    ThreadPool pool(threads);
    EXPECT_EQ(SelectCandidatePairs(images, options, &pool), reference) << threads << " threads";
  }
}

TEST_F(CandidatePairsRingTest, NullEntriesAreSkippedAndKeepTheirIndices) {
  std::vector<const ImageFeatures*> images = Pointers(*ring_);
  images[5] = nullptr;
  images.insert(images.begin(), nullptr);  // Ring view v is now at index v + 1.
  const Pairs pairs = SelectCandidatePairs(images, {});
  EXPECT_TRUE(IsSortedUniqueOrdered(pairs));
  const std::set<std::pair<int, int>> selected(pairs.begin(), pairs.end());
  for (const auto& [a, b] : pairs) {
    EXPECT_NE(a, 0);
    EXPECT_NE(a, 6);
    EXPECT_NE(b, 6);
    EXPECT_LT(b, kRingViews + 1);
  }
  // Views 4 and 6 (indices 5 and 7) still overlap by 500 points; the closure is (1, 30).
  EXPECT_TRUE(selected.count({5, 7}));
  EXPECT_TRUE(selected.count({1, kRingViews}));
}

// A direct, exhaustive implementation of the documented rule, for the exact (unlimited checks)
// search: the same strongest features (stable sort by decreasing response), per feature all
// features of other images by (distance, index) with the kd-forest's distance; then votes of
// the first `neighbors` and the top num_candidates per image.
struct ExhaustiveNeighbors {
  int num_images = 0;
  std::vector<int> owner;                   // Per voting feature, its image.
  std::vector<std::vector<int>> neighbors;  // Per voting feature, images of the others by rank.
};

ExhaustiveNeighbors RankAllNeighbors(const std::vector<const ImageFeatures*>& images,
                                     int features_per_image) {
  ExhaustiveNeighbors result;
  result.num_images = static_cast<int>(images.size());
  std::vector<float> data;
  for (int i = 0; i < result.num_images; ++i) {
    const ImageFeatures* f = images[static_cast<std::size_t>(i)];
    if (f == nullptr) continue;
    std::vector<int> order(static_cast<std::size_t>(f->size()));
    for (int k = 0; k < f->size(); ++k) order[static_cast<std::size_t>(k)] = k;
    std::stable_sort(order.begin(), order.end(), [f](int a, int b) {
      return f->responses[static_cast<std::size_t>(a)] > f->responses[static_cast<std::size_t>(b)];
    });
    order.resize(std::min(order.size(), static_cast<std::size_t>(features_per_image)));
    for (const int k : order) {
      data.insert(data.end(), f->descriptor(k), f->descriptor(k) + kDescriptorSize);
      result.owner.push_back(i);
    }
  }
  const int num_points = static_cast<int>(result.owner.size());
  for (int q = 0; q < num_points; ++q) {
    std::vector<std::pair<float, int>> candidates;
    for (int p = 0; p < num_points; ++p) {
      if (result.owner[static_cast<std::size_t>(p)] == result.owner[static_cast<std::size_t>(q)]) {
        continue;
      }
      candidates.emplace_back(
          std::sqrt(cv::hal::normL2Sqr_(data.data() + static_cast<std::size_t>(q) * kDescriptorSize,
                                        data.data() + static_cast<std::size_t>(p) * kDescriptorSize,
                                        kDescriptorSize)),
          p);
    }
    std::sort(candidates.begin(), candidates.end());
    std::vector<int>& ranked = result.neighbors.emplace_back();
    for (const auto& c : candidates)
      ranked.push_back(result.owner[static_cast<std::size_t>(c.second)]);
  }
  return result;
}

Pairs ReferenceCandidatePairs(const ExhaustiveNeighbors& all, int neighbors, int num_candidates) {
  const auto n = static_cast<std::size_t>(all.num_images);
  std::vector<std::vector<int>> votes(n, std::vector<int>(n, 0));
  for (std::size_t q = 0; q < all.owner.size(); ++q) {
    const std::vector<int>& ranked = all.neighbors[q];
    for (std::size_t j = 0; j < ranked.size() && j < static_cast<std::size_t>(neighbors); ++j) {
      ++votes[static_cast<std::size_t>(all.owner[q])][static_cast<std::size_t>(ranked[j])];
    }
  }
  std::set<std::pair<int, int>> pairs;
  for (int i = 0; i < all.num_images; ++i) {
    std::vector<std::pair<int, int>> ranked;  // (-votes, image)
    for (int j = 0; j < all.num_images; ++j) {
      const int v = votes[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      if (v > 0) ranked.emplace_back(-v, j);
    }
    std::sort(ranked.begin(), ranked.end());
    for (std::size_t c = 0; c < ranked.size() && c < static_cast<std::size_t>(num_candidates);
         ++c) {
      pairs.insert({std::min(i, ranked[c].second), std::max(i, ranked[c].second)});
    }
  }
  return Pairs(pairs.begin(), pairs.end());
}

TEST(CandidatePairs, ExactSearchEqualsTheExhaustiveRule) {
  // 12 views of 100 features (step 40: overlaps of 60 and 20 points), 4 response levels (the
  // strongest 60 are chosen among many ties by index), a null entry; and more neighbours.
  const std::vector<ImageFeatures> views = MakeRing(12, 100, 40, 7, 4);
  std::vector<const ImageFeatures*> images = Pointers(views);
  images[3] = nullptr;
  CandidatePairOptions options;
  options.features_per_image = 60;
  options.kd_forest.checks = kUnlimitedChecks;
  const ExhaustiveNeighbors all = RankAllNeighbors(images, options.features_per_image);
  for (const int neighbors : {1, 4, 16}) {
    for (const int candidates : {1, 3, 6}) {
      SCOPED_TRACE("neighbors " + std::to_string(neighbors) + ", candidates " +
                   std::to_string(candidates));
      options.neighbors = neighbors;
      options.num_candidates = candidates;
      const Pairs pairs = SelectCandidatePairs(images, options);
      EXPECT_EQ(pairs, ReferenceCandidatePairs(all, neighbors, candidates));
      EXPECT_LE(pairs.size(), static_cast<std::size_t>(11 * candidates));
    }
  }
}

TEST(CandidatePairs, FewerThanTwoFeatureSetsGiveNoPairs) {
  const std::vector<ImageFeatures> views = MakeRing(3, 50, 25, 3);
  EXPECT_TRUE(SelectCandidatePairs({}, {}).empty());
  EXPECT_TRUE(SelectCandidatePairs({&views[0]}, {}).empty());
  EXPECT_TRUE(SelectCandidatePairs({nullptr, &views[0], nullptr}, {}).empty());
  const ImageFeatures empty;
  EXPECT_TRUE(SelectCandidatePairs({&empty, &empty}, {}).empty());
  // An image without features gets no votes and casts none.
  EXPECT_EQ(SelectCandidatePairs({&views[0], &empty, &views[1]}, {}), (Pairs{{0, 2}}));
  EXPECT_EQ(SelectCandidatePairs({&views[0], &views[1]}, {}), (Pairs{{0, 1}}));
}

TEST(CandidatePairs, InvalidOptionsAndInputsAreRejected) {
  const CandidatePairOptions defaults;
  std::string why;
  EXPECT_TRUE(defaults.Validate(&why)) << why;
  EXPECT_EQ(defaults.num_candidates, 6);  // Brown & Lowe's m.
  EXPECT_EQ(defaults.neighbors, 4);       // Brown & Lowe's k.
  EXPECT_EQ(defaults.features_per_image, 500);
  EXPECT_EQ(defaults.kd_forest.checks, 64);
  EXPECT_EQ(defaults.kd_forest.seed, kDefaultSeed);
  const auto rejects = [](CandidatePairOptions options, const std::string& expected) {
    std::string message;
    EXPECT_FALSE(options.Validate(&message));
    EXPECT_NE(message.find(expected), std::string::npos) << message;
    EXPECT_FALSE(options.Validate(nullptr));
  };
  CandidatePairOptions bad;
  bad.num_candidates = 0;
  rejects(bad, "num_candidates");
  bad = {};
  bad.features_per_image = 0;
  rejects(bad, "features_per_image");
  bad = {};
  bad.neighbors = 0;
  rejects(bad, "neighbors");
  bad.neighbors = internal::KdForest::kMaxNeighbors + 1;
  rejects(bad, "neighbors");
  bad = {};
  bad.kd_forest.checks = 0;
  rejects(bad, "kd_forest.checks");
  bad = {};
  bad.kd_forest.trees = 0;
  rejects(bad, "kd_forest.trees");

  const std::vector<ImageFeatures> views = MakeRing(2, 20, 10, 5);
  bad = {};
  bad.neighbors = 0;
  EXPECT_THROW(SelectCandidatePairs({&views[0], &views[1]}, bad), PreconditionError);
  ImageFeatures inconsistent = views[0];
  inconsistent.responses.pop_back();
  EXPECT_THROW(SelectCandidatePairs({&views[0], &inconsistent}, {}), PreconditionError);
  ImageFeatures other_size;
  other_size.descriptor_size = 64;
  AddFeature(&other_size, std::vector<float>(64, 0.125f), 1.0f);
  EXPECT_THROW(SelectCandidatePairs({&views[0], &other_size}, {}), PreconditionError);
}

// kd-forest: k > 2 and excluded ranges against brute force.

std::vector<internal::KdForest::Neighbor> BruteForceNeighbors(const std::vector<float>& data,
                                                              int dim,
                                                              const float* query,
                                                              int k,
                                                              int excluded_begin,
                                                              int excluded_end) {
  std::vector<internal::KdForest::Neighbor> all;
  const int n = static_cast<int>(data.size()) / dim;
  for (int p = 0; p < n; ++p) {
    if (p >= excluded_begin && p < excluded_end) continue;
    all.push_back({p, std::sqrt(cv::hal::normL2Sqr_(
                          query, data.data() + static_cast<std::size_t>(p) * dim, dim))});
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
  });
  all.resize(std::min(all.size(), static_cast<std::size_t>(k)));
  return all;
}

TEST(KdForestSearch, KNearestWithUnlimitedChecksEqualBruteForce) {
  constexpr int kDim = 16, kPoints = 1500;
  Rng rng(42);
  std::vector<float> data;
  for (int p = 0; p < kPoints; ++p) {
    for (int d = 0; d < kDim; ++d) {
      // Coarsely quantised, with every 10th point a copy of an earlier one: many tied
      // distances, which must be resolved by the lower index as in brute force.
      data.push_back(p % 10 == 9 ? data[static_cast<std::size_t>((p / 2) * kDim + d)]
                                 : static_cast<float>(rng.UniformInt(8)));
    }
  }
  std::vector<std::vector<float>> queries;
  for (int q = 0; q < 60; ++q) {
    std::vector<float> query(kDim);
    for (float& v : query) v = static_cast<float>(rng.Uniform(0.0, 8.0));
    queries.push_back(query);
    queries.emplace_back(data.begin() + q * 25 * kDim, data.begin() + (q * 25 + 1) * kDim);
  }
  const internal::KdForest forest(data.data(), kPoints, kDim, 4, 99);
  internal::KdForest::Scratch scratch;
  internal::KdForest::Neighbor found[internal::KdForest::kMaxNeighbors];
  for (const int k : {1, 2, 3, 5, 8, 16}) {
    for (const auto& [begin, end] : {std::pair{0, 0}, std::pair{300, 700}, std::pair{0, 1490}}) {
      SCOPED_TRACE("k " + std::to_string(k) + ", excluded [" + std::to_string(begin) + ", " +
                   std::to_string(end) + ")");
      for (const std::vector<float>& query : queries) {
        const int count = begin == end
                              ? forest.Search(query.data(), k, kUnlimitedChecks, found, &scratch)
                              : forest.SearchExcluding(query.data(), k, kUnlimitedChecks, begin,
                                                       end, found, &scratch);
        const std::vector<internal::KdForest::Neighbor> expected =
            BruteForceNeighbors(data, kDim, query.data(), k, begin, end);
        ASSERT_EQ(count, static_cast<int>(expected.size()));
        for (int j = 0; j < count; ++j) {
          EXPECT_EQ(found[j].index, expected[static_cast<std::size_t>(j)].index);
          EXPECT_EQ(found[j].distance, expected[static_cast<std::size_t>(j)].distance);
        }
      }
    }
  }
  // Everything excluded: nothing found; a bad k or range is a precondition error.
  EXPECT_EQ(forest.SearchExcluding(queries[0].data(), 4, 64, 0, kPoints, found, &scratch), 0);
  EXPECT_THROW(
      forest.Search(queries[0].data(), internal::KdForest::kMaxNeighbors + 1, 64, found, &scratch),
      PreconditionError);
  EXPECT_THROW(forest.SearchExcluding(queries[0].data(), 2, 64, 10, 5, found, &scratch),
               PreconditionError);
}

TEST(KdForestSearch, ExcludedPointsDoNotCountAgainstChecks) {
  // Two far-apart clusters; the query sits in the excluded one. With few checks the search
  // must still reach the other cluster: excluded points cost no check.
  constexpr int kDim = 8, kPerCluster = 400;
  Rng rng(7);
  std::vector<float> data;
  for (int p = 0; p < 2 * kPerCluster; ++p) {
    const float centre = p < kPerCluster ? 0.0f : 100.0f;
    for (int d = 0; d < kDim; ++d) data.push_back(centre + static_cast<float>(rng.Uniform(0, 1)));
  }
  const internal::KdForest forest(data.data(), 2 * kPerCluster, kDim, 2, 3);
  internal::KdForest::Scratch scratch;
  internal::KdForest::Neighbor found[4];
  const std::vector<float> query(kDim, 0.5f);
  ASSERT_EQ(forest.SearchExcluding(query.data(), 4, 8, 0, kPerCluster, found, &scratch), 4);
  for (const internal::KdForest::Neighbor& nb : found) EXPECT_GE(nb.index, kPerCluster);
}

}  // namespace
}  // namespace convexstitch
