// Status codes shared by every convexstitch module.
//
// Expected, data-dependent failures (too few points, degenerate geometry, an unreadable file)
// are reported through a Status plus a human-readable message inside a result struct. Violated
// preconditions (programmer errors: mismatched sizes, invalid options passed to an internal
// call) throw std::invalid_argument. The library never aborts and never prints.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace convexstitch {

enum class Status {
  kOk = 0,
  kInvalidOptions,           // Options::Validate() failed.
  kInvalidInput,             // NaN/Inf coordinates, malformed data.
  kTooFewPoints,             // Fewer points than the method needs.
  kDegenerateConfiguration,  // Collinear / coincident points, singular systems.
  kNoPositiveEigenvalue,     // ConvexDLT: no eigenvector satisfies h^T S h > 0.
  kNoConsensus,              // Robust estimation found no acceptable model.
  kImplausibleWarp,          // The guard rejected the model (non-convex, flipped, cheirality).
  kIoError,                  // File could not be read or written.
  kNotConverged,             // An iterative method did not converge.
  kCancelled,                // The caller's progress callback asked to stop (core/progress.h).
  kOverBudget,               // A result exceeds its size budget (a canvas over max_megapixels).
};

// Stable lower_snake_case name, used in JSON output ("ok", "too_few_points", ...).
std::string_view StatusToString(Status status);
// Parses the names above; returns false (and leaves *status unchanged) for anything else.
bool StatusFromString(std::string_view name, Status* status);

// Thrown for programmer errors (violated preconditions). Derives from std::invalid_argument.
class PreconditionError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace convexstitch

// Precondition check: throws convexstitch::PreconditionError with file/line and the message.
#define CONVEXSTITCH_CHECK(condition, message)                                                  \
  do {                                                                                          \
    if (!(condition)) {                                                                         \
      throw ::convexstitch::PreconditionError(std::string(__FILE__) + ":" +                     \
                                              std::to_string(__LINE__) +                        \
                                              ": check '" #condition "' failed: " + (message)); \
    }                                                                                           \
  } while (false)
