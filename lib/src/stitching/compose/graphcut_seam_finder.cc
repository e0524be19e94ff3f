// SeamMode::kGraphCut: OpenCV's colour-gradient graph cut on the seam-resolution images
// (stitching/seam_graphcut.h), with the distance rule where it assigns no cell.
#include <cstddef>

#include "stitching/compose/seam_finder.h"
#include "stitching/seam_graphcut.h"

namespace convexstitch::internal::compose {
namespace {

// Seam score of a cell the graph cut assigns to an image: above any distance in cells.
constexpr float kOwnedCellBonus = 1e6f;

// The cells an image owns after the graph cut score above any distance, so that a
// full-resolution pixel goes to the covering image that owns its cell (bilinear in between,
// which puts the boundary half-way between owned cell centres); elsewhere the distance rule.
class GraphCutSeamFinder final : public SeamFinder {
 public:
  void Find(std::vector<SeamImage>* seams, int channels) const override {
    std::vector<SeamCellImage> cells(seams->size());
    for (std::size_t i = 0; i < seams->size(); ++i) {
      const SeamImage& seam = (*seams)[i];
      cells[i].cells = seam.cells;
      if (seam.cells.empty()) continue;
      cells[i].colour.create(seam.cells.height, seam.cells.width, CV_32FC(channels));
      float* dst = cells[i].colour.ptr<float>();
      for (std::size_t k = 0; k < seam.mean.size(); ++k) dst[k] = static_cast<float>(seam.mean[k]);
      cells[i].mask = seam.mask;
    }
    const std::vector<cv::Mat> owned = FindGraphCutSeams(cells);
    for (std::size_t i = 0; i < seams->size(); ++i) {
      SeamImage& seam = (*seams)[i];
      if (seam.cells.empty()) continue;
      cv::Mat bonus;
      owned[i].convertTo(bonus, CV_32F, kOwnedCellBonus / 255.0);
      seam.score = seam.distance + bonus;
    }
  }
};

}  // namespace

std::unique_ptr<SeamFinder> MakeGraphCutSeamFinder() {
  return std::make_unique<GraphCutSeamFinder>();
}

}  // namespace convexstitch::internal::compose
