// The implausible-warp guard: rejects planted twisted, mirrored and singular homographies,
// accepts ground truth (synthetic, and the Oxford pairs when ../shared/data is present).
#include "convexstitch/estimation/guard.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <filesystem>
#include <fstream>

#include "convexstitch/geometry/checks.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

bool Failed(const WarpGuardResult& r, const char* check) {
  return std::find(r.checks_failed.begin(), r.checks_failed.end(), check) != r.checks_failed.end();
}

TEST(Guard, AcceptsGroundTruthOfRandomScenes) {
  for (int trial = 0; trial < 100; ++trial) {
    const std::uint64_t seed = test::CaseSeed(31, trial);
    SCOPED_TRACE(test::SeedTrace(seed));
    const test::Scene scene = test::MakeRandomScene({.num_points = 50}, seed);
    const WarpGuardResult r =
        CheckPlausibleWarp(scene.H_dst_from_src, scene.src, ImageSize{1000, 800});
    EXPECT_TRUE(r.accepted) << r.reason;
    EXPECT_EQ(r.checks_run.size(), 6u);  // finite, det, hull x2, frame x2.
  }
}

TEST(Guard, RejectsPlantedImplausibleWarps) {
  const test::Scene scene = test::MakeRandomScene({.num_points = 50}, 3);
  const ImageSize frame{1000, 800};
  // Line at infinity through the middle of the frame: x = 500 maps to infinity.
  Eigen::Matrix3d cut = Eigen::Matrix3d::Identity();
  cut(2, 0) = -1.0 / 500.0;
  WarpGuardResult r = CheckPlausibleWarp(cut, scene.src, frame);
  EXPECT_FALSE(r.accepted);
  EXPECT_TRUE(Failed(r, kGuardCheckFrameCheirality));
  EXPECT_TRUE(Failed(r, kGuardCheckHullCheirality));
  EXPECT_FALSE(r.reason.empty());
  // A mirror image (orientation flip).
  Eigen::Matrix3d mirror = Eigen::Matrix3d::Identity();
  mirror(0, 0) = -1.0;
  r = CheckPlausibleWarp(mirror, scene.src, frame);
  EXPECT_FALSE(r.accepted);
  EXPECT_TRUE(Failed(r, kGuardCheckFrameConvexity));
  // Near-singular: collapses the frame onto a line.
  Eigen::Matrix3d flat = Eigen::Matrix3d::Identity();
  flat(1, 1) = 1e-12;
  r = CheckPlausibleWarp(flat, scene.src, frame);
  EXPECT_FALSE(r.accepted);
  EXPECT_TRUE(Failed(r, kGuardCheckDeterminant));
  // Twisted: the DLT through the frame corners with two diagonal corners swapped.
  const auto c = ImageCorners(1000, 800);
  Eigen::Matrix<double, 8, 9> A;
  const Point2 dst[4] = {c[2], c[1], c[0], c[3]};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d x = c[i].homogeneous();
    A.row(2 * i) << x.transpose(), Eigen::RowVector3d::Zero(), -dst[i].x() * x.transpose();
    A.row(2 * i + 1) << Eigen::RowVector3d::Zero(), x.transpose(), -dst[i].y() * x.transpose();
  }
  const Eigen::Matrix<double, 9, 1> h =
      Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV).matrixV().col(8);
  const Eigen::Matrix3d twisted =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(h.data());
  r = CheckPlausibleWarp(twisted, Points2(c.begin(), c.end()), frame);
  EXPECT_FALSE(r.accepted);
  // NaN.
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(0, 1) = std::numeric_limits<double>::quiet_NaN();
  r = CheckPlausibleWarp(nan, scene.src, frame);
  EXPECT_FALSE(r.accepted);
  EXPECT_TRUE(Failed(r, kGuardCheckFinite));
  // Without a frame and with too few inliers only the matrix checks run.
  r = CheckPlausibleWarp(Eigen::Matrix3d::Identity(), {}, std::nullopt);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.checks_run.size(), 2u);
}

// Ground truth of every Oxford affine pair passes (skipped without ../shared/data).
TEST(Guard, AcceptsOxfordGroundTruth) {
  const std::filesystem::path root =
      std::filesystem::path(CONVEXSTITCH_SHARED_DATA_DIR) / "oxford-affine";
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << root << " not found";
  int checked = 0;
  for (const auto& seq : std::filesystem::directory_iterator(root)) {
    if (!seq.is_directory()) continue;
    // Image 1's size from the PNG header (width, height at bytes 16-23, big endian).
    std::ifstream png(seq.path() / "img1.png", std::ios::binary);
    if (!png) continue;
    unsigned char header[24] = {};
    png.read(reinterpret_cast<char*>(header), 24);
    const int w = (header[16] << 24) | (header[17] << 16) | (header[18] << 8) | header[19];
    const int h = (header[20] << 24) | (header[21] << 16) | (header[22] << 8) | header[23];
    for (int n = 2; n <= 6; ++n) {
      std::ifstream file(seq.path() / ("H1to" + std::to_string(n) + "p"));
      if (!file) continue;
      Eigen::Matrix3d H;
      for (int k = 0; k < 9; ++k) file >> H(k / 3, k % 3);
      SCOPED_TRACE(seq.path().filename().string() + " 1->" + std::to_string(n));
      const WarpGuardResult r = CheckPlausibleWarp(H, {}, ImageSize{w, h});
      EXPECT_TRUE(r.accepted) << r.reason;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 40);
}

}  // namespace
}  // namespace convexstitch
