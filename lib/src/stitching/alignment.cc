#include "convexstitch/stitching/alignment.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <queue>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "internal/enum_names.h"

namespace convexstitch {
namespace {

// A pair needs at least this many inlier matches to constrain a homography (4 points).
constexpr int kMinInliersPerPair = 4;
// The bundle adjustments use at most this many inliers of each pair (spread over the overlap,
// SpatialSubsample): enough to constrain 8 dof many times over while bounding the time for
// dense image sets.
constexpr int kMaxBundleMatchesPerPair = 200;
// ... and about this many in all, but never fewer than kMinBundleMatchesPerPair per pair: the
// time of an iteration grows with the residuals (the Jacobian's evaluation dominates once the
// solver is sparse), while 60 spread matches already pin a pair's 8 dof to a fraction of the
// noise. Sets of up to 30 pairs keep 200 per pair (the results of small sets are unchanged).
constexpr int kMaxBundleMatches = 6000;
constexpr int kMinBundleMatchesPerPair = 60;
// Problems with more free parameters than this use the sparse normal Cholesky solver: a dense
// Jacobian costs rows x parameters^2 per iteration to form J^T J (30 planar images, 20000
// residual blocks x 261 parameters: 3.7 s of 5 s), a sparse one 18^2 per row. Up to about 40
// parameters (5 planar or 10 rotation images) both take the same time (bench_align_scaling).
constexpr int kMaxDenseParameters = 40;
// Auto mode stops the rotation model's bundle adjustment early when it cannot win: its RMS
// over all inliers is above this factor times the largest RMS auto could accept (limit, from
// the planar fit), and the relative cost decrease r of the last accepted step, kept up over
// the remaining iterations, could not bring the RMS under the limit (remaining r <
// 2 ln(RMS / limit): the cost goes with the RMS squared). A fit that crawls like that is
// rejected anyway. (A rotation model of a planar scene crawls towards an ever longer focal:
// it used up all 100 iterations, most of auto's time on planar sets.)
constexpr double kHopelessRmsFactor = 2.0;
// The same for auto's affine fit, whose limit is much tighter (1.1 x the planar RMS + 0.1 px,
// AffineFits): on a tilted plane it crawls at ~2 x the planar RMS (30 views: 2.39 px against a
// limit of 1.22 px, 1 s of the 1.5 s of auto), where it cannot be chosen.
constexpr double kHopelessAffineRmsFactor = 1.5;
// SpatialSubsample's grid over the bounding box of a pair's inliers in image a.
constexpr int kSubsampleGridCells = 8;
// Weak pairs (PairMatches::weak) join the second bundle adjustment when their median transfer
// error under the first is at most this fraction of the median image diagonal (9 MP: 130 px,
// 320 x 240: 12 px): they overlap where the alignment says, up to a misclosure that the
// accepted pairs cannot see (issue 16: 89 px on a 9 MP drone set) but that a wrong match
// cluster (repeated texture) far exceeds. Their loss is scaled by kWeakPairWeight x
// min(confidence, 1): at most half an accepted pair's, less the fewer inliers they have.
constexpr double kWeakPairMaxMedianFraction = 0.03;
constexpr double kWeakPairWeight = 0.5;
// Auto selection of the affine model over the planar one: affine RMS <= ratio * planar RMS +
// slack. On a nadir set the planar model's two perspective dof per image absorb only parallax
// and noise (a few percent of the RMS; synthetic 320 x 240 nadir sets with relief of 4 % of
// the altitude: 1.0-1.1 x up to 1 deg of camera tilt, 1.24 x at 2 deg, where the affine
// model's lack of perspective starts to bend the mosaic); on a tilted view of a plane they
// remove most of it.
constexpr double kAutoAffineRmsRatio = 1.1;
constexpr double kAutoAffineSlackPx = 0.1;
// Auto selection (Brown & Lowe's rotation model is preferred when it explains the data about
// as well as the more flexible planar model): rotation RMS <= ratio * planar RMS + slack.
constexpr double kAutoRmsRatio = 1.5;
constexpr double kAutoRmsSlackPx = 0.5;
// Every focal length within this factor of the median (a consistent camera).
constexpr double kAutoMaxFocalSpread = 2.0;
// The rotation model needs perspective to be identifiable: a pairwise homography whose
// homogeneous depth changes by less than this fraction between the image centre and its
// border (|(h31, h32)| s / |h33| in coordinates centred on the image, s = half its larger
// side) is affine, and a rotating camera only produces that at a focal of many image widths,
// where tiny rotations mimic shifts. Data that is affine for every pair (flat-bed scans, a
// camera translating over a plane, extreme telephoto) is no evidence of rotation: planar. A
// rotation of theta gives s tan(theta) / f, e.g. 0.2 for 18 deg at f = 800 px, s = 500 px.
constexpr double kAutoMinPerspective = 0.01;
// Planar distortion (the auto choice weighs what the planar model does to the canvas): the
// planar canvas (the bounding box of every image's warped border) over the summed input
// areas, and the largest anisotropic stretch (ratio of the singular values of the warp's
// Jacobian) at any image's corners. A rotating camera seen through the plane projection gives
// a canvas of 2x the inputs and a stretch of 2 at about 60 deg off the reference's axis; a
// mosaic of a plane with moderate perspective stays near 1. Beyond either limit the planar
// model "distorts strongly" (issue 16: a 54906 x 19604 canvas for six 10 MP photos, bow-ties
// and wedges of 3-4 times the rotation model's canvas).
constexpr double kAutoMaxPlanarAreaRatio = 2.0;
constexpr double kAutoMaxPlanarStretch = 2.5;
// When the planar model distorts strongly, the rotation model is still preferred if its RMS
// is acceptable: at most this fraction of the median image diagonal (10 MP: about 23 px;
// 320 x 240: 2 px): small next to the image, whatever the planar model's extra freedom absorbs
// (moving objects, lens distortion).
constexpr double kAutoAcceptableRmsFraction = 0.005;
// Border samples per image side for the planar canvas.
constexpr int kDistortionSamplesPerSide = 8;
// Homogeneous depths below this are treated as infinity.
constexpr double kMinDepth = 1e-12;
// Wave correction is skipped when the camera x axes do not span a plane (their moment's
// middle eigenvalue, per camera, below this): the up vector would be undetermined.
constexpr double kMinWaveSpread = 1e-5;

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c, d);
  return buffer;
}

Point2 ImageCentre(const ImageSize& size) {
  return Point2(0.5 * (size.width_px - 1), 0.5 * (size.height_px - 1));
}

// Similarity T with T x = (x - c) / s: image pixels -> coordinates of order 1, so that all
// nine entries of a homography have comparable magnitudes in the bundle adjustment.
struct Conditioner {
  Point2 centre = Point2::Zero();
  double scale = 1.0;
  Eigen::Matrix3d T() const {
    Eigen::Matrix3d t;
    t << 1.0 / scale, 0.0, -centre.x() / scale, 0.0, 1.0 / scale, -centre.y() / scale, 0.0, 0.0,
        1.0;
    return t;
  }
  Eigen::Matrix3d TInverse() const {
    Eigen::Matrix3d t;
    t << scale, 0.0, centre.x(), 0.0, scale, centre.y(), 0.0, 0.0, 1.0;
    return t;
  }
  Point2 Apply(const Point2& x) const { return (x - centre) / scale; }
};

Conditioner MakeConditioner(const ImageSize& size) {
  Conditioner c;
  c.centre = ImageCentre(size);
  c.scale = 0.5 * std::max(size.width_px, size.height_px);
  return c;
}

// ---------------------------------------------------------------------------------------
// Match graph.

struct MatchGraph {
  int reference = 0;
  // Tree over the images, rooted at the reference: parent image and the pair linking them
  // (-1 for the reference); `order` lists the images parents-first.
  std::vector<int> parent;
  std::vector<int> parent_pair;
  std::vector<int> order;
};

std::vector<int> HopDistances(const std::vector<std::vector<int>>& neighbours, int source) {
  std::vector<int> distance(neighbours.size(), -1);
  std::queue<int> queue;
  distance[source] = 0;
  queue.push(source);
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop();
    for (int v : neighbours[u]) {
      if (distance[v] < 0) {
        distance[v] = distance[u] + 1;
        queue.push(v);
      }
    }
  }
  return distance;
}

int FindRoot(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) {
    (*parent)[i] = (*parent)[(*parent)[i]];  // Path halving.
    i = (*parent)[i];
  }
  return i;
}

