// Accuracy metrics for estimated homographies.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/core/status.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

struct NsptOptions {
  // Spacing of the pixel grid sampled over each image, in pixels.
  double grid_step_px = 4.0;
  bool Validate(std::string* why) const;
};

// Normalized symmetric pixel transfer error (NSPT) of Nakano, CVPR 2023, Sec. 6. Forward:
// sample pixel centres on a grid over image 1, keep those that H_gt maps inside image 2, take
// the mean distance between their images under H_gt and H_est, each distance capped at the
// image-2 diagonal, divided by that diagonal. Backward: the same with H^-1 and the roles of the
// images swapped. NSPT = (forward + backward) / 2, in [0, 1]. Before anything, H_gt is given
// the sign that maps the centre of image 1 with a positive third coordinate (ground-truth files
// carry an arbitrary sign). H_est, whose overall sign is arbitrary too, gets the sign that
// agrees at that centre; a pixel where its depth then has the opposite sign to H_gt's (it is
// sent through infinity) counts as a capped error. Returns 1 when no pixel is visible.
double Nspt(const Eigen::Matrix3d& H_gt,
            const Eigen::Matrix3d& H_est,
            ImageSize image1,
            ImageSize image2,
            const NsptOptions& options = {});

// Mean Euclidean distance in image 2 between the images under H_gt and H_est of the corners
// (0,0), (w,0), (w,h), (0,h) of image 1 (glue-factory convention). +inf if a corner maps to
// infinity under H_est.
double MeanCornerError(const Eigen::Matrix3d& H_gt, const Eigen::Matrix3d& H_est, ImageSize image1);

// Per-correspondence forward transfer errors |dst_i - pi(H src_i)|, in pixels.
std::vector<double> ForwardTransferErrors(const Eigen::Matrix3d& H_dst_from_src,
                                          std::span<const Point2> src,
                                          std::span<const Point2> dst);

// Per-correspondence symmetric transfer errors, in pixels (see SymmetricTransferError).
std::vector<double> SymmetricTransferErrors(const Eigen::Matrix3d& H_dst_from_src,
                                            std::span<const Point2> src,
                                            std::span<const Point2> dst);

}  // namespace convexstitch
