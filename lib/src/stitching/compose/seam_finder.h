// Seam finders (not installed). A finder gives every seam-resolution image a score per cell
// (SeamImage::score); a tile then labels each pixel with the covering image of highest
// bilinear score (LabelTile), the same rule for every finder. A new seam is one file with its
// Make...SeamFinder, one SeamMode value and one line in MakeSeamFinder.
#pragma once

#include <memory>
#include <vector>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

class SeamFinder {
 public:
  virtual ~SeamFinder() = default;
  // Sets the score of every non-empty image of `seams` (`channels` colour channels in
  // SeamImage::mean), from their masks, distances and colours.
  virtual void Find(std::vector<SeamImage>* seams, int channels) const = 0;
};

// kDistance: the score is the distance to the image's border.
std::unique_ptr<SeamFinder> MakeDistanceSeamFinder();
// kGraphCut: the cells an image owns after the graph cut score above any distance.
std::unique_ptr<SeamFinder> MakeGraphCutSeamFinder();
std::unique_ptr<SeamFinder> MakeSeamFinder(SeamMode mode);

// The seam labels of `tile` (its context, images, regions and masks set; labels allocated
// here): each canvas pixel of the context gets the entry of highest bilinearly interpolated
// seam score among the images whose mask covers it (ties: the lower entry), kNoImage where
// none does.
void LabelTile(const std::vector<ImagePlan>& plans,
               const SeamGrid& grid,
               const CanvasBounds& canvas,
               TileInputs* tile);

}  // namespace convexstitch::internal::compose