// Reference = graph centre; tree = maximum spanning tree of the confidences. Returns an
// error message when the graph is not connected.
std::optional<std::string> BuildMatchGraph(int num_images,
                                           const std::vector<PairMatches>& pairs,
                                           MatchGraph* graph) {
  std::vector<std::vector<int>> neighbours(num_images);
  for (const PairMatches& p : pairs) {
    if (p.weak) continue;  // Weak pairs are no part of the graph.
    neighbours[p.image_a].push_back(p.image_b);
    neighbours[p.image_b].push_back(p.image_a);
  }
  // Centre: minimal eccentricity (max hop distance), then minimal summed distance, then the
  // lowest index. All-pairs BFS is O(n (n + m)), negligible next to the bundle adjustment.
  int best = -1;
  int best_eccentricity = std::numeric_limits<int>::max();
  long best_sum = std::numeric_limits<long>::max();
  for (int i = 0; i < num_images; ++i) {
    const std::vector<int> distance = HopDistances(neighbours, i);
    int eccentricity = 0;
    long sum = 0;
    std::vector<int> unreached;
    for (int j = 0; j < num_images; ++j) {
      if (distance[j] < 0) unreached.push_back(j);
      eccentricity = std::max(eccentricity, distance[j]);
      sum += distance[j];
    }
    if (!unreached.empty()) {
      std::string list;
      for (size_t k = 0; k < unreached.size() && k < 20; ++k) {
        list += (k == 0 ? "" : ", ") + std::to_string(unreached[k]);
      }
      if (unreached.size() > 20) list += ", ...";
      return "the match graph is not connected: images " + list + " are not reachable from image " +
             std::to_string(i);
    }
    if (eccentricity < best_eccentricity || (eccentricity == best_eccentricity && sum < best_sum)) {
      best = i;
      best_eccentricity = eccentricity;
      best_sum = sum;
    }
  }
  graph->reference = best;

  // Kruskal on confidences, descending; ties by inlier count, then by the (ordered) image
  // indices and the pair's position, so that the tree does not depend on sort stability.
  std::vector<int> edge_order(pairs.size());
  std::iota(edge_order.begin(), edge_order.end(), 0);
  auto key = [&](int e) {
    const PairMatches& p = pairs[e];
    return std::make_tuple(-p.confidence, -static_cast<long>(p.inliers_a.size()),
                           std::min(p.image_a, p.image_b), std::max(p.image_a, p.image_b), e);
  };
  std::sort(edge_order.begin(), edge_order.end(), [&](int x, int y) { return key(x) < key(y); });
  std::vector<int> component(num_images);
  std::iota(component.begin(), component.end(), 0);
  std::vector<std::vector<std::pair<int, int>>> tree(num_images);  // (neighbour, pair)
  for (int e : edge_order) {
    if (pairs[e].weak) continue;
    const int ra = FindRoot(&component, pairs[e].image_a);
    const int rb = FindRoot(&component, pairs[e].image_b);
    if (ra == rb) continue;
    component[ra] = rb;
    tree[pairs[e].image_a].emplace_back(pairs[e].image_b, e);
    tree[pairs[e].image_b].emplace_back(pairs[e].image_a, e);
  }
  for (auto& list : tree) std::sort(list.begin(), list.end());

  graph->parent.assign(num_images, -1);
  graph->parent_pair.assign(num_images, -1);
  graph->order.clear();
  std::vector<char> visited(num_images, 0);
  std::queue<int> queue;
  queue.push(graph->reference);
  visited[graph->reference] = 1;
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop();
    graph->order.push_back(u);
    for (const auto& [v, e] : tree[u]) {
      if (visited[v]) continue;
      visited[v] = 1;
      graph->parent[v] = u;
      graph->parent_pair[v] = e;
      queue.push(v);
    }
  }
  return std::nullopt;
}

// The bundle adjustments' matches per pair for `num_pairs` pairs (kMaxBundleMatches).
int BundleMatchesPerPair(size_t num_pairs) {
  return static_cast<int>(std::clamp<size_t>(kMaxBundleMatches / std::max<size_t>(num_pairs, 1),
                                             kMinBundleMatchesPerPair, kMaxBundleMatchesPerPair));
}

// At most `max_points` (BundleMatchesPerPair) indices of `points` (a pair's inliers in image a),
// spread over their extent: the points go into the cells of a kSubsampleGridCells^2 grid over their
// bounding box (in their order), and the cells give one point each in turn (first the first
// point of every non-empty cell in row-major order, then the second, ...) until enough are
// taken. A textured corner with most of the matches then weighs no more than the rest of the
// overlap (the first N, or N evenly spaced in detector order, follow the matches' density).
// Deterministic (no RNG); ascending indices.
std::vector<int> SpatialSubsample(const Points2& points, int max_points) {
  const int n = static_cast<int>(points.size());
  std::vector<int> indices;
  if (n <= max_points) {
    indices.resize(n);
    std::iota(indices.begin(), indices.end(), 0);
    return indices;
  }
  Point2 lo = points[0], hi = points[0];
  for (const Point2& x : points) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const Point2 extent = (hi - lo).cwiseMax(Point2::Constant(1e-9));
  constexpr int g = kSubsampleGridCells;
  std::vector<std::vector<int>> cells(g * g);
  for (int k = 0; k < n; ++k) {
    const Point2 u = (points[k] - lo).cwiseQuotient(extent) * g;
    const int cx = std::clamp(static_cast<int>(u.x()), 0, g - 1);
    const int cy = std::clamp(static_cast<int>(u.y()), 0, g - 1);
    cells[cy * g + cx].push_back(k);
  }
  indices.reserve(max_points);
  for (size_t round = 0; static_cast<int>(indices.size()) < max_points; ++round) {
    for (const std::vector<int>& cell : cells) {
      if (round < cell.size() && static_cast<int>(indices.size()) < max_points) {
        indices.push_back(cell[round]);
      }
    }
  }
  std::sort(indices.begin(), indices.end());
  return indices;
}

// ---------------------------------------------------------------------------------------
// Error metric shared by both models: symmetric transfer through H_b_from_a in pixels.

Eigen::Matrix3d TransferHomography(MotionModel model, const ImageCamera& a, const ImageCamera& b) {
  if (model != MotionModel::kRotation) {  // Planar and affine.
    return b.H_ref_from_image.inverse() * a.H_ref_from_image;
  }
  return b.K() * b.R_camera_from_ref * a.R_camera_from_ref.transpose() * a.K().inverse();
}

// sqrt(sum_k (|e_fwd,k|^2 + |e_bwd,k|^2) / (2 N)) over all inliers of all accepted pairs (not
// the weak ones): the RMS of the 2-D transfer errors, forward in image b pixels and backward
// in image a pixels.
double RmsTransferError(MotionModel model,
                        const std::vector<ImageCamera>& cameras,
                        const std::vector<PairMatches>& pairs) {
  double sum = 0.0;
  long count = 0;
  for (const PairMatches& p : pairs) {
    if (p.weak) continue;
    const Eigen::Matrix3d H_b_from_a =
        TransferHomography(model, cameras[p.image_a], cameras[p.image_b]);
    const Eigen::Matrix3d H_a_from_b = H_b_from_a.inverse();
    for (size_t k = 0; k < p.inliers_a.size(); ++k) {
      const double forward = ForwardTransferError(H_b_from_a, p.inliers_a[k], p.inliers_b[k]);
      const double backward = ForwardTransferError(H_a_from_b, p.inliers_b[k], p.inliers_a[k]);
      sum += forward * forward + backward * backward;
      count += 2;
    }
  }
  if (count == 0) return 0.0;
  return std::sqrt(sum / static_cast<double>(count));
}

// Pair p's residual under `cameras`: median and RMS of its 2 N symmetric transfer errors.
PairResidual PairResidualOf(MotionModel model,
                            const std::vector<ImageCamera>& cameras,
                            const PairMatches& p) {
  PairResidual r;
  r.image_a = p.image_a;
  r.image_b = p.image_b;
  r.weak = p.weak;
  r.num_matches = static_cast<int>(p.inliers_a.size());
  const Eigen::Matrix3d H_b_from_a =
      TransferHomography(model, cameras[p.image_a], cameras[p.image_b]);
  const Eigen::Matrix3d H_a_from_b = H_b_from_a.inverse();
  std::vector<double> errors;
  errors.reserve(2 * p.inliers_a.size());
  double sum = 0.0;
  for (size_t k = 0; k < p.inliers_a.size(); ++k) {
    errors.push_back(ForwardTransferError(H_b_from_a, p.inliers_a[k], p.inliers_b[k]));
    errors.push_back(ForwardTransferError(H_a_from_b, p.inliers_b[k], p.inliers_a[k]));
    sum += errors[errors.size() - 2] * errors[errors.size() - 2] + errors.back() * errors.back();
  }
  if (errors.empty()) return r;
  r.rms_error_px = std::sqrt(sum / static_cast<double>(errors.size()));
  const size_t mid = errors.size() / 2;
  std::nth_element(errors.begin(), errors.begin() + mid, errors.end());
  r.median_error_px = errors[mid];
  if (errors.size() % 2 == 0) {
    r.median_error_px =
        0.5 * (r.median_error_px + *std::max_element(errors.begin(), errors.begin() + mid));
  }
  // A non-finite error (a point mapped to infinity) is the worst residual there is.
  if (!std::isfinite(r.median_error_px)) r.median_error_px = std::numeric_limits<double>::max();
  if (!std::isfinite(r.rms_error_px)) r.rms_error_px = std::numeric_limits<double>::max();
  return r;
}

// ---------------------------------------------------------------------------------------
// Ceres plumbing.

ceres::Solver::Options MakeSolverOptions(int num_parameters, int max_iterations) {
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // One thread and a fixed linear solver: bit-identical results run to run. (More threads
  // would split the residuals' evaluation and sum the cost and gradient in thread-dependent
  // order.) Every residual block links two images, so J^T J is sparse for many images:
  // kMaxDenseParameters. Eigen's simplicial Cholesky (AMD ordering) first: no BLAS, whose
  // threading could reorder sums; SuiteSparse is as fast here (a few hundred parameters).
  options.num_threads = 1;
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  if (num_parameters > kMaxDenseParameters) {
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
      options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
      options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    }
  }
  options.max_num_iterations = max_iterations;
  options.function_tolerance = 1e-10;
  options.parameter_tolerance = 1e-10;
  options.gradient_tolerance = 1e-12;
  // The library never prints.
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  return options;
}

struct BundleOutcome {
  bool usable = false;
  int iterations = 0;
  std::string message;
};

