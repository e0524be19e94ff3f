#pragma once

#include <string>
#include <vector>

namespace convexstitch::cli {

// `convexstitch match [options] IMAGE1 IMAGE2`; returns the process exit code.
int RunMatchCommand(const std::vector<std::string>& args);
extern const char* const kMatchUsage;

}  // namespace convexstitch::cli
