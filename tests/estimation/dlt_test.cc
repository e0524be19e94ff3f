// Normalized DLT: minimal and N-point, weighted.
#include "convexstitch/estimation/solvers/dlt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

// Noise-free recovery, in destination pixels of RMS grid transfer over the 1000 x 800 frame:
// 1e-7 px plus 1e-11 of the coordinate magnitude. The inputs themselves are rounded to about
// 1e-16 of their magnitude, and an exact fit through few points extrapolated over the frame
// amplifies that by up to ~1e4 (measured 1.3e-7 px for 4 points at a 1e5 offset).
double NoiseFreeTolerancePx(double offset) { return 1e-7 + 1e-11 * offset; }

struct DltCase {
  int num_points;
  double offset;
};

class DltNoiseFree : public ::testing::TestWithParam<DltCase> {};

TEST_P(DltNoiseFree, RecoversGroundTruth) {
  const DltCase param = GetParam();
  for (int trial = 0; trial < 20; ++trial) {
    const std::uint64_t seed = test::CaseSeed(100 + param.num_points, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = param.num_points;
    opt.coordinate_offset = param.offset;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    const HomographySolverResult result = SolveHomographyDlt(scene.src, scene.dst);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_NEAR(result.H_dst_from_src.norm(), 1.0, 1e-12);
    EXPECT_GE(result.H_dst_from_src(2, 2), 0.0);
    EXPECT_LT(test::RmsGridTransferDifference(result.H_dst_from_src, scene.H_dst_from_src, 1000,
                                              800, param.offset, param.offset),
              NoiseFreeTolerancePx(param.offset));
    if (param.num_points == 4) {
      const HomographySolverResult minimal = SolveHomography4Point(scene.src, scene.dst);
      ASSERT_TRUE(minimal.ok()) << minimal.message;
      EXPECT_LT(test::RmsGridTransferDifference(minimal.H_dst_from_src, scene.H_dst_from_src, 1000,
                                                800, param.offset, param.offset),
                NoiseFreeTolerancePx(param.offset));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes,
                         DltNoiseFree,
                         ::testing::Values(DltCase{4, 0},
                                           DltCase{5, 0},
                                           DltCase{8, 0},
                                           DltCase{64, 0},
                                           DltCase{1024, 0},
                                           DltCase{4, 1e5},
                                           DltCase{5, 1e5},
                                           DltCase{8, 1e5},
                                           DltCase{64, 1e5},
                                           DltCase{1024, 1e5}));

TEST(Dlt, NoisyDataStaysWithinNoiseBound) {
  // sigma = 1 px on 200 points: at the true point positions the fitted H transfers within
  // about sigma * sqrt(8 / n) ~ 0.2 px RMS; 0.5 px is generous and still fails on bugs.
  constexpr double kMaxRmsPx = 0.5;
  for (int trial = 0; trial < 20; ++trial) {
    const std::uint64_t seed = test::CaseSeed(7, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    test::RandomSceneOptions opt;
    opt.num_points = 200;
    opt.noise_px = 1.0;
    const test::Scene scene = test::MakeRandomScene(opt, seed);
    const HomographySolverResult result = SolveHomographyDlt(scene.src, scene.dst);
    ASSERT_TRUE(result.ok());
    EXPECT_LT(
        test::RmsTransferDifferenceAt(result.H_dst_from_src, scene.H_dst_from_src, scene.src_clean),
        kMaxRmsPx);
  }
}

TEST(Dlt, WeightsActAsMultiplicities) {
  test::RandomSceneOptions opt;
  opt.num_points = 30;
  opt.noise_px = 2.0;
  const test::Scene scene = test::MakeRandomScene(opt, 5);
  // Weight 2 on point 0, weight 0 on point 1 == duplicate 0, drop 1.
  std::vector<double> w(scene.src.size(), 1.0);
  w[0] = 2.0;
  w[1] = 0.0;
  Points2 src = scene.src, dst = scene.dst;
  src.push_back(src[0]);
  dst.push_back(dst[0]);
  src.erase(src.begin() + 1);
  dst.erase(dst.begin() + 1);
  const HomographySolverResult weighted = SolveHomographyDlt(scene.src, scene.dst, w);
  const HomographySolverResult expanded = SolveHomographyDlt(src, dst);
  ASSERT_TRUE(weighted.ok() && expanded.ok());
  EXPECT_EQ(weighted.num_points, 29);
  // Hartley normalization differs (centroid over distinct points), so compare transfers.
  EXPECT_LT(
      test::RmsGridTransferDifference(weighted.H_dst_from_src, expanded.H_dst_from_src, 1000, 800),
      0.05);
  // Scaling all weights changes nothing.
  std::vector<double> w3(scene.src.size(), 3.0);
  const HomographySolverResult scaled = SolveHomographyDlt(scene.src, scene.dst, w3);
  const HomographySolverResult plain = SolveHomographyDlt(scene.src, scene.dst);
  EXPECT_LT((scaled.H_dst_from_src - plain.H_dst_from_src).norm(), 1e-12);
}

TEST(Dlt, DegenerateInputsGiveStatusNotModel) {
  const Points2 collinear = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  const Points2 square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.3}};
  EXPECT_EQ(SolveHomographyDlt(collinear, square).status, Status::kDegenerateConfiguration);
  EXPECT_EQ(SolveHomographyDlt(square, collinear).status, Status::kDegenerateConfiguration);
  const Points2 same(6, Point2(1, 2));
  EXPECT_EQ(SolveHomographyDlt(same, same).status, Status::kDegenerateConfiguration);
  const Points2 three = {{0, 0}, {1, 0}, {0, 1}};
  EXPECT_EQ(SolveHomographyDlt(three, three).status, Status::kTooFewPoints);
  Points2 nan = square;
  nan[2].x() = std::numeric_limits<double>::quiet_NaN();
  const HomographySolverResult r = SolveHomographyDlt(nan, square);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_FALSE(r.message.empty());
  const Points2 four_collinear3 = {{0, 0}, {1, 0}, {2, 0}, {0, 1}};
  EXPECT_EQ(SolveHomography4Point(four_collinear3, std::span<const Point2>(square).first(4)).status,
            Status::kDegenerateConfiguration);
  // Programmer errors throw.
  EXPECT_THROW(SolveHomographyDlt(square, three), PreconditionError);
  const std::vector<double> negative = {1, 1, -1, 1, 1};
  EXPECT_THROW(SolveHomographyDlt(square, square, negative), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
