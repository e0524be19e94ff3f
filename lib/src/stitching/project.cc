// StitchProject from a run, and back to the StitchAlignment that ComposeAlignment renders.
#include "convexstitch/stitching/project.h"

#include <algorithm>
#include <array>
#include <set>
#include <utility>

#include "convexstitch/core/status.h"
#include "convexstitch/core/version.h"

namespace convexstitch {
namespace {

// At most kProjectMaxInliersPerPair of the pair's distinct inliers, evenly spaced over the
// list (the estimator's order, so the choice is deterministic). SIFT gives a keypoint of
// several orientations one descriptor each, so the same correspondence can appear more than
// once; a control point counts once.
ProjectPairInliers CappedInliers(const PairMatches& pair) {
  std::vector<std::size_t> distinct;
  std::set<std::array<double, 4>> seen;
  for (std::size_t i = 0; i < std::min(pair.inliers_a.size(), pair.inliers_b.size()); ++i) {
    const Point2& a = pair.inliers_a[i];
    const Point2& b = pair.inliers_b[i];
    if (seen.insert({a.x(), a.y(), b.x(), b.y()}).second) distinct.push_back(i);
  }
  ProjectPairInliers kept;
  const std::size_t count = distinct.size();
  const std::size_t used = std::min(count, static_cast<std::size_t>(kProjectMaxInliersPerPair));
  for (std::size_t k = 0; k < used; ++k) {
    const std::size_t i = distinct[k * count / used];
    kept.points_a.push_back(pair.inliers_a[i]);
    kept.points_b.push_back(pair.inliers_b[i]);
  }
  return kept;
}

}  // namespace

StitchProject MakeStitchProject(const StitchResult& result, const StitchOptions& options) {
  StitchProject project;
  project.program_version = FullVersion();
  project.options = options;
  for (std::size_t i = 0; i < result.alignment.inputs.size(); ++i) {
    ProjectInput input;
    input.path = result.alignment.inputs[i].path;
    input.size = result.alignment.inputs[i].size;
    if (i < result.inputs.size()) input.orientation = result.inputs[i].orientation;
    project.inputs.push_back(std::move(input));
  }
  const bool with_matches = result.pair_matches.size() == result.pairs.size();
  for (std::size_t k = 0; k < result.pairs.size(); ++k) {
    if (!result.pairs[k].accepted) continue;
    project.pairs.push_back(result.pairs[k]);
    if (with_matches) project.pair_inliers.push_back(CappedInliers(result.pair_matches[k]));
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
