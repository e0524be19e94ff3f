// Tests of the convex hull, the minimum enclosing rectangle / quadrilateral and the three
// ellipse fits of Nakano, CVPR 2023, Sec. 4.2.
#include "convexstitch/geometry/ellipse_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "convexstitch/geometry/conic.h"

namespace convexstitch {
namespace {

// Relative tolerance for areas that two exact algorithms compute in different ways.
constexpr double kAreaRelTol = 1e-9;
// Point-in-polygon slack, relative to the extent of the point cloud.
constexpr double kInsideRelTol = 1e-9;
// Residual of the tangency equation l^T C* l = 0, relative to semi_major^2.
constexpr double kTangencyRelTol = 1e-8;
// Agreement of lengths and coordinates computed by two exact formulas, relative to the extent.
constexpr double kCoordRelTol = 1e-9;
// Angles (radians) computed by two exact formulas.
constexpr double kAngleTol = 1e-9;
// Random quadrilaterals with a corner turning less than this (sine) are skipped as slivers.
constexpr double kMinQuadTurnSine = 1e-3;
constexpr int kNumRandomCases = 240;
constexpr int kNumEllipseSamples = 360;
constexpr double kPi = std::numbers::pi;

using Rng = std::mt19937_64;

double Uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
int UniformInt(Rng& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }
std::string SeedTrace(std::uint64_t seed) { return "seed " + std::to_string(seed); }

double Cross(const Point2& a, const Point2& b) { return a.x() * b.y() - a.y() * b.x(); }

Point2 Rotate(const Point2& p, double angle) {
  return Point2(std::cos(angle) * p.x() - std::sin(angle) * p.y(),
                std::sin(angle) * p.x() + std::cos(angle) * p.y());
}

// Anisotropic, rotated Gaussian-ish cloud at pixel-like coordinates.
Points2 RandomCloud(Rng& rng, int n) {
  const Point2 center(Uniform(rng, -500, 1500), Uniform(rng, -500, 1500));
  const double sx = Uniform(rng, 10, 300);
  const double sy = Uniform(rng, 10, 300);
  const double angle = Uniform(rng, -kPi, kPi);
  std::normal_distribution<double> normal;
  Points2 points;
  for (int i = 0; i < n; ++i) {
    points.push_back(center + Rotate(Point2(sx * normal(rng), sy * normal(rng)), angle));
  }
  return points;
}

// Points at random angles on a random ellipse (a circle when `circle`): hulls with many
// vertices, all of them on the hull.
Points2 RandomPointsOnEllipse(Rng& rng, int n, bool circle) {
  const Point2 center(Uniform(rng, -500, 1500), Uniform(rng, -500, 1500));
  const double ra = Uniform(rng, 20, 400);
  const double rb = circle ? ra : Uniform(rng, 5, ra);
  const double angle = Uniform(rng, -kPi, kPi);
  Points2 points;
  for (int i = 0; i < n; ++i) {
    const double t = Uniform(rng, 0, 2 * kPi);
    points.push_back(center + Rotate(Point2(ra * std::cos(t), rb * std::sin(t)), angle));
  }
  return points;
}

// Width and height of the axis-aligned bounding box.
Eigen::Vector2d BoxSize(std::span<const Point2> points) {
  Eigen::Vector2d lo = points[0];
  Eigen::Vector2d hi = points[0];
  for (const Point2& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return hi - lo;
}

double Extent(std::span<const Point2> points) { return BoxSize(points).norm(); }

// Gift wrapping reference hull: CCW, extreme points only.
Points2 GiftWrappingHull(const Points2& points) {
  int start = 0;
  for (int i = 1; i < static_cast<int>(points.size()); ++i) {
    const Point2& p = points[i];
    const Point2& s = points[start];
    if (p.y() < s.y() || (p.y() == s.y() && p.x() < s.x())) start = i;
  }
  Points2 hull;
  int current = start;
  do {
    hull.push_back(points[current]);
    int next = current == 0 ? 1 : 0;
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
      if (points[i] == points[current]) continue;
      const double turn = Cross(points[next] - points[current], points[i] - points[current]);
      const bool farther = (points[i] - points[current]).squaredNorm() >
                           (points[next] - points[current]).squaredNorm();
      if (turn < 0 || (turn == 0 && farther)) next = i;
    }
    current = next;
  } while (points[current] != points[start]);
  return hull;
}

// Whether `p` is inside the CCW convex polygon, with slack `tol` (a distance).
bool InsideConvex(std::span<const Point2> polygon, const Point2& p, double tol) {
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[(i + 1) % polygon.size()];
    if (Cross(b - a, p - a) / (b - a).norm() < -tol) return false;
  }
  return true;
}

// Strictly convex and counter-clockwise.
bool IsConvexCcw(std::span<const Point2> polygon) {
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[(i + 1) % n];
    const Point2& c = polygon[(i + 2) % n];
    if (!(Cross(b - a, c - b) > 0.0)) return false;
  }
  return true;
}

