// A downstream program that uses only the estimation component: EstimateHomography on exact
// correspondences plus gross outliers, built against find_package(convexstitch COMPONENTS
// estimation).
#include <convexstitch/core/rng.h>
#include <convexstitch/estimation/estimate_homography.h>
#include <convexstitch/geometry/homography.h>

#include <cstdio>

int main() {
  using namespace convexstitch;
  Eigen::Matrix3d H_true;
  H_true << 1.1, 0.05, 20, -0.02, 0.95, -10, 1e-4, -5e-5, 1;
  Rng rng(7);
  Points2 src, dst;
  for (int i = 0; i < 60; ++i) {
    const Point2 p(rng.Uniform(0, 640), rng.Uniform(0, 480));
    src.push_back(p);
    // Every fifth correspondence is an outlier.
    dst.push_back(i % 5 == 0 ? Point2(rng.Uniform(0, 640), rng.Uniform(0, 480))
                             : *ApplyHomography(H_true, p));
  }
  const RobustHomographyResult r = EstimateHomography(src, dst);
  if (!r.ok()) {
    std::printf("EstimateHomography failed: %s\n", r.message.c_str());
    return 1;
  }
  const double error = ForwardTransferError(r.H_dst_from_src, Point2(100, 100),
                                            *ApplyHomography(H_true, Point2(100, 100)));
  std::printf("%d of %d inliers, transfer error %.3g px\n", r.num_inliers, r.num_points, error);
  return error < 1e-6 && r.num_inliers >= 48 ? 0 : 1;
}
