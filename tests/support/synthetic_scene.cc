#include "support/synthetic_scene.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "convexstitch/core/rng.h"

namespace convexstitch::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

// H from the plane z = 0 (world coordinates (X, Y)) to the image of camera (K, R, t), with
// x ~ K (R X + t): the columns r1, r2, t.
Eigen::Matrix3d PlaneToImage(const Eigen::Matrix3d& K,
                             const Eigen::Matrix3d& R,
                             const Eigen::Vector3d& t) {
  Eigen::Matrix3d M;
  M << R.col(0), R.col(1), t;
  return K * M;
}

// A camera at `center` looking at the origin, with image y axis pointing "down" along -Y.
void LookAtOrigin(const Eigen::Vector3d& center, Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  const Eigen::Vector3d z = (-center).normalized();  // Viewing direction.
  Eigen::Vector3d up(0.0, 1.0, 0.0);
  if (std::abs(z.dot(up)) > 0.99) up = Eigen::Vector3d(1.0, 0.0, 0.0);
  const Eigen::Vector3d x = up.cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_cam_from_world;
  R_cam_from_world << x.transpose(), y.transpose(), z.transpose();
  *R = R_cam_from_world;
  *t = -R_cam_from_world * center;
}

Point2 Project(const Eigen::Matrix3d& H, const Point2& p) {
  const Eigen::Vector3d x = H * p.homogeneous();
  return x.hnormalized();
}

}  // namespace

Scene MakeFig5Scene(double phi_deg, int num_inliers, double sigma_px, std::uint64_t seed) {
  Rng rng(seed);
  constexpr double kDistance = 3.0;
  constexpr double kFocalPx = 1000.0;
  Eigen::Matrix3d K;
  K << kFocalPx, 0.0, 500.0, 0.0, kFocalPx, 500.0, 0.0, 0.0, 1.0;
  const double phi = phi_deg * kPi / 180.0;
  Eigen::Matrix3d R1, R2;
  Eigen::Vector3d t1, t2;
  // Camera 1 rotates about the origin in the x-z plane; camera 2 looks straight down.
  LookAtOrigin(kDistance * Eigen::Vector3d(std::sin(phi), 0.0, std::cos(phi)), &R1, &t1);
  LookAtOrigin(Eigen::Vector3d(0.0, 0.0, kDistance), &R2, &t2);
  const Eigen::Matrix3d H1 = PlaneToImage(K, R1, t1);
  const Eigen::Matrix3d H2 = PlaneToImage(K, R2, t2);

  Scene scene;
  scene.H_dst_from_src = H2 * H1.inverse();
  scene.H_dst_from_src /= scene.H_dst_from_src.norm();
  for (int i = 0; i < num_inliers; ++i) {
    const Point2 world(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0));
    const Point2 a = Project(H1, world);
    const Point2 b = Project(H2, world);
    scene.src_clean.push_back(a);
    scene.src.push_back(a + sigma_px * Point2(rng.Normal(), rng.Normal()));
    scene.dst.push_back(b + sigma_px * Point2(rng.Normal(), rng.Normal()));
    scene.is_inlier.push_back(1);
  }
  // "Two different diagonal corners of the two images" (Sec. 6.1): the diagonal c0, c2 of the
  // square in image 1 matched to the other diagonal c1, c3 in image 2. These are the twisting
  // outliers of Fig. 5, regarded as correct matches.
  const Point2 c0(-1.0, -1.0), c1(1.0, -1.0), c2(1.0, 1.0), c3(-1.0, 1.0);
  scene.src.push_back(Project(H1, c0));
  scene.dst.push_back(Project(H2, c1));
  scene.src.push_back(Project(H1, c2));
  scene.dst.push_back(Project(H2, c3));
  for (int k = 0; k < 2; ++k) {
    scene.src_clean.push_back(scene.src[scene.src.size() - 2 + k]);
    scene.is_inlier.push_back(0);
  }
  return scene;
}

