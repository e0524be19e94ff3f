// Kept for source compatibility: Rng moved to core (features and stitching use it too, and they
// must not depend on estimation for it). Include "convexstitch/core/rng.h" instead.
#pragma once

#include "convexstitch/core/rng.h"
