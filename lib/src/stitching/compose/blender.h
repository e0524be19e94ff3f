// Blenders (not installed): how the warped tiles become the panorama. Compositing streams
// over tiles in two passes, and a blender takes part in both:
//  - pass 1 (every tile core of the padded canvas once, the tiles of a row concurrently): the
//    tile's request (what it warps) and what the blender collects from it (multiband: the
//    coarse Gaussians of the images and of their seam weights);
//  - between the passes, once for the canvas (multiband: the coarse levels' blend);
//  - pass 2 (every tile core of the output once, concurrently): a TileBlender per tile takes
//    each warped image of the tile (Add, in entry order, the tile's labels known or not as
//    its request says) and renders the core (Finish).
// A new blend is one file with its Make...Blender, one BlendMode value and one line in
// MakeBlender.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

// One tile of pass 2.
class TileBlender {
 public:
  virtual ~TileBlender() = default;
  // What GatherTile warps for the tile; its consumer is Add.
  TileRequest Request();
  // Tile entry `entry`'s warped pixels (CV_32FC(channels) over tile.regions[entry]).
  virtual void Add(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) = 0;
  // Renders `core` (canvas pixels) into `out` (core.size(), CV_32FC(channels + 1), alpha
  // last: 1 where a label covers the pixel, else all channels 0).
  virtual void Finish(const TileInputs& tile, const cv::Rect& core, cv::Mat* out) = 0;

 protected:
  explicit TileBlender(const TileRequest& request) : request_(request) {}

 private:
  TileRequest request_;  // Without the consumer.
};

class Blender {
 public:
  virtual ~Blender() = default;
  // Pass 1: the request of the tile over `core` (default: its labels for the coverage only)
  // and what the blender collects from the gathered tile (default: nothing). Called for the
  // tiles of a row concurrently: each writes only what belongs to its core.
  virtual TileRequest Pass1Request(const cv::Rect& core);
  virtual void Pass1Collect(const TileInputs& /*tile*/, const cv::Rect& /*core*/) {}
  // Between the passes, on the calling thread (loops on `pool`, may be null).
  virtual void BetweenPasses(ThreadPool* /*pool*/) {}
  // Pass 2: the blender of the tile over `core` (tiles concurrently).
  virtual std::unique_ptr<TileBlender> StartTile(const cv::Rect& core) const = 0;
};

// What every blender is made from: the inputs, the layout (its blend is the mode used) and
// whether to clamp the colour to [0, 1] (integer outputs).
struct BlenderSetup {
  const ComposeInputs& inputs;
  const Layout& layout;
  bool clamp = false;
};

// BlendMode::kMultiband, kFeather and kNone.
std::unique_ptr<Blender> MakeMultibandBlender(const BlenderSetup& setup);
std::unique_ptr<Blender> MakeFeatherBlender(const BlenderSetup& setup);
std::unique_ptr<Blender> MakeNoBlender(const BlenderSetup& setup);
// The blender of setup.layout.blend.
std::unique_ptr<Blender> MakeBlender(const BlenderSetup& setup);

// The core loop every Finish shares: for each pixel of `core` with a label, `colour(r, c,
// label, px)` writes its `channels` colour samples to px (zeroed before), which are then
// clamped (if `clamp`) and get alpha 1.
template <typename Colour>
void RenderCore(const TileInputs& tile,
                const cv::Rect& core,
                int channels,
                bool clamp,
                cv::Mat* out,
                const Colour& colour) {
  const int out_channels = channels + 1;
  out->create(core.height, core.width, CV_32FC(out_channels));
  out->setTo(0);
  for (int r = 0; r < core.height; ++r) {
    const Label* label =
        tile.labels.ptr<Label>(core.y - tile.context.y + r) + (core.x - tile.context.x);
    float* dst = out->ptr<float>(r);
    for (int c = 0; c < core.width; ++c) {
      if (label[c] == kNoImage) continue;
      float* px = dst + static_cast<std::size_t>(c) * out_channels;
      colour(r, c, label[c], px);
      if (clamp) {
        for (int k = 0; k < channels; ++k) px[k] = std::clamp(px[k], 0.0f, 1.0f);
      }
      px[channels] = 1.0f;
    }
  }
}

}  // namespace convexstitch::internal::compose