// The dual conic C* (lines l tangent to the ellipse satisfy l^T C* l = 0), built from the
// geometric fields only, independently of the implementation under test.
Eigen::Matrix3d DualConic(const Ellipse& e) {
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(e.angle_rad).toRotationMatrix();
  Eigen::Matrix3d local = Eigen::Matrix3d::Zero();
  local.topLeftCorner<2, 2>() =
      R * Eigen::Vector2d(e.semi_major * e.semi_major, e.semi_minor * e.semi_minor).asDiagonal() *
      R.transpose();
  local(2, 2) = -1.0;
  Eigen::Matrix3d translate = Eigen::Matrix3d::Identity();
  translate.topRightCorner<2, 1>() = e.center;
  return translate * local * translate.transpose();
}

Points2 SampleEllipse(const Ellipse& e, int n) {
  Points2 samples;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * kPi * i / n;
    samples.push_back(
        e.center +
        Rotate(Point2(e.semi_major * std::cos(t), e.semi_minor * std::sin(t)), e.angle_rad));
  }
  return samples;
}

// Every side of `quad` is tangent to the ellipse, at a point of the side (Sec. 4.2.3).
void ExpectTangentToAllSides(const Ellipse& ellipse, const Quad& quad) {
  const Eigen::Matrix3d dual = DualConic(ellipse);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE("side " + std::to_string(i));
    const Point2& a = quad[i];
    const Point2& b = quad[(i + 1) % 4];
    Eigen::Vector3d line = a.homogeneous().cross(b.homogeneous());
    line /= line.head<2>().norm();  // Unit normal: l^T C* l is then in squared pixels.
    EXPECT_NEAR(line.dot(dual * line), 0.0,
                kTangencyRelTol * ellipse.semi_major * ellipse.semi_major);
    // The tangency point is the pole C* l of the line; it must lie on the segment [a, b].
    const Eigen::Vector3d pole = dual * line;
    const Point2 touch = pole.hnormalized();
    const double t = (touch - a).dot(b - a) / (b - a).squaredNorm();
    EXPECT_GE(t, -kCoordRelTol);
    EXPECT_LE(t, 1.0 + kCoordRelTol);
  }
}

bool AllFieldsFinite(const EllipseFitResult& r) {
  bool finite = r.ellipse.center.allFinite() && std::isfinite(r.ellipse.semi_major) &&
                std::isfinite(r.ellipse.semi_minor) && std::isfinite(r.ellipse.angle_rad);
  for (const Point2& q : r.enclosing_quad) finite = finite && q.allFinite();
  return finite;
}

bool AllFieldsFinite(const EnclosingQuadResult& r) {
  bool finite = std::isfinite(r.area);
  for (const Point2& q : r.quad) finite = finite && q.allFinite();
  return finite;
}

// Index of `q` in `quad` (corners compared to `tol`), or -1.
int FindCorner(const Quad& quad, const Point2& q, double tol) {
  for (int i = 0; i < 4; ++i) {
    if ((quad[i] - q).norm() <= tol) return i;
  }
  return -1;
}

// `actual` is `expected` up to a cyclic relabelling of the corners.
void ExpectSameQuad(const Quad& actual, const Quad& expected, double tol) {
  const int shift = FindCorner(actual, expected[0], tol);
  ASSERT_GE(shift, 0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE((actual[(shift + i) % 4] - expected[i]).norm(), tol) << "corner " << i;
  }
}

constexpr EllipseFitMethod kAllMethods[] = {EllipseFitMethod::kBoundingBox,
                                            EllipseFitMethod::kMinRect, EllipseFitMethod::kMinQuad};

// ---------------------------------------------------------------------------------------------

