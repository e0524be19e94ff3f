// The inputs of one tile (not installed): the warped images over its context and their seam
// labels.
#pragma once

#include <string>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

// Warps the images of `request` (the masks over each image's domain inside the context, and
// the pixels request.pixels asks for, handed to request.consume in entry order) and labels
// each pixel of the context with the seams (LabelTile) into `tile`. Pixels outside the canvas
// (the padded domain) are never covered. Returns false with *error when an image cannot be
// read.
bool GatherTile(const ComposeInputs& inputs,
                const TileRequest& request,
                TileInputs* tile,
                std::string* error);

}  // namespace convexstitch::internal::compose
