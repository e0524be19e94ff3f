// Synthetic two-view scenes with known homographies and inlier masks (test ground truth).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "convexstitch/geometry/homography.h"

namespace convexstitch::test {

struct Scene {
  Eigen::Matrix3d H_dst_from_src = Eigen::Matrix3d::Identity();  // Ground truth.
  Points2 src;
  Points2 dst;
  std::vector<char> is_inlier;  // 1 for true correspondences (with noise), 0 for outliers.
  Points2 src_clean;            // Noise-free source points (src for outliers).
  int image_width_px = 1000;
  int image_height_px = 1000;
};

// The configuration of Nakano, CVPR 2023, Fig. 5: the square [-1, 1]^2 on the plane z = 0 is
// seen by camera 1 at polar angle `phi_deg` about the origin and by a fronto-parallel camera 2,
// both 1000 x 1000 px. `num_inliers` points drawn uniformly on the square are projected into
// both images with i.i.d. Gaussian noise of `sigma_px` on every coordinate. Two outliers that
// survived RANSAC are appended: the diagonal corners (-1,-1), (1,1) in image 1 matched to the
// other diagonal's corners (1,-1), (-1,1) in image 2. src = image 1, dst = image 2.
Scene MakeFig5Scene(double phi_deg, int num_inliers, double sigma_px, std::uint64_t seed);

struct RandomSceneOptions {
  int num_points = 100;
  double outlier_ratio = 0.0;      // Fraction of correspondences replaced by random outliers.
  double noise_px = 0.0;           // Gaussian noise sigma on both images' inlier coordinates.
  double coordinate_offset = 0.0;  // Added to all coordinates of both images (e.g. 1e5).
  double coordinate_scale = 1.0;   // Image size multiplier (1 = 1000 x 800 px).
};

// A random plausible homography between two views of a plane (camera 2 rotated by up to 25 deg
// and translated relative to camera 1, plane tilted by up to 40 deg), src points uniform over
// image 1 whose images fall inside image 2, outliers uniform over image 2. The ground truth maps
// image 1 to a convex region with positive depth.
Scene MakeRandomScene(const RandomSceneOptions& options, std::uint64_t seed);

// RMS over a grid on the w x h source frame of |pi(H_a x) - pi(H_b x)|, in destination pixels.
double RmsGridTransferDifference(const Eigen::Matrix3d& H_a,
                                 const Eigen::Matrix3d& H_b,
                                 double width_px,
                                 double height_px,
                                 double x0 = 0.0,
                                 double y0 = 0.0);

// RMS of |pi(H_a x) - pi(H_b x)| over the given source points, in destination pixels.
double RmsTransferDifferenceAt(const Eigen::Matrix3d& H_a,
                               const Eigen::Matrix3d& H_b,
                               std::span<const Point2> points);

}  // namespace convexstitch::test
