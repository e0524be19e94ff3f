// The pair generators (stitching/pair_generator.h): the pairs of a window, Brown & Lowe's
// candidates within it, and the pipeline's choice between them.
#include "convexstitch/stitching/pair_generator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "convexstitch/core/rng.h"
#include "convexstitch/core/status.h"
#include "convexstitch/core/thread_pool.h"

namespace convexstitch {
namespace {

using Pairs = std::vector<std::pair<int, int>>;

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

// A row of views over a line of world points: view v sees the `arc` points from v * step on,
// so views overlap their neighbours up to (arc / step - 1) apart and no others.
std::vector<ImageFeatures> MakeRow(int num_views, int arc, int step, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::vector<float>> world(static_cast<std::size_t>((num_views - 1) * step + arc));
  for (std::vector<float>& w : world) w = UnitDescriptor(&rng, {}, 1.0);
  std::vector<ImageFeatures> views(static_cast<std::size_t>(num_views));
  for (int v = 0; v < num_views; ++v) {
    ImageFeatures& f = views[static_cast<std::size_t>(v)];
    f.descriptor_size = kDescriptorSize;
    for (int o = 0; o < arc; ++o) {
      const std::vector<float> d =
          UnitDescriptor(&rng, world[static_cast<std::size_t>(v * step + o)], 0.02);
      f.keypoints_px.emplace_back(0.0, 0.0);
      f.sizes_px.push_back(1.0f);
      f.orientations_deg.push_back(0.0f);
      f.responses.push_back(static_cast<float>(rng.UniformDouble()));
      f.descriptors.insert(f.descriptors.end(), d.begin(), d.end());
    }
  }
  return views;
}

// `n` entries, null where `loaded` is false (the features are never read by AllPairsGenerator).
std::vector<const ImageFeatures*> Mask(const std::vector<bool>& loaded) {
  static const ImageFeatures kSome;
  std::vector<const ImageFeatures*> images;
  for (const bool l : loaded) images.push_back(l ? &kSome : nullptr);
  return images;
}

Pairs BruteForceWindow(const std::vector<const ImageFeatures*>& images, int window) {
  Pairs pairs;
  const int n = static_cast<int>(images.size());
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (a < b && images[a] && images[b] && (window == 0 || b - a <= window))
        pairs.push_back({a, b});
    }
  }
  return pairs;
}

TEST(AllPairsGenerator, ReturnsTheLoadedPairsOfTheWindow) {
  ThreadPool pool;
  const std::vector<const ImageFeatures*> images = Mask({true, true, false, true, true, true});
  EXPECT_EQ(
      AllPairsGenerator().Generate(images, pool),
      (Pairs{{0, 1}, {0, 3}, {0, 4}, {0, 5}, {1, 3}, {1, 4}, {1, 5}, {3, 4}, {3, 5}, {4, 5}}));
  EXPECT_EQ(AllPairsGenerator(2).Generate(images, pool),
            (Pairs{{0, 1}, {1, 3}, {3, 4}, {3, 5}, {4, 5}}));
  EXPECT_EQ(AllPairsGenerator(1).Generate(images, pool), (Pairs{{0, 1}, {3, 4}, {4, 5}}));
  EXPECT_EQ(AllPairsGenerator().name(), PairSelectionToString(PairSelection::kAllPairs));
  EXPECT_THROW(AllPairsGenerator(-1), PreconditionError);
}

TEST(AllPairsGenerator, CountsItsPairsWithoutEnumeratingThem) {
  ThreadPool pool;
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = static_cast<int>(rng.UniformInt(30));
    std::vector<bool> loaded(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < loaded.size(); ++i) loaded[i] = rng.UniformDouble() < 0.8;
    const int window = static_cast<int>(rng.UniformInt(6));
    SCOPED_TRACE("trial " + std::to_string(trial));
    const std::vector<const ImageFeatures*> images = Mask(loaded);
    const AllPairsGenerator generator(window);
    const Pairs pairs = generator.Generate(images, pool);
    EXPECT_EQ(pairs, BruteForceWindow(images, window));
    EXPECT_EQ(generator.CountPairs(images), static_cast<long long>(pairs.size()));
  }
}

class CandidatePairsGeneratorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    row_ = new std::vector<ImageFeatures>(MakeRow(12, 400, 200, 2024));
  }
  static void TearDownTestSuite() {
    delete row_;
    row_ = nullptr;
  }
  static std::vector<const ImageFeatures*> Images() {
    std::vector<const ImageFeatures*> images;
    for (const ImageFeatures& f : *row_) images.push_back(&f);
    return images;
  }
  static std::vector<ImageFeatures>* row_;
};
std::vector<ImageFeatures>* CandidatePairsGeneratorTest::row_ = nullptr;

TEST_F(CandidatePairsGeneratorTest, SelectsTheCandidatesWithinTheWindowForEveryThreadCount) {
  CandidatePairOptions options;
  options.num_candidates = 2;
  std::vector<const ImageFeatures*> images = Images();
  images[4] = nullptr;
  ThreadPool one(1), three(3);
  const Pairs candidates = SelectCandidatePairs(images, options);
  // Each view overlaps only its neighbours: they are its candidates.
  for (int v = 0; v + 1 < static_cast<int>(images.size()); ++v) {
    if (images[v] && images[v + 1]) {
      EXPECT_NE(std::find(candidates.begin(), candidates.end(), std::pair{v, v + 1}),
                candidates.end())
          << v;
    }
  }
  for (const int window : {0, 1, 3}) {
    SCOPED_TRACE("window " + std::to_string(window));
    Pairs expected;
    for (const auto& [a, b] : candidates) {
      if (window == 0 || b - a <= window) expected.push_back({a, b});
    }
    const CandidatePairsGenerator generator(options, window);
    EXPECT_EQ(generator.Generate(images, one), expected);
    EXPECT_EQ(generator.Generate(images, three), expected);
    for (const auto& [a, b] : expected) EXPECT_TRUE(images[a] && images[b]);
  }
  EXPECT_EQ(CandidatePairsGenerator(options).name(),
            PairSelectionToString(PairSelection::kCandidates));
  options.num_candidates = 0;
  EXPECT_THROW(CandidatePairsGenerator(options, 0), PreconditionError);
}

TEST(PairSelection, CandidatesOnlyWhenTheWindowHoldsMoreThanTheirBound) {
  PairSelectionOptions options;
  options.candidates = CandidatePairOptions{};
  options.candidates->num_candidates = 2;
  // n loaded images, all pairs: n (n - 1) / 2 <= 2 n up to n = 5.
  EXPECT_EQ(ChoosePairSelection(Mask(std::vector<bool>(5, true)), options),
            PairSelection::kAllPairs);
  EXPECT_EQ(ChoosePairSelection(Mask(std::vector<bool>(6, true)), options),
            PairSelection::kCandidates);
  // Images that failed to load count for neither side.
  EXPECT_EQ(ChoosePairSelection(Mask({true, true, true, false, true, true}), options),
            PairSelection::kAllPairs);
  // A window of 2 holds at most 2 pairs per image.
  options.match_neighbors = 2;
  EXPECT_EQ(ChoosePairSelection(Mask(std::vector<bool>(50, true)), options),
            PairSelection::kAllPairs);
  options.match_neighbors = 3;
  EXPECT_EQ(ChoosePairSelection(Mask(std::vector<bool>(50, true)), options),
            PairSelection::kCandidates);
  // Without candidates (StitchOptions::match_candidates = 0): always every pair.
  options.candidates.reset();
  EXPECT_EQ(ChoosePairSelection(Mask(std::vector<bool>(50, true)), options),
            PairSelection::kAllPairs);
}

TEST(PairSelection, MakesTheChosenGenerator) {
  PairSelectionOptions options;
  EXPECT_EQ(MakePairGenerator(PairSelection::kAllPairs, options)->name(), "all-pairs");
  EXPECT_EQ(MakePairGenerator(PairSelection::kCandidates, options)->name(), "candidates");
  options.candidates.reset();
  EXPECT_THROW(MakePairGenerator(PairSelection::kCandidates, options), PreconditionError);
  options.match_neighbors = -1;
  std::string why;
  EXPECT_FALSE(options.Validate(&why));
  EXPECT_NE(why.find("match_neighbors"), std::string::npos) << why;
  EXPECT_THROW(MakePairGenerator(PairSelection::kAllPairs, options), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
