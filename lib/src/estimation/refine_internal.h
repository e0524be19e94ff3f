// Private pieces of RefineHomography (not installed), exposed so that the tests can check the
// analytic Jacobians against finite differences.
#pragma once

#include <Eigen/Core>

#include "convexstitch/geometry/homography.h"

namespace convexstitch::internal {

using Vector9d = Eigen::Matrix<double, 9, 1>;
using Matrix9d = Eigen::Matrix<double, 9, 9>;

// Linearization of one transfer residual r(h) in R^2 with respect to h = [h1; h2; h3], the
// rows of H stacked (row-major vec). Every transfer residual of a homography has a Jacobian of
// Kronecker form
//   dr/dh = [P(:,0) z^T, P(:,1) z^T, P(:,2) z^T]     (2 x 9),
// i.e. dr/dH_ij = P(:,i) z_j, with a 2x3 P and a 3-vector z (see the functions below). Keeping
// the factors lets RefineHomography accumulate J^T J as kron(P^T P, z z^T) at O(1) cost per
// point without forming J.
struct TransferLinearization {
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 3> P = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Vector3d z = Eigen::Vector3d::Zero();

  // The full 2x9 Jacobian dr/dh (for tests; the solver uses P and z).
  Eigen::Matrix<double, 2, 9> Jacobian() const;
};

// Forward residual r = pi(H x_src) - x_dst (Eq. 4). With q = H x~, x~ = [x_src; 1]:
//   dpi/dq = [1/q3 0 -q1/q3^2; 0 1/q3 -q2/q3^2], dq/dH_ij = e_i x~_j,
// so P = dpi/dq and z = x~. Returns false when x_src maps to (within 1e-300 of) infinity.
// `out` may be null to evaluate only the residual check.
bool LinearizeForward(const Eigen::Matrix3d& H_dst_from_src,
                      const Point2& src,
                      const Point2& dst,
                      TransferLinearization* out);

// Backward residual r = pi(G x_dst) - x_src with G = H^-1 (`H_src_from_dst`, computed once by
// the caller). With p = G x~', the differential of the inverse dG = -G dH G gives
//   dp = -G dH (G x~') = -G dH p,  dp/dH_ij = -G(:,i) p_j,
// so P = -(dpi/dp) G and z = p. Returns false when x_dst maps to infinity under G.
bool LinearizeBackward(const Eigen::Matrix3d& H_src_from_dst,
                       const Point2& src,
                       const Point2& dst,
                       TransferLinearization* out);

}  // namespace convexstitch::internal
