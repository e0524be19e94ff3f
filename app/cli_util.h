// Helpers shared by the convexstitch subcommands: exit codes, argument parsing, JSON output.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/estimation/estimate_homography.h"

namespace convexstitch::cli {

// Process exit codes (docs/cli.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailed = 1,        // The computation ran on valid input and failed (e.g. degenerate).
  kExitUsage = 2,         // Bad command line.
  kExitIo = 3,            // A file could not be read or written.
  kExitInvalidInput = 4,  // The input data are malformed (bad line, NaN, too few points).
};

// Thrown by argument parsing; main() prints the message with the usage hint, exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sets the linear solver of every estimator in `options` from a --solver name: "dlt",
// "convexdlt-bbox", "convexdlt-minrect" or "convexdlt-minquad". Throws UsageError otherwise.
void ApplySolverName(const std::string& name, HomographyEstimationOptions* options);
// The --solver names, from the library's LinearSolver and EllipseFitMethod names: "dlt",
// "convexdlt-bbox", ...
std::vector<std::string> SolverNames();
// The --solver name of the solver that `options` uses.
std::string SolverName(const HomographyEstimationOptions& options);

// Exit code for a library status (kIoError -> 3, input problems -> 4, others -> 1).
int ExitCodeForStatus(Status status);

// Writes `json` followed by a newline to stdout.
void PrintJson(const nlohmann::ordered_json& json);

// A 3 x 3 matrix as three rows of three numbers.
nlohmann::ordered_json MatrixJson(const Eigen::Matrix3d& M);

}  // namespace convexstitch::cli
