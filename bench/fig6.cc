// Reproduction of Fig. 6 of Nakano, "Algebraic Constraint for Preserving Convexity of Planar
// Homography", CVPR 2023 (Sec. 6.1): DLT, ConvexDLT (+bbox / +minrect / +minquad) and DLT
// followed by Levenberg-Marquardt (the paper's NL, Eq. 4) on the Fig. 5 scene: n true inliers
// with 2 px noise plus the two twisted diagonal corners, for phi in {30, 80} deg.
//
// Per (phi, n, method) it reports the mean (and median) NSPT (Sec. 6), the rate of outputs
// that do not map a convex region to a convex region (over the minimum-area rectangle of the
// source points, i.e. the region ConvexDLT+minrect protects, and over the image-1 frame), and
// the mean thread CPU time per solve. Failed solves count as NSPT = 1 and as non-convex.
//
// Usage: bench_fig6 [--trials T] [--csv PATH] [--quick] [--seed S]
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <time.h>  // clock_gettime(CLOCK_THREAD_CPUTIME_ID)

#include "convexstitch/core/rng.h"
#include "convexstitch/estimation/metrics.h"
#include "convexstitch/estimation/refine.h"
#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "support/synthetic_scene.h"

namespace convexstitch {
namespace {

constexpr double kNoiseSigmaPx = 2.0;  // Sec. 6.1.
constexpr int kImageSizePx = 1000;     // Both images, Sec. 6.1.

// CPU time of this thread, in microseconds. Thread CPU time rather than wall time, so that
// preemption on a shared machine does not count as solver time (it still includes cache and
// frequency effects of other load).
double ThreadCpuMicros() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

struct Flags {
  int trials = 1000;  // Sec. 6.1: 1000 independent trials per n.
  std::string csv_path;
  bool quick = false;
  std::uint64_t seed = 20230618;  // Arbitrary, fixed: every run prints the same tables.
};

[[noreturn]] void Usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--trials T] [--csv PATH] [--quick] [--seed S]\n", argv0);
  std::exit(2);
}

Flags ParseFlags(int argc, char** argv) {
  Flags flags;
  bool trials_set = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(argv[0]);
      return argv[++i];
    };
    if (arg == "--trials") {
      flags.trials = std::atoi(value().c_str());
      trials_set = true;
      if (flags.trials < 1) Usage(argv[0]);
    } else if (arg == "--csv") {
      flags.csv_path = value();
    } else if (arg == "--quick") {
      flags.quick = true;
    } else if (arg == "--seed") {
      flags.seed = std::strtoull(value().c_str(), nullptr, 10);
    } else {
      Usage(argv[0]);
    }
  }
  if (flags.quick && !trials_set) flags.trials = 20;
  return flags;
}

struct Solve {
  bool ok = false;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
};

struct Method {
  std::string name;
  std::function<Solve(const test::Scene&)> run;
};

Solve FromSolver(const HomographySolverResult& r) { return {r.ok(), r.H_dst_from_src}; }

std::vector<Method> Methods() {
  const auto convex = [](EllipseFitMethod fit) {
    return [fit](const test::Scene& s) {
      ConvexDltOptions options;
      options.fit = fit;
      return FromSolver(SolveHomographyConvexDlt(s.src, s.dst, {}, options));
    };
  };
  return {
      {"DLT", [](const test::Scene& s) { return FromSolver(SolveHomographyDlt(s.src, s.dst)); }},
      {"ConvexDLT+bbox", convex(EllipseFitMethod::kBoundingBox)},
      {"ConvexDLT+minrect", convex(EllipseFitMethod::kMinRect)},
      {"ConvexDLT+minquad", convex(EllipseFitMethod::kMinQuad)},
      // The paper's NL: DLT as the initial guess, then LM on the one-sided transfer error
      // (Eq. 4), plain least squares on all points. The time includes the DLT.
      {"DLT+LM",
       [](const test::Scene& s) {
         const HomographySolverResult dlt = SolveHomographyDlt(s.src, s.dst);
         if (!dlt.ok()) return Solve{};
         const RefineResult lm = RefineHomography(s.src, s.dst, {}, dlt.H_dst_from_src);
         return lm.ok() ? Solve{true, lm.H_dst_from_src} : Solve{true, dlt.H_dst_from_src};
       }},
  };
}

