// Solver timings (Google Benchmark): the linear solvers of convexstitch against OpenCV on the
// same points in the same run. Scenes: MakeRandomScene with 1 px noise, no outliers.
//
// Notes on what is compared:
//  * cv::findHomography(src, dst, 0) is not a bare DLT: OpenCV 4.x runs its normalized DLT
//    kernel and then 10 Levenberg-Marquardt iterations on all points (h33 = 1), in float32.
//    Its closest counterpart here is DLT+LM (SolveHomographyDlt then RefineHomography).
//  * Point conversion to OpenCV types happens outside the timed loop.
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "convexstitch/core/rng.h"
#include "convexstitch/estimation/refine.h"
#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "support/synthetic_scene.h"

namespace convexstitch {
namespace {

constexpr std::uint64_t kSeed = 20230618;
constexpr double kNoisePx = 1.0;

const test::Scene& SceneFor(int n) {
  // One scene per size, built once (MakeRandomScene is much slower than the solvers).
  static std::vector<std::pair<int, test::Scene>> cache;
  for (const auto& [size, scene] : cache) {
    if (size == n) return scene;
  }
  test::RandomSceneOptions options;
  options.num_points = n;
  options.noise_px = kNoisePx;
  cache.emplace_back(
      n, test::MakeRandomScene(options, DeriveSeed(kSeed, static_cast<std::uint64_t>(n))));
  return cache.back().second;
}

void BM_Dlt(benchmark::State& state) {
  const test::Scene& scene = SceneFor(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    HomographySolverResult r = SolveHomographyDlt(scene.src, scene.dst);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

template <EllipseFitMethod kFit>
void BM_ConvexDlt(benchmark::State& state) {
  const test::Scene& scene = SceneFor(static_cast<int>(state.range(0)));
  ConvexDltOptions options;
  options.fit = kFit;
  for (auto _ : state) {
    HomographySolverResult r = SolveHomographyConvexDlt(scene.src, scene.dst, {}, options);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_DltPlusLm(benchmark::State& state) {
  const test::Scene& scene = SceneFor(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const HomographySolverResult dlt = SolveHomographyDlt(scene.src, scene.dst);
    RefineResult r = RefineHomography(scene.src, scene.dst, {}, dlt.H_dst_from_src);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

std::vector<cv::Point2d> ToCv(const Points2& points) {
  std::vector<cv::Point2d> out;
  out.reserve(points.size());
  for (const Point2& p : points) out.emplace_back(p.x(), p.y());
  return out;
}

void BM_OpenCvFindHomography(benchmark::State& state) {
  const test::Scene& scene = SceneFor(static_cast<int>(state.range(0)));
  // Nx1 CV_64FC2 matrices over the converted points (doubles, like the convexstitch input).
  const std::vector<cv::Point2d> src = ToCv(scene.src), dst = ToCv(scene.dst);
  const cv::Mat src_mat(src), dst_mat(dst);
  for (auto _ : state) {
    cv::Mat H = cv::findHomography(src_mat, dst_mat, 0);
    benchmark::DoNotOptimize(H.data);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_Minimal4Point(benchmark::State& state) {
  const test::Scene& scene = SceneFor(8);
  const Points2 src(scene.src.begin(), scene.src.begin() + 4);
  const Points2 dst(scene.dst.begin(), scene.dst.begin() + 4);
  for (auto _ : state) {
    HomographySolverResult r = SolveHomography4Point(src, dst);
    benchmark::DoNotOptimize(r);
  }
}

void BM_OpenCvGetPerspectiveTransform(benchmark::State& state) {
  const test::Scene& scene = SceneFor(8);
  cv::Point2f src[4], dst[4];
  for (int i = 0; i < 4; ++i) {
    src[i] =
        cv::Point2f(static_cast<float>(scene.src[i].x()), static_cast<float>(scene.src[i].y()));
    dst[i] =
        cv::Point2f(static_cast<float>(scene.dst[i].x()), static_cast<float>(scene.dst[i].y()));
  }
  for (auto _ : state) {
    cv::Mat H = cv::getPerspectiveTransform(src, dst);
    benchmark::DoNotOptimize(H.data);
  }
}

void Sizes(benchmark::internal::Benchmark* b) {
  for (int n : {8, 100, 1000, 10000}) b->Arg(n);
  b->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_Dlt)->Apply(Sizes);
BENCHMARK(BM_ConvexDlt<EllipseFitMethod::kBoundingBox>)->Name("BM_ConvexDlt_bbox")->Apply(Sizes);
BENCHMARK(BM_ConvexDlt<EllipseFitMethod::kMinRect>)->Name("BM_ConvexDlt_minrect")->Apply(Sizes);
BENCHMARK(BM_ConvexDlt<EllipseFitMethod::kMinQuad>)->Name("BM_ConvexDlt_minquad")->Apply(Sizes);
BENCHMARK(BM_DltPlusLm)->Apply(Sizes);
BENCHMARK(BM_OpenCvFindHomography)->Apply(Sizes);
BENCHMARK(BM_Minimal4Point)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvGetPerspectiveTransform)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace convexstitch

BENCHMARK_MAIN();
