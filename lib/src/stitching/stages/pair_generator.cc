// The pipeline's choice between the pair generators (pairs_all.cc, pairs_candidates.cc).
#include "convexstitch/stitching/pair_generator.h"

#include <algorithm>
#include <string>

#include "convexstitch/core/status.h"
#include "internal/enum_names.h"

namespace convexstitch {

std::string_view PairSelectionToString(PairSelection selection) {
  switch (selection) {
    case PairSelection::kAllPairs:
      return "all-pairs";
    case PairSelection::kCandidates:
      return "candidates";
  }
  return "unknown";
}

bool PairSelectionFromString(std::string_view name, PairSelection* selection) {
  return internal::EnumFromName(name, {PairSelection::kAllPairs, PairSelection::kCandidates},
                                &PairSelectionToString, selection);
}

bool PairSelectionOptions::Validate(std::string* why) const {
  if (match_neighbors < 0) {
    if (why != nullptr) *why = "match_neighbors must be >= 0";
    return false;
  }
  return !candidates || candidates->Validate(why);
}

PairSelection ChoosePairSelection(const std::vector<const ImageFeatures*>& images,
                                  const PairSelectionOptions& options) {
  if (!options.candidates) return PairSelection::kAllPairs;
  const long long loaded = std::count_if(images.begin(), images.end(),
                                         [](const ImageFeatures* f) { return f != nullptr; });
  const long long window_pairs = AllPairsGenerator(options.match_neighbors).CountPairs(images);
  return window_pairs <= loaded * options.candidates->num_candidates ? PairSelection::kAllPairs
                                                                     : PairSelection::kCandidates;
}

std::unique_ptr<PairGenerator> MakePairGenerator(PairSelection selection,
                                                 const PairSelectionOptions& options) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), "PairSelectionOptions: " + why);
  if (selection == PairSelection::kCandidates) {
    CONVEXSTITCH_CHECK(options.candidates.has_value(),
                       "MakePairGenerator: kCandidates needs PairSelectionOptions::candidates");
    return std::make_unique<CandidatePairsGenerator>(*options.candidates, options.match_neighbors);
  }
  return std::make_unique<AllPairsGenerator>(options.match_neighbors);
}

}  // namespace convexstitch
