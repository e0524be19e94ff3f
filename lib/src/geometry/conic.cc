#include "convexstitch/geometry/conic.h"

#include <Eigen/Dense>
#include <cmath>

namespace convexstitch {

Eigen::Matrix3d ConicFromEllipse(const Ellipse& ellipse) {
  // Eq. (13) with r_a = semi_major along angle theta and r_b = semi_minor.
  const double ra2 = ellipse.semi_major * ellipse.semi_major;
  const double rb2 = ellipse.semi_minor * ellipse.semi_minor;
  const double s = std::sin(ellipse.angle_rad);
  const double c_t = std::cos(ellipse.angle_rad);
  const double xc = ellipse.center.x();
  const double yc = ellipse.center.y();
  const double a = ra2 * s * s + rb2 * c_t * c_t;
  const double b = 2.0 * (rb2 - ra2) * s * c_t;
  const double c = ra2 * c_t * c_t + rb2 * s * s;
  const double d = -2.0 * a * xc - b * yc;
  const double e = -b * xc - 2.0 * c * yc;
  const double f = a * xc * xc + b * xc * yc + c * yc * yc - ra2 * rb2;
  Eigen::Matrix3d C;  // Eq. (11).
  C << a, b / 2, d / 2, b / 2, c, e / 2, d / 2, e / 2, f;
  return C;
}

double EllipseDiscriminant(const Eigen::Matrix3d& conic) {
  return conic(0, 0) * conic(1, 1) - conic(0, 1) * conic(1, 0);
}

bool IsEllipse(const Eigen::Matrix3d& conic, double relative_tolerance) {
  if (!conic.allFinite()) return false;
  const double block_norm2 = conic.topLeftCorner<2, 2>().squaredNorm();
  if (!(EllipseDiscriminant(conic) > relative_tolerance * block_norm2)) return false;
  // With Delta > 0, det(C) has the sign opposite to a + c exactly for a real ellipse.
  return conic.determinant() * (conic(0, 0) + conic(1, 1)) < 0.0;
}

namespace {
// adj(M) for a 3x3 matrix; adj(M) = det(M) M^-1 when M is invertible.
Eigen::Matrix3d Adjugate(const Eigen::Matrix3d& M) {
  Eigen::Matrix3d adj;
  adj.row(0) = M.col(1).cross(M.col(2)).transpose();
  adj.row(1) = M.col(2).cross(M.col(0)).transpose();
  adj.row(2) = M.col(0).cross(M.col(1)).transpose();
  return adj;
}
}  // namespace

Eigen::Matrix3d TransferConic(const Eigen::Matrix3d& H_dst_from_src,
                              const Eigen::Matrix3d& conic_src) {
  // H^-1 = adj(H) / det(H); the factor 1/det^2 is positive and dropped (Eq. 15).
  const Eigen::Matrix3d H_inv = Adjugate(H_dst_from_src);
  return H_inv.transpose() * conic_src * H_inv;
}

Eigen::Matrix3d EllipseConstraintMatrix(const Eigen::Matrix3d& conic) {
  // S1 of Eq. (17) is adj(C): Delta' of the transferred conic is the (3,3) entry of its
  // adjugate, i.e. the dual conic H adj(C) H^T evaluated at the line at infinity, which is
  // h3^T adj(C) h3 (Eq. 16).
  return Adjugate(conic);
}

double EllipseConstraintValue(const Eigen::Matrix3d& H_dst_from_src, const Eigen::Matrix3d& S1) {
  const Eigen::Vector3d h3 = H_dst_from_src.row(2).transpose();
  return h3.dot(S1 * h3);
}

}  // namespace convexstitch