// Reports every iteration to AlignImages' progress callback. Ceres calls it on the thread that
// called Solve (the solver runs one thread). It stops the solver only when the callback
// cancels (SOLVER_ABORT; AlignImages then returns kCancelled), else it has no effect on the
// result.
class IterationProgress final : public ceres::IterationCallback {
 public:
  IterationProgress(const AlignmentProgress& progress, const char* stage, int max_iterations)
      : progress_(progress), stage_(stage), max_iterations_(max_iterations) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    const bool go_on =
        progress_(stage_, std::min(summary.iteration, max_iterations_), max_iterations_);
    return go_on ? ceres::SOLVER_CONTINUE : ceres::SOLVER_ABORT;
  }

 private:
  const AlignmentProgress& progress_;
  const char* stage_;
  int max_iterations_;
};

// `stop` (optional) may end the solver early (SOLVER_TERMINATE_SUCCESSFULLY).
BundleOutcome RunSolver(ceres::Solver::Options options,
                        ceres::Problem* problem,
                        const AlignmentProgress& progress,
                        const char* stage,
                        ceres::IterationCallback* stop = nullptr) {
  IterationProgress callback(progress, stage, options.max_num_iterations);
  if (progress) options.callbacks.push_back(&callback);
  if (stop != nullptr) {
    // The callback reads the current iterate from the parameter blocks (no effect on the
    // iterates themselves).
    options.update_state_every_iteration = true;
    options.callbacks.push_back(stop);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  BundleOutcome outcome;
  outcome.usable = summary.IsSolutionUsable() && std::isfinite(summary.final_cost);
  outcome.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  outcome.message = summary.termination_type == ceres::NO_CONVERGENCE
                        ? "bundle adjustment stopped at the iteration limit"
                        : "bundle adjustment: " + summary.message;
  return outcome;
}

// x_dst ~ adj(H_ref_from_dst) H_ref_from_src x_src in conditioned coordinates (the adjugate
// is the inverse up to scale, which the dehomogenization removes); residual in dst pixels.
struct PlanarTransferResidual {
  PlanarTransferResidual(const Point2& src, const Point2& dst, double dst_scale_px)
      : src_(src), dst_(dst), dst_scale_px_(dst_scale_px) {}

  template <typename T>
  bool operator()(const T* h_src, const T* h_dst, T* residual) const {
    const T x = T(src_.x());
    const T y = T(src_.y());
    T q[3];
    for (int i = 0; i < 3; ++i) q[i] = h_src[3 * i] * x + h_src[3 * i + 1] * y + h_src[3 * i + 2];
    const T* m = h_dst;  // Row-major 3x3.
    T adj[9];
    adj[0] = m[4] * m[8] - m[5] * m[7];
    adj[1] = m[2] * m[7] - m[1] * m[8];
    adj[2] = m[1] * m[5] - m[2] * m[4];
    adj[3] = m[5] * m[6] - m[3] * m[8];
    adj[4] = m[0] * m[8] - m[2] * m[6];
    adj[5] = m[2] * m[3] - m[0] * m[5];
    adj[6] = m[3] * m[7] - m[4] * m[6];
    adj[7] = m[1] * m[6] - m[0] * m[7];
    adj[8] = m[0] * m[4] - m[1] * m[3];
    T p[3];
    for (int i = 0; i < 3; ++i)
      p[i] = adj[3 * i] * q[0] + adj[3 * i + 1] * q[1] + adj[3 * i + 2] * q[2];
    residual[0] = T(dst_scale_px_) * (p[0] / p[2] - T(dst_.x()));
    residual[1] = T(dst_scale_px_) * (p[1] / p[2] - T(dst_.y()));
    return true;
  }

 private:
  Point2 src_;  // Conditioned coordinates.
  Point2 dst_;
  double dst_scale_px_;
};

// x_dst = A_dst^-1 A_src x_src for affine maps A = [a0 a1 a2; a3 a4 a5; 0 0 1] in conditioned
// coordinates; residual in dst pixels.
struct AffineTransferResidual {
  AffineTransferResidual(const Point2& src, const Point2& dst, double dst_scale_px)
      : src_(src), dst_(dst), dst_scale_px_(dst_scale_px) {}

  template <typename T>
  bool operator()(const T* a_src, const T* a_dst, T* residual) const {
    const T x = T(src_.x());
    const T y = T(src_.y());
    const T qx = a_src[0] * x + a_src[1] * y + a_src[2] - a_dst[2];
    const T qy = a_src[3] * x + a_src[4] * y + a_src[5] - a_dst[5];
    const T det = a_dst[0] * a_dst[4] - a_dst[1] * a_dst[3];
    const T px = (a_dst[4] * qx - a_dst[1] * qy) / det;
    const T py = (a_dst[0] * qy - a_dst[3] * qx) / det;
    residual[0] = T(dst_scale_px_) * (px - T(dst_.x()));
    residual[1] = T(dst_scale_px_) * (py - T(dst_.y()));
    return true;
  }

 private:
  Point2 src_;  // Conditioned coordinates.
  Point2 dst_;
  double dst_scale_px_;
};

// x_dst = f_dst pi(R_dst R_src^T [(x_src - c_src) / f_src; 1]) + c_dst; the residual is the
// difference to the observation in dst pixels (centred coordinates are passed in).
struct RotationTransferResidual {
  RotationTransferResidual(const Point2& src_centred, const Point2& dst_centred)
      : src_(src_centred), dst_(dst_centred) {}

  template <typename T>
  bool operator()(
      const T* aa_src, const T* f_src, const T* aa_dst, const T* f_dst, T* residual) const {
    const T ray_src[3] = {T(src_.x()) / f_src[0], T(src_.y()) / f_src[0], T(1.0)};
    const T aa_src_inverse[3] = {-aa_src[0], -aa_src[1], -aa_src[2]};
    T ray_ref[3];
    ceres::AngleAxisRotatePoint(aa_src_inverse, ray_src, ray_ref);
    T ray_dst[3];
    ceres::AngleAxisRotatePoint(aa_dst, ray_ref, ray_dst);
    residual[0] = f_dst[0] * ray_dst[0] / ray_dst[2] - T(dst_.x());
    residual[1] = f_dst[0] * ray_dst[1] / ray_dst[2] - T(dst_.y());
    return true;
  }

 private:
  Point2 src_;
  Point2 dst_;
};

// Robust loss shared by all residual blocks (the Problem deletes it once), or nullptr for
// plain least squares.
ceres::LossFunction* MakeLoss(double loss_scale_px) {
  if (loss_scale_px <= 0.0) return nullptr;
  return new ceres::CauchyLoss(loss_scale_px);
}

// The loss of a pair of bundle-adjustment weight `weight` (> 0): `shared` itself at weight 1,
// else a scaled copy that the Problem owns (it does not own `shared` through it; the accepted
// pairs, always present, hand `shared` itself to the Problem).
ceres::LossFunction* PairLoss(ceres::LossFunction* shared, double weight) {
  if (weight == 1.0) return shared;
  return new ceres::ScaledLoss(shared, weight, ceres::DO_NOT_TAKE_OWNERSHIP);
}

// ---------------------------------------------------------------------------------------
// The two models.

double Median(std::vector<double> values);

struct ModelFit {
  MotionModel model = MotionModel::kPlanar;
  Status status = Status::kOk;
  std::string message;
  std::vector<ImageCamera> cameras;
  double rms_initial_px = 0.0;
  double rms_final_px = 0.0;
  int iterations = 0;
  WaveCorrection wave_correction_applied = WaveCorrection::kNone;
  double median_focal_px = 0.0;
  // Rotation: per image, where its initial focal came from.
  std::vector<FocalSource> focal_sources;
  // Per pair: its weight in the bundle adjustment (0: not in it).
  std::vector<double> weights;
  bool bundle_adjusted = false;
  int bundle_adjustments = 0;  // Runs of the solver (a weak-pair pass is a second one).
  bool stopped_early = false;  // Rotation in auto mode: HopelessFitStop ended it.
};

// What the planar model does to the canvas (kAutoMaxPlanarAreaRatio, kAutoMaxPlanarStretch).
struct PlanarDistortion {
  bool bounded = true;      // Every image's border stays in front of the reference plane.
  double area_ratio = 0.0;  // Canvas bounding box / summed input areas.
  double max_stretch = 1.0;
  bool Strong() const {
    return !bounded || area_ratio > kAutoMaxPlanarAreaRatio || max_stretch > kAutoMaxPlanarStretch;
  }
};

// The Jacobian of x -> pi(H x) at x: its singular values' ratio (>= 1), infinity at the
// horizon.
double AnisotropicStretch(const Eigen::Matrix3d& H, const Point2& x) {
  const Eigen::Vector3d q = H * x.homogeneous();
  if (!(q.z() > kMinDepth * H.norm())) return std::numeric_limits<double>::infinity();
  Eigen::Matrix2d J;
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) J(r, c) = (H(r, c) * q.z() - q(r) * H(2, c)) / (q.z() * q.z());
  }
  const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues();
  if (!(sv(1) > 0.0)) return std::numeric_limits<double>::infinity();
  return sv(0) / sv(1);
}

