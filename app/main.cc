// convexstitch command-line application.
#include <malloc.h>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli_util.h"
#include "homography_command.h"
#include "match_command.h"
#include "stitch_command.h"

namespace {

constexpr const char* kUsage = R"(usage: convexstitch COMMAND [options]

commands:
  homography   estimate a homography from a correspondence file (prints JSON)
  match        detect and match SIFT features of two images (writes correspondences)
  stitch       stitch images or a folder into panoramas
  batch        stitch every subfolder of a folder
  compare      compare two images (regression tests of mosaics; prints JSON)

Run 'convexstitch COMMAND --help' for the options of a command.
exit codes: 0 ok, 1 failed, 2 usage error, 3 I/O error, 4 invalid input data.
)";

// glibc gives each thread that allocates its own heap (arena), and an arena keeps its freed
// blocks for reuse. The compositor's tile buffers are megabytes each, so with two worker
// threads every arena retains its own high-water mark: measured on the 20 MP benchmark set
// (docs/benchmarks.md), peak RSS 527 -> 461 MB at the default budget and 438 -> 318 MB at
// --memory-budget 256, at the same wall time (the hot loops do not allocate, so sharing one
// arena costs no contention).
// glibc also raises its mmap threshold to the size of each mmapped block freed (up to 32 MB):
// once a full-resolution input (26 MB of codes for 8.6 MP) is freed, SIFT's ~10 MB pyramid
// levels come from the heap instead, whose freed top it keeps, and the load stage's peak then
// varied from run to run (20 MP set: 289 000 or 315 000 KiB). A fixed 16 MB threshold (which also
// stops the adjustment) keeps input images mmapped and returned when freed, while tiles and
// pyramid levels still reuse heap blocks: 287 000 KiB in every run, same wall and system time.
// The library does not touch allocator settings, which belong to the process; embedding
// applications choose their own.
constexpr int kMmapThresholdBytes = 16 << 20;
void ConfigureAllocator() {
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace convexstitch::cli;
  ConfigureAllocator();  // Before any thread starts.
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "-h" || args[0] == "--help") {
    std::cout << kUsage;
    return args.empty() ? kExitUsage : kExitOk;
  }
  const std::string command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    if (command == "homography") return RunHomographyCommand(rest);
    if (command == "match") return RunMatchCommand(rest);
    if (command == "stitch") return RunStitchCommand(rest);
    if (command == "batch") return RunBatchCommand(rest);
    if (command == "compare") return RunCompareCommand(rest);
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    // Usage errors of a JSON-printing command still print valid JSON on stdout.
    if (command == "homography") {
      nlohmann::ordered_json out;
      out["status"] = "usage";
      out["message"] = e.what();
      PrintJson(out);
    }
    const bool known = command == "homography" || command == "match" || command == "stitch" ||
                       command == "batch" || command == "compare";
    std::cerr << "convexstitch: " << e.what() << "\nRun 'convexstitch "
              << (known ? command + " " : std::string()) << "--help' for usage.\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "convexstitch: internal error: " << e.what() << '\n';
    return kExitFailed;
  }
}
