// convexstitch command-line application.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli_util.h"
#include "homography_command.h"
#include "match_command.h"

namespace {

constexpr const char* kUsage = R"(usage: convexstitch COMMAND [options]

commands:
  homography   estimate a homography from a correspondence file (prints JSON)
  match        detect and match SIFT features of two images (writes correspondences)

Run 'convexstitch COMMAND --help' for the options of a command.
exit codes: 0 ok, 1 failed, 2 usage error, 3 I/O error, 4 invalid input data.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace convexstitch::cli;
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
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    // Usage errors of a JSON-printing command still print valid JSON on stdout.
    if (command == "homography") {
      nlohmann::ordered_json out;
      out["status"] = "usage";
      out["message"] = e.what();
      PrintJson(out);
    }
    std::cerr << "convexstitch: " << e.what() << "\nRun 'convexstitch " <<
        (command == "homography" ? "homography " : "") << "--help' for usage.\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "convexstitch: internal error: " << e.what() << '\n';
    return kExitFailed;
  }
}
