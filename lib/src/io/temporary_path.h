// The one naming scheme of the io module's temporaries (io/files.h), shared by its writers.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>

namespace convexstitch::internal {

// ".<name>" + kTemporaryMarker + "<pid>-<n>".
inline constexpr const char* kTemporaryMarker = ".convexstitch-tmp-";

// A temporary name next to `path` (same directory, hence same file system, so the final rename
// is atomic). Unique per process and call: the pid separates concurrent processes (and lets a
// later run tell a dead writer's leftovers, RemoveStaleTemporaries), the counter concurrent
// writers of one process. (An inline function's static is one object program-wide.)
inline std::filesystem::path TemporaryPathFor(const std::filesystem::path& path) {
  static std::atomic<unsigned long> counter{0};
  // Built with += : GCC 12 gives a false -Wrestrict for "literal" + std::string&& (PR 105329).
  std::string name = ".";
  name += path.filename().string();
  name += kTemporaryMarker;
  name += std::to_string(::getpid());
  name += "-";
  name += std::to_string(counter++);
  return path.parent_path() / name;
}

}  // namespace convexstitch::internal