TEST(EllipseFitMethod, NamesRoundTrip) {
  for (EllipseFitMethod method : kAllMethods) {
    EllipseFitMethod parsed = EllipseFitMethod::kBoundingBox;
    ASSERT_TRUE(EllipseFitMethodFromString(EllipseFitMethodToString(method), &parsed));
    EXPECT_EQ(parsed, method);
  }
  EXPECT_EQ(EllipseFitMethodToString(EllipseFitMethod::kBoundingBox), "bbox");
  EXPECT_EQ(EllipseFitMethodToString(EllipseFitMethod::kMinRect), "minrect");
  EXPECT_EQ(EllipseFitMethodToString(EllipseFitMethod::kMinQuad), "minquad");
  EllipseFitMethod parsed = EllipseFitMethod::kMinRect;
  EXPECT_FALSE(EllipseFitMethodFromString("MinQuad", &parsed));
  EXPECT_FALSE(EllipseFitMethodFromString("", &parsed));
  EXPECT_EQ(parsed, EllipseFitMethod::kMinRect);
}

TEST(ConvexHull, MatchesGiftWrappingOnRandomSets) {
  for (int c = 0; c < kNumRandomCases; ++c) {
    const std::uint64_t seed = 1000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Points2 points = RandomCloud(rng, UniformInt(rng, 3, 80));
    const Points2 hull = ConvexHull(points);
    ASSERT_GE(hull.size(), 3u);
    EXPECT_TRUE(IsConvexCcw(hull));
    EXPECT_GT(PolygonSignedArea(hull), 0.0);
    const double tol = kInsideRelTol * Extent(points);
    for (const Point2& p : points) EXPECT_TRUE(InsideConvex(hull, p, tol));
    const Points2 reference = GiftWrappingHull(points);
    ASSERT_EQ(hull.size(), reference.size());
    const auto start = std::find(hull.begin(), hull.end(), reference[0]);
    ASSERT_NE(start, hull.end());
    const size_t shift = static_cast<size_t>(start - hull.begin());
    for (size_t i = 0; i < hull.size(); ++i) {
      EXPECT_EQ(hull[(shift + i) % hull.size()], reference[i]);
    }
  }
}

TEST(ConvexHull, DropsCollinearAndRepeatedPoints) {
  const Points2 points = {{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 2},
                          {0, 2}, {0, 1}, {1, 1}, {2, 2}, {0, 0}, {1, 0.5}};
  const Points2 hull = ConvexHull(points);
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_TRUE(IsConvexCcw(hull));
  EXPECT_DOUBLE_EQ(PolygonSignedArea(hull), 4.0);
  EXPECT_TRUE(ConvexHull({}).empty());
  EXPECT_EQ(ConvexHull(Points2{{3, 4}, {3, 4}}).size(), 1u);
}

TEST(ConvexHull, NonFiniteCoordinateThrows) {
  const Points2 points = {{0, 0}, {1, 0}, {0, std::numeric_limits<double>::quiet_NaN()}};
  EXPECT_THROW(ConvexHull(points), PreconditionError);
}

TEST(PolygonSignedArea, SignFollowsOrientationAndIsTranslationInvariant) {
  Points2 square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_DOUBLE_EQ(PolygonSignedArea(square), 1.0);
  std::reverse(square.begin(), square.end());
  EXPECT_DOUBLE_EQ(PolygonSignedArea(square), -1.0);
  for (Point2& p : square) p += Point2(1e7, -3e7);
  EXPECT_DOUBLE_EQ(PolygonSignedArea(square), -1.0);
  EXPECT_EQ(PolygonSignedArea(Points2{{0, 0}, {1, 1}}), 0.0);
}

TEST(MinAreaRectangle, MatchesHullEdgeDirectionBruteForce) {
  for (int c = 0; c < kNumRandomCases; ++c) {
    const std::uint64_t seed = 2000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Points2 points = RandomCloud(rng, UniformInt(rng, 3, 80));
    const EnclosingQuadResult rect = MinAreaRectangle(points);
    ASSERT_TRUE(rect.ok()) << rect.message;
    const Points2 hull = ConvexHull(points);
    EXPECT_EQ(rect.num_hull_vertices, static_cast<int>(hull.size()));
    // The minimum rectangle has a side flush with a hull edge: try every edge direction.
    double brute_force = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < hull.size(); ++i) {
      const Point2 u = (hull[(i + 1) % hull.size()] - hull[i]).normalized();
      const Point2 v(-u.y(), u.x());
      double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo;
      double v_lo = u_lo, v_hi = -u_lo;
      for (const Point2& p : hull) {
        u_lo = std::min(u_lo, u.dot(p));
        u_hi = std::max(u_hi, u.dot(p));
        v_lo = std::min(v_lo, v.dot(p));
        v_hi = std::max(v_hi, v.dot(p));
      }
      brute_force = std::min(brute_force, (u_hi - u_lo) * (v_hi - v_lo));
    }
    EXPECT_NEAR(rect.area, brute_force, kAreaRelTol * brute_force);
    EXPECT_NEAR(rect.area, PolygonSignedArea(rect.quad), kAreaRelTol * brute_force);
    // Never larger than the axis-aligned box.
    EXPECT_LE(rect.area, BoxSize(points).prod() * (1 + kAreaRelTol));
    // A CCW rectangle containing every point.
    EXPECT_TRUE(IsConvexCcw(rect.quad));
    const double extent = Extent(points);
    for (int i = 0; i < 4; ++i) {
      const Point2 side = rect.quad[(i + 1) % 4] - rect.quad[i];
      const Point2 next = rect.quad[(i + 2) % 4] - rect.quad[(i + 1) % 4];
      EXPECT_NEAR(side.dot(next) / (side.norm() * next.norm()), 0.0, kAngleTol);
    }
    for (const Point2& p : points) EXPECT_TRUE(InsideConvex(rect.quad, p, kInsideRelTol * extent));
  }
}

