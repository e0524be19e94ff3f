#include "cli_util.h"

#include <iostream>

namespace convexstitch::cli {

void ApplySolverName(const std::string& name, HomographyEstimationOptions* options) {
  constexpr std::string_view kConvexPrefix = "convexdlt-";
  if (name == "dlt") {
    options->gnc.solver = LinearSolver::kDlt;
    options->lo_ransac.lo_solver = LinearSolver::kDlt;
    return;
  }
  EllipseFitMethod fit;
  if (name.rfind(kConvexPrefix, 0) != 0 ||
      !EllipseFitMethodFromString(std::string_view(name).substr(kConvexPrefix.size()), &fit)) {
    throw UsageError("unknown --solver '" + name + "'");
  }
  options->gnc.solver = LinearSolver::kConvexDlt;
  options->lo_ransac.lo_solver = LinearSolver::kConvexDlt;
  options->gnc.convex_dlt.fit = fit;
  options->lo_ransac.convex_dlt.fit = fit;
}

std::vector<std::string> SolverNames() {
  std::vector<std::string> names;
  for (int i = 0; LinearSolverToString(static_cast<LinearSolver>(i)) != "unknown"; ++i) {
    const auto solver = static_cast<LinearSolver>(i);
    const std::string name(LinearSolverToString(solver));
    if (solver != LinearSolver::kConvexDlt) {
      names.push_back(name);
      continue;
    }
    for (int f = 0; EllipseFitMethodToString(static_cast<EllipseFitMethod>(f)) != "unknown"; ++f) {
      names.push_back(name + "-" +
                      std::string(EllipseFitMethodToString(static_cast<EllipseFitMethod>(f))));
    }
  }
  return names;
}

std::string SolverName(const HomographyEstimationOptions& options) {
  std::string name(LinearSolverToString(options.gnc.solver));
  if (options.gnc.solver == LinearSolver::kConvexDlt) {
    // Appended piecewise: GCC 12 gives a false -Wrestrict for "literal" + std::string&& (PR
    // 105329).
    name += '-';
    name += EllipseFitMethodToString(options.gnc.convex_dlt.fit);
  }
  return name;
}

int ExitCodeForStatus(Status status) {
  switch (status) {
    case Status::kOk:
      return kExitOk;
    case Status::kIoError:
      return kExitIo;
    case Status::kInvalidInput:
    case Status::kTooFewPoints:
      return kExitInvalidInput;
    default:
      return kExitFailed;
  }
}

void PrintJson(const nlohmann::ordered_json& json) {
  // Replace invalid UTF-8 (e.g. in file names) instead of throwing.
  std::cout << json.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << '\n';
  std::cout.flush();
}

nlohmann::ordered_json MatrixJson(const Eigen::Matrix3d& M) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2)});
  return rows;
}

}  // namespace convexstitch::cli