PlanarDistortion MeasurePlanarDistortion(const std::vector<ImageCamera>& cameras,
                                         const std::vector<ImageSize>& sizes) {
  PlanarDistortion d;
  double input_area = 0.0;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Eigen::Matrix3d& H = cameras[i].H_ref_from_image;
    const double w = sizes[i].width_px, h = sizes[i].height_px;
    input_area += w * h;
    const std::array<Point2, 4> corners = {Point2(0, 0), Point2(w, 0), Point2(w, h), Point2(0, h)};
    for (int side = 0; side < 4; ++side) {
      const Point2& a = corners[side];
      const Point2& b = corners[(side + 1) % 4];
      d.max_stretch = std::max(d.max_stretch, AnisotropicStretch(H, a));
      for (int k = 0; k < kDistortionSamplesPerSide; ++k) {
        const Point2 x = a + (b - a) * (static_cast<double>(k) / kDistortionSamplesPerSide);
        const Eigen::Vector3d q = H * x.homogeneous();
        if (!(q.z() > kMinDepth * H.norm())) {
          d.bounded = false;
          continue;
        }
        const Eigen::Vector2d p = q.hnormalized();
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
  }
  if (d.bounded && input_area > 0.0) {
    d.area_ratio = (hi.x() - lo.x()) * (hi.y() - lo.y()) / input_area;
  }
  if (!std::isfinite(d.area_ratio)) d.bounded = false;
  if (!std::isfinite(d.max_stretch)) d.bounded = false;
  return d;
}

double MedianDiagonalPx(const std::vector<ImageSize>& sizes) {
  std::vector<double> diagonals;
  for (const ImageSize& size : sizes)
    diagonals.push_back(std::hypot(size.width_px, size.height_px));
  return Median(diagonals);
}

// Scales H so that the image centre has homogeneous depth +1 (see camera.h).
bool NormalizeDepthAtCentre(const Point2& centre, Eigen::Matrix3d* H) {
  const double depth = H->row(2).dot(centre.homogeneous());
  if (!(std::abs(depth) > kMinDepth * H->norm())) return false;
  *H /= depth;
  return H->allFinite();
}

// H with its last row exactly (0, 0, 1) after dividing by h33: an affine map.
Eigen::Matrix3d ExactAffine(Eigen::Matrix3d H) {
  H /= H(2, 2);
  H.row(2) << 0.0, 0.0, 1.0;
  return H;
}

// The least-squares affine map x_b ~ A x_a of a pair's inliers (in coordinates conditioned by
// image a's and b's size, for a well-posed system), in pixels; nullopt when the inliers are
// collinear or the map is singular or flips.
std::optional<Eigen::Matrix3d> PairwiseAffine(const PairMatches& p,
                                              const Conditioner& ca,
                                              const Conditioner& cb) {
  const int m = static_cast<int>(p.inliers_a.size());
  Eigen::MatrixXd X(m, 3);
  Eigen::MatrixXd Y(m, 2);
  for (int k = 0; k < m; ++k) {
    X.row(k) << ca.Apply(p.inliers_a[k]).transpose(), 1.0;
    Y.row(k) = cb.Apply(p.inliers_b[k]).transpose();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  if (qr.rank() < 3) return std::nullopt;
  const Eigen::MatrixXd C = qr.solve(Y);  // 3 x 2: x_b^T = [x_a^T 1] C.
  Eigen::Matrix3d Ac = Eigen::Matrix3d::Identity();
  Ac.topRows<2>() = C.transpose();
  const Eigen::Matrix3d A = ExactAffine(cb.TInverse() * Ac * ca.T());
  if (!A.allFinite() || !(A.topLeftCorner<2, 2>().determinant() > 0.0)) return std::nullopt;
  return A;
}

// Stops a bundle adjustment whose RMS (`rms_px()`, of the current iterate) is above
// kHopelessRmsFactor x `limit_px` and that, at the rate of its last accepted step over the
// iterations left of `max_iterations`, could not get under `limit_px`.
class HopelessFitStop final : public ceres::IterationCallback {
 public:
  HopelessFitStop(std::function<double()> rms_px,
                  double limit_px,
                  int max_iterations,
                  double factor = kHopelessRmsFactor)
      : rms_px_(std::move(rms_px)),
        limit_px_(limit_px),
        max_iterations_(max_iterations),
        factor_(factor) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || !summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    const double before = summary.cost + summary.cost_change;
    if (!(before > 0.0 && summary.cost > 0.0)) return ceres::SOLVER_CONTINUE;
    const double rate = std::log(before / summary.cost);  // Per iteration, >= 0.
    const int remaining = std::max(max_iterations_ - summary.iteration, 0);
    // Cheap test first: even the largest RMS ratio worth stopping at is out of reach?
    if (!(rate * remaining < 2.0 * std::log(1e3))) return ceres::SOLVER_CONTINUE;
    last_rms_px_ = rms_px_();
    if (!(last_rms_px_ > factor_ * limit_px_)) return ceres::SOLVER_CONTINUE;
    if (!(rate * remaining < 2.0 * std::log(last_rms_px_ / limit_px_))) {
      return ceres::SOLVER_CONTINUE;
    }
    stopped_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  bool stopped() const { return stopped_; }
  // The fit's message once stopped(): `name` ("rotation", "affine") and its iterations.
  std::string Message(const std::string& name, int iterations) const {
    return name + Format(
                      ": bundle adjustment stopped early after %.0f iterations: RMS %.3g px, "
                      "over %.3g x the %.3g px auto could accept and improving too slowly to "
                      "get there",
                      iterations, last_rms_px_, factor_, limit_px_);
  }

 private:
  std::function<double()> rms_px_;
  double limit_px_;
  int max_iterations_;
  double factor_;
  bool stopped_ = false;
  double last_rms_px_ = 0.0;
};

// The planar model (kPlanar: homographies, 8 dof per image) or its affine restriction
// (kAffine: 6 dof). `weights`: per pair, its weight in the bundle adjustment (0 = left out).
// `start`: the cameras to adjust (a previous fit of the same model), else they are chained
// over the tree.
ModelFit FitPlanar(MotionModel model,
                   const std::vector<ImageSize>& sizes,
                   const std::vector<PairMatches>& pairs,
                   const MatchGraph& graph,
                   const std::vector<double>& weights,
                   const ModelFit* start,
                   const AlignmentOptions& options,
                   const AlignmentProgress& progress,
                   double accept_rms_px = 0.0) {
  const bool affine = model == MotionModel::kAffine;
  const std::string name = affine ? "affine" : "planar";
  const int n = static_cast<int>(sizes.size());
  std::vector<Conditioner> conditioners(n);
  for (int i = 0; i < n; ++i) conditioners[i] = MakeConditioner(sizes[i]);
  ModelFit fit;
  if (start != nullptr) {
    fit = *start;
  } else {
    fit.model = model;
    fit.cameras.resize(n);
    for (int i = 0; i < n; ++i) fit.cameras[i].principal_point_px = ImageCentre(sizes[i]);
    // Chain H_ref_from_image over the tree, parents first.
    for (int i : graph.order) {
      if (i == graph.reference) continue;
      const PairMatches& p = pairs[graph.parent_pair[i]];
      Eigen::Matrix3d H_b_from_a = p.H_b_from_a;
      if (affine) {
        const std::optional<Eigen::Matrix3d> A =
            PairwiseAffine(p, conditioners[p.image_a], conditioners[p.image_b]);
        if (!A) {
          fit.status = Status::kDegenerateConfiguration;
          fit.message = "affine: the inliers of pair " + std::to_string(p.image_a) + "-" +
                        std::to_string(p.image_b) + " determine no orientation-preserving map";
          return fit;
        }
        H_b_from_a = *A;
      }
      const Eigen::Matrix3d& H_parent = fit.cameras[graph.parent[i]].H_ref_from_image;
      Eigen::Matrix3d H = p.image_a == i ? Eigen::Matrix3d(H_parent * H_b_from_a)
                                         : Eigen::Matrix3d(H_parent * H_b_from_a.inverse());
      if (affine) H = ExactAffine(H);
      if (!NormalizeDepthAtCentre(ImageCentre(sizes[i]), &H)) {
        fit.status = Status::kDegenerateConfiguration;
        fit.message = name + ": the centre of image " + std::to_string(i) +
                      " maps to infinity in the reference plane";
        return fit;
      }
      fit.cameras[i].H_ref_from_image = H;
    }
    fit.rms_initial_px = RmsTransferError(model, fit.cameras, pairs);
    fit.rms_final_px = fit.rms_initial_px;
  }
  fit.weights.assign(pairs.size(), 0.0);
  if (!options.bundle_adjust) {
    fit.message = name + ": chained over the maximum spanning tree (no bundle adjustment)";
    return fit;
  }

  // Bundle adjustment of the conditioned maps Hc_i = T_ref H_i T_i^-1; the reference stays the
  // identity. Planar: each on the unit sphere of R^9 (8 dof, no h33 = 1 singularity). Affine:
  // the top two rows (6 dof; the conditioners are similarities, so Hc_i stays affine).
  const int dof = affine ? 6 : 9;
  const Eigen::Matrix3d T_ref = conditioners[graph.reference].T();
  std::vector<std::array<double, 9>> parameters(n);
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix3d Hc = T_ref * fit.cameras[i].H_ref_from_image * conditioners[i].TInverse();
    Hc = affine ? ExactAffine(Hc) : Eigen::Matrix3d(Hc / Hc.norm());
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) parameters[i][3 * r + c] = Hc(r, c);
    }
  }
  ceres::Problem problem;
  ceres::LossFunction* loss = MakeLoss(options.loss_scale_px);
  const int per_pair = BundleMatchesPerPair(pairs.size());
  for (size_t e = 0; e < pairs.size(); ++e) {
    const PairMatches& p = pairs[e];
    if (!(weights[e] > 0.0)) continue;
    fit.weights[e] = weights[e];
    ceres::LossFunction* pair_loss = PairLoss(loss, weights[e]);
    const Conditioner& ca = conditioners[p.image_a];
    const Conditioner& cb = conditioners[p.image_b];
    for (int k : SpatialSubsample(p.inliers_a, per_pair)) {
      const Point2 xa = ca.Apply(p.inliers_a[k]);
      const Point2 xb = cb.Apply(p.inliers_b[k]);
      double* h_a = parameters[p.image_a].data();
      double* h_b = parameters[p.image_b].data();
      if (affine) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AffineTransferResidual, 2, 6, 6>(
                                     new AffineTransferResidual(xa, xb, cb.scale)),
                                 pair_loss, h_a, h_b);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AffineTransferResidual, 2, 6, 6>(
                                     new AffineTransferResidual(xb, xa, ca.scale)),
                                 pair_loss, h_b, h_a);
      } else {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlanarTransferResidual, 2, 9, 9>(
                                     new PlanarTransferResidual(xa, xb, cb.scale)),
                                 pair_loss, h_a, h_b);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlanarTransferResidual, 2, 9, 9>(
                                     new PlanarTransferResidual(xb, xa, ca.scale)),
                                 pair_loss, h_b, h_a);
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (i == graph.reference) {
      problem.SetParameterBlockConstant(parameters[i].data());
    } else if (!affine) {
      problem.SetManifold(parameters[i].data(), new ceres::SphereManifold<9>());
    }
  }
  const std::string stage = "align " + name;
  const Eigen::Matrix3d T_ref_inverse = conditioners[graph.reference].TInverse();
  const auto map_of = [&](int i) {
    Eigen::Matrix3d Hc;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) Hc(r, c) = parameters[i][3 * r + c];
    }
    const Eigen::Matrix3d H = T_ref_inverse * Hc * conditioners[i].T();
    return affine ? ExactAffine(H) : H;
  };
  std::vector<ImageCamera> current = fit.cameras;
  HopelessFitStop stop(
      [&]() {
        for (int i = 0; i < n; ++i) {
          if (i != graph.reference) current[i].H_ref_from_image = map_of(i);
        }
        return RmsTransferError(model, current, pairs);
      },
      accept_rms_px, options.max_iterations, kHopelessAffineRmsFactor);
  const BundleOutcome outcome =
      RunSolver(MakeSolverOptions(dof * (n - 1), options.max_iterations), &problem, progress,
                stage.c_str(), accept_rms_px > 0.0 ? &stop : nullptr);
  fit.iterations += outcome.iterations;
  ++fit.bundle_adjustments;
  fit.stopped_early = stop.stopped();
  if (!outcome.usable) {
    fit.status = Status::kNotConverged;
    fit.message = name + ": " + outcome.message;
    return fit;
  }
  std::vector<ImageCamera> adjusted = fit.cameras;
  for (int i = 0; i < n; ++i) {
    if (i == graph.reference) continue;
    Eigen::Matrix3d H = map_of(i);
    if (!NormalizeDepthAtCentre(ImageCentre(sizes[i]), &H)) {
      fit.status = Status::kNotConverged;
      fit.message = name + ": bundle adjustment sent the centre of image " + std::to_string(i) +
                    " to infinity";
      return fit;
    }
    adjusted[i].H_ref_from_image = H;
  }
  fit.cameras = std::move(adjusted);
  fit.rms_final_px = RmsTransferError(model, fit.cameras, pairs);
  fit.message = name + ": " + outcome.message;
  if (fit.stopped_early) {
    fit.message = stop.Message(name, fit.iterations);
  }
  fit.bundle_adjusted = true;
  return fit;
}

