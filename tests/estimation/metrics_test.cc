#include "convexstitch/estimation/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/synthetic_scene.h"

namespace convexstitch {
namespace {

constexpr double kTight = 1e-12;

TEST(Nspt, ZeroForEqualAndSignInvariant) {
  const test::Scene scene = test::MakeRandomScene({.num_points = 4}, 1);
  const Eigen::Matrix3d& H = scene.H_dst_from_src;
  EXPECT_NEAR(Nspt(H, H, {1000, 800}, {1000, 800}), 0.0, kTight);
  EXPECT_NEAR(Nspt(-H, 3.0 * H, {1000, 800}, {1000, 800}), 0.0, kTight);
}

TEST(Nspt, PureTranslationErrorHasClosedForm) {
  // H_gt = I, H_est = translation by t (|t| = 5 px): every visible pixel is off by 5 px in both
  // directions, so NSPT = 5 / diagonal.
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = 3.0;
  T(1, 2) = 4.0;
  const double diagonal = std::hypot(640.0, 480.0);
  EXPECT_NEAR(Nspt(Eigen::Matrix3d::Identity(), T, {640, 480}, {640, 480}), 5.0 / diagonal, kTight);
  EXPECT_NEAR(MeanCornerError(Eigen::Matrix3d::Identity(), T, {640, 480}), 5.0, kTight);
}

TEST(Nspt, CapsAtDiagonalAndCountsWrongSideAsCapped) {
  // An estimate off by far more than the diagonal everywhere is capped: NSPT = 1.
  Eigen::Matrix3d far = Eigen::Matrix3d::Identity();
  far(0, 2) = 1e6;
  EXPECT_NEAR(Nspt(Eigen::Matrix3d::Identity(), far, {100, 100}, {100, 100}), 1.0, kTight);
  // The line at infinity of H_est crosses image 1 at x = 60: 40% of the pixels are sent behind.
  Eigen::Matrix3d cut = Eigen::Matrix3d::Identity();
  cut(2, 0) = -1.0 / 60.0;
  cut(2, 2) = 1.0;
  const double forward_lower_bound = 0.5 * 0.4;  // 40% of the forward pixels are capped.
  EXPECT_GT(Nspt(Eigen::Matrix3d::Identity(), cut, {100, 100}, {100, 100}), forward_lower_bound);
}

TEST(TransferErrors, MatchPerPointDefinitions) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(0, 2) = 1.0;
  const Points2 src = {{0, 0}, {5, 5}};
  const Points2 dst = {{1, 0}, {6, 8}};
  const std::vector<double> fwd = ForwardTransferErrors(H, src, dst);
  EXPECT_NEAR(fwd[0], 0.0, kTight);
  EXPECT_NEAR(fwd[1], 3.0, kTight);
  const std::vector<double> sym = SymmetricTransferErrors(H, src, dst);
  EXPECT_NEAR(sym[1], 6.0, kTight);
  EXPECT_THROW(ForwardTransferErrors(H, src, Points2(1)), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