TEST(MinAreaRectangle, RecoversARotatedRectangle) {
  for (int c = 0; c < 20; ++c) {
    const std::uint64_t seed = 3000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Point2 center(Uniform(rng, 0, 1000), Uniform(rng, 0, 1000));
    const double w = Uniform(rng, 10, 300), h = Uniform(rng, 10, 300);
    const double angle = Uniform(rng, -kPi, kPi);
    Quad rectangle;
    const Point2 half[4] = {{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}};
    for (int i = 0; i < 4; ++i) rectangle[i] = center + Rotate(half[i], angle);
    Points2 points(rectangle.begin(), rectangle.end());
    for (int i = 0; i < 30; ++i) {
      points.push_back(
          center + Rotate(Point2(Uniform(rng, -w / 2, w / 2), Uniform(rng, -h / 2, h / 2)), angle));
    }
    const EnclosingQuadResult rect = MinAreaRectangle(points);
    ASSERT_TRUE(rect.ok()) << rect.message;
    EXPECT_NEAR(rect.area, w * h, kAreaRelTol * w * h);
    ExpectSameQuad(rect.quad, rectangle, kCoordRelTol * (w + h));
  }
}

TEST(MinAreaQuadrilateral, FastMatchesBruteForce) {
  int num_compared = 0;
  for (int c = 0; c < kNumRandomCases; ++c) {
    const std::uint64_t seed = 4000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    Points2 points;
    switch (c % 3) {
      case 0:
        points = RandomCloud(rng, UniformInt(rng, 5, 60));
        break;
      case 1:
        points = RandomPointsOnEllipse(rng, UniformInt(rng, 5, 60), /*circle=*/false);
        break;
      default:
        points = RandomPointsOnEllipse(rng, UniformInt(rng, 5, 60), /*circle=*/true);
        break;
    }
    if (ConvexHull(points).size() < 4) continue;  // Triangles are tested separately.
    ++num_compared;
    const EnclosingQuadResult fast = MinAreaQuadrilateral(points);
    const EnclosingQuadResult brute = MinAreaQuadrilateralBruteForce(points);
    ASSERT_TRUE(fast.ok()) << fast.message;
    ASSERT_TRUE(brute.ok()) << brute.message;
    EXPECT_EQ(fast.num_hull_vertices, brute.num_hull_vertices);
    EXPECT_NEAR(fast.area, brute.area, kAreaRelTol * brute.area);
    EXPECT_NEAR(fast.area, PolygonSignedArea(fast.quad), kAreaRelTol * brute.area);
    EXPECT_TRUE(IsConvexCcw(fast.quad));
    const double extent = Extent(points);
    for (const Point2& p : points) EXPECT_TRUE(InsideConvex(fast.quad, p, kInsideRelTol * extent));
    // The rectangle is one of the candidates only when it is flush with 4 hull edges, but a
    // quadrilateral flush with 4 edges of smaller area always exists (the minimum enclosing
    // quadrilateral has its sides flush with hull edges).
    const EnclosingQuadResult rect = MinAreaRectangle(points);
    ASSERT_TRUE(rect.ok()) << rect.message;
    EXPECT_LE(fast.area, rect.area * (1 + kAreaRelTol));
    EXPECT_GE(fast.area, PolygonSignedArea(ConvexHull(points)) * (1 - kAreaRelTol));
  }
  EXPECT_GE(num_compared, 200);
}

