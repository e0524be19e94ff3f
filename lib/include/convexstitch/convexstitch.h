// Umbrella header of the convexstitch library.
#pragma once

#include "convexstitch/core/status.h"
#include "convexstitch/estimation/metrics.h"
#include "convexstitch/estimation/refine.h"
#include "convexstitch/estimation/rng.h"
#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/conic.h"
#include "convexstitch/geometry/ellipse_fit.h"
#include "convexstitch/geometry/homography.h"
#include "convexstitch/geometry/normalization.h"
#include "convexstitch/estimation/estimate_homography.h"
#include "convexstitch/estimation/gnc.h"
#include "convexstitch/estimation/guard.h"
#include "convexstitch/estimation/lo_ransac.h"
