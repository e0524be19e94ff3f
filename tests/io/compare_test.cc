// Tests of CompareImages' thresholds: the fail tier and idiff's warn tier.
#include "convexstitch/io/compare.h"

#include <gtest/gtest.h>

#include <string>

#include "convexstitch/io/image.h"

namespace convexstitch {
namespace {

// A 10 x 10 single-channel image of 0.5 and a copy with `count` samples raised by `shift`.
struct Pair {
  Image a, b;
};
Pair ShiftedPair(int count, float shift) {
  Pair p{Image::Zeros(10, 10, 1, PixelFormat::kFloat32),
         Image::Zeros(10, 10, 1, PixelFormat::kFloat32)};
  for (float& v : p.a.pixels) v = 0.5f;
  p.b = p.a;
  for (int i = 0; i < count; ++i) p.b.pixels[static_cast<size_t>(i)] += shift;
  return p;
}

TEST(CompareImagesTest, WarnTierIsOffByDefault) {
  const Pair p = ShiftedPair(3, 0.01f);
  CompareOptions options;
  options.fail_threshold = 0.1;
  const CompareResult r = CompareImages(p.a, p.b, options);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.agree);
  EXPECT_FALSE(r.warn);
  EXPECT_EQ(r.num_warning, 0);
}

TEST(CompareImagesTest, AgreeingImagesPastTheWarnLimitsWarn) {
  const Pair p = ShiftedPair(3, 0.01f);  // 3 % of the samples differ by 0.01.
  CompareOptions options;
  options.fail_threshold = 0.1;
  options.warn_threshold = 0.005;
  options.warn_percent = 2.0;
  CompareResult r = CompareImages(p.a, p.b, options);
  EXPECT_TRUE(r.agree);
  EXPECT_TRUE(r.warn);
  EXPECT_EQ(r.num_warning, 3);
  EXPECT_NEAR(r.warning_percent, 3.0, 1e-9);
  EXPECT_EQ(r.num_failing, 0);

  options.warn_percent = 3.0;  // At most 3 % allowed: no warning.
  r = CompareImages(p.a, p.b, options);
  EXPECT_TRUE(r.agree);
  EXPECT_FALSE(r.warn);

  options.warn_percent = 0.0;
  options.warn_threshold = 0.02;  // Under the warn threshold.
  r = CompareImages(p.a, p.b, options);
  EXPECT_FALSE(r.warn);
}

TEST(CompareImagesTest, DifferingImagesNeverWarn) {
  const Pair p = ShiftedPair(3, 0.2f);
  CompareOptions options;
  options.fail_threshold = 0.1;
  options.warn_threshold = 0.005;
  const CompareResult r = CompareImages(p.a, p.b, options);
  EXPECT_FALSE(r.agree);
  EXPECT_FALSE(r.warn);
  EXPECT_EQ(r.num_warning, 3);
}

TEST(CompareImagesTest, ValidateChecksTheWarnLimits) {
  std::string why;
  CompareOptions options;
  EXPECT_TRUE(options.Validate(&why));
  options.warn_percent = 101.0;
  EXPECT_FALSE(options.Validate(&why));
  EXPECT_NE(why.find("warn_percent"), std::string::npos);
  options.warn_percent = 0.0;
  options.warn_threshold = -1.0;
  EXPECT_FALSE(options.Validate(&why));
}

}  // namespace
}  // namespace convexstitch
