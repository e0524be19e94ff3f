// Image dimensions in pixels, shared by every module.
#pragma once

namespace convexstitch {

struct ImageSize {
  int width_px = 0;
  int height_px = 0;
};

}  // namespace convexstitch
