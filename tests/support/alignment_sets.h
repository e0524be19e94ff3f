// Synthetic image sets of N views with known geometry and their verified pairwise matches, as
// AlignImages takes them: the alignment scaling benchmark (bench/align_scaling.cc) and the
// alignment tests of many images share them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/stitching/alignment.h"

namespace convexstitch::test {

struct AlignmentSet {
  std::vector<ImageSize> sizes;
  std::vector<PairMatches> pairs;  // Every pair with at least min_matches_per_pair matches.
  // Rotating camera: x_i ~ K R_camera_from_world[i] d_world, K = [f 0 cx; 0 f cy; 0 0 1] with
  // the principal point at the image centre ((w - 1) / 2, (h - 1) / 2).
  double focal_px = 0.0;
  std::vector<Eigen::Matrix3d> R_camera_from_world;
  // Planar set (and, for the rotating camera, the induced homographies of the plane at
  // infinity in the frame of view 0): x_world ~ H_world_from_image[i] x_i.
  std::vector<Eigen::Matrix3d> H_world_from_image;
};

struct AlignmentSetOptions {
  int num_images = 10;
  int width_px = 640;
  int height_px = 480;
  // Matches of a pair whose views overlap completely; a pair gets this times its overlap
  // fraction (candidate points uniform over view a, kept where they land inside view b).
  int matches_per_full_overlap = 500;
  // Pairs with fewer matches are left out (no real overlap).
  int min_matches_per_pair = 40;
  // Gaussian noise (sigma) on every matched coordinate of both views.
  double noise_px = 0.5;
};

// A camera turning about its centre (f = 0.94 x width: 56 deg horizontal field of view for
// 4:3 views): rows of 12 views 30 deg apart in yaw (a full ring), rows 35 deg apart in pitch
// centred on the horizon, views filled row by row; +-1 deg jitter of pitch and roll per view.
// Neighbours in a row overlap by about 45 %, rows by about 20 %.
AlignmentSet MakeRotatingCameraSet(const AlignmentSetOptions& options, std::uint64_t seed);

// A camera (the same intrinsics) translating over a plane at unit height, tilted by 20 deg
// (+-2 deg, +-2 deg of roll per view): a grid of ceil(sqrt(N)) columns of camera centres 0.5
// apart in x and 0.4 in y (+-0.02): strongly planar, no rotation about a common centre.
// Neighbours overlap by about half a view.
AlignmentSet MakePlanarMosaicSet(const AlignmentSetOptions& options, std::uint64_t seed);

}  // namespace convexstitch::test
