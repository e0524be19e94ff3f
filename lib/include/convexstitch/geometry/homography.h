// Planar homography basics.
//
// Convention used everywhere in convexstitch: a homography H_dst_from_src maps a point x of the
// source image to the destination image as x_dst ~ H_dst_from_src * [x_src; 1] (Eq. 1 of
// Nakano, CVPR 2023). All coordinates are in pixels unless a name says otherwise.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <vector>

namespace convexstitch {

using Point2 = Eigen::Vector2d;
using Points2 = std::vector<Point2>;

// Applies H to a point. Returns std::nullopt when the point maps to (or within 1e-300 of)
// infinity, i.e. when the third homogeneous coordinate h3^T x vanishes.
std::optional<Point2> ApplyHomography(const Eigen::Matrix3d& H_dst_from_src, const Point2& src);

// Third homogeneous coordinate h3^T [x; 1] of the image of `src`; its sign is the point's
// projective orientation (Eq. 7 uses it).
double HomogeneousDepth(const Eigen::Matrix3d& H_dst_from_src, const Point2& src);

// One-sided (forward) transfer error |dst - pi(H src)| in destination pixels. Points that map
// to infinity get +infinity.
double ForwardTransferError(const Eigen::Matrix3d& H_dst_from_src,
                            const Point2& src,
                            const Point2& dst);

// Symmetric transfer error |dst - pi(H src)| + |src - pi(H^-1 dst)| (Hartley & Zisserman),
// in pixels; `H_src_from_dst` must be the inverse of `H_dst_from_src`.
double SymmetricTransferError(const Eigen::Matrix3d& H_dst_from_src,
                              const Eigen::Matrix3d& H_src_from_dst,
                              const Point2& src,
                              const Point2& dst);

// Scales H to unit Frobenius norm with H(2,2) >= 0 (the output convention of the CLI and of
// every estimator). A zero matrix is returned unchanged.
Eigen::Matrix3d NormalizeHomographyScale(const Eigen::Matrix3d& H);

// Returns a copy of H whose sign makes h3^T [point; 1] > 0 (e.g. the centre of the source
// image). Ground-truth files carry an arbitrary sign; metrics fix it first.
Eigen::Matrix3d FixHomographySign(const Eigen::Matrix3d& H, const Point2& point);

}  // namespace convexstitch