TEST(MinAreaQuadrilateral, CutSquareGivesTheSquare) {
  // The unit square with one corner cut: the only optimum drops the cut edge.
  const Points2 points = {{0, 0}, {1, 0}, {1, 0.9}, {0.9, 1}, {0, 1}, {0.5, 0.5}};
  const Quad square = {Point2(0, 0), Point2(1, 0), Point2(1, 1), Point2(0, 1)};
  for (const EnclosingQuadResult& quad :
       {MinAreaQuadrilateral(points), MinAreaQuadrilateralBruteForce(points)}) {
    ASSERT_TRUE(quad.ok()) << quad.message;
    EXPECT_EQ(quad.num_hull_vertices, 5);
    EXPECT_NEAR(quad.area, 1.0, kAreaRelTol);
    ExpectSameQuad(quad.quad, square, kCoordRelTol);
  }
}

TEST(MinAreaQuadrilateral, FourVertexHullIsTheHull) {
  const Points2 points = {{0, 0}, {4, 1}, {3, 3}, {1, 2}, {2, 1.5}, {1, 1}};
  const Points2 hull = ConvexHull(points);
  ASSERT_EQ(hull.size(), 4u);
  const EnclosingQuadResult quad = MinAreaQuadrilateral(points);
  ASSERT_TRUE(quad.ok()) << quad.message;
  EXPECT_NEAR(quad.area, PolygonSignedArea(hull), kAreaRelTol);
  ExpectSameQuad(quad.quad, {hull[0], hull[1], hull[2], hull[3]}, kCoordRelTol);
}

TEST(MinAreaQuadrilateral, TriangleHullIsDegenerate) {
  const Points2 points = {{0, 0}, {10, 0}, {3, 8}, {4, 2}, {5, 3}};
  for (const EnclosingQuadResult& quad :
       {MinAreaQuadrilateral(points), MinAreaQuadrilateralBruteForce(points)}) {
    EXPECT_EQ(quad.status, Status::kDegenerateConfiguration);
    EXPECT_FALSE(quad.message.empty());
    EXPECT_TRUE(AllFieldsFinite(quad));
  }
}

// Random strictly convex quadrilateral: four sorted angles on a circle, then an affine map.
Quad RandomConvexQuad(Rng& rng) {
  std::vector<double> angles;
  for (int i = 0; i < 4; ++i) angles.push_back(Uniform(rng, 0, 2 * kPi));
  std::sort(angles.begin(), angles.end());
  Eigen::Matrix2d A;
  A << Uniform(rng, 50, 200), Uniform(rng, -50, 50), Uniform(rng, -50, 50), Uniform(rng, 50, 200);
  const Point2 offset(Uniform(rng, 0, 1000), Uniform(rng, 0, 1000));
  Quad quad;
  for (int i = 0; i < 4; ++i) {
    quad[i] = offset + A * Point2(std::cos(angles[i]), std::sin(angles[i]));
  }
  if (PolygonSignedArea(quad) < 0) std::reverse(quad.begin(), quad.end());
  return quad;
}

TEST(EllipseInscribedInQuad, TangentToAllSidesWithCentreAtCornerCentroid) {
  int num_tested = 0;
  for (int c = 0; c < kNumRandomCases; ++c) {
    const std::uint64_t seed = 5000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Quad quad = RandomConvexQuad(rng);
    // Skip slivers whose smallest turn is tiny: their tangency points are ill-conditioned.
    double min_sine = 1.0;
    for (int i = 0; i < 4; ++i) {
      const Point2 u = quad[(i + 1) % 4] - quad[i];
      const Point2 v = quad[(i + 2) % 4] - quad[(i + 1) % 4];
      min_sine = std::min(min_sine, Cross(u, v) / (u.norm() * v.norm()));
    }
    if (min_sine < kMinQuadTurnSine) continue;
    ++num_tested;
    const EllipseFitResult fit = EllipseInscribedInQuad(quad);
    ASSERT_TRUE(fit.ok()) << fit.message;
    const Ellipse& e = fit.ellipse;
    const double extent = Extent(quad);
    EXPECT_LE((e.center - (quad[0] + quad[1] + quad[2] + quad[3]) / 4).norm(),
              kCoordRelTol * extent);
    EXPECT_GE(e.semi_major, e.semi_minor);
    EXPECT_GT(e.semi_minor, 0.0);
    EXPECT_GT(e.angle_rad, -kPi / 2);
    EXPECT_LE(e.angle_rad, kPi / 2);
    ExpectTangentToAllSides(e, quad);
    for (const Point2& p : SampleEllipse(e, kNumEllipseSamples)) {
      EXPECT_TRUE(InsideConvex(quad, p, kInsideRelTol * extent));
    }
    const Eigen::Matrix3d conic = ConicFromEllipse(e);
    EXPECT_GT(EllipseDiscriminant(conic), 0.0);
    EXPECT_LT(e.center.homogeneous().dot(conic * e.center.homogeneous()), 0.0);
  }
  EXPECT_GE(num_tested, 200);
}

