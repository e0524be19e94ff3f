// Tests of homography application, normalization, conics (Eq. 10-19) and plausibility checks
// (Eq. 7, 9).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "convexstitch/core/rng.h"
#include "convexstitch/core/status.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/conic.h"
#include "convexstitch/geometry/homography.h"
#include "convexstitch/geometry/normalization.h"
#include "support/synthetic_scene.h"

namespace convexstitch {
namespace {

constexpr double kTight = 1e-12;  // Relative tolerance for exact algebra in double precision.
constexpr double kPi = 3.14159265358979323846;
constexpr int kNumRandomCases = 200;

Eigen::Matrix3d RandomHomography(Rng* rng, double perspective) {
  Eigen::Matrix3d H;
  H << rng->Uniform(0.5, 1.5), rng->Uniform(-0.3, 0.3), rng->Uniform(-50, 50),
      rng->Uniform(-0.3, 0.3), rng->Uniform(0.5, 1.5), rng->Uniform(-50, 50),
      rng->Uniform(-perspective, perspective), rng->Uniform(-perspective, perspective), 1.0;
  return H;
}

TEST(Homography, ApplyAndTransferErrors) {
  Eigen::Matrix3d H;
  H << 2, 0, 10, 0, 3, -5, 0, 0, 1;
  const std::optional<Point2> q = ApplyHomography(H, Point2(1, 2));
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->x(), 12.0, kTight);
  EXPECT_NEAR(q->y(), 1.0, kTight);
  EXPECT_NEAR(ForwardTransferError(H, Point2(1, 2), Point2(15, 5)), 5.0, kTight);
  // Symmetric: forward 5 px; backward the inverse maps (15,5) to (2.5, 10/3).
  const double backward = (Point2(2.5, 10.0 / 3.0) - Point2(1, 2)).norm();
  EXPECT_NEAR(SymmetricTransferError(H, H.inverse(), Point2(1, 2), Point2(15, 5)), 5.0 + backward,
              kTight);
  // A point on the pre-image of the line at infinity has no image.
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  P(2, 0) = -1.0;  // w = 1 - x vanishes at x = 1.
  EXPECT_FALSE(ApplyHomography(P, Point2(1.0, 7.0)).has_value());
  EXPECT_TRUE(std::isinf(ForwardTransferError(P, Point2(1.0, 7.0), Point2(0, 0))));
}

TEST(Homography, NormalizeScaleAndSign) {
  Eigen::Matrix3d H;
  H << 1, 2, 3, 4, 5, 6, 7, 8, -9;
  const Eigen::Matrix3d N = NormalizeHomographyScale(-4.0 * H);
  EXPECT_NEAR(N.norm(), 1.0, kTight);
  EXPECT_GE(N(2, 2), 0.0);
  EXPECT_NEAR((N - (-H / H.norm())).norm(), 0.0, kTight);
  const Eigen::Matrix3d F = FixHomographySign(H, Point2(0, 0));  // depth -9 at the origin.
  EXPECT_GT(HomogeneousDepth(F, Point2(0, 0)), 0.0);
}

TEST(Normalization, HartleyProperties) {
  Rng rng(7);
  Points2 pts;
  for (int i = 0; i < 50; ++i) pts.emplace_back(1e5 + rng.Uniform(0, 900), rng.Uniform(0, 700));
  const std::optional<Eigen::Matrix3d> T = HartleyNormalization(pts);
  ASSERT_TRUE(T.has_value());
  const Points2 n = TransformPoints(*T, pts);
  Point2 centroid = Point2::Zero();
  double mean_distance = 0.0;
  for (const Point2& p : n) centroid += p / double(n.size());
  for (const Point2& p : n) mean_distance += p.norm() / double(n.size());
  EXPECT_NEAR(centroid.norm(), 0.0, 1e-9);
  EXPECT_NEAR(mean_distance, std::sqrt(2.0), 1e-12);
  // Coincident points have no scale.
  const Points2 same(5, Point2(3, 4));
  EXPECT_FALSE(HartleyNormalization(same).has_value());
  // Zero weights exclude points.
  std::vector<double> w(pts.size(), 1.0);
  w[0] = 0.0;
  const Points2 rest(pts.begin() + 1, pts.end());
  EXPECT_NEAR((*HartleyNormalization(pts, w) - *HartleyNormalization(rest)).norm(), 0.0, kTight);
}

TEST(Normalization, DenormalizeRoundTrip) {
  Rng rng(11);
  const Eigen::Matrix3d H = RandomHomography(&rng, 1e-3);
  Eigen::Matrix3d Ts, Td;
  Ts << 2, 0, -3, 0, 2, 5, 0, 0, 1;
  Td << 0.5, 0, 1, 0, 0.5, -2, 0, 0, 1;
  const Eigen::Matrix3d Hn = Td * H * Ts.inverse();
  EXPECT_NEAR((DenormalizeHomography(Hn, Ts, Td) - H).norm() / H.norm(), 0.0, kTight);
}

TEST(Conic, EllipseParametersToConicEq13) {
  Rng rng(3);
  for (int trial = 0; trial < kNumRandomCases; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    Ellipse e;
    e.center = Point2(rng.Uniform(-100, 100), rng.Uniform(-100, 100));
    e.semi_major = rng.Uniform(1, 50);
    e.semi_minor = e.semi_major * rng.Uniform(0.05, 1.0);
    e.angle_rad = rng.Uniform(-kPi, kPi);
    const Eigen::Matrix3d C = ConicFromEllipse(e);
    EXPECT_TRUE(IsEllipse(C));
    EXPECT_GT(EllipseDiscriminant(C), 0.0);
    // Points of the parametric ellipse satisfy x^T C x = 0 (Eq. 10); the centre is inside.
    const double scale = C.norm() * e.semi_major * e.semi_major;
    for (int k = 0; k < 16; ++k) {
      const double t = 2 * kPi * k / 16;
      const Point2 local(e.semi_major * std::cos(t), e.semi_minor * std::sin(t));
      const Point2 p = e.center + Eigen::Rotation2Dd(e.angle_rad) * local;
      EXPECT_NEAR(p.homogeneous().dot(C * p.homogeneous()) / scale, 0.0, 1e-9);
    }
    EXPECT_LT(e.center.homogeneous().dot(C * e.center.homogeneous()), 0.0);
  }
}

TEST(Conic, TransferEq15AndConstraintEq18) {
  // The constraint h^T S h > 0 (Eq. 18) must agree with "the transferred conic is an
  // ellipse" (Eq. 15-16) for every H, and points on C must map onto C'.
  Rng rng(5);
  int num_ellipse = 0, num_hyperbola = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    Ellipse e;
    e.center = Point2(rng.Uniform(0, 1000), rng.Uniform(0, 1000));
    e.semi_major = rng.Uniform(100, 500);
    e.semi_minor = e.semi_major * rng.Uniform(0.2, 1.0);
    e.angle_rad = rng.Uniform(-kPi, kPi);
    const Eigen::Matrix3d C = ConicFromEllipse(e);
    const Eigen::Matrix3d H = RandomHomography(&rng, 3e-3);
    const Eigen::Matrix3d C_dst = TransferConic(H, C);
    const Eigen::Matrix3d S1 = EllipseConstraintMatrix(C);
    const double constraint = EllipseConstraintValue(H, S1);
    // Delta' = h^T S h / det(H)^2 (Eq. 16), for C' = H^-T C H^-1 exactly.
    const Eigen::Matrix3d C_exact = H.inverse().transpose() * C * H.inverse();
    EXPECT_NEAR(EllipseDiscriminant(C_exact) * H.determinant() * H.determinant() / constraint, 1.0,
                1e-6);
    const bool ellipse = EllipseDiscriminant(C_dst) > 0.0;
    EXPECT_EQ(ellipse, constraint > 0.0);
    (ellipse ? num_ellipse : num_hyperbola)++;
    for (int k = 0; k < 8; ++k) {
      const double t = 2 * kPi * k / 8;
      const Point2 p =
          e.center + Eigen::Rotation2Dd(e.angle_rad) *
                         Point2(e.semi_major * std::cos(t), e.semi_minor * std::sin(t));
      const Eigen::Vector3d q = H * p.homogeneous();
      const Eigen::Vector3d qn = q / q.norm();
      EXPECT_NEAR(qn.dot(C_dst * qn) / C_dst.norm(), 0.0, 1e-9);
    }
  }
  // The random family must exercise both outcomes for the test to mean anything.
  EXPECT_GT(num_ellipse, 100);
  EXPECT_GT(num_hyperbola, 100);
}

