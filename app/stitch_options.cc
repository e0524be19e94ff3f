#include "stitch_options.h"

#include <algorithm>
#include <string>
#include <thread>

#include "cli_util.h"

namespace convexstitch::cli {
namespace {

// --depth: the output sample type (the library's PixelFormat), by the CLI's short names.
struct DepthName {
  const char* name;
  std::optional<PixelFormat> format;  // nullopt: the inputs' highest.
};
constexpr DepthName kDepthNames[] = {{"auto", std::nullopt},
                                     {"8", PixelFormat::kUInt8},
                                     {"16", PixelFormat::kUInt16},
                                     {"float", PixelFormat::kFloat32}};

void AddModelOptions(OptionTable* t, StitchOptions* s) {
  std::vector<std::string> models = {"auto"};
  for (const std::string& name : EnumNames(&MotionModelToString)) models.push_back(name);
  t->Choice(
      "--model", models,
      s->alignment.auto_model ? "auto" : std::string(MotionModelToString(s->alignment.model)),
      [s](const std::string& name) {
        s->alignment.auto_model = name == "auto";
        if (!s->alignment.auto_model) MotionModelFromString(name, &s->alignment.model);
      },
      "");
  AddProjectionOption(t, &s->projection, " (default: plane for planar, spherical for rotation)");
  // Stitching always needs a robust estimator: "none" is not offered.
  std::vector<std::string> estimators = EnumNames(&RobustMethodToString);
  estimators.erase(std::remove(estimators.begin(), estimators.end(),
                               std::string(RobustMethodToString(RobustMethod::kNone))),
                   estimators.end());
  t->Choice(
      "--estimator", estimators, std::string(RobustMethodToString(s->estimation.method)),
      [s](const std::string& name) { RobustMethodFromString(name, &s->estimation.method); },
      ": pairwise homography estimator");
  t->Choice(
      "--solver", SolverNames(), SolverName(s->estimation),
      [s](const std::string& name) { ApplySolverName(name, &s->estimation); }, "");
}

void AddRegistrationOptions(OptionTable* t, StitchOptions* s) {
  t->Integer("--threads", &s->num_threads, AtLeast(0), "N",
             "threads of this stitch (default 0 = all cores, " + std::to_string(AllCores()) +
                 " here); output is identical for every N");
  t->Integer("--seed", &s->seed, AtLeast(0), "N",
             "seed of the randomized parts (default 1592639710)");
  t->Real("--max-megapixels", &s->max_megapixels, Above(0), "M",
          "canvas budget: larger panoramas are not rendered (default 250)");
  t->Real("--work-megapixels", &s->work_megapixels, Above(0), "W",
          "registration resolution for features (default 0.6)");
  t->Real("--max-input-megapixels", &s->max_input_megapixels, AtLeast(0), "M",
          "inputs whose header declares more pixels are left out before decoding "
          "(decompression bombs; default 1000; 0 = no limit)");
  t->Integer("--match-neighbors", &s->match_neighbors, AtLeast(0), "K",
             "match only images at most K apart in name order (default 0 = all)");
  t->Integer("--match-candidates", &s->match_candidates, AtLeast(0), "M",
             "past 2M+1 images, match each image only with its M best candidates by feature "
             "votes (Brown & Lowe; default 6; 0 = all pairs)");
  t->Real("--min-confidence", &s->min_pair_confidence, AtLeast(0), "C",
          "pair confidence threshold, inliers/(8+0.3*matches) (default 1)");
}

void AddComposeOptions(OptionTable* t, StitchCliOptions* o) {
  ComposeOptions& c = o->stitch.compose;
  t->EnumChoice("--blend", &c.blend, &BlendModeToString, &BlendModeFromString, "");
  t->EnumChoice("--seam", &c.seam, &SeamModeToString, &SeamModeFromString, "");
  t->Switch("--gain", "--no-gain", &c.gain_compensation,
            "gain compensation on (the default) or off");
  t->Switch("--crop", "--no-crop", &c.crop,
            "crop to the largest fully covered rectangle, or not (the default)");
}

void AddQualityOptions(OptionTable* t, ImageWriterOptions& w) {
  t->Integer("--jpeg-quality", &w.jpeg_quality, Between(1, 100), "Q", "1..100 (default 95)");
  t->Integer("--deflate-level", &w.deflate_level, Between(1, 9), "N",
             "TIFF/PNG compression effort 1 (fastest) .. 9 (smallest) (default 4)");
}

void AddMemoryOption(OptionTable* t, StitchCliOptions* o) {
  t->Real("--memory-budget", &o->stitch.memory_budget_mb, AtLeast(64, " (MB)"), "MB",
          "memory of the whole stitch, shared by its stages (report: memory_plan; default 1024)");
}

void AddFormatOptions(OptionTable* t, ImageWriterOptions& w) {
  std::vector<std::string> depths;
  for (const DepthName& d : kDepthNames) depths.emplace_back(d.name);
  t->Choice(
      "--depth", depths, "auto",
      [&w](const std::string& name) {
        for (const DepthName& d : kDepthNames) {
          if (name == d.name) w.format = d.format;
        }
      },
      ": auto is the inputs' highest");
  t->Switch("--tiled", "--no-tiled", &w.tiled,
            "tiled TIFF/EXR output (256 px tiles), or not (the default); BigTIFF is automatic "
            "past 4 GB");
  t->Switch("--bigtiff", "--no-bigtiff", &w.bigtiff,
            "force BigTIFF (TIFF output), or not (the default)");
  // Applied after --tiled / --no-tiled (rows are applied in order): a pyramid is always tiled.
  t->Switch(
      "--pyramid", "--no-pyramid",
      [&w](bool on) {
        w.pyramid = on;
        if (on) w.tiled = true;
      },
      "tiled TIFF with reduced-resolution levels for viewers (implies --tiled), or not (the "
      "default)");
}

void AddOutputOptions(OptionTable* t, StitchCliOptions* o) {
  AddQualityOptions(t, o->writer);
  t->EnumChoice("--matcher", &o->stitch.matching.matcher, &MatcherKindToString,
                &MatcherKindFromString,
                "\nkdforest: approximate, ~2x faster at 2000 features, seeded per pair; "
                "bruteforce: exact");
  AddMemoryOption(t, o);
  AddFormatOptions(t, o->writer);
  t->Text("--masks", &o->masks_dir, "DIR",
          "feature masks: DIR/<stem>.<image extension> for each input (where it exists) limits "
          "its features to where channel 0 > 0.5; it must have the image's size");
  t->Flag("--quiet", &o->quiet, "no progress output");
}

}  // namespace

void AddProjectionOption(OptionTable* table,
                         std::optional<ProjectionKind>* projection,
                         const std::string& description) {
  table->Choice(
      "--projection", EnumNames(&ProjectionKindToString), "",
      [projection](const std::string& name) {
        ProjectionKind kind;
        ProjectionKindFromString(name, &kind);
        *projection = kind;
      },
      description);
}

int AllCores() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

int ResolveThreads(int num_threads) { return num_threads == 0 ? AllCores() : num_threads; }

void AddStitchOptions(OptionTable* table, StitchCliOptions* options) {
  // The CLI uses every core by default, as OpenCV, enblend and oiiotool do (the library's
  // default stays 1: an embedding application owns its threads); output does not depend on it.
  options->stitch.num_threads = 0;
  AddModelOptions(table, &options->stitch);
  AddRegistrationOptions(table, &options->stitch);
  AddComposeOptions(table, options);
  AddOutputOptions(table, options);
}

void AddComposeCommandOptions(OptionTable* table, StitchCliOptions* options) {
  table->Integer("--threads", &options->stitch.num_threads, AtLeast(0), "N",
                 "worker threads (default: the project's; 0 = all cores); output is identical "
                 "for every N");
  AddComposeOptions(table, options);
  AddQualityOptions(table, options->writer);
  AddMemoryOption(table, options);
  AddFormatOptions(table, options->writer);
  table->Flag("--quiet", &options->quiet, "no progress output");
}

}  // namespace convexstitch::cli
