#pragma once

#include <string>
#include <vector>

namespace convexstitch::cli {

// `convexstitch homography [options] INPUT`; returns the process exit code.
int RunHomographyCommand(const std::vector<std::string>& args);
extern const char* const kHomographyUsage;

}  // namespace convexstitch::cli