TEST(Conic, CentredConstraintMatrixIsEq19WithLemma1Signature) {
  Ellipse e;
  e.semi_major = 1.0;
  e.semi_minor = 0.4;
  e.angle_rad = 0.7;
  const Eigen::Matrix3d C = ConicFromEllipse(e);
  const double a = C(0, 0), b = 2 * C(0, 1), c = C(1, 1), f = C(2, 2);
  Eigen::Matrix3d eq19;
  eq19 << c * f, -b * f / 2, 0, -b * f / 2, a * f, 0, 0, 0, a * c - b * b / 4;
  const Eigen::Matrix3d S1 = EllipseConstraintMatrix(C);
  EXPECT_NEAR((S1 - eq19).norm(), 0.0, kTight);
  // Lemma 1: eigenvalues -r_b^4, -r_b^2, +r_b^2 (Eq. 20).
  Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S1).eigenvalues();
  const double rb2 = e.semi_minor * e.semi_minor;
  EXPECT_NEAR(eig[0], -rb2, kTight);
  EXPECT_NEAR(eig[1], -rb2 * rb2, kTight);
  EXPECT_NEAR(eig[2], rb2, kTight);
}

TEST(Checks, SignedAreaSampleTestEq9) {
  const Points2 square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_TRUE(SignedAreaSampleTest(square, square));
  // Swapping two diagonal corners in one image twists the sample.
  const Points2 twisted = {{1, 1}, {1, 0}, {0, 0}, {0, 1}};
  EXPECT_FALSE(SignedAreaSampleTest(square, twisted));
  // A mirror image flips every triangle: rejected (unlike OpenCV's legacy 0-or-4 rule).
  const Points2 mirrored = {{0, 0}, {-1, 0}, {-1, 1}, {0, 1}};
  EXPECT_FALSE(SignedAreaSampleTest(square, mirrored));
  // Collinear triple.
  const Points2 collinear = {{0, 0}, {1, 0}, {2, 0}, {0, 1}};
  EXPECT_FALSE(SignedAreaSampleTest(collinear, square));
  EXPECT_THROW(SignedAreaSampleTest(Points2(3), Points2(3)), PreconditionError);
}

