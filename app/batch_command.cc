// `convexstitch batch`: one stitch job per subfolder, on a convexstitch::ThreadPool (the
// pieces are in batch_job.h, shared with the Python package).
#include <algorithm>
#include <iostream>
#include <optional>

#include "batch_job.h"
#include "cli_util.h"
#include "commands.h"
#include "convexstitch/core/thread_pool.h"

namespace convexstitch::cli {
namespace {

// One result slot per folder: --jobs folders at a time, each job's output in its own slot.
std::vector<FolderResult> StitchFolders(const BatchOptions& b,
                                        const std::vector<BatchFolder>& folders) {
  std::vector<FolderResult> results(folders.size());
  const int count = static_cast<int>(folders.size());
  ThreadPool pool(std::max(1, std::min(b.jobs, count)));
  pool.ParallelFor(count, [&](int k) {
    results[static_cast<size_t>(k)] = StitchFolder(b, folders[static_cast<size_t>(k)]);
  });
  return results;
}

}  // namespace

int RunBatchCommand(const std::vector<std::string>& args) {
  bool help = false;
  const BatchOptions b = ParseBatch(args, &help);
  if (help) return kExitOk;
  std::string error;
  if (const std::optional<int> failed = PrepareBatch(b, &error)) {
    std::cerr << "convexstitch: " << error << '\n';
    return *failed;
  }
  const std::vector<BatchFolder> folders = FindFolders(b);
  return Summarize(b, folders, StitchFolders(b, folders), &std::cerr);
}

}  // namespace convexstitch::cli