TEST(EllipseInscribedInQuad, RectangleGivesTheAxisAlignedInscribedEllipse) {
  for (int c = 0; c < 20; ++c) {
    const std::uint64_t seed = 6000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Point2 center(Uniform(rng, 0, 1000), Uniform(rng, 0, 1000));
    const double w = Uniform(rng, 10, 300), h = Uniform(rng, 10, 300);
    const double angle = Uniform(rng, -kPi / 2 + 0.01, kPi / 2);
    Quad rect;
    const Point2 half[4] = {{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}};
    for (int i = 0; i < 4; ++i) rect[i] = center + Rotate(half[i], angle);
    const EllipseFitResult fit = EllipseInscribedInQuad(rect);
    ASSERT_TRUE(fit.ok()) << fit.message;
    const double tol = kCoordRelTol * (w + h);
    EXPECT_LE((fit.ellipse.center - center).norm(), tol);
    EXPECT_NEAR(fit.ellipse.semi_major, std::max(w, h) / 2, tol);
    EXPECT_NEAR(fit.ellipse.semi_minor, std::min(w, h) / 2, tol);
    // The major axis follows the longer side (an undirected axis: compare modulo pi).
    const double expected_angle = w >= h ? angle : angle + kPi / 2;
    EXPECT_NEAR(std::sin(fit.ellipse.angle_rad - expected_angle), 0.0, kAngleTol);
    ExpectTangentToAllSides(fit.ellipse, rect);
  }
}

TEST(EllipseInscribedInQuad, ParallelogramEllipseTouchesSideMidpoints) {
  const Quad parallelogram = {Point2(10, 20), Point2(110, 20), Point2(150, 80), Point2(50, 80)};
  const EllipseFitResult fit = EllipseInscribedInQuad(parallelogram);
  ASSERT_TRUE(fit.ok()) << fit.message;
  ExpectTangentToAllSides(fit.ellipse, parallelogram);
  const Eigen::Matrix3d dual = DualConic(fit.ellipse);
  for (int i = 0; i < 4; ++i) {
    const Point2& a = parallelogram[i];
    const Point2& b = parallelogram[(i + 1) % 4];
    Eigen::Vector3d line = a.homogeneous().cross(b.homogeneous());
    const Point2 touch = (dual * line).hnormalized();
    EXPECT_LE((touch - (a + b) / 2).norm(), kCoordRelTol * 100) << "side " << i;
  }
}

TEST(EllipseInscribedInQuad, NonConvexOrCollapsedQuadIsDegenerate) {
  const Quad dart = {Point2(0, 0), Point2(10, 0), Point2(2, 2), Point2(0, 10)};
  const Quad collapsed = {Point2(0, 0), Point2(1, 1), Point2(2, 2), Point2(3, 3)};
  const Quad point = {Point2(5, 5), Point2(5, 5), Point2(5, 5), Point2(5, 5)};
  for (const Quad& quad : {dart, collapsed, point}) {
    const EllipseFitResult fit = EllipseInscribedInQuad(quad);
    EXPECT_EQ(fit.status, Status::kDegenerateConfiguration);
    EXPECT_FALSE(fit.message.empty());
    EXPECT_TRUE(AllFieldsFinite(fit));
  }
  const Quad nan_quad = {Point2(0, 0), Point2(1, 0), Point2(1, 1),
                         Point2(0, std::numeric_limits<double>::quiet_NaN())};
  const EllipseFitResult fit = EllipseInscribedInQuad(nan_quad);
  EXPECT_EQ(fit.status, Status::kInvalidInput);
  EXPECT_TRUE(AllFieldsFinite(fit));
}

