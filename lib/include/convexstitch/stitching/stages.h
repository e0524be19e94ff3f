// The stitching pipeline's stages, each a public function with its own options and result
// (Stitch, pipeline.h, calls them in this order; each can be called and tested alone):
//
//   OpenInputs -> PlanMemory -> LoadAndDetect        load at full resolution, detect features
//   ChoosePairSelection -> PairGenerator::Generate   the pairs to match (pair_generator.h)
//   MatchPairs                                       match, estimate, confidence per pair
//   FindComponents                                   connected components of accepted pairs
//   per component:
//     AlignPanorama                                  align, guard every warp, drop, repeat
//     MakePanoramaMetadata                           what the output inherits
//     PlanPanorama                                   projection, mapping, canvas, budget
//     GatherComposeInputs -> PlanPanoramaMemory -> ComposePanorama
//
// Resources are arguments: the threads as a ThreadPool (core/thread_pool.h) that every stage
// shares, the memory as the MemoryPlan (memory_plan.h). The alignment stages produce a plain
// value, StitchAlignment (one PanoramaAlignment per panorama), which holds everything that
// compositing needs besides the pixels: the natural place to save a run and resume it.
// The load stage's result, on the other hand, holds runtime handles (open files, kept pixels).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "convexstitch/core/image_size.h"
#include "convexstitch/core/progress.h"
#include "convexstitch/core/thread_pool.h"
#include "convexstitch/estimation/estimate_homography.h"
#include "convexstitch/features/features.h"
#include "convexstitch/io/exif_focal.h"
#include "convexstitch/io/image_attribute.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/alignment.h"
#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"
#include "convexstitch/stitching/memory_plan.h"
#include "convexstitch/stitching/pair_generator.h"