// Focal lengths of the source (f_a) and destination (f_b) of a homography between centred
// image coordinates of a rotating camera, H ~ K_b R K_a^-1 (Szeliski & Shum 1997; the formula
// of OpenCV's detail::focalsFromHomography): the first two columns of K_b^-1 H K_a are
// orthogonal and of equal norm (f_b), and so are its first two rows (f_a).
bool FocalsFromHomography(const Eigen::Matrix3d& H, double* f_a, double* f_b) {
  const auto pick = [](double d1, double d2, double v1, double v2, double* f) {
    if (v1 < v2) std::swap(v1, v2);
    if (v1 > 0.0 && v2 > 0.0) {
      *f = std::sqrt(std::abs(d1) > std::abs(d2) ? v1 : v2);
    } else if (v1 > 0.0) {
      *f = std::sqrt(v1);
    } else {
      return false;
    }
    return std::isfinite(*f) && *f > 0.0;
  };
  const double h0 = H(0, 0), h1 = H(0, 1), h2 = H(0, 2);
  const double h3 = H(1, 0), h4 = H(1, 1), h5 = H(1, 2);
  const double h6 = H(2, 0), h7 = H(2, 1);
  // Destination focal.
  double d1 = h6 * h7;
  double d2 = (h7 - h6) * (h7 + h6);
  double v1 = -(h0 * h1 + h3 * h4) / d1;
  double v2 = (h0 * h0 + h3 * h3 - h1 * h1 - h4 * h4) / d2;
  const bool ok_b = pick(d1, d2, v1, v2, f_b);
  // Source focal.
  d1 = h0 * h3 + h1 * h4;
  d2 = h0 * h0 + h1 * h1 - h3 * h3 - h4 * h4;
  v1 = -h2 * h5 / d1;
  v2 = (h5 * h5 - h2 * h2) / d2;
  const bool ok_a = pick(d1, d2, v1, v2, f_a);
  return ok_a && ok_b;
}

double Median(std::vector<double> values) {
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    median = 0.5 * (median + *std::max_element(values.begin(), values.begin() + mid));
  }
  return median;
}

// The nearest rotation to M (or to -M: a homography has an arbitrary sign).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& M) {
  const Eigen::Matrix3d A = M.determinant() < 0.0 ? Eigen::Matrix3d(-M) : M;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

// Brown & Lowe 2007, Sec. 5.1, on R_camera_from_ref (row 0 = camera x axis, row 1 = y, row 2
// = viewing direction, in the reference frame). Returns the kind applied.
WaveCorrection ApplyWaveCorrection(WaveCorrection kind,
                                   int reference,
                                   std::vector<ImageCamera>* cameras) {
  const int n = static_cast<int>(cameras->size());
  if (kind == WaveCorrection::kNone || n < 2) return WaveCorrection::kNone;
  if (kind == WaveCorrection::kAuto) {
    // Like OpenCV's autoDetectWaveCorrectKind: a sweep mostly along the pitch is vertical.
    // Angles instead of tangents, so that views beyond 90 deg do not wrap.
    double min_yaw = 0.0, max_yaw = 0.0, min_pitch = 0.0, max_pitch = 0.0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d z = (*cameras)[i].R_camera_from_ref.row(2).transpose();
      const double yaw = std::atan2(z.x(), z.z());
      const double pitch = std::asin(std::clamp(z.y(), -1.0, 1.0));
      min_yaw = i == 0 ? yaw : std::min(min_yaw, yaw);
      max_yaw = i == 0 ? yaw : std::max(max_yaw, yaw);
      min_pitch = i == 0 ? pitch : std::min(min_pitch, pitch);
      max_pitch = i == 0 ? pitch : std::max(max_pitch, pitch);
    }
    kind = max_pitch - min_pitch > max_yaw - min_yaw ? WaveCorrection::kVertical
                                                     : WaveCorrection::kHorizontal;
  }
  Eigen::Matrix3d moment = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sum_x = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_y = Eigen::Vector3d::Zero();
  for (const ImageCamera& c : *cameras) {
    const Eigen::Vector3d x_axis = c.R_camera_from_ref.row(0).transpose();
    moment += x_axis * x_axis.transpose();
    sum_x += x_axis;
    sum_y += c.R_camera_from_ref.row(1).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(moment);  // Ascending.
  const Eigen::Vector3d forward = (*cameras)[reference].R_camera_from_ref.row(2).transpose();
  Eigen::Vector3d x_w, y_w, z_w;
  if (kind == WaveCorrection::kHorizontal) {
    // Up (here: down, the y axis) is the direction orthogonal to every camera's x axis.
    if (eigen.eigenvalues()(1) < kMinWaveSpread * n) return WaveCorrection::kNone;
    y_w = eigen.eigenvectors().col(0);
    if (y_w.dot(sum_y) < 0.0) y_w = -y_w;  // Keep the images' "down" pointing down.
    z_w = forward - forward.dot(y_w) * y_w;
    if (z_w.norm() < 1e-6) return WaveCorrection::kNone;  // Reference looks straight up.
    z_w.normalize();
    x_w = y_w.cross(z_w);
  } else {
    // Vertical sweep (the camera tilts about a common x axis): that axis becomes the world's
    // x axis, so that the images stay upright and the sweep runs along the output's y axis.
    // (OpenCV's WAVE_CORRECT_VERT makes it the y axis instead, which lays the sweep along the
    // equator with every image turned by 90 deg.)
    x_w = eigen.eigenvectors().col(2);
    if (x_w.dot(sum_x) < 0.0) x_w = -x_w;
    z_w = forward - forward.dot(x_w) * x_w;
    if (z_w.norm() < 1e-6) return WaveCorrection::kNone;
    z_w.normalize();
    y_w = z_w.cross(x_w);
  }
  Eigen::Matrix3d R_world_from_ref;
  R_world_from_ref.row(0) = x_w.transpose();
  R_world_from_ref.row(1) = y_w.transpose();
  R_world_from_ref.row(2) = z_w.transpose();
  for (ImageCamera& c : *cameras) {
    c.R_camera_from_ref = c.R_camera_from_ref * R_world_from_ref.transpose();
  }
  return kind;
}

