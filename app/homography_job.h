// The `homography` command's options and estimation, shared by the CLI
// (homography_command.cc) and the Python package's estimate_homography.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "convexstitch/estimation/estimate_homography.h"
#include "correspondences.h"

namespace convexstitch::cli {

struct HomographyCommandOptions {
  std::string solver = "convexdlt-minrect";
  std::string robust = "mestimator";
  std::string input;
  double threshold_px = 5.0;
  std::uint64_t seed = kDefaultSeed;
  int image_width_px = 0;
  int image_height_px = 0;
  HomographyEstimationOptions estimation;  // Solver and method, from --solver and --robust.
};

// Parses the command's arguments into *options; false if the help or version was printed
// instead. Throws UsageError (an unknown option, a value that is not one of the valid names).
// require_input: INPUT must be given (the CLI); else it may be left out (the caller has the
// points).
bool ParseHomographyArgs(const std::vector<std::string>& argv,
                         bool require_input,
                         HomographyCommandOptions* options);

// Estimates H from `data` as the command does and returns its JSON object (docs/cli.md);
// *exit_code gets the command's exit code.
nlohmann::ordered_json HomographyJson(const HomographyCommandOptions& options,
                                      const Correspondences& data,
                                      int* exit_code);

}  // namespace convexstitch::cli
