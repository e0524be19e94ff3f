#include "stitching/compose/blender.h"

#include "stitching/compose/layout.h"

namespace convexstitch::internal::compose {

TileRequest TileBlender::Request() {
  TileRequest request = request_;
  request.consume = [this](const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) {
    Add(tile, entry, pixels);
  };
  return request;
}

TileRequest Blender::Pass1Request(const cv::Rect& core) {
  TileRequest request;
  request.context = core;
  request.images = TileImages::kTouchingDomain;
  request.pixels = TilePixels::kNone;
  return request;
}

std::unique_ptr<Blender> MakeBlender(const BlenderSetup& setup) {
  switch (setup.layout.blend) {
    case BlendMode::kMultiband:
      return MakeMultibandBlender(setup);
    case BlendMode::kFeather:
      return MakeFeatherBlender(setup);
    case BlendMode::kNone:
      return MakeNoBlender(setup);
  }
  return MakeNoBlender(setup);  // Not reached: ComposeOptions::Validate.
}

}  // namespace convexstitch::internal::compose
