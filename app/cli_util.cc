#include "cli_util.h"

#include <charconv>
#include <cmath>
#include <iostream>

namespace convexstitch::cli {

std::string Args::Next() {
  inline_value_.reset();
  std::string token = args_.at(index_++);
  if (IsFlag(token)) {
    const size_t eq = token.find('=');
    if (eq != std::string::npos) {
      inline_value_ = token.substr(eq + 1);
      token.resize(eq);
    }
  }
  return token;
}

std::string Args::Value(const std::string& flag) {
  if (inline_value_) {
    std::string v = *inline_value_;
    inline_value_.reset();
    return v;
  }
  if (Done()) throw UsageError("option " + flag + " needs a value");
  return args_[index_++];
}

double Args::DoubleValue(const std::string& flag) {
  const std::string text = Value(flag);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) {
    throw UsageError("option " + flag + " needs a finite number, got '" + text + "'");
  }
  return value;
}

long long Args::IntValue(const std::string& flag) {
  const std::string text = Value(flag);
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw UsageError("option " + flag + " needs an integer, got '" + text + "'");
  }
  return value;
}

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

}  // namespace convexstitch::cli
