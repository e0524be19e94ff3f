// The library's version, for reports, project files and `--version`.
#pragma once

#include <string>
#include <string_view>

namespace convexstitch {

// The release version, "MAJOR.MINOR.PATCH" (CMake's project version).
std::string_view VersionString();
// `git describe --always --dirty --tags` of the checkout the library was configured from, ""
// when it was not built from a git checkout (a release tarball). Read at configure time: a
// build after new commits without re-running CMake keeps the old description.
std::string_view GitDescribe();
// VersionString(), followed by " (GitDescribe())" when there is one.
std::string FullVersion();

}  // namespace convexstitch