TEST(FitEllipse, EveryMethodGivesAnEllipseInsideItsEnclosingQuad) {
  for (int c = 0; c < kNumRandomCases; ++c) {
    const std::uint64_t seed = 7000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Points2 points = c % 2 == 0 ? RandomCloud(rng, UniformInt(rng, 5, 100))
                                      : RandomPointsOnEllipse(rng, UniformInt(rng, 5, 60), false);
    const Points2 hull = ConvexHull(points);
    const double extent = Extent(points);
    for (EllipseFitMethod method : kAllMethods) {
      SCOPED_TRACE(std::string(EllipseFitMethodToString(method)));
      if (method == EllipseFitMethod::kMinQuad && hull.size() == 3) continue;
      const EllipseFitResult fit = FitEllipse(points, method);
      ASSERT_TRUE(fit.ok()) << fit.message;
      EXPECT_EQ(fit.num_hull_vertices, static_cast<int>(hull.size()));
      const Ellipse& e = fit.ellipse;
      EXPECT_GE(e.semi_major, e.semi_minor);
      EXPECT_GT(e.semi_minor, 0.0);
      EXPECT_TRUE(IsConvexCcw(fit.enclosing_quad));
      for (const Point2& p : points) {
        EXPECT_TRUE(InsideConvex(fit.enclosing_quad, p, kInsideRelTol * extent));
      }
      for (const Point2& p : SampleEllipse(e, kNumEllipseSamples)) {
        EXPECT_TRUE(InsideConvex(fit.enclosing_quad, p, kInsideRelTol * extent));
      }
      ExpectTangentToAllSides(e, fit.enclosing_quad);
      const Eigen::Matrix3d conic = ConicFromEllipse(e);
      EXPECT_GT(EllipseDiscriminant(conic), 0.0);
      EXPECT_LT(e.center.homogeneous().dot(conic * e.center.homogeneous()), 0.0);
      // The enclosing quad is the one of the method.
      const double quad_area = PolygonSignedArea(fit.enclosing_quad);
      if (method == EllipseFitMethod::kMinRect) {
        const double area = MinAreaRectangle(points).area;
        EXPECT_NEAR(quad_area, area, kAreaRelTol * area);
      } else if (method == EllipseFitMethod::kMinQuad) {
        const double area = MinAreaQuadrilateral(points).area;
        EXPECT_NEAR(quad_area, area, kAreaRelTol * area);
      } else {
        EXPECT_TRUE(e.angle_rad == 0.0 || e.angle_rad == kPi / 2);
        EXPECT_EQ(fit.enclosing_quad[0].x(), fit.enclosing_quad[3].x());
        EXPECT_EQ(fit.enclosing_quad[0].y(), fit.enclosing_quad[1].y());
      }
    }
  }
}

TEST(FitEllipse, BoundingBoxAxesAndAngle) {
  const Points2 wide = {{0, 0}, {10, 0}, {10, 4}, {0, 4}, {5, 2}};
  const EllipseFitResult w = FitEllipse(wide, EllipseFitMethod::kBoundingBox);
  ASSERT_TRUE(w.ok()) << w.message;
  EXPECT_EQ(w.ellipse.center, Point2(5, 2));
  EXPECT_EQ(w.ellipse.semi_major, 5.0);
  EXPECT_EQ(w.ellipse.semi_minor, 2.0);
  EXPECT_EQ(w.ellipse.angle_rad, 0.0);
  const Points2 tall = {{1, 1}, {3, 1}, {2, 9}};
  const EllipseFitResult t = FitEllipse(tall, EllipseFitMethod::kBoundingBox);
  ASSERT_TRUE(t.ok()) << t.message;
  EXPECT_EQ(t.ellipse.center, Point2(2, 5));
  EXPECT_EQ(t.ellipse.semi_major, 4.0);
  EXPECT_EQ(t.ellipse.semi_minor, 1.0);
  EXPECT_EQ(t.ellipse.angle_rad, kPi / 2);
}

TEST(FitEllipse, TriangleHullWorksForBoxAndRectangleOnly) {
  const Points2 triangle = {{0, 0}, {10, 0}, {3, 8}, {4, 2}};
  for (EllipseFitMethod method : {EllipseFitMethod::kBoundingBox, EllipseFitMethod::kMinRect}) {
    const EllipseFitResult fit = FitEllipse(triangle, method);
    ASSERT_TRUE(fit.ok()) << fit.message;
    EXPECT_EQ(fit.num_hull_vertices, 3);
    for (const Point2& p : SampleEllipse(fit.ellipse, kNumEllipseSamples)) {
      EXPECT_TRUE(InsideConvex(fit.enclosing_quad, p, kInsideRelTol * 10));
    }
  }
  const EllipseFitResult fit = FitEllipse(triangle, EllipseFitMethod::kMinQuad);
  EXPECT_EQ(fit.status, Status::kDegenerateConfiguration);
  EXPECT_FALSE(fit.message.empty());
  EXPECT_TRUE(AllFieldsFinite(fit));
}