namespace convexstitch {

// Progress callback: stage name, items done, items total. Called from the calling thread. It
// may cancel (return false, or ProgressCallback::Cancel from any thread; core/progress.h):
// every stage checks between its items (images, pairs, bundle-adjustment iterations, rows of
// tiles) and stops; Stitch then returns Status::kCancelled and renders nothing.
using StitchProgress = ProgressCallback;

// ---------------------------------------------------------------------------------------
// Loading and feature detection.

struct LoadOptions {
  // Features are detected on a copy of about this many megapixels (registration resolution).
  double work_megapixels = 0.6;
  // Inputs whose header declares more pixels than this are left out before any pixel is
  // decoded (LoadImageOptions::max_input_megapixels); 0 = no limit.
  double max_input_megapixels = kDefaultMaxInputMegapixels;
  FeatureOptions features{.max_features = 2000};
  // Optional feature masks: empty = none; else one path per input ("" = no mask for that
  // image), as StitchOptions::mask_paths.
  std::vector<std::string> mask_paths;
  bool Validate(std::string* why) const;
};

// The input files, opened (headers read, no pixel decoded). Runtime handles: the sources are
// valid while `cache` lives, and compositing reads them through it.
struct OpenedInputs {
  std::vector<std::string> paths;
  // The decoded-pixel cache, bound kMinCacheMb until compositing sizes it per panorama.
  std::unique_ptr<ImageSourceCache> cache;
  std::vector<ImageSourceCache::OpenResult> sources;  // One per path.
  // One per path, or empty (all files): true for an input given as a view (StitchInput).
  std::vector<bool> from_view;
  // One per path: what PlanMemory needs.
  std::vector<InputHeader> Headers() const;
};
// Opens every path (unreadable files are reported by LoadAndDetect).
OpenedInputs OpenInputs(const std::vector<std::string>& paths);

// One input of the pipeline: an image file, or pixels in the caller's memory.
struct StitchInput {
  // The file; for a view, only its name in the report and messages ("" = "memory:<index>").
  std::string path;
  // Set: the pixels are read from here (ImageViewSource: in place when upright, never through
  // a file or the cache), and no file is opened. The memory must stay valid until Stitch
  // returns. Views have no metadata; their panorama gets only {"Software", "convexstitch"}.
  std::optional<ImageView> view;
};
// As above, for files and views; a view's source is an ImageViewSource, and an invalid view
// is reported by LoadAndDetect as an input that could not be loaded (its reason says why).
OpenedInputs OpenInputs(const std::vector<StitchInput>& inputs);

// One input after loading.
struct LoadedInput {
  std::string path;
  std::string error;  // Why it was not loaded (the loader's or the mask's message); "" = loaded.
  ImageSize size;     // Full resolution, upright.
  // The file's EXIF orientation 1..8 that made it upright (LoadImageResult::file_orientation;
  // 1 without a tag); 0 where not loaded.
  int orientation = 0;
  // Detected on the registration copy, keypoints in full-resolution pixels.
  ImageFeatures features;
  // Runtime handles: the full-resolution codes kept for compositing (MemoryPlan::keep_codes)
  // or null (read again through the cache), and the seam stage's preview (the registration
  // copy averaged over 2 x 2 blocks, in the file's sample type; MemoryPlan::keep_previews)
  // or null.
  std::shared_ptr<const CodedImageSource> codes;
  std::shared_ptr<const CodedImageSource> preview;
  // What a panorama's output may inherit (LoadImageResult::metadata, ::attributes), and the
  // file's channel count.
  std::vector<std::pair<std::string, std::string>> metadata;
  std::vector<ImageAttribute> attributes;
  int channels = 0;
  bool decoded_in_strips = false;     // LoadImageResult::decoded_in_strips.
  std::vector<std::string> warnings;  // LoadImageResult::warnings.
  // LoadImageResult::exif_focal: the EXIF focal length in full-resolution pixels of the
  // upright image (`size`), the rotation model's prior (AlignPanorama).
  ExifFocal exif_focal;
  bool ok() const { return error.empty(); }
};

struct LoadResult {
  std::vector<LoadedInput> inputs;  // One per path.
  OpenedInputs files;               // The opened files, for compositing.
  int NumLoaded() const;
  std::vector<bool> Loaded() const;  // Per input: ok() (FindComponents' input).
  // Per input: its features, null where not loaded (PairGenerator's input).
  std::vector<const ImageFeatures*> Features() const;
  std::vector<ImageSize> Sizes() const;  // Per input (0 x 0 where not loaded).
  // Per input: exif_focal.focal_px, 0 where none or not loaded (AlignPanorama's priors).
  std::vector<double> ExifFocalsPx() const;
};

// Loads every input with `plan` (PlanMemory of files.Headers()): decoded and downscaled to the
// registration size in the file's sample type, at most plan.images_in_flight at once on
// `pool`, each within plan.decode_bound_mb; features detected (within its mask, if any);
// codes and previews kept as the plan says. Reports "load+features" (0 and n of n) through
// `progress`, and returns the freed heap to the system. Inputs opened from views load from
// memory (LoadImageView). When `progress` is cancelled, the images not begun are left out
// (reason "cancelled"). Throws PreconditionError for invalid
// options or a mask list of the wrong size.
LoadResult LoadAndDetect(OpenedInputs files,
                         const MemoryPlan& plan,
                         const LoadOptions& options,
                         ThreadPool& pool,
                         const StitchProgress& progress = {});

// The reason of inputs and pairs left out because the progress callback cancelled.
inline constexpr const char* kCancelledReason = "cancelled";

// ---------------------------------------------------------------------------------------
// Pairwise matching and estimation (the pairs come from a PairGenerator, pair_generator.h).

struct StitchPairReport {
  int image_a = 0, image_b = 0;
  int num_matches = 0, num_inliers = 0;
  double confidence = 0.0;
  bool accepted = false;
  std::string reason = {};  // Rejection reason (guard, low confidence, estimator status).
};

struct MatchPairsOptions {
  // The kd-forest with 128 checks (as StitchOptions::matching): one FeatureIndex per image
  // searched by a pair (its second image), built once for all its pairs. kd_forest.seed is
  // derived per image from `seed` and must stay at its default.
  MatchOptions matching{.matcher = MatcherKind::kKdForest, .kd_forest = {.checks = 128}};
  // Pairwise geometry. lo_ransac.seed (derived per pair from `seed`) and image1 (the pair's
  // first image size) are set per pair and must stay at their defaults. The final refit is off
  // in the pipeline (see StitchOptions::estimation).
  HomographyEstimationOptions estimation{.refit_iterations = 0};
  // Pass each match's Lowe ratio to the estimator (PROSAC + SPRT seeding, issue 18). On by
  // default since 2026-12-24: the outputs of arches, roofs, graf (the goldens), DFM and the
  // synthetic rotation and planar sets are byte-identical with and without it; on budapest one
  // pair's inliers change (578 -> 542 of its matches) and the alignment RMS moves 2.259 ->
  // 2.262 px. (Measured before the per-image kd-forests, at d11bd5b, it changed roofs; the
  // goldens regenerated since are the same either way.)
  bool use_match_quality = true;
  // Pairs with confidence num_inliers / (8 + 0.3 num_matches) below this are rejected.
  double min_pair_confidence = 1.0;
  std::uint64_t seed = kDefaultSeed;
  bool Validate(std::string* why) const;
};

struct MatchPairsResult {
  std::vector<StitchPairReport> reports;  // One per pair, in the order given.
  // One per pair: the verified matches (input indices) where reports[k].accepted, and where
  // the pair was rejected only for its confidence (the estimator succeeded; weak = true: a weak
  // constraint of the alignment, AlignPanorama), else empty.
  std::vector<PairMatches> matches;
};

// Matches the features of each pair (a, b) of `inputs` (both loaded), estimates its
// homography and confidence; the pairs run in parallel on `pool`, each with seeds of its own
// (results do not depend on the order or thread). Reports "match" (0 and n of n pairs). When
// `progress` is cancelled, the pairs not begun are reported rejected with reason "cancelled".
// Throws PreconditionError for invalid options or a pair of unloaded or out-of-range images.
MatchPairsResult MatchPairs(const std::vector<LoadedInput>& inputs,
                            const std::vector<std::pair<int, int>>& pairs,
                            const MatchPairsOptions& options,
                            ThreadPool& pool,
                            const StitchProgress& progress = {});

// ---------------------------------------------------------------------------------------
// Connected components.

// An input left out, and why (the sentence of StitchInputReport::reason).
struct InputRejection {
  int image = 0;
  std::string reason;
};

struct ComponentsResult {
  // The connected components of two or more loaded images, each in increasing index order,
  // sorted (lexicographically, hence by lowest index).
  std::vector<std::vector<int>> components;
  // Loaded images without an accepted pair: "no accepted overlap with any other image".
  std::vector<InputRejection> isolated;
};

// Components of the graph of `loaded` images (one flag per input) whose edges are the accepted
// pairs. Throws PreconditionError for an accepted pair out of range.
ComponentsResult FindComponents(const std::vector<bool>& loaded,
                                const std::vector<StitchPairReport>& pairs);

// ---------------------------------------------------------------------------------------
// Alignment of one component.

struct AlignPanoramaResult {
  std::vector<int> images;  // The component's images that are kept, in input order.
  // Of the last alignment run: cameras in the order of the images it aligned (`images`, unless
  // the attempts ran out while dropping images).
  AlignmentResult alignment;
  // Images whose global warp maps their frame to a non-convex or flipped region.
  std::vector<InputRejection> dropped;
  std::vector<double> attempt_seconds;  // Wall time of each AlignImages run (and its set-up).
  // "" when ok(), else why not ("fewer than 2 images left after the guard" or
  // "alignment failed: " + AlignmentResult::message).
  std::string message;
  bool ok() const { return message.empty(); }
};

// Aligns `component` (input indices) with the accepted pairs among them (`matched`, from
// MatchPairs) and, as weak pairs, those rejected only for low confidence, then checks every image's
// final planar warp; images that fail are dropped and the rest aligned again (dropping may
// disconnect it), at most 8 runs. `sizes` holds every input's size (LoadResult::Sizes()).
// `progress`: AlignImages' (bundle-adjustment iterations).
AlignPanoramaResult AlignPanorama(const std::vector<int>& component,
                                  const std::vector<ImageSize>& sizes,
                                  const MatchPairsResult& matched,
                                  const AlignmentOptions& options,
                                  const StitchProgress& progress = {});
// As above, with every input's focal-length prior in pixels (LoadResult::ExifFocalsPx(); 0 =
// none; empty = none), passed to AlignImages for the images aligned. `component_alignment`
// (optional): what AlignImages returns for all of `component` with `options` and these priors,
// already at hand (AlignmentResult::other_model of an auto run over the same images); the first
// attempt takes it instead of aligning (no attempt_seconds entry for it), the guard as always.
AlignPanoramaResult AlignPanorama(const std::vector<int>& component,
                                  const std::vector<ImageSize>& sizes,
                                  const std::vector<double>& focal_priors_px,
                                  const MatchPairsResult& matched,
                                  const AlignmentOptions& options,
                                  const StitchProgress& progress = {},
                                  const AlignmentResult* component_alignment = nullptr);

// ---------------------------------------------------------------------------------------
// The output's metadata.

struct PanoramaMetadata {
  // String attributes: the reference image's LoadImageResult::metadata, with
  // {"Software", "convexstitch"} instead of its own.
  std::vector<std::pair<std::string, std::string>> metadata;
  // Typed attributes: the reference image's LoadImageResult::attributes without Software;
  // its ICC profile only if it is for the panorama's colours (grey or RGB).
  std::vector<ImageAttribute> attributes;
  int icc_profile_image = -1;         // The input whose ICC profile `attributes` carry, or -1.
  bool icc_profiles_differ = false;   // Not all images carry the same profile (none counts).
  std::vector<std::string> warnings;  // One sentence each (profiles left out or differing).
};

// The metadata of a panorama of `images` (input indices, non-empty) whose reference is
// images[reference_image] (images[0] if out of range). No timestamp: outputs stay
// byte-identical across runs. No colour is converted.
PanoramaMetadata MakePanoramaMetadata(const std::vector<int>& images,
                                      int reference_image,
                                      const std::vector<LoadedInput>& inputs);

// ---------------------------------------------------------------------------------------
// The canvas.

struct PlanPanoramaOptions {
  // Unset = plane for the planar model, spherical for the rotation model.
  std::optional<ProjectionKind> projection;
  // A canvas of more megapixels than this is not rendered. > 0.
  double max_megapixels = 250.0;
  // Render scale, finite and > 0: the surface scale (output px per surface unit) is this times
  // the model's (1 for planar, the median focal length for rotation), so the panorama is about
  // `scale` times as wide and high, of the same geometry (compose --scale).
  double scale = 1.0;
  bool Validate(std::string* why) const;
};

struct PlanPanoramaResult {
  bool ok = false;
  // kOk; kOverBudget for a canvas over max_megapixels; the canvas' status when it could not
  // be computed; kInvalidOptions for a projection the model does not support.
  Status status = Status::kInvalidInput;
  std::string message;      // Why not ok.
  PanoramaMapping mapping;  // Filled unless the alignment failed.
  CanvasBounds canvas;      // Set when ok.
};

// The mapping of an aligned panorama (`image_sizes`: its images', in the order of
// alignment.cameras): plane at scale 1 for the planar model, else the projection at the median
// focal length (either times options.scale); then its canvas (ComputeCanvas) and the canvas
// budget.
PlanPanoramaResult PlanPanorama(const AlignmentResult& alignment,
                                const std::vector<ImageSize>& image_sizes,
                                const PlanPanoramaOptions& options);

// ---------------------------------------------------------------------------------------
// The alignment of a run: a plain value (std, Eigen and library value types only; no handle of
// a file or a cache), everything that compositing needs besides the inputs' pixels.

struct AlignmentInput {
  std::string path;
  ImageSize size;  // 0 x 0 where not loaded.
};

struct PanoramaAlignment {
  std::string name;         // "" for the first component, then ".1", ".2", ...
  std::vector<int> images;  // Input indices, in input order.
  AlignmentResult alignment;
  PanoramaMapping mapping;  // Cameras in the order of `images`.
  CanvasBounds canvas;      // Where it is rendered (before any crop).
  PanoramaMetadata metadata;
  bool planned = false;        // Aligned, mapped and within the canvas budget: composable.
  std::string status_message;  // Why not planned ("" when planned).
  // Gains that ComposePanorama applies instead of estimating them (ComposeOptions::
  // fixed_gains: per image of `images`, per colour channel), e.g. a project's saved gains for
  // new frames of the same rig; empty (what Stitch leaves) = as the compose options say.
  std::vector<std::vector<double>> fixed_gains;
  // Why not planned, as a status: of the model chosen first (kOverBudget for a canvas over the
  // budget, kNoConsensus for an alignment that failed; Stitch then tried the other model, see
  // StitchOptions::alignment); kOk when planned. Not stored in a project.
  Status plan_status = Status::kOk;
};

// `panorama` (aligned, e.g. read from a project) planned again with `options` (another
// projection, a render scale; PlanPanorama on its alignment and mapping.image_sizes): its
// mapping, canvas, planned and status_message replaced, the rest kept. Throws
// PreconditionError for invalid options or a panorama whose alignment failed.
PanoramaAlignment ReplanPanorama(PanoramaAlignment panorama, const PlanPanoramaOptions& options);

struct StitchAlignment {
  std::vector<AlignmentInput> inputs;        // Every input, in input order.
  std::vector<PanoramaAlignment> panoramas;  // One per component.
};

// ---------------------------------------------------------------------------------------
// Compositing of one panorama.

// The runtime handles compositing reads one panorama's inputs from (GatherComposeInputs).
struct ComposeInputs {
  std::vector<const ImageSource*> sources;   // Kept codes or cached file sources.
  std::vector<const ImageSource*> previews;  // Null entries: no preview.
  ImageSourceCache* cache = nullptr;
  std::string error;  // Why the inputs cannot be read ("" = ok).
  bool ok() const { return error.empty(); }
};

// The sources of `images` (input indices) in `load`: the kept codes, else the opened files
// (which must still have the size they were loaded with), and their previews. Valid while
// `load` lives.
ComposeInputs GatherComposeInputs(LoadResult& load, const std::vector<int>& images);

// The per-panorama part of `plan` (MemoryPlan::ForPanorama): with kept codes none to compute,
// else the input strips that the busiest row of tiles reads for these inputs and canvas, with
// `options` (the strips do not depend on the thread count). `options` must leave num_threads
// and memory_budget_mb at their defaults (they come from the caller's pool and `plan`).
PanoramaMemoryPlan PlanPanoramaMemory(const MemoryPlan& plan,
                                      const ComposeInputs& inputs,
                                      const PanoramaAlignment& panorama,
                                      const ComposeOptions& options);

struct ComposePanoramaResult {
  ComposeResult composed;  // The panorama in composed.panorama when no sink was given.
  // MB of input pixels decoded from the files while compositing (0 with kept inputs).
  double inputs_decoded_mb = 0.0;
  bool rendered = false;
  std::string status_message;  // "ok", or "compositing failed: " + the compositor's message.
};

// Composes a planned panorama from `inputs` into `sink` (null: in memory), with the cache
// bounded by memory.inputs_mb, the compositor by memory.compose_mb and the threads of `pool`,
// and the panorama's fixed_gains if it has any (over options.fixed_gains).
// `options` must leave num_threads and memory_budget_mb at their defaults. `progress` gets the
// rows of tiles of both passes (ComposeResources::progress). Throws PreconditionError for a
// panorama that is not planned or inputs that do not match it.
ComposePanoramaResult ComposePanorama(const ComposeInputs& inputs,
                                      const PanoramaAlignment& panorama,
                                      const PanoramaMemoryPlan& memory,
                                      const ComposeOptions& options,
                                      ThreadPool& pool,
                                      PanoramaSink* sink,
                                      const StitchProgress& progress = {});

}  // namespace convexstitch