Eigen::Vector3d AngleAxisOf(const Eigen::Matrix3d& R) {
  Eigen::Vector3d aa;
  ceres::RotationMatrixToAngleAxis(R.data(), aa.data());  // Column-major, as Eigen.
  return aa;
}

Eigen::Matrix3d RotationOf(const Eigen::Vector3d& aa) {
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(aa.data(), R.data());
  return R;
}

// The induced homography into the reference image (see ImageCamera::H_ref_from_image).
void FillInducedHomographies(int reference,
                             const std::vector<ImageSize>& sizes,
                             std::vector<ImageCamera>* cameras) {
  const ImageCamera& ref = (*cameras)[reference];
  const Eigen::Matrix3d KR_ref = ref.K() * ref.R_camera_from_ref;
  for (size_t i = 0; i < cameras->size(); ++i) {
    ImageCamera& c = (*cameras)[i];
    Eigen::Matrix3d H = KR_ref * c.R_camera_from_ref.transpose() * c.K().inverse();
    if (static_cast<int>(i) == reference) H = Eigen::Matrix3d::Identity();
    if (NormalizeDepthAtCentre(ImageCentre(sizes[i]), &H)) c.H_ref_from_image = H;
  }
}

// The rotation model's bundle adjustment of fit->cameras (when options.bundle_adjust), with
// the pairs of positive `weights`, then its median focal, the wave correction and the induced
// homographies. `accept_rms_px` > 0 (auto mode: the largest RMS auto could accept): the
// adjustment may stop early (HopelessFitStop); the fit then says so (ModelFit::stopped_early).
void AdjustRotation(const std::vector<ImageSize>& sizes,
                    const MatchGraph& graph,
                    const std::vector<PairMatches>& pairs,
                    const std::vector<double>& weights,
                    const AlignmentOptions& options,
                    const AlignmentProgress& progress,
                    double accept_rms_px,
                    ModelFit* out) {
  ModelFit& fit = *out;
  const int n = static_cast<int>(sizes.size());
  fit.weights.assign(pairs.size(), 0.0);
  if (options.bundle_adjust) {
    // Angle-axis of R_camera_from_ref and the focal per image; the reference rotation is fixed
    // (gauge), all focals are free; principal points stay at the image centres.
    std::vector<Eigen::Vector3d> angle_axis(n);
    std::vector<double> focal(n);
    for (int i = 0; i < n; ++i) focal[i] = fit.cameras[i].focal_px;
    for (int i = 0; i < n; ++i) angle_axis[i] = AngleAxisOf(fit.cameras[i].R_camera_from_ref);
    ceres::Problem problem;
    ceres::LossFunction* loss = MakeLoss(options.loss_scale_px);
    const int per_pair = BundleMatchesPerPair(pairs.size());
    for (size_t e = 0; e < pairs.size(); ++e) {
      const PairMatches& p = pairs[e];
      if (!(weights[e] > 0.0)) continue;
      fit.weights[e] = weights[e];
      ceres::LossFunction* pair_loss = PairLoss(loss, weights[e]);
      const Point2 ca = ImageCentre(sizes[p.image_a]);
      const Point2 cb = ImageCentre(sizes[p.image_b]);
      for (int k : SpatialSubsample(p.inliers_a, per_pair)) {
        const Point2 xa = p.inliers_a[k] - ca;
        const Point2 xb = p.inliers_b[k] - cb;
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<RotationTransferResidual, 2, 3, 1, 3, 1>(
                new RotationTransferResidual(xa, xb)),
            pair_loss, angle_axis[p.image_a].data(), &focal[p.image_a],
            angle_axis[p.image_b].data(), &focal[p.image_b]);
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<RotationTransferResidual, 2, 3, 1, 3, 1>(
                new RotationTransferResidual(xb, xa)),
            pair_loss, angle_axis[p.image_b].data(), &focal[p.image_b],
            angle_axis[p.image_a].data(), &focal[p.image_a]);
      }
    }
    problem.SetParameterBlockConstant(angle_axis[graph.reference].data());
    std::vector<ImageCamera> current = fit.cameras;
    HopelessFitStop stop(
        [&]() {
          for (int i = 0; i < n; ++i) {
            current[i].focal_px = focal[i];
            current[i].R_camera_from_ref = RotationOf(angle_axis[i]);
          }
          return RmsTransferError(MotionModel::kRotation, current, pairs);
        },
        accept_rms_px, options.max_iterations);
    const BundleOutcome outcome =
        RunSolver(MakeSolverOptions(4 * n - 3, options.max_iterations), &problem, progress,
                  "align rotation", accept_rms_px > 0.0 ? &stop : nullptr);
    fit.iterations += outcome.iterations;
    ++fit.bundle_adjustments;
    fit.stopped_early = stop.stopped();
    if (!outcome.usable) {
      fit.status = Status::kNotConverged;
      fit.message = "rotation: " + outcome.message;
      FillInducedHomographies(graph.reference, sizes, &fit.cameras);
      return;
    }
    for (int i = 0; i < n; ++i) {
      if (!(std::isfinite(focal[i]) && focal[i] > 0.0)) {
        fit.status = Status::kDegenerateConfiguration;
        fit.message = "rotation: bundle adjustment made the focal length of image " +
                      std::to_string(i) + " non-positive";
        return;
      }
      fit.cameras[i].focal_px = focal[i];
      if (i != graph.reference) fit.cameras[i].R_camera_from_ref = RotationOf(angle_axis[i]);
    }
    fit.rms_final_px = RmsTransferError(MotionModel::kRotation, fit.cameras, pairs);
    fit.message = "rotation: " + outcome.message;
    if (fit.stopped_early) {
      fit.message = stop.Message("rotation", fit.iterations);
    }
    fit.bundle_adjusted = true;
  }

  std::vector<double> final_focals;
  for (const ImageCamera& c : fit.cameras) final_focals.push_back(c.focal_px);
  fit.median_focal_px = Median(final_focals);
  fit.wave_correction_applied =
      ApplyWaveCorrection(options.wave_correction, graph.reference, &fit.cameras);
  FillInducedHomographies(graph.reference, sizes, &fit.cameras);
}

// The rotation model. `weights` and `start` as for FitPlanar (a start skips the initial focal
// and the chaining); `accept_rms_px` as for AdjustRotation.
ModelFit FitRotation(const std::vector<ImageSize>& sizes,
                     const std::vector<PairMatches>& pairs,
                     const std::vector<double>& focal_priors_px,
                     const MatchGraph& graph,
                     const std::vector<double>& weights,
                     const ModelFit* start,
                     const AlignmentOptions& options,
                     const AlignmentProgress& progress,
                     double accept_rms_px) {
  const int n = static_cast<int>(sizes.size());
  if (start != nullptr) {
    ModelFit fit = *start;
    AdjustRotation(sizes, graph, pairs, weights, options, progress, accept_rms_px, &fit);
    return fit;
  }
  ModelFit fit;
  fit.model = MotionModel::kRotation;
  fit.cameras.resize(n);
  for (int i = 0; i < n; ++i) fit.cameras[i].principal_point_px = ImageCentre(sizes[i]);

  // Initial focal: the image's EXIF prior where it has one; else the median over the pairs of
  // sqrt(f_a f_b), from the homographies between centred coordinates.
  std::vector<double> focals;
  for (const PairMatches& p : pairs) {
    if (p.weak) continue;
    Eigen::Matrix3d shift_a = Eigen::Matrix3d::Identity();
    shift_a.topRightCorner<2, 1>() = ImageCentre(sizes[p.image_a]);
    Eigen::Matrix3d unshift_b = Eigen::Matrix3d::Identity();
    unshift_b.topRightCorner<2, 1>() = -ImageCentre(sizes[p.image_b]);
    double f_a = 0.0, f_b = 0.0;
    if (FocalsFromHomography(unshift_b * p.H_b_from_a * shift_a, &f_a, &f_b)) {
      focals.push_back(std::sqrt(f_a * f_b));
    }
  }
  // No pairwise homography gives a focal length (e.g. a pure pan, where h31 h32 ~ 0 leaves
  // the formulas undetermined, common with two images): the default of OpenCV's
  // HomographyBasedEstimator, the mean of width + height over the images (a horizontal field
  // of view of about 53 deg for 4:3 images), which the bundle adjustment then refines.
  FocalSource pooled_source = FocalSource::kHomography;
  if (focals.empty()) {
    double sum = 0.0;
    for (const ImageSize& size : sizes) sum += size.width_px + size.height_px;
    focals.push_back(sum / n);
    pooled_source = FocalSource::kDefault;
  }
  const double f0 = Median(focals);
  fit.focal_sources.assign(n, pooled_source);
  for (int i = 0; i < n; ++i) {
    const bool has_prior = !focal_priors_px.empty() && focal_priors_px[i] > 0.0;
    fit.cameras[i].focal_px = has_prior ? focal_priors_px[i] : f0;
    if (has_prior) fit.focal_sources[i] = FocalSource::kExif;
  }

  // Chain the rotations: R_b_from_a = nearest rotation to K_b^-1 H_b_from_a K_a.
  for (int i : graph.order) {
    if (i == graph.reference) continue;
    const PairMatches& p = pairs[graph.parent_pair[i]];
    const Eigen::Matrix3d R_b_from_a = NearestRotation(fit.cameras[p.image_b].K().inverse() *
                                                       p.H_b_from_a * fit.cameras[p.image_a].K());
    const Eigen::Matrix3d& R_parent = fit.cameras[graph.parent[i]].R_camera_from_ref;
    fit.cameras[i].R_camera_from_ref = p.image_a == i
                                           ? Eigen::Matrix3d(R_b_from_a.transpose() * R_parent)
                                           : Eigen::Matrix3d(R_b_from_a * R_parent);
  }
  fit.rms_initial_px = RmsTransferError(MotionModel::kRotation, fit.cameras, pairs);
  fit.rms_final_px = fit.rms_initial_px;
  fit.message = "rotation: chained over the maximum spanning tree (no bundle adjustment)";
  AdjustRotation(sizes, graph, pairs, weights, options, progress, accept_rms_px, &fit);
  return fit;
}

