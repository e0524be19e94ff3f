// Convex hulls, minimum enclosing rectangles and quadrilaterals, and the three ellipse fits of
// Nakano, CVPR 2023, Sec. 4.2 that define the ConvexDLT constraint.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>

#include "convexstitch/core/status.h"
#include "convexstitch/geometry/conic.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch {

enum class EllipseFitMethod {
  kBoundingBox,  // Ellipse inscribed in the axis-aligned bounding box (Sec. 4.2.1).
  kMinRect,      // Ellipse inscribed in the minimum-area rotated rectangle (Sec. 4.2.2).
  kMinQuad,      // Ellipse tangent to the minimum-area enclosing quadrilateral (Sec. 4.2.3).
};

// "bbox", "minrect", "minquad".
std::string_view EllipseFitMethodToString(EllipseFitMethod method);
// Parses the names above; returns false for anything else.
bool EllipseFitMethodFromString(std::string_view name, EllipseFitMethod* method);

// A quadrilateral as four corners in counter-clockwise order.
using Quad = std::array<Point2, 4>;

// All-zero quad, so that result structs never carry uninitialised (possibly NaN) corners.
inline Quad ZeroQuad() { return {Point2::Zero(), Point2::Zero(), Point2::Zero(), Point2::Zero()}; }

struct EllipseFitResult {
  Status status = Status::kInvalidInput;
  std::string message = "FitEllipse() was not called.";
  Ellipse ellipse;                   // Valid only if status == kOk.
  Quad enclosing_quad = ZeroQuad();  // The box / rectangle / quadrilateral of the ellipse.
  int num_hull_vertices = 0;         // Vertices of the convex hull of the used points.
  bool ok() const { return status == Status::kOk; }
};

// Convex hull of `points` in counter-clockwise order without collinear vertices (CGAL).
// Precondition (throws PreconditionError): all coordinates are finite.
Points2 ConvexHull(std::span<const Point2> points);

// Signed area of a simple polygon (positive for counter-clockwise order).
double PolygonSignedArea(std::span<const Point2> polygon);

// Minimum-area enclosing rectangle of a point set, counter-clockwise (CGAL rotating calipers).
// Returns kDegenerateConfiguration when the points are collinear or coincide, kInvalidInput for
// non-finite coordinates (also for the two quadrilateral functions below).
struct EnclosingQuadResult {
  Status status = Status::kInvalidInput;
  std::string message;
  Quad quad = ZeroQuad();
  double area = 0.0;
  int num_hull_vertices = 0;
  bool ok() const { return status == Status::kOk; }
};
EnclosingQuadResult MinAreaRectangle(std::span<const Point2> points);

// Minimum-area enclosing quadrilateral of a point set, among quadrilaterals whose four sides
// are flush with edges of the convex hull (the search space of D'Errico's minboundquad used by
// the paper). Exact over that space in O(N^3) for N hull vertices (the paper's brute force is
// O(N^4)). A hull with exactly 3 vertices has no enclosing quadrilateral of this kind:
// kDegenerateConfiguration.
EnclosingQuadResult MinAreaQuadrilateral(std::span<const Point2> points);

// Reference O(N^4) brute force over all 4-subsets of hull edges (for tests and benchmarks).
EnclosingQuadResult MinAreaQuadrilateralBruteForce(std::span<const Point2> points);

// The ellipse tangent to the four sides of a convex quadrilateral with its centre at the
// centroid of the four corners (Sec. 4.2.3, steps 1-5, via the dual conic). For a
// parallelogram that ellipse is not unique (the four tangency equations have rank 2); the one
// touching the side midpoints is returned (for a rectangle, the axis-aligned inscribed one).
// A quad that is not strictly convex, or gives no real ellipse, gives kDegenerateConfiguration.
EllipseFitResult EllipseInscribedInQuad(const Quad& quad);

// Fits the ellipse of `method` to the points. Only points with weight > 0 are used when
// `weights` is not empty. Degenerate inputs (fewer than 3 distinct points, all points
// collinear, and for kMinQuad a hull with 3 vertices) give kDegenerateConfiguration, never NaN;
// non-finite coordinates of a used point give kInvalidInput. Throws PreconditionError when
// `weights` is neither empty nor of the size of `points`.
EllipseFitResult FitEllipse(std::span<const Point2> points,
                            EllipseFitMethod method,
                            std::span<const double> weights = {});

}  // namespace convexstitch
