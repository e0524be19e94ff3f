#include "project_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "cli_util.h"
#include "convexstitch/io/files.h"
#include "option_table.h"

namespace convexstitch::cli {
namespace {

using nlohmann::json;

// A malformed project: the message names the field. Thrown only inside this file and caught by
// ProjectFromJson.
struct ProjectError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw ProjectError(field + ": " + what);
}

// ---------------------------------------------------------------------------------------
// Writing.

json Matrix(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

json OptionsJson(const StitchOptions& o) {
  return {{"work_megapixels", o.work_megapixels},
          {"max_input_megapixels", o.max_input_megapixels},
          {"max_features", o.features.max_features},
          {"mask_paths", o.mask_paths},
          {"matcher", MatcherKindToString(o.matching.matcher)},
          {"kd_forest_checks", o.matching.kd_forest.checks},
          {"match_neighbors", o.match_neighbors},
          {"match_candidates", o.match_candidates},
          {"estimator", RobustMethodToString(o.estimation.method)},
          {"solver", SolverName(o.estimation)},
          {"min_pair_confidence", o.min_pair_confidence},
          {"model", o.alignment.auto_model ? "auto" : MotionModelToString(o.alignment.model)},
          {"bundle_adjust", o.alignment.bundle_adjust},
          {"loss_scale_px", o.alignment.loss_scale_px},
          {"max_iterations", o.alignment.max_iterations},
          {"wave_correction", WaveCorrectionToString(o.alignment.wave_correction)},
          {"projection", o.projection ? json(ProjectionKindToString(*o.projection)) : json()},
          {"blend", BlendModeToString(o.compose.blend)},
          {"seam", SeamModeToString(o.compose.seam)},
          {"gain_compensation", o.compose.gain_compensation},
          {"gain_sigma_noise", o.compose.gain_sigma_noise},
          {"gain_sigma_gain", o.compose.gain_sigma_gain},
          {"num_bands", o.compose.num_bands},
          {"seam_megapixels", o.compose.seam_megapixels},
          {"crop", o.compose.crop},
          {"tile_px", o.compose.tile_px},
          {"max_megapixels", o.max_megapixels},
          {"num_threads", o.num_threads},
          {"seed", o.seed},
          {"memory_budget_mb", o.memory_budget_mb}};
}

json OutputJson(const ImageWriterOptions& w) {
  return {{"depth", w.format ? json(PixelFormatToString(*w.format)) : json("auto")},
          {"jpeg_quality", w.jpeg_quality},
          {"deflate_level", w.deflate_level},
          {"tiled", w.tiled},
          {"bigtiff", w.bigtiff},
          {"pyramid", w.pyramid}};
}

json CameraJson(const ImageCamera& c) {
  return {{"H_ref_from_image", Matrix(c.H_ref_from_image)},
          {"focal_px", c.focal_px},
          {"principal_point_px", {c.principal_point_px.x(), c.principal_point_px.y()}},
          {"R_camera_from_ref", Matrix(c.R_camera_from_ref)}};
}

json PanoramaJson(const ProjectPanorama& p) {
  const PanoramaAlignment& a = p.alignment;
  json cameras = json::array();
  for (const ImageCamera& c : a.mapping.cameras) cameras.push_back(CameraJson(c));
  return {{"name", a.name},
          {"images", a.images},
          {"planned", a.planned},
          {"status_message", a.status_message},
          {"model", MotionModelToString(a.mapping.model)},
          {"model_reason", a.alignment.model_reason},
          {"reference_image", a.alignment.reference_image},
          {"rms_error_initial_px", a.alignment.rms_error_initial_px},
          {"rms_error_final_px", a.alignment.rms_error_final_px},
          {"iterations", a.alignment.iterations},
          {"wave_correction", WaveCorrectionToString(a.alignment.wave_correction_applied)},
          {"projection", ProjectionKindToString(a.mapping.projection)},
          {"scale", a.mapping.scale},
          {"canvas",
           {{"x0", a.canvas.x0},
            {"y0", a.canvas.y0},
            {"width_px", a.canvas.width_px},
            {"height_px", a.canvas.height_px}}},
          {"cameras", cameras},
          {"gains", p.gains}};
}

// ---------------------------------------------------------------------------------------
// Reading: each function names the field it reads in its errors.

const json& Member(const json& object, const std::string& field, const char* key) {
  if (!object.is_object()) Fail(field, "expected an object");
  const auto found = object.find(key);
  if (found == object.end()) Fail(field + "." + key, "missing");
  return *found;
}

std::string Sub(const std::string& field, const char* key) {
  return field.empty() ? std::string(key) : field + "." + key;
}

double Number(const json& j, const std::string& field) {
  if (!j.is_number()) Fail(field, "expected a number");
  const double value = j.get<double>();
  if (!std::isfinite(value)) Fail(field, "expected a finite number");
  return value;
}

double NumberAt(const json& object, const std::string& field, const char* key) {
  return Number(Member(object, field, key), Sub(field, key));
}

std::int64_t IntegerAt(const json& object,
                       const std::string& field,
                       const char* key,
                       std::int64_t min = std::numeric_limits<int>::min(),
                       std::int64_t max = std::numeric_limits<int>::max()) {
  const json& j = Member(object, field, key);
  const std::string name = Sub(field, key);
  if (!j.is_number_integer()) Fail(name, "expected an integer");
  const std::int64_t value = j.is_number_unsigned() && j.get<std::uint64_t>() > INT64_MAX
                                 ? INT64_MAX
                                 : j.get<std::int64_t>();
  if (value < min || value > max) {
    Fail(name, "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return value;
}

int IntAt(const json& object, const std::string& field, const char* key, int min, int max) {
  return static_cast<int>(IntegerAt(object, field, key, min, max));
}

bool BoolAt(const json& object, const std::string& field, const char* key) {
  const json& j = Member(object, field, key);
  if (!j.is_boolean()) Fail(Sub(field, key), "expected true or false");
  return j.get<bool>();
}

std::string StringAt(const json& object, const std::string& field, const char* key) {
  const json& j = Member(object, field, key);
  if (!j.is_string()) Fail(Sub(field, key), "expected a string");
  return j.get<std::string>();
}

const json& ArrayAt(const json& object, const std::string& field, const char* key) {
  const json& j = Member(object, field, key);
  if (!j.is_array()) Fail(Sub(field, key), "expected an array");
  return j;
}

std::string Item(const std::string& field, std::size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

template <typename Enum>
Enum EnumAt(const json& object,
            const std::string& field,
            const char* key,
            std::string_view (*to_string)(Enum),
            bool (*from_string)(std::string_view, Enum*)) {
  const std::string name = StringAt(object, field, key);
  Enum value{};
  if (!from_string(name, &value)) {
    std::string valid;
    for (const std::string& n : EnumNames(to_string)) valid += (valid.empty() ? "" : ", ") + n;
    Fail(Sub(field, key), "unknown '" + name + "' (valid: " + valid + ")");
  }
  return value;
}

Eigen::Matrix3d MatrixAt(const json& object, const std::string& field, const char* key) {
  const json& j = Member(object, field, key);
  const auto bad = [&] { Fail(Sub(field, key), "expected a 3x3 array of finite numbers"); };
  Eigen::Matrix3d m;
  if (!j.is_array() || j.size() != 3) bad();
  for (int r = 0; r < 3; ++r) {
    if (!j[r].is_array() || j[r].size() != 3) bad();
    for (int c = 0; c < 3; ++c) {
      if (!j[r][c].is_number() || !std::isfinite(j[r][c].get<double>())) bad();
      m(r, c) = j[r][c].get<double>();
    }
  }
  return m;
}

void ReadRegistration(const json& j, const std::string& f, StitchOptions* o) {
  o->work_megapixels = NumberAt(j, f, "work_megapixels");
  o->max_input_megapixels = NumberAt(j, f, "max_input_megapixels");
  o->features.max_features = IntAt(j, f, "max_features", 0, INT32_MAX);
  o->mask_paths.clear();
  const json& masks = ArrayAt(j, f, "mask_paths");
  for (std::size_t i = 0; i < masks.size(); ++i) {
    if (!masks[i].is_string()) Fail(Item(f + ".mask_paths", i), "expected a string");
    o->mask_paths.push_back(masks[i].get<std::string>());
  }
  o->matching.matcher = EnumAt(j, f, "matcher", &MatcherKindToString, &MatcherKindFromString);
  o->matching.kd_forest.checks = IntAt(j, f, "kd_forest_checks", 1, INT32_MAX);
  o->match_neighbors = IntAt(j, f, "match_neighbors", 0, INT32_MAX);
  o->match_candidates = IntAt(j, f, "match_candidates", 0, INT32_MAX);
  o->estimation.method = EnumAt(j, f, "estimator", &RobustMethodToString, &RobustMethodFromString);
  const std::string solver = StringAt(j, f, "solver");
  const std::vector<std::string> solvers = SolverNames();
  if (std::find(solvers.begin(), solvers.end(), solver) == solvers.end()) {
    Fail(f + ".solver", "unknown '" + solver + "'");
  }
  ApplySolverName(solver, &o->estimation);
  o->min_pair_confidence = NumberAt(j, f, "min_pair_confidence");
  o->seed = static_cast<std::uint64_t>(IntegerAt(j, f, "seed", 0, INT64_MAX));
}

void ReadAlignmentOptions(const json& j, const std::string& f, StitchOptions* o) {
  const std::string model = StringAt(j, f, "model");
  o->alignment.auto_model = model == "auto";
  if (!o->alignment.auto_model && !MotionModelFromString(model, &o->alignment.model)) {
    Fail(f + ".model", "unknown '" + model + "' (valid: auto, planar, rotation, affine)");
  }
  o->alignment.bundle_adjust = BoolAt(j, f, "bundle_adjust");
  o->alignment.loss_scale_px = NumberAt(j, f, "loss_scale_px");
  o->alignment.max_iterations = IntAt(j, f, "max_iterations", 0, INT32_MAX);
  o->alignment.wave_correction =
      EnumAt(j, f, "wave_correction", &WaveCorrectionToString, &WaveCorrectionFromString);
  o->projection.reset();
  if (!Member(j, f, "projection").is_null()) {
    o->projection = EnumAt(j, f, "projection", &ProjectionKindToString, &ProjectionKindFromString);
  }
}

void ReadComposeOptions(const json& j, const std::string& f, StitchOptions* o) {
  ComposeOptions& c = o->compose;
  c.blend = EnumAt(j, f, "blend", &BlendModeToString, &BlendModeFromString);
  c.seam = EnumAt(j, f, "seam", &SeamModeToString, &SeamModeFromString);
  c.gain_compensation = BoolAt(j, f, "gain_compensation");
  c.gain_sigma_noise = NumberAt(j, f, "gain_sigma_noise");
  c.gain_sigma_gain = NumberAt(j, f, "gain_sigma_gain");
  c.num_bands = IntAt(j, f, "num_bands", 0, 64);
  c.seam_megapixels = NumberAt(j, f, "seam_megapixels");
  c.crop = BoolAt(j, f, "crop");
  c.tile_px = IntAt(j, f, "tile_px", 0, 1 << 20);
  o->max_megapixels = NumberAt(j, f, "max_megapixels");
  o->num_threads = IntAt(j, f, "num_threads", 1, 4096);
  o->memory_budget_mb = NumberAt(j, f, "memory_budget_mb");
  if (!(o->memory_budget_mb >= kMinMemoryBudgetMb)) {
    Fail(f + ".memory_budget_mb", "expected a number >= 64 (MB)");
  }
}

StitchOptions ReadOptions(const json& root) {
  const json& j = Member(root, "", "options");
  StitchOptions o;
  ReadRegistration(j, "options", &o);
  ReadAlignmentOptions(j, "options", &o);
  ReadComposeOptions(j, "options", &o);
  std::string why;
  if (!o.Validate(&why)) Fail("options", why);
  return o;
}

ImageWriterOptions ReadOutput(const json& root) {
  const json& j = Member(root, "", "output");
  ImageWriterOptions w;
  const std::string depth = StringAt(j, "output", "depth");
  if (depth != "auto")
    w.format = EnumAt(j, "output", "depth", &PixelFormatToString, &PixelFormatFromString);
  w.jpeg_quality = IntAt(j, "output", "jpeg_quality", 1, 100);
  w.deflate_level = IntAt(j, "output", "deflate_level", 1, 9);
  w.tiled = BoolAt(j, "output", "tiled");
  w.bigtiff = BoolAt(j, "output", "bigtiff");
  w.pyramid = BoolAt(j, "output", "pyramid");
  return w;
}

std::vector<ProjectInput> ReadInputs(const json& root) {
  const json& inputs = ArrayAt(root, "", "inputs");
  std::vector<ProjectInput> result;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const std::string f = Item("inputs", i);
    ProjectInput in;
    in.path = StringAt(inputs[i], f, "path");
    in.size.width_px = IntAt(inputs[i], f, "width_px", 0, 1 << 30);
    in.size.height_px = IntAt(inputs[i], f, "height_px", 0, 1 << 30);
    in.orientation = IntAt(inputs[i], f, "orientation", 0, 8);
    in.content_hash = StringAt(inputs[i], f, "content_hash");
    result.push_back(std::move(in));
  }
  if (result.size() < 2) Fail("inputs", "expected at least 2 inputs");
  return result;
}

// Whether `p` lies in an image of `size` (with a margin of a pixel for sub-pixel keypoints at
// the border); any point for an image of unknown size (0 x 0).
bool InsideImage(const Point2& p, const ImageSize& size) {
  constexpr double kMarginPx = 1.0;
  if (size.width_px <= 0 || size.height_px <= 0) return true;
  return p.x() >= -kMarginPx && p.y() >= -kMarginPx && p.x() <= size.width_px - 1 + kMarginPx &&
         p.y() <= size.height_px - 1 + kMarginPx;
}

// The optional "inliers" of pair `pair` ([[xa, ya, xb, yb], ...]; absent: none).
ProjectPairInliers ReadInliers(const json& j,
                               const std::string& f,
                               const StitchPairReport& pair,
                               const std::vector<ProjectInput>& inputs) {
  ProjectPairInliers result;
  if (!j.is_object() || !j.contains("inliers")) return result;
  const json& inliers = ArrayAt(j, f, "inliers");
  const ImageSize& size_a = inputs[pair.image_a].size;
  const ImageSize& size_b = inputs[pair.image_b].size;
  for (std::size_t k = 0; k < inliers.size(); ++k) {
    const std::string name = Item(f + ".inliers", k);
    const json& c = inliers[k];
    if (!c.is_array() || c.size() != 4) Fail(name, "expected [xa, ya, xb, yb]");
    const Point2 a(Number(c[0], Item(name, 0)), Number(c[1], Item(name, 1)));
    const Point2 b(Number(c[2], Item(name, 2)), Number(c[3], Item(name, 3)));
    if (!InsideImage(a, size_a) || !InsideImage(b, size_b)) {
      Fail(name, "expected a point inside each image (" + std::to_string(size_a.width_px) + " x " +
                     std::to_string(size_a.height_px) + " and " + std::to_string(size_b.width_px) +
                     " x " + std::to_string(size_b.height_px) + " px)");
    }
    result.points_a.push_back(a);
    result.points_b.push_back(b);
  }
  return result;
}

std::vector<StitchPairReport> ReadPairs(const json& root,
                                        const std::vector<ProjectInput>& inputs,
                                        std::vector<ProjectPairInliers>* pair_inliers) {
  const int num_inputs = static_cast<int>(inputs.size());
  const json& pairs = ArrayAt(root, "", "pairs");
  std::vector<StitchPairReport> result;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::string f = Item("pairs", i);
    StitchPairReport p;
    p.image_a = IntAt(pairs[i], f, "image_a", 0, num_inputs - 1);
    p.image_b = IntAt(pairs[i], f, "image_b", 0, num_inputs - 1);
    p.num_matches = IntAt(pairs[i], f, "num_matches", 0, INT32_MAX);
    p.num_inliers = IntAt(pairs[i], f, "num_inliers", 0, INT32_MAX);
    p.confidence = NumberAt(pairs[i], f, "confidence");
    p.accepted = true;
    pair_inliers->push_back(ReadInliers(pairs[i], f, p, inputs));
    result.push_back(p);
  }
  return result;
}

ImageCamera ReadCamera(const json& j, const std::string& f) {
  ImageCamera c;
  c.H_ref_from_image = MatrixAt(j, f, "H_ref_from_image");
  c.focal_px = NumberAt(j, f, "focal_px");
  const json& pp = Member(j, f, "principal_point_px");
  if (!pp.is_array() || pp.size() != 2) Fail(f + ".principal_point_px", "expected [x, y]");
  c.principal_point_px = Point2(Number(pp[0], f + ".principal_point_px[0]"),
                                Number(pp[1], f + ".principal_point_px[1]"));
  c.R_camera_from_ref = MatrixAt(j, f, "R_camera_from_ref");
  return c;
}

// The images, cameras and their sizes (from `inputs`).
void ReadImages(const json& j,
                const std::string& f,
                const std::vector<ProjectInput>& inputs,
                PanoramaAlignment* a) {
  const json& images = ArrayAt(j, f, "images");
  for (std::size_t k = 0; k < images.size(); ++k) {
    const std::string name = Item(f + ".images", k);
    if (!images[k].is_number_integer()) Fail(name, "expected an integer");
    const std::int64_t i = images[k].get<std::int64_t>();
    if (i < 0 || i >= static_cast<std::int64_t>(inputs.size()) ||
        (k > 0 && i <= a->images.back())) {
      Fail(name,
           "expected an increasing input index in [0, " + std::to_string(inputs.size() - 1) + "]");
    }
    a->images.push_back(static_cast<int>(i));
    a->mapping.image_sizes.push_back(inputs[i].size);
  }
  const json& cameras = ArrayAt(j, f, "cameras");
  if (a->planned && (cameras.size() != images.size() || images.size() < 2)) {
    Fail(f + ".cameras", "expected one camera per image (at least 2)");
  }
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    a->mapping.cameras.push_back(ReadCamera(cameras[k], Item(f + ".cameras", k)));
  }
}

void ReadCanvas(const json& j, const std::string& f, PanoramaAlignment* a) {
  const json& canvas = Member(j, f, "canvas");
  const std::string name = f + ".canvas";
  a->canvas.x0 = NumberAt(canvas, name, "x0");
  a->canvas.y0 = NumberAt(canvas, name, "y0");
  a->canvas.width_px = IntAt(canvas, name, "width_px", 0, 1 << 30);
  a->canvas.height_px = IntAt(canvas, name, "height_px", 0, 1 << 30);
  if (a->planned && (a->canvas.width_px < 1 || a->canvas.height_px < 1)) {
    Fail(name, "a planned panorama needs a canvas of at least 1 x 1 px");
  }
}

std::vector<std::vector<double>> ReadGains(const json& j, const std::string& f) {
  const json& gains = ArrayAt(j, f, "gains");
  std::vector<std::vector<double>> result;
  for (std::size_t k = 0; k < gains.size(); ++k) {
    const std::string name = Item(f + ".gains", k);
    if (!gains[k].is_array()) Fail(name, "expected an array of numbers");
    result.emplace_back();
    for (std::size_t c = 0; c < gains[k].size(); ++c) {
      result.back().push_back(Number(gains[k][c], Item(name, c)));
    }
  }
  return result;
}

ProjectPanorama ReadPanorama(const json& j,
                             const std::string& f,
                             const std::vector<ProjectInput>& inputs) {
  ProjectPanorama p;
  PanoramaAlignment& a = p.alignment;
  a.name = StringAt(j, f, "name");
  a.planned = BoolAt(j, f, "planned");
  a.status_message = StringAt(j, f, "status_message");
  ReadImages(j, f, inputs, &a);
  a.mapping.model = EnumAt(j, f, "model", &MotionModelToString, &MotionModelFromString);
  a.mapping.projection =
      EnumAt(j, f, "projection", &ProjectionKindToString, &ProjectionKindFromString);
  a.mapping.scale = NumberAt(j, f, "scale");
  if (a.planned && !(a.mapping.scale > 0.0)) Fail(f + ".scale", "expected a number > 0");
  // An affine alignment is mapped (and written) as planar (PlanPanorama).
  if (a.mapping.model == MotionModel::kAffine) {
    Fail(f + ".model", "a panorama's mapping is planar or rotation (affine maps as planar)");
  }
  if (a.mapping.model == MotionModel::kPlanar && a.mapping.projection != ProjectionKind::kPlane) {
    Fail(f + ".projection", "the planar model needs the plane projection");
  }
  for (std::size_t k = 0;
       a.planned && a.mapping.model == MotionModel::kRotation && k < a.mapping.cameras.size();
       ++k) {
    if (!(a.mapping.cameras[k].focal_px > 0.0)) {
      Fail(Item(f + ".cameras", k) + ".focal_px", "expected a number > 0 (rotation model)");
    }
  }
  a.alignment.status = a.mapping.cameras.empty() ? Status::kNoConsensus : Status::kOk;
  a.alignment.message = a.mapping.cameras.empty() ? a.status_message : "ok";
  a.alignment.model = a.mapping.model;
  a.alignment.model_reason = StringAt(j, f, "model_reason");
  a.alignment.reference_image =
      IntAt(j, f, "reference_image", 0, std::max(0, static_cast<int>(a.images.size()) - 1));
  a.alignment.rms_error_initial_px = NumberAt(j, f, "rms_error_initial_px");
  a.alignment.rms_error_final_px = NumberAt(j, f, "rms_error_final_px");
  a.alignment.iterations = IntAt(j, f, "iterations", 0, INT32_MAX);
  a.alignment.wave_correction_applied =
      EnumAt(j, f, "wave_correction", &WaveCorrectionToString, &WaveCorrectionFromString);
  a.alignment.cameras = a.mapping.cameras;
  ReadCanvas(j, f, &a);
  p.gains = ReadGains(j, f);
  return p;
}

void ReadVersion(const json& root, StitchProject* project) {
  if (!root.is_object()) Fail("(top level)", "expected an object");
  if (StringAt(root, "", "format") != "convexstitch-project") {
    Fail("format", "expected \"convexstitch-project\"");
  }
  project->format_version = IntAt(root, "", "format_version", 1, INT32_MAX);
  if (project->format_version > kProjectFormatVersion) {
    throw ProjectError("project format " + std::to_string(project->format_version) +
                       " is newer than this convexstitch (reads " +
                       std::to_string(kProjectFormatVersion) + "); upgrade");
  }
  project->program_version = StringAt(root, "", "program_version");
}

void ReadProject(const json& root, StitchProject* project, ImageWriterOptions* writer) {
  ReadVersion(root, project);
  project->options = ReadOptions(root);
  *writer = ReadOutput(root);
  project->inputs = ReadInputs(root);
  if (!project->options.mask_paths.empty() &&
      project->options.mask_paths.size() != project->inputs.size()) {
    Fail("options.mask_paths", "expected none or one per input");
  }
  project->pairs = ReadPairs(root, project->inputs, &project->pair_inliers);
  const json& panoramas = ArrayAt(root, "", "panoramas");
  if (panoramas.empty()) Fail("panoramas", "expected at least one panorama");
  for (std::size_t p = 0; p < panoramas.size(); ++p) {
    project->panoramas.push_back(ReadPanorama(panoramas[p], Item("panoramas", p), project->inputs));
  }
}

}  // namespace

nlohmann::json ProjectToJson(const StitchProject& project, const ImageWriterOptions& writer) {
  json inputs = json::array();
  for (const ProjectInput& in : project.inputs) {
    inputs.push_back({{"path", in.path},
                      {"width_px", in.size.width_px},
                      {"height_px", in.size.height_px},
                      {"orientation", in.orientation},
                      {"content_hash", in.content_hash}});
  }
  json pairs = json::array();
  const bool with_inliers = project.pair_inliers.size() == project.pairs.size();
  for (std::size_t k = 0; k < project.pairs.size(); ++k) {
    const StitchPairReport& p = project.pairs[k];
    json pair = {{"image_a", p.image_a},
                 {"image_b", p.image_b},
                 {"num_matches", p.num_matches},
                 {"num_inliers", p.num_inliers},
                 {"confidence", p.confidence}};
    if (with_inliers) {
      const ProjectPairInliers& in = project.pair_inliers[k];
      json points = json::array();
      for (std::size_t i = 0; i < in.points_a.size() && i < in.points_b.size(); ++i) {
        points.push_back(
            {in.points_a[i].x(), in.points_a[i].y(), in.points_b[i].x(), in.points_b[i].y()});
      }
      pair["inliers"] = std::move(points);
    }
    pairs.push_back(std::move(pair));
  }
  json panoramas = json::array();
  for (const ProjectPanorama& p : project.panoramas) panoramas.push_back(PanoramaJson(p));
  return {{"format", "convexstitch-project"},
          {"format_version", project.format_version},
          {"program_version", project.program_version},
          {"options", OptionsJson(project.options)},
          {"output", OutputJson(writer)},
          {"inputs", inputs},
          {"pairs", pairs},
          {"panoramas", panoramas}};
}

bool ProjectFromJson(std::string_view text,
                     StitchProject* project,
                     ImageWriterOptions* writer,
                     std::string* error) {
  try {
    const json root = json::parse(text.begin(), text.end());
    StitchProject read;
    ImageWriterOptions read_writer;
    ReadProject(root, &read, &read_writer);
    *project = std::move(read);
    *writer = std::move(read_writer);
    return true;
  } catch (const json::exception& e) {  // Parse errors, number overflow (1e999).
    *error = std::string("not valid JSON: ") + e.what();
  } catch (const std::exception& e) {
    *error = e.what();
  }
  return false;
}

bool WriteProjectFile(const std::string& path,
                      const StitchResult& result,
                      const StitchOptions& options,
                      const ImageWriterOptions& writer,
                      std::string* error) {
  namespace fs = std::filesystem;
  StitchProject project = MakeStitchProject(result, options);
  std::error_code ec;
  const fs::path folder = fs::absolute(path, ec).parent_path();
  for (ProjectInput& in : project.inputs) {
    in.content_hash = FileContentHash(in.path, error);
    if (in.content_hash.empty()) return false;
    const fs::path absolute = fs::absolute(in.path, ec);
    const fs::path relative = absolute.lexically_relative(folder);
    in.path = relative.empty() ? absolute.string() : relative.string();
  }
  for (std::string& mask : project.options.mask_paths) {
    if (mask.empty()) continue;
    const fs::path relative = fs::absolute(mask, ec).lexically_relative(folder);
    if (!relative.empty()) mask = relative.string();
  }
  // The attributes and metadata of the output come from the inputs again (ComposeAlignment).
  ImageWriterOptions saved = writer;
  saved.attributes.clear();
  saved.metadata.clear();
  return WriteFileAtomically(path, ProjectToJson(project, saved).dump(2) + "\n", error) ==
         Status::kOk;
}

int ReadProjectFile(const std::string& path,
                    StitchProject* project,
                    ImageWriterOptions* writer,
                    std::ostream& err) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    err << "convexstitch: " << path << ": cannot be read\n";
    return kExitIo;
  }
  std::ostringstream text;
  text << in.rdbuf();
  std::string error;
  if (!ProjectFromJson(text.str(), project, writer, &error)) {
    err << "convexstitch: " << path << ": " << error << '\n';
    return kExitInvalidInput;
  }
  return kExitOk;
}

std::string ResolveProjectPath(const std::string& project_path, const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.is_absolute()) return path;
  return (fs::path(project_path).parent_path() / p).lexically_normal().string();
}

std::string FileContentHash(const std::string& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot be read";
    return "";
  }
  std::uint64_t hash = 0xcbf29ce484222325ULL;  // FNV-1a 64-bit offset basis.
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    for (std::streamsize k = 0; k < in.gcount(); ++k) {
      hash = (hash ^ static_cast<unsigned char>(buffer[k])) * 0x100000001b3ULL;
    }
  }
  static const char kHex[] = "0123456789abcdef";
  std::string hex(16, '0');
  for (int k = 15; k >= 0; --k, hash >>= 4) hex[k] = kHex[hash & 0xF];
  return hex;
}

}  // namespace convexstitch::cli
