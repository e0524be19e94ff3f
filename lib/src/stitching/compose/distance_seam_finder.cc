// SeamMode::kDistance: each canvas pixel goes to the covering image for which it is farthest
// from that image's border.
#include "stitching/compose/seam_finder.h"

namespace convexstitch::internal::compose {
namespace {

class DistanceSeamFinder final : public SeamFinder {
 public:
  void Find(std::vector<SeamImage>* seams, int /*channels*/) const override {
    for (SeamImage& seam : *seams) {
      if (!seam.cells.empty()) seam.score = seam.distance.clone();
    }
  }
};

}  // namespace

std::unique_ptr<SeamFinder> MakeDistanceSeamFinder() {
  return std::make_unique<DistanceSeamFinder>();
}

}  // namespace convexstitch::internal::compose
