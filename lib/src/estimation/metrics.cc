#include "convexstitch/estimation/metrics.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "convexstitch/core/status.h"

namespace convexstitch {
namespace {

// One direction of the NSPT (Sec. 6, steps 1-5): grid over image `from`, kept where H_gt maps
// it inside image `to`, mean capped distance normalized by the diagonal of `to`. Returns the
// mean and the number of visible samples through *visible.
double DirectionalTransferError(const Eigen::Matrix3d& H_gt,
                                const Eigen::Matrix3d& H_est,
                                ImageSize from,
                                ImageSize to,
                                double step_px,
                                int* visible) {
  const double diagonal = std::hypot(to.width_px, to.height_px);
  double sum = 0.0;
  int count = 0;
  for (double y = 0.5 * step_px; y < from.height_px; y += step_px) {
    for (double x = 0.5 * step_px; x < from.width_px; x += step_px) {
      const Point2 p(x, y);
      // Visible: in front (positive depth after the sign fix) and inside image `to`.
      if (!(HomogeneousDepth(H_gt, p) > 0.0)) continue;
      const std::optional<Point2> q_gt = ApplyHomography(H_gt, p);
      if (!q_gt || q_gt->x() < 0.0 || q_gt->y() < 0.0 || q_gt->x() > to.width_px ||
          q_gt->y() > to.height_px) {
        continue;
      }
      double distance = diagonal;
      // H_est is used with its own sign: a pixel it sends behind the camera (negative depth
      // where H_gt has positive depth) is a wrong transfer and counts as capped.
      if (HomogeneousDepth(H_est, p) * HomogeneousDepth(H_gt, p) > 0.0) {
        if (const std::optional<Point2> q_est = ApplyHomography(H_est, p)) {
          distance = std::min(diagonal, (*q_est - *q_gt).norm());
        }
      }
      sum += distance;
      ++count;
    }
  }
  *visible = count;
  return count > 0 ? sum / count / diagonal : 1.0;
}

}  // namespace

bool NsptOptions::Validate(std::string* why) const {
  if (!(grid_step_px > 0.0) || !std::isfinite(grid_step_px)) {
    if (why != nullptr) *why = "NsptOptions::grid_step_px must be finite and > 0";
    return false;
  }
  return true;
}

double Nspt(const Eigen::Matrix3d& H_gt,
            const Eigen::Matrix3d& H_est,
            ImageSize image1,
            ImageSize image2,
            const NsptOptions& options) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  CONVEXSTITCH_CHECK(
      image1.width_px > 0 && image1.height_px > 0 && image2.width_px > 0 && image2.height_px > 0,
      "image sizes must be positive");
  const Point2 center1(0.5 * image1.width_px, 0.5 * image1.height_px);
  // Sign fix: the centre of image 1 maps with a positive third coordinate under H_gt. The
  // estimate is compared in the same sign convention, i.e. with the sign that agrees with H_gt
  // at the centre of image 1 (the estimate's overall sign is arbitrary too).
  const Eigen::Matrix3d H_gt_fwd = FixHomographySign(H_gt, center1);
  const Eigen::Matrix3d H_est_fwd = FixHomographySign(H_est, center1);
  const Eigen::Matrix3d H_gt_bwd = H_gt_fwd.inverse();
  const Eigen::Matrix3d H_est_bwd = H_est_fwd.inverse();
  int visible_fwd = 0, visible_bwd = 0;
  const double forward = DirectionalTransferError(H_gt_fwd, H_est_fwd, image1, image2,
                                                  options.grid_step_px, &visible_fwd);
  // Backward: the inverse of a positively-oriented H_gt keeps positive depth on the region it
  // maps onto; fix its sign at the image of centre 1 for the same reason as forward.
  const Point2 center2 = ApplyHomography(H_gt_fwd, center1).value_or(center1);
  const double backward = DirectionalTransferError(FixHomographySign(H_gt_bwd, center2),
                                                   FixHomographySign(H_est_bwd, center2), image2,
                                                   image1, options.grid_step_px, &visible_bwd);
  return 0.5 * (forward + backward);
}

double MeanCornerError(const Eigen::Matrix3d& H_gt,
                       const Eigen::Matrix3d& H_est,
                       ImageSize image1) {
  const Point2 corners[4] = {{0.0, 0.0},
                             {double(image1.width_px), 0.0},
                             {double(image1.width_px), double(image1.height_px)},
                             {0.0, double(image1.height_px)}};
  double sum = 0.0;
  for (const Point2& c : corners) {
    const std::optional<Point2> a = ApplyHomography(H_gt, c);
    const std::optional<Point2> b = ApplyHomography(H_est, c);
    if (!a || !b) return std::numeric_limits<double>::infinity();
    sum += (*a - *b).norm();
  }
  return sum / 4.0;
}

std::vector<double> ForwardTransferErrors(const Eigen::Matrix3d& H_dst_from_src,
                                          std::span<const Point2> src,
                                          std::span<const Point2> dst) {
  CONVEXSTITCH_CHECK(src.size() == dst.size(), "src and dst must have the same size");
  std::vector<double> errors(src.size());
  for (size_t i = 0; i < src.size(); ++i) {
    errors[i] = ForwardTransferError(H_dst_from_src, src[i], dst[i]);
  }
  return errors;
}

std::vector<double> SymmetricTransferErrors(const Eigen::Matrix3d& H_dst_from_src,
                                            std::span<const Point2> src,
                                            std::span<const Point2> dst) {
  CONVEXSTITCH_CHECK(src.size() == dst.size(), "src and dst must have the same size");
  const Eigen::Matrix3d H_src_from_dst = H_dst_from_src.inverse();
  std::vector<double> errors(src.size());
  for (size_t i = 0; i < src.size(); ++i) {
    errors[i] = SymmetricTransferError(H_dst_from_src, H_src_from_dst, src[i], dst[i]);
  }
  return errors;
}

}  // namespace convexstitch
