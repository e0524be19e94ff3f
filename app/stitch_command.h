#pragma once

#include <string>
#include <vector>

namespace convexstitch::cli {

// `convexstitch stitch INPUT... -o OUTPUT [options]`; returns the exit code.
int RunStitchCommand(const std::vector<std::string>& args);
// `convexstitch batch ROOT -o OUTDIR [--jobs N] [stitch options]`.
int RunBatchCommand(const std::vector<std::string>& args);
// `convexstitch compare A B [--fail T] [--failpercent P] [--hardfail H] [--diff OUT]`.
int RunCompareCommand(const std::vector<std::string>& args);

}  // namespace convexstitch::cli