// Why the rotation fit is not acceptable in auto mode, or nullopt if it is.
// *distorted is set when the rotation model is preferred only because the planar model
// distorts strongly.
std::optional<std::string> RotationRejection(const ModelFit& rotation,
                                             const ModelFit& planar,
                                             const std::vector<ImageSize>& sizes,
                                             const std::vector<PairMatches>& pairs,
                                             std::optional<PlanarDistortion>* distorted) {
  if (rotation.status != Status::kOk) return "the rotation model failed (" + rotation.message + ")";
  const double limit = kAutoRmsRatio * planar.rms_final_px + kAutoRmsSlackPx;
  if (!(rotation.rms_final_px <= limit)) {
    // The planar model's extra freedom explains the matches better; it wins unless it distorts
    // the canvas strongly while the rotation model's error is still small next to the images.
    const double acceptable_px = kAutoAcceptableRmsFraction * MedianDiagonalPx(sizes);
    const PlanarDistortion distortion = MeasurePlanarDistortion(planar.cameras, sizes);
    if (!distortion.Strong() || !(rotation.rms_final_px <= acceptable_px)) {
      return Format("rotation RMS %.3g px > %.3g x planar RMS %.3g px + %.3g px",
                    rotation.rms_final_px, kAutoRmsRatio, planar.rms_final_px, kAutoRmsSlackPx) +
             (distortion.Strong()
                  ? Format(" and > %.3g px (%.3g %% of the image diagonal)", acceptable_px,
                           100.0 * kAutoAcceptableRmsFraction)
                  : Format(", and the planar canvas is not distorted (%.3g x the input area, "
                           "stretch %.3g)",
                           distortion.area_ratio, distortion.max_stretch));
    }
    *distorted = distortion;
  }
  const double median = rotation.median_focal_px;
  for (size_t i = 0; i < rotation.cameras.size(); ++i) {
    const double f = rotation.cameras[i].focal_px;
    if (!(f > 0.0) || f > kAutoMaxFocalSpread * median || f * kAutoMaxFocalSpread < median) {
      return Format("inconsistent focal lengths: %.4g px (image %.0f) vs median %.4g px", f,
                    static_cast<double>(i), median);
    }
  }
  double max_perspective = 0.0;
  for (const PairMatches& p : pairs) {
    if (p.weak) continue;
    const Conditioner ca = MakeConditioner(sizes[p.image_a]);
    const Conditioner cb = MakeConditioner(sizes[p.image_b]);
    const Eigen::Matrix3d Hc = cb.T() * p.H_b_from_a * ca.TInverse();
    max_perspective =
        std::max(max_perspective, std::hypot(Hc(2, 0), Hc(2, 1)) / std::abs(Hc(2, 2)));
  }
  if (!(max_perspective >= kAutoMinPerspective)) {
    return Format(
        "every pairwise homography is affine (max perspective %.3g < %.3g): no "
        "evidence of a rotating camera (rotation RMS %.3g px, median focal %.4g px)",
        max_perspective, kAutoMinPerspective, rotation.rms_final_px, median);
  }
  return std::nullopt;
}

// Auto selection: the affine fit explains the matches as well as the planar one.
bool AffineFits(const ModelFit& affine, const ModelFit& planar) {
  return affine.status == Status::kOk && planar.status == Status::kOk &&
         affine.rms_final_px <= kAutoAffineRmsRatio * planar.rms_final_px + kAutoAffineSlackPx;
}

// `model` fitted with the accepted pairs, then adjusted again from that fit with the weak
// pairs that agree with it (median transfer error <= kWeakPairMaxMedianFraction of the median
// image diagonal) at weight kWeakPairWeight x min(confidence, 1). If that second adjustment
// fails, the first fit stands. `accept_rms_px`: for the rotation and affine models, the
// largest RMS auto could accept, above which the adjustment may stop early (HopelessFitStop;
// a fit stopped early gets no second adjustment).
ModelFit FitWithWeakPairs(MotionModel model,
                          const std::vector<ImageSize>& sizes,
                          const std::vector<PairMatches>& pairs,
                          const std::vector<double>& focal_priors_px,
                          const MatchGraph& graph,
                          const AlignmentOptions& options,
                          const AlignmentProgress& progress,
                          double accept_rms_px = 0.0) {
  std::vector<double> weights(pairs.size());
  for (size_t e = 0; e < pairs.size(); ++e) weights[e] = pairs[e].weak ? 0.0 : 1.0;
  const auto fit = [&](const ModelFit* start) {
    return model == MotionModel::kRotation
               ? FitRotation(sizes, pairs, focal_priors_px, graph, weights, start, options,
                             progress, accept_rms_px)
               : FitPlanar(model, sizes, pairs, graph, weights, start, options, progress,
                           accept_rms_px);
  };
  ModelFit first = fit(nullptr);
  if (first.status != Status::kOk || !first.bundle_adjusted || first.stopped_early ||
      progress.cancelled()) {
    return first;
  }
  const double max_median_px = kWeakPairMaxMedianFraction * MedianDiagonalPx(sizes);
  bool any = false;
  for (size_t e = 0; e < pairs.size(); ++e) {
    if (!pairs[e].weak || !(pairs[e].confidence > 0.0)) continue;
    if (PairResidualOf(model, first.cameras, pairs[e]).median_error_px <= max_median_px) {
      weights[e] = kWeakPairWeight * std::min(pairs[e].confidence, 1.0);
      any = true;
    }
  }
  if (!any) return first;
  ModelFit second = fit(&first);
  if (second.status != Status::kOk) {
    first.bundle_adjustments = second.bundle_adjustments;  // The failed pass ran all the same.
    return first;
  }
  return second;
}

// The parts of an AlignmentResult that come from one model's fit, with the residual of every
// pair under its cameras when it succeeded.
void FillFromFit(const ModelFit& fit,
                 MotionModel model,
                 const std::vector<PairMatches>& pairs,
                 AlignmentResult* result) {
  result->status = fit.status;
  result->message = fit.message;
  result->cameras = fit.cameras;
  result->rms_error_initial_px = fit.rms_initial_px;
  result->rms_error_final_px = fit.rms_final_px;
  result->iterations = fit.iterations;
  result->wave_correction_applied = fit.wave_correction_applied;
  if (model == MotionModel::kRotation) result->focal_sources = fit.focal_sources;
  if (!result->ok()) return;
  for (size_t e = 0; e < pairs.size(); ++e) {
    PairResidual r = PairResidualOf(model, result->cameras, pairs[e]);
    r.weight = e < fit.weights.size() ? fit.weights[e] : 0.0;
    r.constrained = r.weight > 0.0;
    if (result->worst_pair < 0 ||
        r.median_error_px > result->pair_residuals[result->worst_pair].median_error_px) {
      result->worst_pair = static_cast<int>(e);
    }
    result->pair_residuals.push_back(r);
  }
}

}  // namespace

