#include "convexstitch/core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace convexstitch {
namespace {

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferentSequence) {
  Rng a(42), b(42), c(43);
  int equal_to_c = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::uint32_t x = a.NextU32();
    EXPECT_EQ(x, b.NextU32());
    equal_to_c += (x == c.NextU32());
  }
  EXPECT_LE(equal_to_c, 2);
}

TEST(Rng, UniformIntIsUnbiasedWithinChiSquareBound) {
  // 7 bins, 70000 draws: chi-square with 6 dof; P(chi2 > 22.46) = 0.001.
  constexpr double kChiSquare999 = 22.46;
  Rng rng(1);
  std::vector<int> bins(7, 0);
  constexpr int kDraws = 70000;
  for (int i = 0; i < kDraws; ++i) {
    const std::uint32_t k = rng.UniformInt(7);
    ASSERT_LT(k, 7u);
    ++bins[k];
  }
  double chi2 = 0.0;
  for (int count : bins) chi2 += std::pow(count - kDraws / 7.0, 2) / (kDraws / 7.0);
  EXPECT_LT(chi2, kChiSquare999);
}

TEST(Rng, UniformDoubleAndNormalMoments) {
  Rng rng(2);
  constexpr int kDraws = 200000;
  double sum = 0, sum_sq = 0, nsum = 0, nsum_sq = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double u = rng.UniformDouble();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
    const double z = rng.Normal();
    nsum += z;
    nsum_sq += z * z;
  }
  // Five standard errors of the sample moments.
  EXPECT_NEAR(sum / kDraws, 0.5, 5 * std::sqrt(1.0 / 12 / kDraws));
  EXPECT_NEAR(sum_sq / kDraws, 1.0 / 3, 5 * std::sqrt(4.0 / 45 / kDraws));
  EXPECT_NEAR(nsum / kDraws, 0.0, 5 / std::sqrt(double(kDraws)));
  EXPECT_NEAR(nsum_sq / kDraws, 1.0, 5 * std::sqrt(2.0 / kDraws));
}

TEST(Rng, KnownValuesArePinned) {
  // SplitMix64 reference values for state 0 (Vigna's splitmix64.c).
  std::uint64_t state = 0;
  EXPECT_EQ(SplitMix64(&state), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(SplitMix64(&state), 0x6E789E6AA1B965F4ull);
  // Derived seeds differ per task and are order-independent functions of (seed, a, b).
  EXPECT_NE(DeriveSeed(0, 1, 2), DeriveSeed(0, 2, 1));
  EXPECT_EQ(DeriveSeed(5, 3, 4), DeriveSeed(5, 3, 4));
}

}  // namespace
}  // namespace convexstitch
