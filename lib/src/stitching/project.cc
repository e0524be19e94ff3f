// StitchProject from a run, and back to the StitchAlignment that ComposeAlignment renders.
#include "convexstitch/stitching/project.h"

#include <utility>

#include "convexstitch/core/status.h"
#include "convexstitch/core/version.h"

namespace convexstitch {

StitchProject MakeStitchProject(const StitchResult& result, const StitchOptions& options) {
  StitchProject project;
  project.program_version = FullVersion();
  project.options = options;
  for (const AlignmentInput& in : result.alignment.inputs) {
    ProjectInput input;
    input.path = in.path;
    input.size = in.size;
    project.inputs.push_back(std::move(input));
  }
  for (const StitchPairReport& pair : result.pairs) {
    if (pair.accepted) project.pairs.push_back(pair);
  }
  for (std::size_t p = 0; p < result.alignment.panoramas.size(); ++p) {
    ProjectPanorama pano;
    pano.alignment = result.alignment.panoramas[p];
    pano.alignment.metadata = {};
    // Stitch reports the panoramas in the order of the alignment's.
    if (p < result.panoramas.size() && result.panoramas[p].rendered) {
      pano.gains = result.panoramas[p].composed.gains;
    }
    project.panoramas.push_back(std::move(pano));
  }
  return project;
}

StitchAlignment ToStitchAlignment(const StitchProject& project,
                                  const std::vector<std::string>& paths) {
  CONVEXSTITCH_CHECK(paths.size() == project.inputs.size(),
                     "ToStitchAlignment: " + std::to_string(paths.size()) + " paths for " +
                         std::to_string(project.inputs.size()) + " inputs");
  StitchAlignment alignment;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    alignment.inputs.push_back({.path = paths[i], .size = project.inputs[i].size});
  }
  for (const ProjectPanorama& pano : project.panoramas)
    alignment.panoramas.push_back(pano.alignment);
  return alignment;
}

}  // namespace convexstitch