TEST(FitEllipse, DegenerateInputsNeverGiveNaN) {
  Rng rng(8000);
  Points2 collinear, noisy_collinear;
  const Point2 origin(300, 200), direction = Point2(3, 1).normalized();
  for (int i = 0; i < 20; ++i) {
    const double t = Uniform(rng, -100, 100);
    collinear.push_back(origin + t * direction);
    // Noise of 1e-12 relative to the 200 px extent, perpendicular to the line.
    noisy_collinear.push_back(origin + t * direction +
                              Uniform(rng, -1, 1) * 200e-12 *
                                  Point2(-direction.y(), direction.x()));
  }
  const std::vector<std::pair<std::string, Points2>> cases = {
      {"empty", {}},
      {"one point", {{1, 2}}},
      {"two points", {{1, 2}, {3, 5}}},
      {"identical points", Points2(6, Point2(7, 7))},
      {"collinear", collinear},
      {"collinear with 1e-12 noise", noisy_collinear},
      {"axis-aligned collinear", {{0, 1}, {2, 1}, {5, 1}, {9, 1}}},
  };
  for (const auto& [name, points] : cases) {
    SCOPED_TRACE(name);
    for (EllipseFitMethod method : kAllMethods) {
      SCOPED_TRACE(std::string(EllipseFitMethodToString(method)));
      const EllipseFitResult fit = FitEllipse(points, method);
      EXPECT_EQ(fit.status, Status::kDegenerateConfiguration);
      EXPECT_FALSE(fit.message.empty());
      EXPECT_TRUE(AllFieldsFinite(fit));
    }
    for (const EnclosingQuadResult& quad : {MinAreaRectangle(points), MinAreaQuadrilateral(points),
                                            MinAreaQuadrilateralBruteForce(points)}) {
      EXPECT_EQ(quad.status, Status::kDegenerateConfiguration);
      EXPECT_FALSE(quad.message.empty());
      EXPECT_TRUE(AllFieldsFinite(quad));
    }
  }
}

TEST(FitEllipse, NonFiniteUsedPointIsInvalidInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Points2 points = {{0, 0}, {10, 0}, {10, 5}, {0, 5}, {nan, 1}};
  for (EllipseFitMethod method : kAllMethods) {
    const EllipseFitResult fit = FitEllipse(points, method);
    EXPECT_EQ(fit.status, Status::kInvalidInput);
    EXPECT_TRUE(AllFieldsFinite(fit));
    // Excluded by a zero weight, the bad point does not matter.
    const std::vector<double> weights = {1, 1, 1, 1, 0};
    EXPECT_TRUE(FitEllipse(points, method, weights).ok());
  }
  EXPECT_EQ(MinAreaRectangle(points).status, Status::kInvalidInput);
  EXPECT_EQ(MinAreaQuadrilateral(points).status, Status::kInvalidInput);
}

TEST(FitEllipse, PointsWithoutPositiveWeightAreIgnored) {
  for (int c = 0; c < 40; ++c) {
    const std::uint64_t seed = 9000 + c;
    SCOPED_TRACE(SeedTrace(seed));
    Rng rng(seed);
    const Points2 points = RandomCloud(rng, UniformInt(rng, 10, 60));
    std::vector<double> weights;
    Points2 subset;
    for (const Point2& p : points) {
      const int kind = UniformInt(rng, 0, 3);  // 0: zero, 1: negative, else positive.
      weights.push_back(kind == 0 ? 0.0 : kind == 1 ? -1.0 : Uniform(rng, 0.1, 5));
      if (weights.back() > 0) subset.push_back(p);
    }
    for (EllipseFitMethod method : kAllMethods) {
      SCOPED_TRACE(std::string(EllipseFitMethodToString(method)));
      const EllipseFitResult weighted = FitEllipse(points, method, weights);
      const EllipseFitResult plain = FitEllipse(subset, method);
      ASSERT_EQ(weighted.status, plain.status) << weighted.message;
      if (!plain.ok()) continue;
      EXPECT_EQ(weighted.ellipse.center, plain.ellipse.center);
      EXPECT_EQ(weighted.ellipse.semi_major, plain.ellipse.semi_major);
      EXPECT_EQ(weighted.ellipse.semi_minor, plain.ellipse.semi_minor);
      EXPECT_EQ(weighted.ellipse.angle_rad, plain.ellipse.angle_rad);
      EXPECT_EQ(weighted.num_hull_vertices, plain.num_hull_vertices);
      for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(weighted.enclosing_quad[i], plain.enclosing_quad[i]);
      }
    }
  }
}

TEST(FitEllipse, WeightSizeMismatchThrows) {
  const Points2 points = {{0, 0}, {1, 0}, {0, 1}};
  const std::vector<double> weights = {1.0, 1.0};
  EXPECT_THROW(FitEllipse(points, EllipseFitMethod::kMinRect, weights), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
