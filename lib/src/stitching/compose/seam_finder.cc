#include "stitching/compose/seam_finder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace convexstitch::internal::compose {
namespace {

// The seam-grid column of every context column: floor and fraction (shared by all rows and
// images of a tile).
struct ContextCells {
  std::vector<int> col;
  std::vector<float> frac;
};

ContextCells CellsOfColumns(const cv::Rect& context, const SeamGrid& grid, int canvas_width) {
  ContextCells cells;
  cells.col.resize(static_cast<std::size_t>(context.width));
  cells.frac.resize(static_cast<std::size_t>(context.width));
  for (int c = 0; c < context.width; ++c) {
    const int u = std::clamp(context.x + c, 0, canvas_width - 1);
    const float x = grid.col_coord[static_cast<std::size_t>(u)];
    cells.col[static_cast<std::size_t>(c)] = static_cast<int>(std::floor(x));
    cells.frac[static_cast<std::size_t>(c)] = x - std::floor(x);
  }
  return cells;
}

// Canvas row v of tile entry `e` (its region holds the row): the two score rows around the
// pixel row are blended once per cell column (into `blended`, cell columns -1 .. width, 0
// outside), then per pixel along the row; a covered pixel whose score beats best[] takes
// the entry's label.
void LabelRowFromEntry(const TileInputs& tile,
                       std::size_t e,
                       const SeamImage& seam,
                       const ContextCells& cells,
                       int v,
                       float ys,
                       std::vector<float>* blended,
                       std::vector<float>* best,
                       Label* label) {
  const cv::Rect& region = tile.regions[e];
  const float ly = ys - static_cast<float>(seam.cells.y);
  const int iy = static_cast<int>(std::floor(ly));
  const float fy = ly - static_cast<float>(iy);
  const int cw = seam.cells.width;
  const int offset = region.x - tile.context.x;
  // Only the cell columns under the region (cells.col grows with the column).
  const int j_lo =
      std::max(0, std::clamp(cells.col[static_cast<std::size_t>(offset)] - seam.cells.x, -1, cw));
  const int j_hi = std::min(
      cw - 1,
      std::clamp(cells.col[static_cast<std::size_t>(offset + region.width - 1)] - seam.cells.x, -1,
                 cw) +
          1);
  blended->assign(static_cast<std::size_t>(cw) + 2, 0.0f);
  for (int k = 0; k < 2; ++k) {
    const int row = iy + k;
    if (row < 0 || row >= seam.cells.height) continue;
    const float weight = k == 0 ? 1.0f - fy : fy;
    const float* src = seam.score.ptr<float>(row);
    for (int j = j_lo; j <= j_hi; ++j) {
      (*blended)[static_cast<std::size_t>(j) + 1] += weight * src[j];
    }
  }
  const std::uint8_t* valid = tile.masks[e].ptr<std::uint8_t>(v - region.y);
  for (int c = 0; c < region.width; ++c) {
    if (!valid[c]) continue;
    const std::size_t k = static_cast<std::size_t>(offset + c);
    const int j = std::clamp(cells.col[k] - seam.cells.x, -1, cw);  // Blended index j + 1.
    const float fx = cells.frac[k];
    const float a = (*blended)[static_cast<std::size_t>(j + 1)];
    const float b = j + 2 <= cw + 1 ? (*blended)[static_cast<std::size_t>(j + 2)] : 0.0f;
    const float score = (1.0f - fx) * a + fx * b;
    if (score > (*best)[k]) {
      (*best)[k] = score;
      label[k] = static_cast<Label>(e);
    }
  }
}

}  // namespace

std::unique_ptr<SeamFinder> MakeSeamFinder(SeamMode mode) {
  switch (mode) {
    case SeamMode::kDistance:
      return MakeDistanceSeamFinder();
    case SeamMode::kGraphCut:
      return MakeGraphCutSeamFinder();
  }
  return MakeDistanceSeamFinder();  // Not reached: ComposeOptions::Validate.
}

void LabelTile(const std::vector<ImagePlan>& plans,
               const SeamGrid& grid,
               const CanvasBounds& canvas,
               TileInputs* tile) {
  const cv::Rect& context = tile->context;
  tile->labels.create(context.height, context.width, CV_16U);
  tile->labels.setTo(kNoImage);
  // Bilinear seam scores, separably (LabelRowFromEntry).
  const ContextCells cells = CellsOfColumns(context, grid, canvas.width_px);
  std::vector<float> best(static_cast<std::size_t>(context.width));
  std::vector<float> blended;
  for (int r = 0; r < context.height; ++r) {
    const int v = context.y + r;
    if (v < 0 || v >= canvas.height_px) continue;
    Label* label = tile->labels.ptr<Label>(r);
    std::fill(best.begin(), best.end(), -1.0f);
    const float ys = grid.row_coord[static_cast<std::size_t>(v)];
    for (std::size_t e = 0; e < tile->images.size(); ++e) {
      const cv::Rect& region = tile->regions[e];
      if (v < region.y || v >= region.y + region.height) continue;
      const SeamImage& seam = plans[static_cast<std::size_t>(tile->images[e])].seam;
      LabelRowFromEntry(*tile, e, seam, cells, v, ys, &blended, &best, label);
    }
  }
}

}  // namespace convexstitch::internal::compose