TEST(Checks, CheiralityAndConvexityOverRegion) {
  const auto corners = ImageCorners(1000, 800);
  Rng rng(9);
  for (int trial = 0; trial < kNumRandomCases; ++trial) {
    SCOPED_TRACE("seed 9, trial " + std::to_string(trial));
    test::RandomSceneOptions opt;
    opt.num_points = 10;
    const test::Scene scene = test::MakeRandomScene(opt, DeriveSeed(9, trial));
    EXPECT_TRUE(IsCheiralOverRegion(scene.H_dst_from_src, corners));
    EXPECT_TRUE(MapsConvexPolygonToConvex(scene.H_dst_from_src, corners));
    // The sign of H is irrelevant for Eq. 7 (numerator and det flip together).
    EXPECT_TRUE(IsCheiralOverRegion(-scene.H_dst_from_src, corners));
  }
  // A homography whose line at infinity crosses the frame: x = 500 maps to infinity.
  Eigen::Matrix3d cut = Eigen::Matrix3d::Identity();
  cut(2, 0) = -1.0 / 500.0;
  EXPECT_FALSE(IsCheiralOverRegion(cut, corners));
  EXPECT_FALSE(MapsConvexPolygonToConvex(cut, corners));
  // A reflection keeps convexity but flips orientation.
  Eigen::Matrix3d mirror = Eigen::Matrix3d::Identity();
  mirror(0, 0) = -1.0;
  EXPECT_FALSE(IsCheiralOverRegion(mirror, corners));
  EXPECT_FALSE(MapsConvexPolygonToConvex(mirror, corners));
  // The twisted homography from swapping diagonal corners of the frame.
  const Points2 src(corners.begin(), corners.end());
  const Points2 dst = {corners[2], corners[1], corners[0], corners[3]};
  Eigen::Matrix<double, 8, 9> A;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d x = src[i].homogeneous();
    A.row(2 * i) << x.transpose(), Eigen::RowVector3d::Zero(), -dst[i].x() * x.transpose();
    A.row(2 * i + 1) << Eigen::RowVector3d::Zero(), x.transpose(), -dst[i].y() * x.transpose();
  }
  const Eigen::Matrix<double, 9, 1> h =
      Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV).matrixV().col(8);
  Eigen::Matrix3d twisted;
  twisted << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8];
  EXPECT_FALSE(MapsConvexPolygonToConvex(twisted, corners));
}

TEST(Checks, StrictConvexity) {
  int orientation = 0;
  const Points2 ccw = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  EXPECT_TRUE(IsStrictlyConvexPolygon(ccw, &orientation));
  EXPECT_EQ(orientation, 1);
  const Points2 cw(ccw.rbegin(), ccw.rend());
  EXPECT_TRUE(IsStrictlyConvexPolygon(cw, &orientation));
  EXPECT_EQ(orientation, -1);
  const Points2 bowtie = {{0, 0}, {2, 1}, {2, 0}, {0, 1}};
  EXPECT_FALSE(IsStrictlyConvexPolygon(bowtie));
  const Points2 pentagram = {
      {0, 1}, {0.588, -0.809}, {-0.951, 0.309}, {0.951, 0.309}, {-0.588, -0.809}};
  EXPECT_FALSE(IsStrictlyConvexPolygon(pentagram));  // Same turn signs, winds twice.
}

}  // namespace
}  // namespace convexstitch
