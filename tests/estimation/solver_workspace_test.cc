// The workspace overloads of the DLT / ConvexDLT solvers (solvers/solver_workspace.h): one
// workspace reused across solves of different sizes, weights and outcomes gives, bit for bit,
// what the allocating overloads give. GNC and LO-RANSAC rely on this for their reused buffers.
#include "convexstitch/estimation/solvers/solver_workspace.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "support/synthetic_scene.h"
#include "support/test_util.h"

namespace convexstitch {
namespace {

// Exact equality of every field (no tolerance: the same arithmetic must run).
void ExpectSameBits(const HomographySolverResult& a, const HomographySolverResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.num_points, b.num_points);
  for (int k = 0; k < 9; ++k) {
    EXPECT_EQ(a.H_dst_from_src(k / 3, k % 3), b.H_dst_from_src(k / 3, k % 3)) << "entry " << k;
  }
  EXPECT_EQ(a.algebraic_cost, b.algebraic_cost);
  EXPECT_EQ(a.constraint_enforced, b.constraint_enforced);
  EXPECT_EQ(a.constraint_value, b.constraint_value);
  EXPECT_EQ(a.ellipse.center, b.ellipse.center);
  EXPECT_EQ(a.ellipse.semi_major, b.ellipse.semi_major);
  EXPECT_EQ(a.ellipse.semi_minor, b.ellipse.semi_minor);
  EXPECT_EQ(a.ellipse.angle_rad, b.ellipse.angle_rad);
}

struct Problem {
  std::string name;
  Points2 src;
  Points2 dst;
  std::vector<double> weights;  // Empty: unweighted.
};

// Sizes that grow and shrink (so a reused workspace holds stale, longer contents), weighted and
// unweighted, n = 4 weighted points, and degenerate inputs that fail at different stages.
std::vector<Problem> Problems() {
  std::vector<Problem> problems;
  int case_index = 0;
  for (const int n : {300, 40, 1000, 5, 120}) {
    test::RandomSceneOptions so;
    so.num_points = n;
    so.outlier_ratio = 0.3;
    so.noise_px = 1.0;
    const test::Scene scene = test::MakeRandomScene(so, test::CaseSeed(71, case_index++));
    problems.push_back({"n=" + std::to_string(n), scene.src, scene.dst, {}});
    std::vector<double> w(scene.src.size());
    for (size_t i = 0; i < w.size(); ++i)
      w[i] = scene.is_inlier[i] ? 1.0 - 0.001 * static_cast<double>(i % 7) : 0.0;
    problems.push_back({"weighted n=" + std::to_string(n), scene.src, scene.dst, w});
    std::vector<double> four(scene.src.size(), 0.0);
    for (size_t i = 0; i < four.size() && i < 4; ++i) four[i] = 0.5;
    problems.push_back({"4 weighted of n=" + std::to_string(n), scene.src, scene.dst, four});
  }
  const Points2 square = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {5, 3}};
  const Points2 collinear = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  problems.push_back({"collinear src", collinear, square, {}});
  problems.push_back({"collinear dst", square, collinear, {}});
  problems.push_back({"coincident", Points2(6, Point2(2, 3)), Points2(6, Point2(1, 1)), {}});
  problems.push_back({"too few", Points2(3, Point2(0, 0)), Points2(3, Point2(1, 1)), {}});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  problems.push_back({"nan", {{nan, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 2}}, square, {}});
  // Three distinct correspondences repeated: rank(A) < 8.
  const Points2 three = {{0, 0}, {10, 0}, {0, 10}, {0, 0}, {10, 0}, {0, 10}};
  const Points2 three_dst = {{1, 1}, {11, 1}, {1, 11}, {1, 1}, {11, 1}, {1, 11}};
  problems.push_back({"three repeated", three, three_dst, {}});
  return problems;
}

TEST(SolverWorkspace, ReusedWorkspaceGivesTheAllocatingSolversBits) {
  const std::vector<Problem> problems = Problems();
  HomographySolverWorkspace dlt_workspace;
  HomographySolverWorkspace convex_workspace(10);  // Too small at first: grows.
  for (int pass = 0; pass < 2; ++pass) {
    for (const Problem& p : problems) {
      SCOPED_TRACE(p.name + " pass " + std::to_string(pass));
      ExpectSameBits(SolveHomographyDlt(p.src, p.dst, p.weights, &dlt_workspace),
                     SolveHomographyDlt(p.src, p.dst, p.weights));
      for (const EllipseFitMethod fit : {EllipseFitMethod::kBoundingBox, EllipseFitMethod::kMinRect,
                                         EllipseFitMethod::kMinQuad}) {
        for (const bool fit_to_inliers : {false, true}) {
          SCOPED_TRACE(std::string(EllipseFitMethodToString(fit)) +
                       (fit_to_inliers ? " fit_to_weighted_inliers" : ""));
          ConvexDltOptions o;
          o.fit = fit;
          o.fit_to_weighted_inliers = fit_to_inliers;
          ExpectSameBits(SolveHomographyConvexDlt(p.src, p.dst, p.weights, o, &convex_workspace),
                         SolveHomographyConvexDlt(p.src, p.dst, p.weights, o));
        }
      }
    }
  }
}

TEST(SolverWorkspace, NullWorkspaceIsAPreconditionError) {
  const Points2 square = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {5, 3}};
  EXPECT_THROW(SolveHomographyDlt(square, square, {}, nullptr), PreconditionError);
  EXPECT_THROW(SolveHomographyConvexDlt(square, square, {}, {}, nullptr), PreconditionError);
}

}  // namespace
}  // namespace convexstitch
