#include "support/alignment_sets.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <span>

#include "convexstitch/core/rng.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch::test {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// Matches land at least this far inside the destination view (features need a support).
constexpr double kBorderMarginPx = 2.0;

Point2 CentreOf(const ImageSize& s) {
  return Point2(0.5 * (s.width_px - 1), 0.5 * (s.height_px - 1));
}

bool InsideWithMargin(const ImageSize& s, const Point2& x) {
  return x.x() >= kBorderMarginPx && x.y() >= kBorderMarginPx &&
         x.x() <= s.width_px - 1 - kBorderMarginPx && x.y() <= s.height_px - 1 - kBorderMarginPx;
}

using Transfer = std::function<std::optional<Point2>(int, int, const Point2&)>;

// Every pair i < j: matches_per_full_overlap candidates uniform over view i, those that land
// inside view j kept, noise on both; the pairwise H by DLT on the noisy matches.
void AddPairs(const AlignmentSetOptions& options,
              const Transfer& transfer,
              std::uint64_t seed,
              AlignmentSet* set) {
  Rng rng(seed);
  const int n = static_cast<int>(set->sizes.size());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      PairMatches p;
      p.image_a = i;
      p.image_b = j;
      for (int k = 0; k < options.matches_per_full_overlap; ++k) {
        const Point2 xa(rng.Uniform(0.0, set->sizes[i].width_px - 1.0),
                        rng.Uniform(0.0, set->sizes[i].height_px - 1.0));
        const std::optional<Point2> xb = transfer(i, j, xa);
        if (!xb || !InsideWithMargin(set->sizes[j], *xb)) continue;
        p.inliers_a.push_back(xa + options.noise_px * Point2(rng.Normal(), rng.Normal()));
        p.inliers_b.push_back(*xb + options.noise_px * Point2(rng.Normal(), rng.Normal()));
      }
      const int num_inliers = static_cast<int>(p.inliers_a.size());
      if (num_inliers < std::max(options.min_matches_per_pair, 4)) continue;
      const HomographySolverResult dlt = SolveHomographyDlt(p.inliers_a, p.inliers_b);
      if (!dlt.ok()) continue;
      p.H_b_from_a = dlt.H_dst_from_src;
      p.num_matches = num_inliers + num_inliers / 3;
      p.confidence = num_inliers / (8.0 + 0.3 * p.num_matches);
      set->pairs.push_back(std::move(p));
    }
  }
}

}  // namespace

AlignmentSet MakeRotatingCameraSet(const AlignmentSetOptions& options, std::uint64_t seed) {
  constexpr int kViewsPerRow = 12;
  constexpr double kYawStepDeg = 30.0;
  constexpr double kPitchStepDeg = 35.0;
  constexpr double kJitterDeg = 1.0;
  Rng rng(seed);
  AlignmentSet set;
  const ImageSize size{options.width_px, options.height_px};
  set.focal_px = 0.94 * options.width_px;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = set.focal_px;
  K.topRightCorner<2, 1>() = CentreOf(size);
  const int num_rows = (options.num_images + kViewsPerRow - 1) / kViewsPerRow;
  for (int i = 0; i < options.num_images; ++i) {
    const int row = i / kViewsPerRow;
    const double yaw = (i % kViewsPerRow) * kYawStepDeg * kDegToRad;
    const double pitch =
        ((row - 0.5 * (num_rows - 1)) * kPitchStepDeg + rng.Uniform(-kJitterDeg, kJitterDeg)) *
        kDegToRad;
    const double roll = rng.Uniform(-kJitterDeg, kJitterDeg) * kDegToRad;
    const Eigen::Matrix3d R_world_from_camera =
        (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
            .matrix();
    set.sizes.push_back(size);
    set.R_camera_from_world.push_back(R_world_from_camera.transpose());
  }
  for (int i = 0; i < options.num_images; ++i) {
    set.H_world_from_image.push_back(K * set.R_camera_from_world[0] *
                                     set.R_camera_from_world[i].transpose() * K.inverse());
  }
  const Eigen::Matrix3d K_inverse = K.inverse();
  const Transfer transfer = [&set, K, K_inverse](int i, int j,
                                                 const Point2& x) -> std::optional<Point2> {
    const Eigen::Vector3d d = set.R_camera_from_world[j] * set.R_camera_from_world[i].transpose() *
                              K_inverse * x.homogeneous();
    if (d.z() <= 0.1 * d.norm()) return std::nullopt;
    return Point2((K * d).hnormalized());
  };
  AddPairs(options, transfer, DeriveSeed(seed, 1), &set);
  return set;
}

AlignmentSet MakePlanarMosaicSet(const AlignmentSetOptions& options, std::uint64_t seed) {
  constexpr double kTiltDeg = 20.0;
  constexpr double kJitterDeg = 2.0;
  constexpr double kStepX = 0.5, kStepY = 0.4;  // Units of the camera height.
  constexpr double kJitterStep = 0.02;
  Rng rng(seed);
  AlignmentSet set;
  const ImageSize size{options.width_px, options.height_px};
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = 0.94 * options.width_px;
  K.topRightCorner<2, 1>() = CentreOf(size);
  const int num_cols =
      static_cast<int>(std::ceil(std::sqrt(static_cast<double>(options.num_images))));
  for (int i = 0; i < options.num_images; ++i) {
    const int row = i / num_cols, col = i % num_cols;
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(rng.Uniform(-kJitterDeg, kJitterDeg) * kDegToRad,
                           Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd((kTiltDeg + rng.Uniform(-kJitterDeg, kJitterDeg)) * kDegToRad,
                           Eigen::Vector3d::UnitX()))
            .matrix();
    // x ~ K R (P - C) for P = (X, Y, 0): H_image_from_plane = K R [e1 e2 -C].
    const Eigen::Vector3d C(kStepX * col + rng.Uniform(-kJitterStep, kJitterStep),
                            kStepY * row + rng.Uniform(-kJitterStep, kJitterStep), -1.0);
    Eigen::Matrix3d M;
    M.col(0) = Eigen::Vector3d::UnitX();
    M.col(1) = Eigen::Vector3d::UnitY();
    M.col(2) = -C;
    set.sizes.push_back(size);
    set.H_world_from_image.push_back((K * R * M).inverse());
  }
  const Transfer transfer = [&set](int i, int j, const Point2& x) -> std::optional<Point2> {
    const Eigen::Matrix3d H = set.H_world_from_image[j].inverse() * set.H_world_from_image[i];
    if (HomogeneousDepth(set.H_world_from_image[i], x) * HomogeneousDepth(H, x) <= 0.0) {
      return std::nullopt;
    }
    return ApplyHomography(H, x);
  };
  AddPairs(options, transfer, DeriveSeed(seed, 1), &set);
  return set;
}

}  // namespace convexstitch::test
