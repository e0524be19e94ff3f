// The stitching pipeline's choice of the image pairs to match, as pluggable pair generators (as
// COLMAP's pairing.h): each generator is one class implementing PairGenerator, defined in its
// own source file (lib/src/stitching/pairs_*.cc). A new selector is one more such class; the
// pipeline chooses between the two below (ChoosePairSelection).
#pragma once

#include <memory>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "convexstitch/core/thread_pool.h"
#include "convexstitch/features/features.h"

namespace convexstitch {

// Chooses the image pairs worth matching from the images' features.
class PairGenerator {
 public:
  virtual ~PairGenerator() = default;
  // A short name for reports, e.g. "all-pairs".
  virtual std::string_view name() const = 0;
  // The pairs (a, b) to match, as indices into `images` (one entry per input; null for an
  // input that failed to load, which is in no pair), a < b, sorted, no duplicates.
  // Deterministic: equal inputs give equal pairs for every thread count of `pool`.
  virtual std::vector<std::pair<int, int>> Generate(const std::vector<const ImageFeatures*>& images,
                                                    ThreadPool& pool) const = 0;
};

// Every pair of images at most `match_neighbors` apart in input order (0: every pair).
// Cost: the pairs themselves (quadratic without a window).
class AllPairsGenerator final : public PairGenerator {
 public:
  explicit AllPairsGenerator(int match_neighbors = 0);  // match_neighbors >= 0.
  std::string_view name() const override { return "all-pairs"; }
  std::vector<std::pair<int, int>> Generate(const std::vector<const ImageFeatures*>& images,
                                            ThreadPool& pool) const override;
  // How many pairs Generate returns, counted in O(images) without enumerating them.
  long long CountPairs(const std::vector<const ImageFeatures*>& images) const;

 private:
  int match_neighbors_ = 0;
};

// Brown & Lowe's candidates (SelectCandidatePairs, with `options`), of those the pairs at most
// `match_neighbors` apart in input order (0: all of them). At most
// options.num_candidates x (loaded images) pairs.
class CandidatePairsGenerator final : public PairGenerator {
 public:
  explicit CandidatePairsGenerator(const CandidatePairOptions& options, int match_neighbors = 0);
  std::string_view name() const override { return "candidates"; }
  std::vector<std::pair<int, int>> Generate(const std::vector<const ImageFeatures*>& images,
                                            ThreadPool& pool) const override;

 private:
  CandidatePairOptions options_;
  int match_neighbors_ = 0;
};

// Which of the generators above the pipeline used (StitchResult::pair_selection).
enum class PairSelection {
  kAllPairs,    // AllPairsGenerator: every pair of loaded images (within match_neighbors).
  kCandidates,  // CandidatePairsGenerator (within match_neighbors).
};
std::string_view PairSelectionToString(PairSelection selection);  // "all-pairs", "candidates"
// Parses the names above; returns false for anything else.
bool PairSelectionFromString(std::string_view name, PairSelection* selection);

// The pair stage's options (from StitchOptions::match_neighbors, match_candidates,
// candidate_pairs and seed).
struct PairSelectionOptions {
  // k > 0: only pairs at most k apart in input order (long sequences); 0: no limit. >= 0.
  int match_neighbors = 0;
  // Unset: every pair (within match_neighbors). Set: when that would be more than
  // candidates->num_candidates x (loaded images) pairs, the candidates of
  // CandidatePairsGenerator instead, so that no stage is quadratic in the image count.
  std::optional<CandidatePairOptions> candidates = CandidatePairOptions{};
  bool Validate(std::string* why) const;
};

// kCandidates when options.candidates is set and the window holds more than
// options.candidates->num_candidates x (non-null images) pairs, else kAllPairs. O(images).
PairSelection ChoosePairSelection(const std::vector<const ImageFeatures*>& images,
                                  const PairSelectionOptions& options);

// The generator of `selection` with `options` (kCandidates needs options.candidates). Throws
// PreconditionError for invalid options.
std::unique_ptr<PairGenerator> MakePairGenerator(PairSelection selection,
                                                 const PairSelectionOptions& options);

}  // namespace convexstitch
