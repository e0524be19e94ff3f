// AllPairsGenerator: every pair of loaded images within the match_neighbors window.
#include <algorithm>
#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/stitching/pair_generator.h"

namespace convexstitch {

AllPairsGenerator::AllPairsGenerator(int match_neighbors) : match_neighbors_(match_neighbors) {
  CONVEXSTITCH_CHECK(match_neighbors >= 0, "AllPairsGenerator: match_neighbors must be >= 0, got " +
                                               std::to_string(match_neighbors));
}

std::vector<std::pair<int, int>> AllPairsGenerator::Generate(
    const std::vector<const ImageFeatures*>& images, ThreadPool& /*pool*/) const {
  const int n = static_cast<int>(images.size());
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < n; ++a) {
    if (images[a] == nullptr) continue;
    for (int b = a + 1; b < n && (match_neighbors_ == 0 || b - a <= match_neighbors_); ++b) {
      if (images[b] == nullptr) continue;
      pairs.emplace_back(a, b);
    }
  }
  return pairs;
}

long long AllPairsGenerator::CountPairs(const std::vector<const ImageFeatures*>& images) const {
  const int n = static_cast<int>(images.size());
  if (match_neighbors_ == 0) {
    const long long loaded = std::count_if(images.begin(), images.end(),
                                           [](const ImageFeatures* f) { return f != nullptr; });
    return loaded * (loaded - 1) / 2;
  }
  std::vector<int> loaded_before(n + 1, 0);  // Loaded images among [0, i).
  for (int i = 0; i < n; ++i) loaded_before[i + 1] = loaded_before[i] + (images[i] != nullptr);
  long long count = 0;
  for (int a = 0; a < n; ++a) {
    if (images[a] == nullptr) continue;
    const int last =
        static_cast<int>(std::min<long long>(n - 1, static_cast<long long>(a) + match_neighbors_));
    count += loaded_before[last + 1] - loaded_before[a + 1];
  }
  return count;
}

}  // namespace convexstitch
