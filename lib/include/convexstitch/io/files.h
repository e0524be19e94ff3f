// Safe file output: whole files written through a temporary next to the target and renamed
// into place, and the removal of temporaries that a killed process left behind.
//
// Every convexstitch writer (ImageWriter, SaveImage, WriteFileAtomically) names its temporary
// ".<target name>.convexstitch-tmp-<pid>-<n>" in the target's folder (same file system, so the
// final rename is atomic): the target path is either the complete new file or untouched.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "convexstitch/core/status.h"

namespace convexstitch {

// What a temporary's name says: the file name it was going to become and the writing process.
struct TemporaryFileName {
  std::string target_name;  // e.g. "pano.jpg" for ".pano.jpg.convexstitch-tmp-4711-0"
  long pid = 0;
};

// The parts of a convexstitch temporary's file name (no folder), or nullopt when `file_name`
// is not one. Scratch files of pyramid levels (".<target>.convexstitch-tmp-<pid>-<n>.level<k>")
// are temporaries too.
std::optional<TemporaryFileName> ParseTemporaryFileName(std::string_view file_name);

// Removes the temporaries in `directory` whose target name satisfies `is_target` and whose
// process is gone (no such process on this host: kill(pid, 0) fails with ESRCH). Temporaries of
// running processes, this one included, are kept, so concurrent runs are safe; a PID reused by
// another live process keeps its temporary until that process ends. Returns the number
// removed; a folder that cannot be listed removes nothing.
int RemoveStaleTemporaries(const std::string& directory,
                           const std::function<bool(const std::string& target_name)>& is_target);

// Writes `bytes` to `path` through a temporary (see above); on failure `path` is untouched, no
// temporary is left, and *message (if not null) says why (kIoError).
Status WriteFileAtomically(const std::string& path, std::string_view bytes, std::string* message);

}  // namespace convexstitch
