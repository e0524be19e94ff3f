// BlendMode::kFeather: the weighted mean of every covering image, weighted by the distance to
// its border (ignores the seams).
#include "stitching/compose/blender.h"
#include "stitching/compose/layout.h"
#include "stitching/compose/seam_grid.h"

namespace convexstitch::internal::compose {
namespace {

// Floor of the feathering weight (seam cells) of a covering image.
constexpr float kMinFeatherWeight = 1e-3f;

// Keeps the pixels of every image of the tile.
class FeatherTile final : public TileBlender {
 public:
  FeatherTile(const TileRequest& request, const BlenderSetup& setup)
      : TileBlender(request),
        plans_(setup.inputs.plans),
        grid_(setup.inputs.grid),
        channels_(setup.inputs.channels),
        clamp_(setup.clamp) {}
  void Add(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) override {
    pixels_.resize(tile.images.size());
    pixels_[entry] = pixels;
  }
  void Finish(const TileInputs& tile, const cv::Rect& core, cv::Mat* out) override {
    RenderCore(tile, core, channels_, clamp_, out,
               [&](int r, int c, Label, float* px) { Mix(tile, core.x + c, core.y + r, px); });
  }

 private:
  // Weighted mean at canvas pixel (u, v) with the seam-resolution distance to each image's
  // border (in cells; a floor keeps pixels at the very border, where it interpolates to 0,
  // defined).
  void Mix(const TileInputs& tile, int u, int v, float* px) const {
    const float ys = grid_.row_coord[static_cast<std::size_t>(v)];
    float total = 0.0f;
    for (std::size_t e = 0; e < tile.images.size(); ++e) {
      const cv::Rect& region = tile.regions[e];
      if (!region.contains(cv::Point(u, v))) continue;
      if (!tile.masks[e].at<std::uint8_t>(v - region.y, u - region.x)) continue;
      const SeamImage& seam = plans_[static_cast<std::size_t>(tile.images[e])].seam;
      const float wt = std::max(
          kMinFeatherWeight,
          SampleCells(seam.distance, seam.cells, grid_.col_coord[static_cast<std::size_t>(u)], ys));
      const float* s =
          pixels_[e].ptr<float>(v - region.y) + static_cast<std::size_t>(u - region.x) * channels_;
      for (int k = 0; k < channels_; ++k) px[k] += wt * s[k];
      total += wt;
    }
    for (int k = 0; k < channels_; ++k) px[k] /= total;
  }

  const std::vector<ImagePlan>& plans_;
  const SeamGrid& grid_;
  int channels_;
  bool clamp_;
  std::vector<cv::Mat> pixels_;  // Per entry.
};

class FeatherBlender final : public Blender {
 public:
  explicit FeatherBlender(const BlenderSetup& setup) : setup_(setup), layout_(setup.layout) {}
  std::unique_ptr<TileBlender> StartTile(const cv::Rect& core) const override {
    TileRequest request;
    request.context = RenderContext(core, layout_);
    request.images = TileImages::kCovering;
    request.pixels = TilePixels::kAll;
    return std::make_unique<FeatherTile>(request, setup_);
  }

 private:
  BlenderSetup setup_;  // Its references outlive the blender (Compose's locals).
  Layout layout_;
};

}  // namespace

std::unique_ptr<Blender> MakeFeatherBlender(const BlenderSetup& setup) {
  return std::make_unique<FeatherBlender>(setup);
}

}  // namespace convexstitch::internal::compose