struct Accumulator {
  std::vector<double> nspt;
  int failures = 0;
  int nonconvex_minrect = 0;
  int nonconvex_frame = 0;
  double total_time_us = 0.0;
};

struct Row {
  double phi_deg = 0.0;
  int n = 0;
  std::string method;
  int trials = 0;
  int failures = 0;
  double nspt_mean = 0.0;
  double nspt_median = 0.0;
  double nonconvex_minrect_rate = 0.0;
  double nonconvex_frame_rate = 0.0;
  double time_us_mean = 0.0;
};

Row Summarize(double phi, int n, const std::string& method, Accumulator acc) {
  Row row;
  row.phi_deg = phi;
  row.n = n;
  row.method = method;
  row.trials = static_cast<int>(acc.nspt.size());
  row.failures = acc.failures;
  double sum = 0.0;
  for (double v : acc.nspt) sum += v;
  row.nspt_mean = sum / row.trials;
  std::sort(acc.nspt.begin(), acc.nspt.end());
  const size_t mid = acc.nspt.size() / 2;
  row.nspt_median =
      acc.nspt.size() % 2 == 1 ? acc.nspt[mid] : 0.5 * (acc.nspt[mid - 1] + acc.nspt[mid]);
  row.nonconvex_minrect_rate = static_cast<double>(acc.nonconvex_minrect) / row.trials;
  row.nonconvex_frame_rate = static_cast<double>(acc.nonconvex_frame) / row.trials;
  row.time_us_mean = acc.total_time_us / row.trials;
  return row;
}

double InlierRatio(int n) { return static_cast<double>(n) / (n + 2); }

