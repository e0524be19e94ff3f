#include "convexstitch/core/status.h"

#include "internal/enum_names.h"

namespace convexstitch {

std::string_view StatusToString(Status status) {
  switch (status) {
    case Status::kOk:
      return "ok";
    case Status::kInvalidOptions:
      return "invalid_options";
    case Status::kInvalidInput:
      return "invalid_input";
    case Status::kTooFewPoints:
      return "too_few_points";
    case Status::kDegenerateConfiguration:
      return "degenerate_configuration";
    case Status::kNoPositiveEigenvalue:
      return "no_positive_eigenvalue";
    case Status::kNoConsensus:
      return "no_consensus";
    case Status::kImplausibleWarp:
      return "implausible_warp";
    case Status::kIoError:
      return "io_error";
    case Status::kNotConverged:
      return "not_converged";
    case Status::kCancelled:
      return "cancelled";
    case Status::kOverBudget:
      return "over_budget";
  }
  return "unknown";
}

bool StatusFromString(std::string_view name, Status* status) {
  return internal::EnumFromName(
      name,
      {Status::kOk, Status::kInvalidOptions, Status::kInvalidInput, Status::kTooFewPoints,
       Status::kDegenerateConfiguration, Status::kNoPositiveEigenvalue, Status::kNoConsensus,
       Status::kImplausibleWarp, Status::kIoError, Status::kNotConverged, Status::kCancelled,
       Status::kOverBudget},
      &StatusToString, status);
}

}  // namespace convexstitch
