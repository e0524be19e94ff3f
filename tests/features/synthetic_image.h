// Procedural test images with known geometry: a random textured image and its warp by a known
// homography (ground truth for feature detection, matching and the match CLI).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "convexstitch/io/image.h"

namespace convexstitch::test {

// Random filled circles, rectangles and thick lines of random colours on a random gradient,
// then a Gaussian blur (sigma 1 px) against aliasing. Values in [0, 1]; `channels` is 1 or 3.
// Deterministic for a given seed (std::mt19937_64 with our own integer-to-real mapping).
Image MakeTexturedImage(int width_px, int height_px, std::uint64_t seed, int channels = 3);

// dst(x) = src(H^-1 x) with bilinear interpolation (cv::warpPerspective); outside src is 0.
Image WarpImage(const Image& src,
                const Eigen::Matrix3d& H_dst_from_src,
                int width_px,
                int height_px);

// A moderate perspective warp of a 640 x 480 image that keeps most of it in view: rotation by
// about 8 degrees, scale 0.9, a shift and a mild keystone.
Eigen::Matrix3d ModerateHomography();

}  // namespace convexstitch::test