bool AlignmentOptions::Validate(std::string* why) const {
  auto fail = [why](const char* reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (model != MotionModel::kPlanar && model != MotionModel::kRotation &&
      model != MotionModel::kAffine) {
    return fail("model must be kPlanar, kRotation or kAffine");
  }
  if (!(std::isfinite(loss_scale_px) && loss_scale_px >= 0.0)) {
    return fail("loss_scale_px must be finite and >= 0 (0 = plain least squares)");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (wave_correction != WaveCorrection::kNone && wave_correction != WaveCorrection::kHorizontal &&
      wave_correction != WaveCorrection::kVertical && wave_correction != WaveCorrection::kAuto) {
    return fail("wave_correction is not a WaveCorrection value");
  }
  return true;
}

std::string_view WaveCorrectionToString(WaveCorrection kind) {
  switch (kind) {
    case WaveCorrection::kNone:
      return "none";
    case WaveCorrection::kHorizontal:
      return "horizontal";
    case WaveCorrection::kVertical:
      return "vertical";
    case WaveCorrection::kAuto:
      return "auto";
  }
  return "unknown";
}

AlignmentResult AlignImages(const std::vector<ImageSize>& image_sizes,
                            const std::vector<PairMatches>& pairs,
                            const AlignmentOptions& options,
                            const AlignmentProgress& progress) {
  return AlignImages(image_sizes, pairs, std::vector<double>(), options, progress);
}

AlignmentResult AlignImages(const std::vector<ImageSize>& image_sizes,
                            const std::vector<PairMatches>& pairs,
                            const std::vector<double>& focal_priors_px,
                            const AlignmentOptions& options,
                            const AlignmentProgress& progress) {
  AlignmentResult result;
  const int n = static_cast<int>(image_sizes.size());
  CONVEXSTITCH_CHECK(focal_priors_px.empty() || focal_priors_px.size() == image_sizes.size(),
                     "focal_priors_px must be empty or have one entry per image (" +
                         std::to_string(focal_priors_px.size()) + " for " + std::to_string(n) +
                         " images)");
  for (const PairMatches& p : pairs) {
    CONVEXSTITCH_CHECK(p.image_a >= 0 && p.image_a < n && p.image_b >= 0 && p.image_b < n,
                       "pair image index out of range");
    CONVEXSTITCH_CHECK(p.image_a != p.image_b, "a pair must link two different images");
    CONVEXSTITCH_CHECK(p.inliers_a.size() == p.inliers_b.size(),
                       "inliers_a and inliers_b must have the same size");
  }
  std::string why;
  if (!options.Validate(&why)) {
    result.status = Status::kInvalidOptions;
    result.message = "invalid AlignmentOptions: " + why;
    return result;
  }
  result.status = Status::kInvalidInput;
  if (n < 2) {
    result.message = "alignment needs at least two images";
    return result;
  }
  if (std::all_of(pairs.begin(), pairs.end(), [](const PairMatches& p) { return p.weak; })) {
    result.message = "no image pairs (weak pairs do not count)";
    return result;
  }
  for (int i = 0; i < n; ++i) {
    if (image_sizes[i].width_px <= 0 || image_sizes[i].height_px <= 0) {
      result.message = "image " + std::to_string(i) + " has an empty size";
      return result;
    }
    if (!focal_priors_px.empty() &&
        !(std::isfinite(focal_priors_px[i]) && focal_priors_px[i] >= 0.0)) {
      result.message =
          "image " + std::to_string(i) + " has a negative or non-finite focal prior (0 = none)";
      return result;
    }
  }
  for (size_t e = 0; e < pairs.size(); ++e) {
    const PairMatches& p = pairs[e];
    const std::string name = "pair " + std::to_string(p.image_a) + "-" + std::to_string(p.image_b);
    if (static_cast<int>(p.inliers_a.size()) < kMinInliersPerPair) {
      result.message = name + " has fewer than 4 inlier matches";
      return result;
    }
    if (!p.H_b_from_a.allFinite() || std::abs(p.H_b_from_a.determinant()) <= 0.0 ||
        !std::isfinite(p.confidence)) {
      result.message = name + " has a non-finite or singular homography or confidence";
      return result;
    }
    for (size_t k = 0; k < p.inliers_a.size(); ++k) {
      if (!p.inliers_a[k].allFinite() || !p.inliers_b[k].allFinite()) {
        result.message = name + " has non-finite inlier coordinates";
        return result;
      }
    }
  }

  MatchGraph graph;
  if (std::optional<std::string> error = BuildMatchGraph(n, pairs, &graph)) {
    result.message = *error;
    return result;
  }
  result.reference_image = graph.reference;

  const auto run = [&](MotionModel model) { return options.auto_model || options.model == model; };
  ModelFit planar, rotation, affine;
  if (run(MotionModel::kPlanar)) {
    planar = FitWithWeakPairs(MotionModel::kPlanar, image_sizes, pairs, focal_priors_px, graph,
                              options, progress);
  }
  if (run(MotionModel::kRotation) && !progress.cancelled()) {
    // Auto with a planar fit: the largest rotation RMS RotationRejection could accept (the
    // RMS test's or, were the planar canvas distorted, the image-diagonal one); the rotation
    // fit may stop early far above it (HopelessFitStop).
    double accept_rms_px = 0.0;
    if (options.auto_model && planar.status == Status::kOk) {
      accept_rms_px = std::max(kAutoRmsRatio * planar.rms_final_px + kAutoRmsSlackPx,
                               kAutoAcceptableRmsFraction * MedianDiagonalPx(image_sizes));
    }
    rotation = FitWithWeakPairs(MotionModel::kRotation, image_sizes, pairs, focal_priors_px, graph,
                                options, progress, accept_rms_px);
  }
  if (run(MotionModel::kAffine) && !progress.cancelled()) {
    // Auto: affine is only chosen within AffineFits' bound of the planar RMS; a fit that
    // cannot get there (a rotating or tilted camera) may stop early.
    const double accept_rms_px =
        options.auto_model && planar.status == Status::kOk
            ? kAutoAffineRmsRatio * planar.rms_final_px + kAutoAffineSlackPx
            : 0.0;
    affine = FitWithWeakPairs(MotionModel::kAffine, image_sizes, pairs, focal_priors_px, graph,
                              options, progress, accept_rms_px);
  }
  if (progress.cancelled()) {
    result.status = Status::kCancelled;
    result.message = "cancelled by the progress callback during bundle adjustment";
    return result;
  }

  const ModelFit* chosen = nullptr;
  std::optional<PlanarDistortion> distorted;
  if (!options.auto_model) {
    result.model = options.model;
    result.model_reason = "requested";
    chosen = options.model == MotionModel::kPlanar   ? &planar
             : options.model == MotionModel::kAffine ? &affine
                                                     : &rotation;
  } else if (planar.status != Status::kOk) {
    // Rare (the planar model is the most flexible): fall back to the rotation model if it
    // worked at all.
    result.model = MotionModel::kRotation;
    result.model_reason = "auto: the planar model failed (" + planar.message + ")";
    chosen = &rotation;
  } else if (const std::optional<std::string> rejection =
                 RotationRejection(rotation, planar, image_sizes, pairs, &distorted);
             AffineFits(affine, planar) &&
             (rejection || !(rotation.rms_final_px <= affine.rms_final_px))) {
    // The affine restriction of the planar model fits as well, and the rotation model is
    // rejected or fits worse than it: a nadir or scan set (a camera translating over ground,
    // which the rotation model mimics with tiny rotations at a huge focal length).
    result.model = MotionModel::kAffine;
    result.model_reason =
        Format(
            "auto: affine, because it fits as well as planar (RMS %.3g px <= %.3g x planar "
            "RMS %.3g px + %.3g px) and ",
            affine.rms_final_px, kAutoAffineRmsRatio, planar.rms_final_px, kAutoAffineSlackPx) +
        (rejection ? *rejection
                   : Format("better than rotation (RMS %.3g px, median focal %.4g px)",
                            rotation.rms_final_px, rotation.median_focal_px));
    chosen = &affine;
  } else if (rejection) {
    result.model = MotionModel::kPlanar;
    result.model_reason =
        "auto: planar, because " + *rejection +
        (rotation.stopped_early ? " (the rotation model's bundle adjustment stopped early, at " +
                                      std::to_string(rotation.iterations) +
                                      " iterations: too far above the limit to reach it)"
                                : std::string()) +
        (affine.status == Status::kOk
             ? Format("; affine RMS %.3g px > %.3g x planar RMS + %.3g px", affine.rms_final_px,
                      kAutoAffineRmsRatio, kAutoAffineSlackPx)
             : "; the affine model failed (" + affine.message + ")");
    chosen = &planar;
  } else if (distorted) {
    result.model = MotionModel::kRotation;
    result.model_reason =
        (distorted->bounded
             ? Format("auto: rotation, because the planar model distorts strongly (canvas "
                      "%.3g x the input area, stretch %.3g)",
                      distorted->area_ratio, distorted->max_stretch)
             : std::string("auto: rotation, because the planar model sends an image beyond "
                           "the horizon")) +
        Format(" and the rotation RMS %.3g px is acceptable (<= %.3g px; planar RMS %.3g px, ",
               rotation.rms_final_px, kAutoAcceptableRmsFraction * MedianDiagonalPx(image_sizes),
               planar.rms_final_px) +
        Format("median focal %.4g px)", rotation.median_focal_px);
    chosen = &rotation;
  } else {
    result.model = MotionModel::kRotation;
    result.model_reason =
        Format("auto: rotation (RMS %.3g px vs planar %.3g px, median focal %.4g px)",
               rotation.rms_final_px, planar.rms_final_px, rotation.median_focal_px);
    chosen = &rotation;
  }
  FillFromFit(*chosen, result.model, pairs, &result);
  result.bundle_adjustments =
      planar.bundle_adjustments + rotation.bundle_adjustments + affine.bundle_adjustments;
  // The fallback model (pipeline's OtherModel: planar for rotation, rotation for planar and
  // affine), as a request for it would return it (the fits do not depend on each other; an
  // early-stopped rotation fit is not what a request would give).
  const ModelFit& other = chosen == &rotation ? planar : rotation;
  if (options.auto_model && other.status == Status::kOk && !other.stopped_early) {
    auto alternative = std::make_shared<AlignmentResult>();
    alternative->reference_image = result.reference_image;
    alternative->model = chosen == &rotation ? MotionModel::kPlanar : MotionModel::kRotation;
    alternative->model_reason = "requested";
    FillFromFit(other, alternative->model, pairs, alternative.get());
    alternative->bundle_adjustments = other.bundle_adjustments;
    result.other_model = std::move(alternative);
  }
  return result;
}

std::string_view FocalSourceToString(FocalSource source) {
  switch (source) {
    case FocalSource::kNone:
      return "none";
    case FocalSource::kHomography:
      return "homography";
    case FocalSource::kDefault:
      return "default";
    case FocalSource::kExif:
      return "exif";
  }
  return "unknown";
}

bool FocalSourceFromString(std::string_view name, FocalSource* source) {
  return internal::EnumFromName(
      name,
      {FocalSource::kNone, FocalSource::kHomography, FocalSource::kDefault, FocalSource::kExif},
      &FocalSourceToString, source);
}

bool WaveCorrectionFromString(std::string_view name, WaveCorrection* kind) {
  return internal::EnumFromName(name,
                                {WaveCorrection::kNone, WaveCorrection::kHorizontal,
                                 WaveCorrection::kVertical, WaveCorrection::kAuto},
                                &WaveCorrectionToString, kind);
}

}  // namespace convexstitch
