#include "homography_command.h"

#include <chrono>
#include <iostream>

#include "cli_util.h"
#include "convexstitch/estimation/metrics.h"
#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "correspondences.h"

namespace convexstitch::cli {

const char* const kHomographyUsage = R"(usage: convexstitch homography [options] INPUT

Estimates the planar homography H with x2 ~ H x1 from point correspondences and prints one
JSON object on stdout.

INPUT      a text file with one correspondence per line, "x1 y1 x2 y2" (pixels), separated by
           spaces, tabs or commas; '#' starts a comment; blank lines are ignored; '-' reads stdin.

options:
  --solver NAME     dlt | convexdlt-bbox | convexdlt-minrect | convexdlt-minquad
                    (default convexdlt-minrect: ConvexDLT of Nakano, CVPR 2023, with the ellipse
                    inscribed in the minimum-area rotated rectangle of the image-1 points)
  --robust NAME     none (default): fit all correspondences
  --image-size WxH  size of image 1 in pixels; "convex" is then checked over the image-1 frame
                    instead of over the convex hull of the image-1 points
  -h, --help        print this help

output (one line of JSON):
  status        "ok" or the failure ("invalid_input", "too_few_points",
                "degenerate_configuration", "no_positive_eigenvalue", "io_error", "usage")
  message       what failed and why (or "ok")
  H             3x3 row-major, unit Frobenius norm, H[2][2] >= 0
  solver, robust, num_points
  convex        true if H maps the region (frame or hull) to a convex polygon with the same
                orientation and positive depth (Eq. 7)
  constraint_enforced, constraint_value   ConvexDLT: whether h^T S h > 0 (Eq. 18) was imposed
                (not for 4 points, Sec. 5.2) and its value for the unit-norm normalized h
  rms_transfer_error_px   RMS of |x2 - pi(H x1)| over the correspondences
  time_ms       solver wall time

exit codes: 0 ok, 1 estimation failed, 2 usage error, 3 I/O error, 4 invalid input data.
)";

namespace {

struct HomographyCommandOptions {
  std::string solver = "convexdlt-minrect";
  std::string robust = "none";
  std::string input;
  int image_width_px = 0;
  int image_height_px = 0;
};

void ParseImageSize(const std::string& text, int* width, int* height) {
  const size_t x = text.find_first_of("xX");
  try {
    if (x == std::string::npos) throw std::invalid_argument("no x");
    size_t end_w = 0, end_h = 0;
    const std::string w = text.substr(0, x), h = text.substr(x + 1);
    *width = std::stoi(w, &end_w);
    *height = std::stoi(h, &end_h);
    if (end_w != w.size() || end_h != h.size() || *width <= 0 || *height <= 0) {
      throw std::invalid_argument("bad size");
    }
  } catch (const std::exception&) {
    throw UsageError("--image-size needs WxH with positive integers, got '" + text + "'");
  }
}

HomographyCommandOptions ParseArgs(const std::vector<std::string>& argv) {
  HomographyCommandOptions options;
  Args args(argv);
  while (!args.Done()) {
    const std::string token = args.Next();
    if (token == "--solver") {
      options.solver = args.Value(token);
    } else if (token == "--robust") {
      options.robust = args.Value(token);
    } else if (token == "--image-size") {
      ParseImageSize(args.Value(token), &options.image_width_px, &options.image_height_px);
    } else if (args.IsFlag(token)) {
      throw UsageError("unknown option " + token);
    } else if (options.input.empty()) {
      options.input = token;
    } else {
      throw UsageError("more than one INPUT given ('" + options.input + "', '" + token + "')");
    }
  }
  if (options.input.empty()) throw UsageError("missing INPUT (a file, or - for stdin)");
  if (options.solver != "dlt" && options.solver.rfind("convexdlt-", 0) != 0) {
    throw UsageError("unknown --solver '" + options.solver + "'");
  }
  if (options.solver != "dlt") {
    EllipseFitMethod fit;
    if (!EllipseFitMethodFromString(options.solver.substr(10), &fit)) {
      throw UsageError("unknown --solver '" + options.solver + "'");
    }
  }
  if (options.robust != "none") throw UsageError("unknown --robust '" + options.robust + "'");
  return options;
}

nlohmann::ordered_json MatrixJson(const Eigen::Matrix3d& H) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({H(r, 0), H(r, 1), H(r, 2)});
  return rows;
}

}  // namespace

int RunHomographyCommand(const std::vector<std::string>& argv) {
  for (const std::string& a : argv) {
    if (a == "-h" || a == "--help") {
      std::cout << kHomographyUsage;
      return kExitOk;
    }
  }
  const HomographyCommandOptions options = ParseArgs(argv);
  nlohmann::ordered_json out;
  out["status"] = "ok";
  out["message"] = "ok";
  out["solver"] = options.solver;
  out["robust"] = options.robust;

  const ReadCorrespondencesResult read = ReadCorrespondences(options.input);
  if (!read.ok()) {
    out["status"] = StatusToString(read.status);
    out["message"] = read.message;
    PrintJson(out);
    return ExitCodeForStatus(read.status);
  }
  const Correspondences& data = read.correspondences;
  out["num_points"] = data.src.size();

  const auto start = std::chrono::steady_clock::now();
  HomographySolverResult result;
  if (options.solver == "dlt") {
    result = SolveHomographyDlt(data.src, data.dst);
  } else {
    ConvexDltOptions convex;
    EllipseFitMethodFromString(options.solver.substr(10), &convex.fit);
    result = SolveHomographyConvexDlt(data.src, data.dst, {}, convex);
  }
  const double time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  if (!result.ok()) {
    out["status"] = StatusToString(result.status);
    out["message"] = result.message;
    PrintJson(out);
    return ExitCodeForStatus(result.status);
  }
  const Eigen::Matrix3d& H = result.H_dst_from_src;
  out["H"] = MatrixJson(H);
  Points2 region;
  if (options.image_width_px > 0) {
    const auto corners = ImageCorners(options.image_width_px, options.image_height_px);
    region.assign(corners.begin(), corners.end());
    out["convex_region"] = "image_frame";
  } else {
    region = ConvexHull(data.src);
    out["convex_region"] = "points_hull";
  }
  out["convex"] = MapsConvexPolygonToConvex(H, region);
  out["constraint_enforced"] = result.constraint_enforced;
  if (result.constraint_enforced) out["constraint_value"] = result.constraint_value;
  double sum_sq = 0.0;
  for (double e : ForwardTransferErrors(H, data.src, data.dst)) sum_sq += e * e;
  out["rms_transfer_error_px"] = std::sqrt(sum_sq / static_cast<double>(data.src.size()));
  out["time_ms"] = time_ms;
  PrintJson(out);
  return kExitOk;
}

}  // namespace convexstitch::cli
