// GatherComposeInputs, PlanPanoramaMemory and ComposePanorama: one planned panorama rendered
// from the loaded inputs. The only caller of Compose and ComposeRowBandMegabytes in the
// pipeline (marked COMPOSE-API).
#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/stitching/stages.h"

namespace convexstitch {
namespace {

// The compositor's resources come from the pool and the memory plan, never from its options.
void CheckResourceFieldsUnset(const ComposeOptions& options, const char* stage) {
  const ComposeOptions defaults;
  CONVEXSTITCH_CHECK(options.num_threads == defaults.num_threads &&
                         options.memory_budget_mb == defaults.memory_budget_mb,
                     std::string(stage) +
                         ": ComposeOptions::num_threads and ::memory_budget_mb must stay at their "
                         "defaults (the threads come from the pool, the budget from the memory "
                         "plan)");
}

// COMPOSE-API: today's ComposeOptions carries the resources; after the compositor's split they
// are ComposeResources{&pool, compose_mb}.
ComposeOptions WithResources(const ComposeOptions& options, ThreadPool& pool, double compose_mb) {
  ComposeOptions compose = options;
  compose.num_threads = pool.num_threads();
  compose.memory_budget_mb = compose_mb;
  return compose;
}

}  // namespace

ComposeInputs GatherComposeInputs(LoadResult& load, const std::vector<int>& images) {
  ComposeInputs inputs;
  inputs.cache = load.files.cache.get();
  for (int i : images) {
    CONVEXSTITCH_CHECK(i >= 0 && static_cast<size_t>(i) < load.inputs.size() &&
                           static_cast<size_t>(i) < load.files.sources.size(),
                       "GatherComposeInputs: image " + std::to_string(i) + " out of range");
    const ImageSourceCache::OpenResult& opened = load.files.sources[i];
    const LoadedInput& in = load.inputs[i];
    if (!opened.ok()) {
      inputs.error = opened.message;
    } else if (opened.source->width_px() != in.size.width_px ||
               opened.source->height_px() != in.size.height_px) {
      inputs.error = in.path + ": the file changed while stitching";
    }
    if (!inputs.error.empty()) break;
    inputs.previews.push_back(in.preview.get());
    inputs.sources.push_back(in.codes ? static_cast<const ImageSource*>(in.codes.get())
                                      : opened.source.get());
  }
  if (!inputs.error.empty()) {
    inputs.sources.clear();
    inputs.previews.clear();
  }
  return inputs;
}

PanoramaMemoryPlan PlanPanoramaMemory(const MemoryPlan& plan,
                                      const ComposeInputs& inputs,
                                      const PanoramaAlignment& panorama,
                                      const ComposeOptions& options,
                                      ThreadPool& pool) {
  CheckResourceFieldsUnset(options, "PlanPanoramaMemory");
  CONVEXSTITCH_CHECK(inputs.ok(), "PlanPanoramaMemory: " + inputs.error);
  if (plan.keep_codes) return plan.ForPanorama(0.0);
  // The cache's size comes from the layout of the smallest compositor budget it may leave (a
  // smaller budget never means fewer input rows per row of tiles: more levels per tile, wider
  // margins).
  const ComposeOptions compose = WithResources(options, pool, plan.cache_layout_compose_mb);
  // COMPOSE-API: ComposeRowBandMegabytes(sources, mapping, canvas, options,
  // plan.cache_layout_compose_mb, strip_rows) after the compositor's split.
  const double row_band_mb = ComposeRowBandMegabytes(
      inputs.sources, panorama.mapping, panorama.canvas, compose, ImageSourceCache::kStripRows);
  return plan.ForPanorama(row_band_mb);
}

ComposePanoramaResult ComposePanorama(const ComposeInputs& inputs,
                                      const PanoramaAlignment& panorama,
                                      const PanoramaMemoryPlan& memory,
                                      const ComposeOptions& options,
                                      ThreadPool& pool,
                                      PanoramaSink* sink) {
  CheckResourceFieldsUnset(options, "ComposePanorama");
  CONVEXSTITCH_CHECK(panorama.planned,
                     "ComposePanorama: the panorama is not planned: " + panorama.status_message);
  CONVEXSTITCH_CHECK(inputs.ok() && inputs.cache != nullptr,
                     "ComposePanorama: no inputs: " + inputs.error);
  inputs.cache->SetMaxMegabytes(memory.inputs_mb);
  const ComposeOptions compose = WithResources(options, pool, memory.compose_mb);
  MemoryPanoramaSink in_memory;
  ComposePanoramaResult result;
  const double decoded_before_mb = inputs.cache->DecodedMegabytes();
  // COMPOSE-API: Compose(sources, mapping, canvas, options, ComposeResources{&pool,
  // memory.compose_mb}, sink, previews) after the compositor's split.
  result.composed = Compose(inputs.sources, panorama.mapping, panorama.canvas, compose,
                            sink ? sink : &in_memory, inputs.previews);
  result.inputs_decoded_mb = inputs.cache->DecodedMegabytes() - decoded_before_mb;
  if (sink == nullptr && result.composed.ok()) {
    result.composed.panorama = std::move(in_memory.image);
  }
  if (!result.composed.ok()) {
    result.status_message = "compositing failed: " + result.composed.message;
  } else {
    result.rendered = true;
    result.status_message = "ok";
  }
  return result;
}

}  // namespace convexstitch