void PrintTable(const std::vector<Row>& rows,
                double phi,
                const std::vector<Method>& methods,
                const std::vector<int>& sizes,
                const char* title,
                const std::function<std::string(const Row&)>& cell) {
  std::printf("\n#### phi = %.0f deg: %s\n\n| n | inlier ratio |", phi, title);
  for (const Method& m : methods) std::printf(" %s |", m.name.c_str());
  std::printf("\n|---:|---:|");
  for (size_t k = 0; k < methods.size(); ++k) std::printf("---:|");
  std::printf("\n");
  for (int n : sizes) {
    std::printf("| %d | %.1f%% |", n, 100.0 * InlierRatio(n));
    for (const Method& m : methods) {
      for (const Row& r : rows) {
        if (r.phi_deg == phi && r.n == n && r.method == m.name) {
          std::printf(" %s |", cell(r).c_str());
        }
      }
    }
    std::printf("\n");
  }
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

int Main(int argc, char** argv) {
  const Flags flags = ParseFlags(argc, argv);
  const std::vector<double> phis = {30.0, 80.0};
  const std::vector<int> sizes =
      flags.quick ? std::vector<int>{8, 20, 100, 998}
                  : std::vector<int>{8, 10, 14, 20, 30, 50, 70, 100, 200, 300, 500, 700, 998};
  const std::vector<Method> methods = Methods();
  const ImageSize image{kImageSizePx, kImageSizePx};
  const std::array<Point2, 4> frame = ImageCorners(kImageSizePx, kImageSizePx);
  std::printf("bench_fig6: Fig. 5 scene, sigma = %.1f px, %d trials per (phi, n) (%s), seed %llu\n",
              kNoiseSigmaPx, flags.trials, flags.quick ? "--quick" : "full",
              static_cast<unsigned long long>(flags.seed));

  std::vector<Row> rows;
  for (size_t p = 0; p < phis.size(); ++p) {
    for (int n : sizes) {
      std::vector<Accumulator> acc(methods.size());
      Accumulator truth;  // Convexity of the ground truth itself, for reference.
      for (int t = 0; t < flags.trials; ++t) {
        const std::uint64_t seed = DeriveSeed(flags.seed, p * 100000 + n, t);
        const test::Scene scene = test::MakeFig5Scene(phis[p], n, kNoiseSigmaPx, seed);
        const EnclosingQuadResult rect = MinAreaRectangle(scene.src);
        const auto record = [&](Accumulator& a, const Solve& s, double time_us) {
          a.total_time_us += time_us;
          if (!s.ok) {
            ++a.failures;
            a.nspt.push_back(1.0);
            ++a.nonconvex_minrect;
            ++a.nonconvex_frame;
            return;
          }
          a.nspt.push_back(Nspt(scene.H_dst_from_src, s.H, image, image));
          if (!rect.ok() || !MapsConvexPolygonToConvex(s.H, rect.quad)) ++a.nonconvex_minrect;
          if (!MapsConvexPolygonToConvex(s.H, frame)) ++a.nonconvex_frame;
        };
        for (size_t m = 0; m < methods.size(); ++m) {
          const double start_us = ThreadCpuMicros();
          const Solve s = methods[m].run(scene);
          record(acc[m], s, ThreadCpuMicros() - start_us);
        }
        record(truth, Solve{true, scene.H_dst_from_src}, 0.0);
      }
      for (size_t m = 0; m < methods.size(); ++m) {
        rows.push_back(Summarize(phis[p], n, methods[m].name, acc[m]));
      }
      rows.push_back(Summarize(phis[p], n, "GroundTruth", truth));
      std::fprintf(stderr, "phi %.0f n %d done\n", phis[p], n);
    }
  }

  if (!flags.csv_path.empty()) {
    std::ofstream csv(flags.csv_path);
    if (!csv) {
      std::fprintf(stderr, "cannot write %s\n", flags.csv_path.c_str());
      return 1;
    }
    csv << "phi_deg,n,inlier_ratio,method,trials,failures,nspt_mean,nspt_median,"
           "nonconvex_minrect_rate,nonconvex_frame_rate,time_us_mean\n";
    char line[512];
    for (const Row& r : rows) {
      std::snprintf(line, sizeof(line), "%.0f,%d,%.6f,%s,%d,%d,%.9g,%.9g,%.6f,%.6f,%.4f\n",
                    r.phi_deg, r.n, InlierRatio(r.n), r.method.c_str(), r.trials, r.failures,
                    r.nspt_mean, r.nspt_median, r.nonconvex_minrect_rate, r.nonconvex_frame_rate,
                    r.time_us_mean);
      csv << line;
    }
    std::printf("CSV written to %s\n", flags.csv_path.c_str());
  }

  for (double phi : phis) {
    PrintTable(rows, phi, methods, sizes, "mean NSPT (median in parentheses)", [](const Row& r) {
      return Format("%.2e", r.nspt_mean) + " (" + Format("%.1e", r.nspt_median) + ")";
    });
    std::vector<Method> with_truth = methods;
    with_truth.push_back({"GroundTruth", nullptr});
    PrintTable(rows, phi, with_truth, sizes,
               "non-convex rate, min-area rectangle of the source points / image-1 frame",
               [](const Row& r) {
                 return Format("%.1f%%", 100.0 * r.nonconvex_minrect_rate) + " / " +
                        Format("%.1f%%", 100.0 * r.nonconvex_frame_rate);
               });
    PrintTable(rows, phi, methods, sizes, "mean thread CPU time per solve [us]",
               [](const Row& r) { return Format("%.1f", r.time_us_mean); });
  }
  int total_failures = 0;
  for (const Row& r : rows) total_failures += r.failures;
  std::printf("\nTrials used: %d per (phi, n); solver failures (counted as NSPT = 1): %d\n",
              flags.trials, total_failures);
  return 0;
}

}  // namespace
}  // namespace convexstitch

int main(int argc, char** argv) { return convexstitch::Main(argc, argv); }
