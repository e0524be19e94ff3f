// One stitch run as `stitch` and each folder of `batch` do it: checks, inputs, the library's
// Stitch into streaming file sinks, messages, the report.
#pragma once

#include <ostream>
#include <string>

#include "stitch_options.h"

namespace convexstitch::cli {

// Runs one stitch job; returns the exit code. `log` receives progress and messages (the notes
// on skipped folder files go to stderr); *summary gets a one-line outcome for batch's table.
int StitchJob(const StitchCliOptions& options, std::ostream& log, std::string* summary);

}  // namespace convexstitch::cli
