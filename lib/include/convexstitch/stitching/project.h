// A stitch project: what a run decided (options, inputs, accepted pairs, per panorama its
// alignment, mapping and canvas), a plain value that a file format (the CLI's JSON, app/
// project_json.h) saves and reads back, and that ComposeAlignment (pipeline.h) renders again
// without matching or aligning. The library holds no serializer: JSON is the app's business
// (docs/architecture.md "Third-party dependencies").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/stitching/pipeline.h"
#include "convexstitch/stitching/stages.h"

namespace convexstitch {

// The format version this library writes and reads; a reader refuses newer ones.
inline constexpr int kProjectFormatVersion = 1;

struct ProjectInput {
  std::string path;  // As given to Stitch (a file format may store it relative to itself).
  ImageSize size;    // Full resolution, upright; 0 x 0 where not loaded.
  // EXIF orientation 1..8 of the file (StitchInputReport::orientation: size and every pixel
  // coordinate of the project are of the upright image); 0 = not known.
  int orientation = 0;
  std::string content_hash;  // Of the file's bytes (the writer's choice, e.g. FNV-1a hex); "".
};

// A project keeps at most this many of an accepted pair's distinct inliers (evenly spaced over
// the estimator's list, so deterministic): enough control points for Hugin's optimizer (a few
// dozen per pair) at about 14 kB of the CLI's indented JSON per pair.
inline constexpr int kProjectMaxInliersPerPair = 100;

// Inlier correspondences of an accepted pair, in full-resolution upright pixels of each image
// (PairMatches::inliers_a / inliers_b): the control points of a Hugin export.
struct ProjectPairInliers {
  Points2 points_a;  // points_a[k] in image_a matches points_b[k] in image_b.
  Points2 points_b;
};

struct ProjectPanorama {
  // Its images, alignment (model, reference, cameras), mapping and canvas; `metadata` is not
  // part of a project (ComposeAlignment makes it again from the reference image's file).
  PanoramaAlignment alignment;
  // Per image, per channel: the gains of the stitch run's compositing (empty if not composed).
  // Compositing estimates them again unless they are copied into alignment.fixed_gains (compose
  // --keep-gains).
  std::vector<std::vector<double>> gains;
};

struct StitchProject {
  int format_version = kProjectFormatVersion;
  std::string program_version;  // FullVersion() of the writer.
  // Every option of the run (Validate()d by the reader), so that a render is reproducible from
  // the project alone. num_threads does not change the result.
  StitchOptions options;
  std::vector<ProjectInput> inputs;     // Every input, in input order.
  std::vector<StitchPairReport> pairs;  // The accepted pairs (reason empty).
  // One per entry of `pairs` (at most kProjectMaxInliersPerPair each), or empty: a project
  // without them (files written before they were stored) has no control points.
  std::vector<ProjectPairInliers> pair_inliers;
  std::vector<ProjectPanorama> panoramas;  // One per component, as StitchResult::alignment.
};

// The project of a finished (or align_only) Stitch run with `options`: the inputs' paths,
// sizes and orientations, the accepted pairs with their inliers (StitchResult::pair_matches,
// capped at kProjectMaxInliersPerPair), the panoramas. Content hashes are left for the caller
// (the library does not read the files again).
StitchProject MakeStitchProject(const StitchResult& result, const StitchOptions& options);

// The alignment that ComposeAlignment renders: inputs with `paths` (one per project input,
// e.g. resolved against the project file's folder) and the project's sizes, and its panoramas.
// Throws PreconditionError if `paths` has another size than project.inputs.
StitchAlignment ToStitchAlignment(const StitchProject& project,
                                  const std::vector<std::string>& paths);

}  // namespace convexstitch
