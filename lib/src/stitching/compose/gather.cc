#include "stitching/compose/gather.h"

#include <cstdint>
#include <utility>
#include <vector>

#include "stitching/compose/seam_finder.h"
#include "stitching/compose/warp.h"

namespace convexstitch::internal::compose {
namespace {

// Source coordinates of one tile entry, kept between its mask and its deferred sampling.
struct EntryMaps {
  cv::Mat x, y;
};

// Image i's entry of the tile, if the request warps it: its region, mask and (unless no
// pixels or deferred) its pixels, handed to the consumer. Returns false with *error on a read
// failure.
bool WarpEntry(const ComposeInputs& inputs,
               const TileRequest& request,
               int i,
               TileInputs* tile,
               std::vector<EntryMaps>* maps,
               std::string* error) {
  const ImagePlan& plan = inputs.plans[static_cast<std::size_t>(i)];
  if (plan.ws.roi.empty()) return true;
  const cv::Rect& context = request.context;
  const cv::Rect domain =
      request.domains != nullptr ? (*request.domains)[static_cast<std::size_t>(i)] : plan.ws.roi;
  const cv::Rect region = domain & context;
  if (region.empty()) return true;
  if (request.images == TileImages::kCovering && (plan.ws.roi & context).empty()) return true;
  EntryMaps map;
  cv::Mat pixels;
  cv::Mat mask(region.height, region.width, CV_8U);
  if (request.pixels != TilePixels::kNone) {
    MapRegion(plan.ws, inputs.canvas, region, &map.x, &map.y, mask);
    if (request.pixels == TilePixels::kAll) {
      pixels.create(region.height, region.width, CV_32FC(inputs.channels));
      if (!SampleRegion(plan.ws, map.x, map.y, inputs.channels, plan.gain, pixels, error)) {
        return false;
      }
      map = EntryMaps();
    }
  } else {
    MapRegion(plan.ws, inputs.canvas, region, nullptr, nullptr, mask);
  }
  // Pixels outside the canvas (the padded domain) are never covered.
  const cv::Rect inside = region & cv::Rect(0, 0, inputs.canvas.width_px, inputs.canvas.height_px);
  if (inside != region) {
    cv::Mat keep = cv::Mat::zeros(region.height, region.width, CV_8U);
    if (!inside.empty()) keep(inside - region.tl()).setTo(255);
    cv::bitwise_and(mask, keep, mask);
  }
  tile->images.push_back(i);
  tile->regions.push_back(region);
  tile->masks.push_back(std::move(mask));
  maps->push_back(std::move(map));
  if (!pixels.empty()) request.consume(*tile, tile->images.size() - 1, pixels);
  return true;
}

// TilePixels::kOwners: samples and hands over the entries that own some pixel of the context
// after the seams.
bool SampleOwners(const ComposeInputs& inputs,
                  const TileRequest& request,
                  const TileInputs& tile,
                  std::vector<EntryMaps>* maps,
                  std::string* error) {
  std::vector<char> owns(tile.images.size(), 0);
  for (int r = 0; r < tile.context.height; ++r) {
    const Label* label = tile.labels.ptr<Label>(r);
    for (int c = 0; c < tile.context.width; ++c) {
      if (label[c] != kNoImage) owns[label[c]] = 1;
    }
  }
  for (std::size_t e = 0; e < tile.images.size(); ++e) {
    const EntryMaps map = std::move((*maps)[e]);  // Released at the end of the iteration.
    if (!owns[e]) continue;
    const ImagePlan& plan = inputs.plans[static_cast<std::size_t>(tile.images[e])];
    const cv::Rect& region = tile.regions[e];
    cv::Mat pixels(region.height, region.width, CV_32FC(inputs.channels));
    if (!SampleRegion(plan.ws, map.x, map.y, inputs.channels, plan.gain, pixels, error)) {
      return false;
    }
    request.consume(tile, e, pixels);
  }
  return true;
}

}  // namespace

bool GatherTile(const ComposeInputs& inputs,
                const TileRequest& request,
                TileInputs* tile,
                std::string* error) {
  tile->context = request.context;
  std::vector<EntryMaps> maps;  // kOwners: per entry, kept for sampling.
  for (int i = 0; i < static_cast<int>(inputs.plans.size()); ++i) {
    if (!WarpEntry(inputs, request, i, tile, &maps, error)) return false;
  }
  LabelTile(inputs.plans, inputs.grid, inputs.canvas, tile);
  if (request.pixels != TilePixels::kOwners) return true;
  return SampleOwners(inputs, request, *tile, &maps, error);
}

}  // namespace convexstitch::internal::compose
