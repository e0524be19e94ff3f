// Helpers shared by the convexstitch subcommands: exit codes, argument parsing, JSON output.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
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

// A minimal argument cursor: flags with values (--name VALUE or --name=VALUE) and positionals.
class Args {
 public:
  explicit Args(std::vector<std::string> args) : args_(std::move(args)) {}
  bool Done() const { return index_ >= args_.size(); }
  // The next token; flags are returned with their "--name" part only.
  std::string Next();
  bool IsFlag(const std::string& token) const {
    return token.size() > 1 && token[0] == '-' && token != "-";
  }
  // The value of the flag just returned by Next().
  std::string Value(const std::string& flag);
  double DoubleValue(const std::string& flag);
  long long IntValue(const std::string& flag);

 private:
  std::vector<std::string> args_;
  size_t index_ = 0;
  std::optional<std::string> inline_value_;
};

// Sets the linear solver of every estimator in `options` from a --solver name: "dlt",
// "convexdlt-bbox", "convexdlt-minrect" or "convexdlt-minquad". Throws UsageError otherwise.
void ApplySolverName(const std::string& name, HomographyEstimationOptions* options);

// Exit code for a library status (kIoError -> 3, input problems -> 4, others -> 1).
int ExitCodeForStatus(Status status);

// Writes `json` followed by a newline to stdout.
void PrintJson(const nlohmann::ordered_json& json);

}  // namespace convexstitch::cli
