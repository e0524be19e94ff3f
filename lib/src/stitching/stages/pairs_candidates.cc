// CandidatePairsGenerator: Brown & Lowe's candidate pairs (SelectCandidatePairs) within the
// match_neighbors window.
#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/stitching/pair_generator.h"

namespace convexstitch {

CandidatePairsGenerator::CandidatePairsGenerator(const CandidatePairOptions& options,
                                                 int match_neighbors)
    : options_(options), match_neighbors_(match_neighbors) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), "CandidatePairsGenerator: " + why);
  CONVEXSTITCH_CHECK(match_neighbors >= 0,
                     "CandidatePairsGenerator: match_neighbors must be >= 0, got " +
                         std::to_string(match_neighbors));
}

std::vector<std::pair<int, int>> CandidatePairsGenerator::Generate(
    const std::vector<const ImageFeatures*>& images, ThreadPool& pool) const {
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [a, b] : SelectCandidatePairs(images, options_, &pool)) {
    if (match_neighbors_ == 0 || b - a <= match_neighbors_) pairs.emplace_back(a, b);
  }
  return pairs;
}

}  // namespace convexstitch