Scene MakeRandomScene(const RandomSceneOptions& options, std::uint64_t seed) {
  Rng rng(seed);
  const double w = 1000.0 * options.coordinate_scale;
  const double h = 800.0 * options.coordinate_scale;
  const double f = 900.0 * options.coordinate_scale;
  Eigen::Matrix3d K;
  K << f, 0.0, 0.5 * w, 0.0, f, 0.5 * h, 0.0, 0.0, 1.0;
  // Plane n^T X = d in camera-1 coordinates, tilted by up to 40 degrees.
  const double tilt = rng.Uniform(0.0, 40.0) * kPi / 180.0;
  const double azimuth = rng.Uniform(0.0, 2.0 * kPi);
  const Eigen::Vector3d n(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth),
                          std::cos(tilt));
  const double d = 5.0;
  // Camera 2: a rotation about a random axis by up to 25 degrees and a modest baseline.
  const Eigen::Vector3d axis =
      Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(rng.Uniform(0.0, 25.0) * kPi / 180.0, axis).toRotationMatrix();
  const Eigen::Vector3d t(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0), rng.Uniform(-0.5, 0.5));
  // Plane-induced homography x2 ~ K (R + t n^T / d) K^-1 x1 (Hartley & Zisserman, Eq. 13.2).
  Eigen::Matrix3d H = K * (R + t * n.transpose() / d) * K.inverse();
  Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
  shift(0, 2) = shift(1, 2) = options.coordinate_offset;
  H = shift * H * shift.inverse();
  H /= H.norm();
  const Point2 offset = Point2::Constant(options.coordinate_offset);
  const Point2 center = offset + Point2(0.5 * w, 0.5 * h);
  if (HomogeneousDepth(H, center) < 0.0) H = -H;

  Scene scene;
  scene.H_dst_from_src = H;
  scene.image_width_px = static_cast<int>(w);
  scene.image_height_px = static_cast<int>(h);
  const int num_outliers =
      static_cast<int>(std::lround(options.outlier_ratio * options.num_points));
  int attempts = 0;
  while (static_cast<int>(scene.src.size()) < options.num_points && attempts < 1000000) {
    ++attempts;
    const bool outlier = static_cast<int>(scene.src.size()) < num_outliers;
    const Point2 a = offset + Point2(rng.Uniform(0.0, w), rng.Uniform(0.0, h));
    if (outlier) {
      const Point2 b = offset + Point2(rng.Uniform(0.0, w), rng.Uniform(0.0, h));
      // A random match that happens to agree with H within 20 px is not an outlier.
      if ((Project(H, a) - b).norm() < 20.0 * options.coordinate_scale) continue;
      scene.src.push_back(a);
      scene.src_clean.push_back(a);
      scene.dst.push_back(b);
      scene.is_inlier.push_back(0);
      continue;
    }
    if (HomogeneousDepth(H, a) <= 0.0) continue;
    const Point2 b = Project(H, a);
    if ((b - offset).x() < 0.0 || (b - offset).y() < 0.0 || (b - offset).x() > w ||
        (b - offset).y() > h) {
      continue;
    }
    scene.src_clean.push_back(a);
    scene.src.push_back(a + options.noise_px * Point2(rng.Normal(), rng.Normal()));
    scene.dst.push_back(b + options.noise_px * Point2(rng.Normal(), rng.Normal()));
    scene.is_inlier.push_back(1);
  }
  // Interleave outliers and inliers (Fisher-Yates with the scene's own generator).
  for (size_t i = scene.src.size(); i > 1; --i) {
    const size_t j = rng.UniformInt(static_cast<std::uint32_t>(i));
    std::swap(scene.src[i - 1], scene.src[j]);
    std::swap(scene.dst[i - 1], scene.dst[j]);
    std::swap(scene.src_clean[i - 1], scene.src_clean[j]);
    std::swap(scene.is_inlier[i - 1], scene.is_inlier[j]);
  }
  return scene;
}

double RmsGridTransferDifference(const Eigen::Matrix3d& H_a,
                                 const Eigen::Matrix3d& H_b,
                                 double width_px,
                                 double height_px,
                                 double x0,
                                 double y0) {
  constexpr int kGrid = 21;
  double sum = 0.0;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const Point2 p(x0 + width_px * i / (kGrid - 1), y0 + height_px * j / (kGrid - 1));
      sum += (Project(H_a, p) - Project(H_b, p)).squaredNorm();
    }
  }
  return std::sqrt(sum / (kGrid * kGrid));
}

double RmsTransferDifferenceAt(const Eigen::Matrix3d& H_a,
                               const Eigen::Matrix3d& H_b,
                               std::span<const Point2> points) {
  double sum = 0.0;
  for (const Point2& p : points) sum += (Project(H_a, p) - Project(H_b, p)).squaredNorm();
  return points.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(points.size()));
}

}  // namespace convexstitch::test
