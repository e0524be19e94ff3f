// Conics and ellipses (Nakano, CVPR 2023, Sec. 4.1).
//
// A conic is the symmetric 3x3 matrix C of Eq. (11), x^T C x = 0 (Eq. 10). A non-degenerate
// conic is an ellipse iff Delta = a*c - b^2/4 > 0 (Eq. 12).
#pragma once

#include <Eigen/Core>

#include "convexstitch/geometry/homography.h"

namespace convexstitch {

// Geometric ellipse parameters, in pixels and radians.
struct Ellipse {
  Point2 center = Point2::Zero();
  double semi_major = 1.0;  // r_a >= semi_minor > 0.
  double semi_minor = 1.0;  // r_b.
  double angle_rad = 0.0;   // Angle theta from the x axis to the major axis.
};

// The conic matrix of an ellipse, from the parameters by Eq. (13):
//   a = ra^2 sin^2 t + rb^2 cos^2 t, b = 2 (rb^2 - ra^2) sin t cos t,
//   c = ra^2 cos^2 t + rb^2 sin^2 t, d = -2 a xc - b yc, e = -b xc - 2 c yc,
//   f = a xc^2 + b xc yc + c yc^2 - ra^2 rb^2,
// arranged as Eq. (11). Points inside the ellipse have x^T C x < 0.
Eigen::Matrix3d ConicFromEllipse(const Ellipse& ellipse);

// Delta = a c - b^2 / 4 of Eq. (12), i.e. the determinant of the top-left 2x2 block.
double EllipseDiscriminant(const Eigen::Matrix3d& conic);

// True iff the conic is a real, non-degenerate ellipse: Delta > 0 (Eq. 12) beyond
// `relative_tolerance` times the squared norm of the 2x2 block (so that near-parabolas are
// rejected scale-free), and det(C) (a + c) < 0 (real, not imaginary, and det(C) != 0).
bool IsEllipse(const Eigen::Matrix3d& conic, double relative_tolerance = 1e-12);

// Conic transfer under x_dst ~ H x_src: C_dst ~ H^-T C_src H^-1 (Eq. 15). Computed with the
// adjugate so that it is defined up to a positive factor for any invertible H.
Eigen::Matrix3d TransferConic(const Eigen::Matrix3d& H_dst_from_src,
                              const Eigen::Matrix3d& conic_src);

// The 3x3 block S1 of the ellipse constraint matrix (Eq. 17): for C = [a b/2 d/2; b/2 c e/2;
// d/2 e/2 f],
//   S1 = 1/4 [4cf - e^2, de - 2bf, be - 2cd; de - 2bf, 4af - d^2, bd - 2ae;
//             be - 2cd, bd - 2ae, 4ac - b^2],
// which is the adjugate of C. The image of the ellipse under H is an ellipse iff
// h3^T S1 h3 > 0 (Eq. 16, 18), where h3 is the third row of H. For a centred conic (d = e = 0)
// this reduces to Eq. (19).
Eigen::Matrix3d EllipseConstraintMatrix(const Eigen::Matrix3d& conic);

// h^T S h of Eq. (18) for the full 9-vector h, i.e. h3^T S1 h3.
double EllipseConstraintValue(const Eigen::Matrix3d& H_dst_from_src, const Eigen::Matrix3d& S1);

}  // namespace convexstitch
