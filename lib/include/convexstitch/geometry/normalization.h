// Point conditioning for the linear solvers (Hartley, "In defense of the eight-point
// algorithm", 1997; Hartley & Zisserman Sec. 4.4.4).
#pragma once

#include <Eigen/Core>
#include <span>

#include "convexstitch/geometry/homography.h"

namespace convexstitch {

// A similarity T = [s 0 -s*cx; 0 s -s*cy; 0 0 1] such that T*x has centroid 0 and mean
// distance sqrt(2) from the origin. Only points with weight > 0 count when `weights` is not
// empty (weights.size() must equal points.size()). Returns std::nullopt when all counted
// points coincide (no scale can be defined).
std::optional<Eigen::Matrix3d> HartleyNormalization(std::span<const Point2> points,
                                                    std::span<const double> weights = {});

// Un-does conditioning: H_dst_from_src = T_dst^-1 * H_normalized * T_src.
Eigen::Matrix3d DenormalizeHomography(const Eigen::Matrix3d& H_normalized,
                                      const Eigen::Matrix3d& T_src,
                                      const Eigen::Matrix3d& T_dst);

// Applies a similarity or affine map (third row [0 0 1]) to every point.
Points2 TransformPoints(const Eigen::Matrix3d& T, std::span<const Point2> points);

}  // namespace convexstitch
