// Stitch: the stages of stages.h in order, and the report they add up to.
#include "convexstitch/stitching/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <utility>

#include "convexstitch/core/rng.h"

namespace convexstitch {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Derives the candidate selection's kd-forest seed from StitchOptions::seed.
constexpr std::uint64_t kCandidateSeedSalt = 0x63616E6469646174ULL;  // "candidat"

// The message naming the StitchOptions field that sets a derived nested field.
bool DerivedField(std::string* why, const char* field, const char* from) {
  if (why != nullptr) {
    *why = std::string("StitchOptions::") + field +
           " is set by Stitch from StitchOptions::" + from + "; leave it at its default";
  }
  return false;
}

// The nested fields that Stitch derives from its own must stay at their defaults.
bool ValidateDerivedFields(const StitchOptions& o, std::string* why) {
  const CandidatePairOptions candidates;
  if (o.candidate_pairs.num_candidates != candidates.num_candidates) {
    return DerivedField(why, "candidate_pairs.num_candidates", "match_candidates");
  }
  if (o.candidate_pairs.kd_forest.seed != candidates.kd_forest.seed) {
    return DerivedField(why, "candidate_pairs.kd_forest.seed", "seed");
  }
  if (o.matching.kd_forest.seed != KdForestOptions{}.seed) {
    return DerivedField(why, "matching.kd_forest.seed", "seed");
  }
  if (o.estimation.lo_ransac.seed != LoRansacOptions{}.seed) {
    return DerivedField(why, "estimation.lo_ransac.seed", "seed");
  }
  if (o.estimation.image1) {
    return DerivedField(why, "estimation.image1", "the image sizes (per pair)");
  }
  return true;
}

// The inputs' part of the report after loading.
void ReportInputs(const LoadResult& load, StitchResult* result) {
  for (std::size_t i = 0; i < load.inputs.size(); ++i) {
    const LoadedInput& loaded = load.inputs[i];
    StitchInputReport& in = result->inputs[i];
    in.warnings = loaded.warnings;
    in.decoded_in_strips = loaded.decoded_in_strips;
    if (!loaded.ok()) {
      in.reason = loaded.error;
      continue;
    }
    in.size = loaded.size;
    in.num_features = loaded.features.size();
    in.orientation = loaded.orientation;
    in.exif_focal_px = loaded.exif_focal.focal_px;
    in.exif_focal_note = loaded.exif_focal.note;
    result->alignment.inputs[i].size = loaded.size;
  }
}

// One alignment of component `c` with `options`, its metadata, and planned; the guard's drops
// in *dropped.
PanoramaAlignment AlignAndPlan(std::size_t c,
                               const std::vector<int>& component,
                               const LoadResult& load,
                               const MatchPairsResult& matched,
                               const AlignmentOptions& options,
                               const PlanPanoramaOptions& plan,
                               const StitchProgress& progress,
                               std::vector<InputRejection>* dropped,
                               StitchResult* result,
                               const AlignmentResult* component_alignment = nullptr) {
  PanoramaAlignment pano;
  if (c > 0) pano.name = std::string(".").append(std::to_string(c));  // "" for the first.
  AlignPanoramaResult aligned = AlignPanorama(component, load.Sizes(), load.ExifFocalsPx(), matched,
                                              options, progress, component_alignment);
  for (double seconds : aligned.attempt_seconds) result->timings.push_back({"align", seconds});
  *dropped = aligned.dropped;
  pano.images = aligned.images;
  pano.alignment = std::move(aligned.alignment);
  if (!pano.images.empty()) {
    pano.metadata = MakePanoramaMetadata(pano.images, pano.alignment.reference_image, load.inputs);
  }
  if (!aligned.ok()) {
    pano.status_message = aligned.message;
    pano.plan_status = Status::kNoConsensus;
    return pano;
  }
  std::vector<ImageSize> sizes;
  for (int i : pano.images) sizes.push_back(load.inputs[i].size);
  PlanPanoramaResult planned = PlanPanorama(pano.alignment, sizes, plan);
  pano.mapping = std::move(planned.mapping);
  pano.canvas = planned.canvas;
  pano.planned = planned.ok;
  pano.status_message = planned.message;
  pano.plan_status = planned.status;
  return pano;
}

// The fallback of a model that cannot be rendered: rotation for the planar and affine models.
MotionModel OtherModel(MotionModel model) {
  return model == MotionModel::kRotation ? MotionModel::kPlanar : MotionModel::kRotation;
}

// Component `c`: aligned (the guard's drops and the timings go to *result), its metadata, and
// planned. With the automatic model, a panorama that cannot be planned with the model chosen
// (a canvas over the budget, an alignment the guard left too few images of) is aligned again
// with the other model; only when that fails too is it not planned, with both attempts in
// status_message. The other model's fit of the whole component comes from the first alignment
// (AlignmentResult::other_model) when that kept every image; it is aligned again only if not.
PanoramaAlignment AlignComponent(std::size_t c,
                                 const std::vector<int>& component,
                                 const LoadResult& load,
                                 const MatchPairsResult& matched,
                                 const StitchStageOptions& stages,
                                 const StitchProgress& progress,
                                 StitchResult* result) {
  std::vector<InputRejection> dropped;
  PanoramaAlignment pano = AlignAndPlan(c, component, load, matched, stages.alignment, stages.plan,
                                        progress, &dropped, result);
  // A cancelled run tries no other model (its stages would only return kCancelled).
  if (!pano.planned && stages.alignment.auto_model && !progress.cancelled()) {
    const MotionModel first = pano.alignment.model;
    AlignmentOptions other = stages.alignment;
    other.auto_model = false;
    other.model = OtherModel(first);
    std::vector<InputRejection> other_dropped;
    const AlignmentResult* reuse = nullptr;
    if (pano.images == component && pano.alignment.other_model &&
        pano.alignment.other_model->model == other.model) {
      reuse = pano.alignment.other_model.get();
    }
    PanoramaAlignment second = AlignAndPlan(c, component, load, matched, other, stages.plan,
                                            progress, &other_dropped, result, reuse);
    const std::string first_name(MotionModelToString(first));
    const std::string second_name(MotionModelToString(other.model));
    if (second.planned) {
      second.alignment.model_reason = "auto: " + second_name + ", because the " + first_name +
                                      " model cannot be rendered (" + pano.status_message + "; " +
                                      pano.alignment.model_reason + ")";
      pano = std::move(second);
      dropped = std::move(other_dropped);
    } else {
      pano.status_message = first_name + " model (" + pano.alignment.model_reason +
                            "): " + pano.status_message + "; then the " + second_name +
                            " model: " + second.status_message;
    }
  }
  for (const InputRejection& drop : dropped) result->inputs[drop.image].reason = drop.reason;
  return pano;
}

// The report of a panorama before compositing.
StitchPanorama PanoramaReport(const PanoramaAlignment& aligned) {
  StitchPanorama pano;
  pano.name = aligned.name;
  pano.images = aligned.images;
  pano.alignment = aligned.alignment;
  pano.mapping = aligned.mapping;
  pano.metadata = aligned.metadata.metadata;
  pano.attributes = aligned.metadata.attributes;
  pano.icc_profile_image = aligned.metadata.icc_profile_image;
  pano.icc_profiles_differ = aligned.metadata.icc_profiles_differ;
  pano.warnings = aligned.metadata.warnings;
  pano.status_message = aligned.status_message;
  return pano;
}

// Composes planned panorama `c` of `count` into *pano (the sink from `sinks`; the timing in
// *result).
void ComposeComponent(int c,
                      int count,
                      const PanoramaAlignment& aligned,
                      LoadResult& load,
                      const ComposeOptions& options,
                      ThreadPool& pool,
                      const StitchProgress& progress,
                      const StitchSinkFactory& sinks,
                      StitchPanorama* pano,
                      StitchResult* result) {
  const auto start = Clock::now();
  const ComposeInputs inputs = GatherComposeInputs(load, aligned.images);
  if (!inputs.ok()) {
    pano->status_message = "compositing failed: " + inputs.error;
    pano->composed.status = Status::kIoError;
    pano->composed.message = inputs.error;
    return;
  }
  pano->memory = PlanPanoramaMemory(result->memory_plan, inputs, aligned, options);
  pano->inputs_mb = pano->memory.inputs_mb;
  pano->inputs_kept = pano->memory.inputs_kept;
  if (progress) progress("compose", c, count);
  PanoramaSink* sink = sinks ? sinks(*pano) : nullptr;
  ComposePanoramaResult composed =
      ComposePanorama(inputs, aligned, pano->memory, options, pool, sink, progress);
  pano->composed = std::move(composed.composed);
  pano->memory.tile_px = pano->composed.tile_px;
  pano->memory.concurrent_tiles = pano->composed.concurrent_tiles;
  pano->memory.fine_levels = pano->composed.fine_levels;
  pano->memory.tiles_peak_mb = pano->composed.estimated_peak_mb;
  pano->inputs_decoded_mb = composed.inputs_decoded_mb;
  result->timings.push_back({"compose", SecondsSince(start)});
  pano->status_message = composed.status_message;
  pano->rendered = composed.rendered;
  if (pano->rendered) {
    for (int i : aligned.images) result->inputs[i].used = true;
  }
}

constexpr const char* kNotComposedMessage = "not composed (align_only)";

// "" if every image of `images` is loaded with its size in `alignment`, else why not.
std::string CheckLoaded(const std::vector<int>& images,
                        const StitchAlignment& alignment,
                        const LoadResult& load) {
  for (int i : images) {
    CONVEXSTITCH_CHECK(i >= 0 && static_cast<std::size_t>(i) < load.inputs.size(),
                       "ComposeAlignment: image " + std::to_string(i) + " out of range");
    const LoadedInput& in = load.inputs[i];
    if (!in.ok()) return in.path + ": " + in.error;
    const ImageSize& saved = alignment.inputs[i].size;
    if (in.size.width_px != saved.width_px || in.size.height_px != saved.height_px) {
      return in.path + " is " + std::to_string(in.size.width_px) + "x" +
             std::to_string(in.size.height_px) + " px, the alignment's " +
             std::to_string(saved.width_px) + "x" + std::to_string(saved.height_px) + " px";
    }
  }
  return "";
}

// *result with its final status.
StitchResult Finish(StitchResult result, Status status, std::string message) {
  result.status = status;
  result.message = std::move(message);
  return result;
}

// The images of a panorama that was not rendered get its status message as their reason
// (unless they have one already, e.g. the guard's).
void ReportNotRendered(const StitchPanorama& pano, StitchResult* result) {
  if (pano.rendered) return;
  for (int i : pano.images) {
    StitchInputReport& in = result->inputs[i];
    if (in.reason.empty()) {
      in.reason = "its panorama" + (pano.name.empty() ? std::string() : " " + pano.name) +
                  " was not rendered: " + pano.status_message;
    }
  }
}

// Ok if a panorama was rendered (with align_only: planned), else why the first one was not:
// kOverBudget if its canvas exceeds the budget (with every model tried), else kNoConsensus.
StitchResult FinishRendered(StitchResult result, bool align_only = false) {
  if (align_only &&
      std::any_of(result.alignment.panoramas.begin(), result.alignment.panoramas.end(),
                  [](const PanoramaAlignment& p) { return p.planned; })) {
    return Finish(std::move(result), Status::kOk, "ok");
  }
  if (std::any_of(result.panoramas.begin(), result.panoramas.end(),
                  [](const StitchPanorama& p) { return p.rendered; })) {
    return Finish(std::move(result), Status::kOk, "ok");
  }
  const std::string first = result.panoramas.front().status_message;
  const Status status = result.alignment.panoramas.empty()
                            ? Status::kNoConsensus
                            : result.alignment.panoramas.front().plan_status;
  return Finish(std::move(result), status == Status::kOverBudget ? status : Status::kNoConsensus,
                "no panorama could be rendered: " + first);
}

// The result of a run whose progress callback cancelled: kCancelled, nothing rendered (the
// caller's sinks are not finished, so no file is left), the panoramas' messages say so.
StitchResult Cancelled(StitchResult result) {
  for (StitchPanorama& pano : result.panoramas) {
    pano.rendered = false;
    pano.status_message = "cancelled";
    if (pano.composed.ok()) {
      pano.composed.status = Status::kCancelled;
      pano.composed.message = "cancelled";
      pano.composed.panorama = Image();
    }
  }
  return Finish(std::move(result), Status::kCancelled, "cancelled by the progress callback");
}

// Stitch's preconditions.
void CheckArguments(const std::vector<std::string>& image_paths, const StitchOptions& options) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  CONVEXSTITCH_CHECK(options.mask_paths.empty() || options.mask_paths.size() == image_paths.size(),
                     "StitchOptions::mask_paths must be empty or have one entry per image (" +
                         std::to_string(options.mask_paths.size()) + " for " +
                         std::to_string(image_paths.size()) + " images)");
}

