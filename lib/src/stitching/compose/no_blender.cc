// BlendMode::kNone: hard seams, each pixel from the image that owns it.
#include "stitching/compose/blender.h"
#include "stitching/compose/layout.h"

namespace convexstitch::internal::compose {
namespace {

// Keeps the pixels of the images that own some pixel of the tile (the only ones warped).
class HardSeamTile final : public TileBlender {
 public:
  HardSeamTile(const TileRequest& request, int channels, bool clamp)
      : TileBlender(request), channels_(channels), clamp_(clamp) {}
  void Add(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) override {
    pixels_.resize(tile.images.size());
    pixels_[entry] = pixels;
  }
  void Finish(const TileInputs& tile, const cv::Rect& core, cv::Mat* out) override {
    RenderCore(tile, core, channels_, clamp_, out, [&](int r, int c, Label e, float* px) {
      const cv::Rect& region = tile.regions[e];
      const float* s = pixels_[e].ptr<float>(core.y + r - region.y) +
                       static_cast<std::size_t>(core.x + c - region.x) * channels_;
      std::copy(s, s + channels_, px);
    });
  }

 private:
  int channels_;
  bool clamp_;
  std::vector<cv::Mat> pixels_;  // Per entry; empty for the images that own no pixel.
};

class NoBlender final : public Blender {
 public:
  explicit NoBlender(const BlenderSetup& setup)
      : layout_(setup.layout), channels_(setup.inputs.channels), clamp_(setup.clamp) {}
  std::unique_ptr<TileBlender> StartTile(const cv::Rect& core) const override {
    TileRequest request;
    request.context = RenderContext(core, layout_);
    request.images = TileImages::kCovering;
    request.pixels = TilePixels::kOwners;
    return std::make_unique<HardSeamTile>(request, channels_, clamp_);
  }

 private:
  Layout layout_;
  int channels_;
  bool clamp_;
};

}  // namespace

std::unique_ptr<Blender> MakeNoBlender(const BlenderSetup& setup) {
  return std::make_unique<NoBlender>(setup);
}

}  // namespace convexstitch::internal::compose
