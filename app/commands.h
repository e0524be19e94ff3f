// The subcommands of the convexstitch CLI (one file each); each returns the process exit code
// and throws UsageError for a bad command line (main() prints it, exit code 2).
#pragma once

#include <string>
#include <vector>

namespace convexstitch::cli {

// `convexstitch homography [options] INPUT` (homography_command.cc).
int RunHomographyCommand(const std::vector<std::string>& args);
// `convexstitch match [options] IMAGE1 IMAGE2` (match_command.cc).
int RunMatchCommand(const std::vector<std::string>& args);
// `convexstitch stitch INPUT... -o OUTPUT [options]` (stitch_command.cc).
int RunStitchCommand(const std::vector<std::string>& args);
// `convexstitch batch ROOT -o OUTDIR [--jobs N] [--format EXT] [stitch options]`
// (batch_command.cc).
int RunBatchCommand(const std::vector<std::string>& args);
// `convexstitch compose PROJECT -o OUTPUT [options]` (compose_command.cc).
int RunComposeCommand(const std::vector<std::string>& args);
// `convexstitch pto PROJECT -o FILE.pto [options]` (pto_command.cc).
int RunPtoCommand(const std::vector<std::string>& args);
// `convexstitch compare A B [options]` (compare_command.cc).
int RunCompareCommand(const std::vector<std::string>& args);

}  // namespace convexstitch::cli