// The result before any stage ran: every input's path.
StitchResult EmptyResult(const std::vector<std::string>& image_paths) {
  StitchResult result;
  result.inputs.resize(image_paths.size());
  result.alignment.inputs.resize(image_paths.size());
  for (std::size_t i = 0; i < image_paths.size(); ++i) {
    result.inputs[i].path = image_paths[i];
    result.alignment.inputs[i].path = image_paths[i];
  }
  return result;
}

}  // namespace

bool StitchOptions::Validate(std::string* why) const {
  const auto fail = [why](const char* text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (!(work_megapixels > 0.0)) return fail("StitchOptions::work_megapixels must be > 0");
  if (!(max_input_megapixels >= 0.0 && std::isfinite(max_input_megapixels))) {
    return fail("StitchOptions::max_input_megapixels must be finite and >= 0");
  }
  if (match_neighbors < 0) return fail("StitchOptions::match_neighbors must be >= 0");
  if (match_candidates < 0) return fail("StitchOptions::match_candidates must be >= 0");
  if (!ValidateDerivedFields(*this, why)) return false;
  if (match_candidates > 0 && !ToStageOptions(*this).pairs.candidates->Validate(why)) return false;
  if (!(min_pair_confidence >= 0.0)) return fail("StitchOptions::min_pair_confidence must be >= 0");
  if (!(max_megapixels > 0.0)) return fail("StitchOptions::max_megapixels must be > 0");
  if (!compose.fixed_gains.empty()) {
    return fail(
        "StitchOptions::compose.fixed_gains must be empty (gains are per panorama: "
        "PanoramaAlignment::fixed_gains)");
  }
  if (num_threads < 1) return fail("StitchOptions::num_threads must be >= 1");
  if (!(memory_budget_mb >= kMinMemoryBudgetMb)) {
    return fail("StitchOptions::memory_budget_mb must be >= 64");
  }
  return features.Validate(why) && matching.Validate(why) && estimation.Validate(why) &&
         alignment.Validate(why) && compose.Validate(why);
}

StitchStageOptions ToStageOptions(const StitchOptions& options) {
  StitchStageOptions stages;
  stages.load = {.work_megapixels = options.work_megapixels,
                 .max_input_megapixels = options.max_input_megapixels,
                 .features = options.features,
                 .mask_paths = options.mask_paths};
  stages.pairs.match_neighbors = options.match_neighbors;
  stages.pairs.candidates.reset();
  if (options.match_candidates > 0) {
    CandidatePairOptions candidates = options.candidate_pairs;
    candidates.num_candidates = options.match_candidates;
    candidates.kd_forest.seed = DeriveSeed(options.seed, kCandidateSeedSalt);
    stages.pairs.candidates = candidates;
  }
  stages.match = {.matching = options.matching,
                  .estimation = options.estimation,
                  .min_pair_confidence = options.min_pair_confidence,
                  .seed = options.seed};
  stages.alignment = options.alignment;
  stages.plan = {.projection = options.projection, .max_megapixels = options.max_megapixels};
  stages.compose = options.compose;
  return stages;
}

StitchResult Stitch(const std::vector<std::string>& image_paths,
                    const StitchOptions& options,
                    const StitchProgress& progress,
                    const StitchSinkFactory& sinks) {
  std::vector<StitchInput> inputs;
  inputs.reserve(image_paths.size());
  for (const std::string& path : image_paths) inputs.push_back({.path = path, .view = {}});
  return Stitch(inputs, options, progress, sinks);
}

StitchResult Stitch(const std::vector<StitchInput>& inputs,
                    const StitchOptions& options,
                    const StitchProgress& progress,
                    const StitchSinkFactory& sinks) {
  OpenedInputs files = OpenInputs(inputs);
  const std::vector<std::string> image_paths = files.paths;  // Views named "memory:<i>".
  CheckArguments(image_paths, options);
  StitchResult result = EmptyResult(image_paths);
  const int n = static_cast<int>(image_paths.size());
  if (n < 2) {
    return Finish(std::move(result), Status::kInvalidInput,
                  "need at least 2 images, got " + std::to_string(n));
  }
  const StitchStageOptions stages = ToStageOptions(options);
  ThreadPool pool(options.num_threads);

  auto start = Clock::now();
  result.memory_plan =
      PlanMemory(files.Headers(), options.memory_budget_mb, options.work_megapixels,
                 options.max_input_megapixels, pool.num_threads());
  LoadResult load =
      LoadAndDetect(std::move(files), result.memory_plan, stages.load, pool, progress);
  ReportInputs(load, &result);
  result.timings.push_back({"load+features", SecondsSince(start)});
  if (progress.cancelled()) return Cancelled(std::move(result));
  if (load.NumLoaded() < 2) {
    return Finish(std::move(result), Status::kIoError,
                  "fewer than 2 readable images (" + std::to_string(load.NumLoaded()) + " of " +
                      std::to_string(n) + ")");
  }

  start = Clock::now();
  const std::vector<const ImageFeatures*> features = load.Features();
  result.pair_selection = ChoosePairSelection(features, stages.pairs);
  const std::vector<std::pair<int, int>> pairs =
      MakePairGenerator(result.pair_selection, stages.pairs)->Generate(features, pool);
  if (result.pair_selection == PairSelection::kCandidates) {
    result.timings.push_back({"candidate-pairs", SecondsSince(start)});
    start = Clock::now();
  }
  const MatchPairsResult matched = MatchPairs(load.inputs, pairs, stages.match, pool, progress);
  result.pairs = matched.reports;
  result.pair_matches = matched.matches;
  result.timings.push_back({"match+pairwise", SecondsSince(start)});
  if (progress.cancelled()) return Cancelled(std::move(result));

  const ComponentsResult components = FindComponents(load.Loaded(), matched.reports);
  for (const InputRejection& alone : components.isolated) {
    result.inputs[alone.image].reason = alone.reason;
  }
  if (components.components.empty()) {
    return Finish(std::move(result), Status::kNoConsensus,
                  "no pair of images overlaps with enough confidence");
  }
  const int count = static_cast<int>(components.components.size());
  for (int c = 0; c < count; ++c) {
    result.alignment.panoramas.push_back(AlignComponent(static_cast<std::size_t>(c),
                                                        components.components[c], load, matched,
                                                        stages, progress, &result));
    const PanoramaAlignment& aligned = result.alignment.panoramas.back();
    StitchPanorama pano = PanoramaReport(aligned);
    if (progress.cancelled()) {
      result.panoramas.push_back(std::move(pano));
      return Cancelled(std::move(result));
    }
    if (aligned.planned && options.align_only) {
      pano.status_message = kNotComposedMessage;
    } else if (aligned.planned) {
      ComposeComponent(c, count, aligned, load, stages.compose, pool, progress, sinks, &pano,
                       &result);
    }
    ReportNotRendered(pano, &result);
    result.panoramas.push_back(std::move(pano));
    if (progress.cancelled()) return Cancelled(std::move(result));
  }
  return FinishRendered(std::move(result), options.align_only);
}

StitchResult ComposeAlignment(const StitchAlignment& alignment,
                              const StitchOptions& options,
                              const StitchProgress& progress,
                              const StitchSinkFactory& sinks) {
  std::vector<std::string> paths;
  for (const AlignmentInput& in : alignment.inputs) paths.push_back(in.path);
  CheckArguments(paths, options);
  StitchResult result = EmptyResult(paths);
  if (alignment.panoramas.empty()) {
    return Finish(std::move(result), Status::kInvalidInput, "the alignment has no panorama");
  }
  const StitchStageOptions stages = ToStageOptions(options);
  ThreadPool pool(options.num_threads);
  // The same stages as Stitch up to loading: the memory plan, kept codes and previews that
  // compositing reads must be those of the stitch run for byte-identical output.
  OpenedInputs files = OpenInputs(paths);
  result.memory_plan =
      PlanMemory(files.Headers(), options.memory_budget_mb, options.work_megapixels,
                 options.max_input_megapixels, pool.num_threads());
  LoadResult load =
      LoadAndDetect(std::move(files), result.memory_plan, stages.load, pool, progress);
  ReportInputs(load, &result);
  const int count = static_cast<int>(alignment.panoramas.size());
  for (int c = 0; c < count; ++c) {
    PanoramaAlignment aligned = alignment.panoramas[c];
    aligned.metadata = {};
    const std::string missing = CheckLoaded(aligned.images, alignment, load);
    if (!aligned.images.empty() && missing.empty()) {
      aligned.metadata =
          MakePanoramaMetadata(aligned.images, aligned.alignment.reference_image, load.inputs);
    }
    StitchPanorama pano = PanoramaReport(aligned);
    if (!missing.empty() && aligned.planned) {
      pano.status_message = "compositing failed: " + missing;
      pano.composed.status = Status::kIoError;
      pano.composed.message = missing;
    } else if (aligned.planned) {
      ComposeComponent(c, count, aligned, load, stages.compose, pool, progress, sinks, &pano,
                       &result);
    }
    ReportNotRendered(pano, &result);
    result.alignment.panoramas.push_back(std::move(aligned));
    result.panoramas.push_back(std::move(pano));
    if (progress.cancelled()) return Cancelled(std::move(result));
  }
  return FinishRendered(std::move(result));
}

}  // namespace convexstitch
