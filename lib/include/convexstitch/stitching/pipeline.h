// The stitching pipeline: image files -> panoramas, with an honest report. Stitch runs the
// stages of stages.h in order; ToStageOptions gives the options it runs them with.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/estimation/estimate_homography.h"
#include "convexstitch/features/features.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/stitching/alignment.h"
#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"
#include "convexstitch/stitching/memory_plan.h"
#include "convexstitch/stitching/pair_generator.h"
#include "convexstitch/stitching/stages.h"

namespace convexstitch {

struct StitchOptions {
  // Features are detected on a copy of about this many megapixels (registration resolution).
  double work_megapixels = 0.6;
  // Inputs whose header declares more pixels than this are left out before any pixel is
  // decoded, with the declared size in the reason (LoadImageOptions::max_input_megapixels);
  // 0 = no limit. Larger inputs below it are decoded for registration in bounded strips.
  double max_input_megapixels = kDefaultMaxInputMegapixels;
  // At most 2000 SIFT features per image: brute-force matching of all pairs costs
  // O(features^2) per pair, and 8000 features made matching 90% of the run time on a
  // 6-image set (docs/benchmarks.md) without improving the alignment.
  FeatureOptions features{.max_features = 2000};
  // Optional feature masks: empty = none; else one path per input ("" = no mask for that
  // image). A mask is an image file of the input's (upright) size whose channel 0 is > 0.5
  // where features may be detected (e.g. not on a moving crowd or a watermark). It is resized
  // with the image to the registration resolution (area averaging, then the 0.5 threshold).
  // An unreadable mask, or one of another size, leaves its image out with the reason
  // "mask PATH: ..." (for the size: "mask PATH is WxH px but the image is WxH px"). Stitch
  // throws PreconditionError if the size of the list is neither 0 nor that of the inputs.
  std::vector<std::string> mask_paths;
  // The kd-forest (one per image, seeded per image from `seed`, built once and searched by
  // every pair that matches against that image) with 128 checks: ~99.9 % of the exact
  // ratio-test matches at 2000 features for about half the brute-force time (64 checks, 99.5 %,
  // moved a synthetic planar set's frame error from < 1 px to 1.1 px). Its kd_forest.seed
  // must stay at its default (Validate rejects other values).
  MatchOptions matching{.matcher = MatcherKind::kKdForest, .kd_forest = {.checks = 128}};
  // 0 = match all pairs; k > 0 = only pairs at most k apart in file order (long sequences).
  int match_neighbors = 0;
  // 0 = match every pair (within match_neighbors). m > 0: when that would match more than
  // m x (loaded images) pairs - without match_neighbors, for more than 2m + 1 images - only
  // the pairs SelectCandidatePairs chooses are matched (Brown & Lowe 2007, Sec. 4: each image
  // with its m best candidates by k-nearest-neighbour votes), intersected with the
  // match_neighbors window if set: at most m x (loaded images) pairs, so no stage is quadratic
  // in the image count. Smaller sets match every pair as before. Must be >= 0.
  int match_candidates = 6;
  // The candidate selection's other parameters. Its num_candidates (set from
  // match_candidates) and kd_forest.seed (derived from seed) must stay at their defaults
  // (Validate rejects other values).
  CandidatePairOptions candidate_pairs;
  // Pairwise geometry (default: M-estimator+ConvexDLT). Its lo_ransac.seed (derived per pair
  // from seed) and image1 (set per pair) must stay at their defaults (Validate rejects others).
  // The final refit is off here (refit_iterations = 0; the estimator's default is one gated
  // round): with it the golden panoramas change (roofs and graf, measured at 9fe1afa with the
  // gate; ungated at d11bd5b: roofs 1376x803 -> 1376x802, graf 1729x962 -> 1729x963, arches
  // 4 samples), and its accuracy for the pipeline, whose bundle adjustment refines every pair
  // again, has not been measured against truth.
  HomographyEstimationOptions estimation{.refit_iterations = 0};
  // Pairs with confidence num_inliers / (8 + 0.3 num_matches) below this are rejected.
  double min_pair_confidence = 1.0;
  AlignmentOptions alignment;
  // Projection; unset = plane for the planar model, spherical for the rotation model.
  std::optional<ProjectionKind> projection;
  // Compositing choices (blend, seams, gains, crop, tiles). Its threads and memory are not
  // options: Stitch lends compositing its ThreadPool and the memory plan's compose share
  // (ComposeResources). Its fixed_gains must stay empty: fixed gains are per panorama
  // (PanoramaAlignment::fixed_gains, for ComposeAlignment).
  ComposeOptions compose;
  // Canvas budget: a component whose canvas exceeds this many megapixels is not rendered.
  double max_megapixels = 250.0;
  // Threads of the one ThreadPool that Stitch makes and hands to every stage. Results are
  // bit-identical for every value.
  int num_threads = 1;
  std::uint64_t seed = kDefaultSeed;
  // Memory of the whole stitch, MB (>= 64), shared between the stages by the MemoryPlan
  // (memory_plan.h; reported in StitchResult::memory_plan): a quarter bounds the registration
  // images decoded and searched for features at once; an eighth may keep all inputs' decoded
  // codes for compositing (8/16-bit files; each file is then decoded once), else compositing
  // reads the inputs through a cache of the strips one row of tiles needs (at most a quarter);
  // a sixteenth may keep the seam stage's previews; what the inputs leave bounds the tiles
  // rendered at once and picks the fine/coarse multi-band split. The registration copies and
  // features are held in memory, and so is the output when no sink is given.
  double memory_budget_mb = 1024.0;
  // Stop after alignment and planning: no panorama is composed (StitchPanorama::rendered
  // stays false, status_message "not composed (align_only)"); the result is ok when a panorama
  // was planned. StitchResult::alignment then holds what ComposeAlignment needs to render it.
  bool align_only = false;
  bool Validate(std::string* why) const;
};

struct StitchInputReport {
  std::string path;
  ImageSize size;
  bool used = false;
  std::string reason;  // Why not used (unreadable, no accepted pair, dropped by the guard...).
  int num_features = 0;
  int orientation = 0;  // LoadedInput::orientation: EXIF 1..8 applied; 0 = not loaded.
  // Decoded for registration in bounded strips (an input too large for its share of the
  // budget), not whole.
  bool decoded_in_strips = false;
  // LoadedInput::exif_focal: the EXIF focal length in pixels of the upright full-resolution
  // image (0 = none), the rotation model's prior; how it was derived or why the tags were
  // ignored ("" = no focal tags).
  double exif_focal_px = 0.0;
  std::string exif_focal_note;
  // Problems that did not stop its use (LoadImageResult::warnings).
  std::vector<std::string> warnings;
};

// StitchPairReport: stages.h (MatchPairs).

struct StitchPanorama {
  std::string name;         // "" for the first component, then ".1", ".2", ... suffixes.
  std::vector<int> images;  // Input indices, in input order.
  AlignmentResult alignment;
  PanoramaMapping mapping;  // Cameras in the order of `images`.
  ComposeResult composed;   // The rendered panorama (with alpha).
  // Memory of the full-resolution inputs while compositing, MB: the codes kept from loading
  // (inputs_kept) or the bound of the decoded-pixel cache that compositing reads them through.
  double inputs_mb = 0.0;
  bool inputs_kept = false;
  // The memory plan's part for this panorama (inputs_mb and inputs_kept above are its
  // inputs_mb and inputs_kept), set when it reached compositing.
  PanoramaMemoryPlan memory;
  // MB of input pixels decoded from the files while compositing (0 with kept inputs): about
  // three passes' worth (seams, pass 1, pass 2) when the cache holds a row of tiles' strips;
  // more means strips were evicted and decoded again (a budget too small for the canvas).
  double inputs_decoded_mb = 0.0;
  // Basic metadata for the output file (string attributes, e.g. {"Make", "..."}): those of the
  // panorama's reference image (images[alignment.reference_image]) plus
  // {"Software", "convexstitch"}.
  std::vector<std::pair<std::string, std::string>> metadata;
  // Typed metadata for the output file (ImageWriterOptions::attributes, written before
  // `metadata`): the reference image's LoadImageResult::attributes (EXIF, GPS, IPTC, XMP
  // fields, ICC profile; its Orientation 1, as the panorama is upright). Its ICC profile is
  // left out, with a warning, when it is for grey data and the panorama is RGB (grey and RGB
  // inputs mixed) or the other way round.
  std::vector<ImageAttribute> attributes;
  // The input (index into StitchResult::inputs) whose ICC profile `attributes` carry, -1 for
  // none.
  int icc_profile_image = -1;
  // True if the panorama's images do not all carry the same ICC profile (a missing profile
  // counts as one): the panorama carries the reference image's and converts no colours.
  bool icc_profiles_differ = false;
  // Problems that did not stop the panorama, one sentence each (e.g. different ICC profiles).
  std::vector<std::string> warnings;
  std::string status_message;
  bool rendered = false;
};

// PairSelection (StitchResult::pair_selection): pair_generator.h.

struct StitchStageTiming {
  std::string stage;
  double seconds = 0.0;
};

struct StitchResult {
  Status status = Status::kInvalidInput;
  std::string message = "Stitch() was not called.";
  std::vector<StitchInputReport> inputs;
  std::vector<StitchPairReport> pairs;  // The pairs matched, in increasing (a, b) order.
  // One per entry of `pairs`: its verified matches (input indices, full-resolution upright
  // pixels) where accepted or rejected only for low confidence (PairMatches::weak), else empty
  // (MatchPairsResult::matches); empty after
  // ComposeAlignment.
  std::vector<PairMatches> pair_matches;
  // How `pairs` were chosen (StitchOptions::match_candidates).
  PairSelection pair_selection = PairSelection::kAllPairs;
  std::vector<StitchPanorama> panoramas;
  std::vector<StitchStageTiming> timings;
  // How the memory budget was shared (computed once the inputs' headers are read; each
  // panorama's part is StitchPanorama::memory).
  MemoryPlan memory_plan;
  // The alignment stages' plain value: per component its images, alignment, mapping, canvas
  // and metadata (the same as in `panoramas`), and the inputs' paths and sizes. Everything
  // compositing needs besides the pixels, e.g. to compose again later.
  StitchAlignment alignment;
  bool ok() const { return status == Status::kOk; }
};

// StitchProgress: stages.h.

// Destination of the panoramas: called once per component just before it is composed (with
// its name, images and mapping filled in); returns the sink that receives its rows (owned by
// the caller and alive until Stitch returns), or nullptr to keep the panorama in memory in
// StitchPanorama::composed.panorama. A sink that fails makes that panorama's composition fail
// with the sink's message (kIoError).
using StitchSinkFactory = std::function<PanoramaSink*(const StitchPanorama& panorama)>;

// Loads, matches, aligns and composes `image_paths`. Every connected component of two or more
// images becomes a panorama. Expected failures (unreadable files, no overlap, canvas over
// budget) are statuses with messages; partial success keeps the panoramas that worked.
// `progress` may cancel (stages.h, core/progress.h): the stages stop at their next check
// (between images, pairs, bundle-adjustment iterations and rows of tiles, so within a fraction
// of a second), nothing is rendered, the sinks are left unfinished (a file sink then removes
// its temporary: no file) and the status is kCancelled.
StitchResult Stitch(const std::vector<std::string>& image_paths,
                    const StitchOptions& options = {},
                    const StitchProgress& progress = {},
                    const StitchSinkFactory& sinks = {});

// The same for inputs that are files or pixels in the caller's memory (StitchInput, stages.h;
// e.g. arrays from Python). A view is read in place, never copied (except once to turn it
// upright when its orientation is not 1), and gives the same panorama as a file of the same
// pixels (the same registration copy, memory plan and compositing reads). The views' memory
// must stay valid until Stitch returns. Their report paths are StitchInput::path, or
// "memory:<index>".
StitchResult Stitch(const std::vector<StitchInput>& inputs,
                    const StitchOptions& options = {},
                    const StitchProgress& progress = {},
                    const StitchSinkFactory& sinks = {});

// Composes the planned panoramas of `alignment` (e.g. read back from a project file) from its
// inputs' files, without matching or aligning again: the inputs are opened, planned and loaded
// as Stitch does with `options` (so that compositing gets the same kept codes, previews and
// memory shares, and the output is byte-identical to Stitch's with the same compose options),
// each panorama's metadata made again from its reference image. A panorama whose inputs are not
// loaded, or not of the sizes in `alignment`, is not rendered (kIoError). Throws
// PreconditionError for invalid options or an image index out of range.
StitchResult ComposeAlignment(const StitchAlignment& alignment,
                              const StitchOptions& options,
                              const StitchProgress& progress = {},
                              const StitchSinkFactory& sinks = {});

// The options of each stage as Stitch derives them from `options` (which should be valid):
// the pair generators' from match_neighbors, match_candidates, candidate_pairs and seed, the
// matcher's from matching, estimation, min_pair_confidence and seed.
struct StitchStageOptions {
  LoadOptions load;
  PairSelectionOptions pairs;
  MatchPairsOptions match;
  AlignmentOptions alignment;
  PlanPanoramaOptions plan;
  ComposeOptions compose;
};
StitchStageOptions ToStageOptions(const StitchOptions& options);

}  // namespace convexstitch
