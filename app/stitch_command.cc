#include "stitch_command.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "cli_util.h"
#include "convexstitch/io/compare.h"
#include "convexstitch/io/files.h"
#include "convexstitch/io/formats.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/pipeline.h"
#include "run_outputs.h"

namespace convexstitch::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kStitchUsage = R"(usage: convexstitch stitch INPUT... -o OUTPUT [options]

Stitches overlapping images into panoramas. INPUT is a folder (its image files, sorted by
name; other files are skipped with a warning) or image files. Every connected group of two or
more overlapping images becomes a panorama: OUTPUT, then OUTPUT with ".1", ".2", ... before
the extension. The format follows OUTPUT's extension (png, jpg, tif, exr, ...); an alpha
(coverage) channel is written where the format has one.

options:
  -o, --output FILE        output panorama (required)
  --report FILE            write a JSON report (inputs, pairs, panoramas, transforms, timings)
  --model NAME             auto (default) | planar | rotation
  --projection NAME        plane | cylindrical | spherical (default: plane for planar,
                           spherical for rotation)
  --estimator NAME         mestimator (default) | lo-ransac: pairwise homography estimator
  --solver NAME            dlt | convexdlt-bbox | convexdlt-minrect (default) | convexdlt-minquad
  --threads N              worker threads (default 1); output is identical for every N
  --seed N                 seed of the randomized parts (default 1592639710)
  --max-megapixels M       canvas budget: larger panoramas are not rendered (default 250)
  --work-megapixels W      registration resolution for features (default 0.6)
  --max-input-megapixels M inputs whose header declares more pixels are left out before
                           decoding (decompression bombs; default 1000; 0 = no limit)
  --match-neighbors K      match only images at most K apart in name order (default 0 = all)
  --match-candidates M     past 2M+1 images, match each image only with its M best candidates
                           by feature votes (Brown & Lowe; default 6; 0 = all pairs)
  --min-confidence C       pair confidence threshold, inliers/(8+0.3*matches) (default 1)
  --blend NAME             multiband (default) | feather | none
  --seam NAME              distance (default) | graphcut
  --no-gain                disable gain compensation
  --crop                   crop to the largest fully covered rectangle
  --jpeg-quality Q         1..100 (default 95)
  --deflate-level N        TIFF/PNG compression effort 1 (fastest) .. 9 (smallest) (default 4)
  --matcher NAME           kdforest (default: approximate, ~2x faster at 2000 features,
                           seeded per pair) | bruteforce (exact)
  --memory-budget MB       compositing memory, decoded-input cache included (default 1024)
  --depth D                auto (default: the inputs' highest) | 8 | 16 | float
  --tiled                  tiled TIFF/EXR output (256 px tiles); BigTIFF is automatic past 4 GB
  --bigtiff                force BigTIFF (TIFF output)
  --pyramid                tiled TIFF with reduced-resolution levels for viewers
  --masks DIR              feature masks: DIR/<stem>.<image extension> for each input (where
                           it exists) limits its features to where channel 0 > 0.5; it must
                           have the image's size
  --quiet                  no progress output
  -h, --help               this help

exit codes: 0 ok, 1 stitching failed (no overlap, over budget, alignment failed),
2 usage (also: an output or report path that is an input), 3 I/O (missing or unreadable
input, unwritable output, an output format that cannot be written faithfully), 4 invalid
input (no images, a single image). Safety guarantees: docs/cli.md "Safety".
)";

constexpr const char* kBatchUsage =
    R"(usage: convexstitch batch ROOT -o OUTDIR [--jobs N] [--format EXT] [stitch options]

Stitches every subfolder of ROOT that contains images into OUTDIR/<subfolder>.<EXT> (default
EXT png). One failing folder does not stop the others. Prints a summary table on stderr and
writes OUTDIR/summary.json. --jobs runs that many folders at once (default 1). Accepts every
option of 'convexstitch stitch' except -o and --report (each folder's report is written as
OUTDIR/<subfolder>.json).

exit codes: 0 only if every folder succeeded, 1 if any failed, 2 usage, 3 I/O.
)";

constexpr const char* kCompareUsage = R"(usage: convexstitch compare A B [options]

Compares two images sample by sample (OpenImageIO; integer files are scaled to [0, 1]) and
prints one JSON object. Exit 0 when they agree: same size and channels, at most P percent of
samples differ by more than T, and none by more than H.

options:
  --fail T          per-sample threshold (default 1e-6)
  --failpercent P   allowed percentage of samples over T (default 0)
  --hardfail H      no sample may differ by more than H (default: no limit)
  --diff FILE       write |A - B| to FILE
  -h, --help        this help

exit codes: 0 agree, 1 differ, 2 usage, 3 I/O.
)";

struct StitchCliOptions {
  std::vector<std::string> inputs;
  std::string output;
  std::string report;
  bool quiet = false;
  std::string masks_dir;      // --masks: folder of feature masks, by file stem.
  ImageWriterOptions writer;  // --depth, --tiled, --bigtiff, --pyramid, --jpeg-quality,
                              // --deflate-level.
  StitchOptions stitch;
};

// Streams one panorama into its file: opens the writer when the final size is known, then
// writes the rows as the compositor produces them. Finish() renames the file into place; a
// sink destroyed without it leaves nothing behind (ImageWriter removes its temporary).
class FileSink final : public PanoramaSink {
 public:
  FileSink(std::string path, ImageWriterOptions options)
      : path_(std::move(path)), options_(std::move(options)) {}
  Status Begin(const CanvasBounds& canvas,
               int channels,
               PixelFormat format,
               std::string* message) override {
    ImageWriter::OpenResult opened =
        ImageWriter::Open(path_, canvas.width_px, canvas.height_px, channels, format, options_);
    if (!opened.ok()) {
      *message = opened.message;
      return opened.status;
    }
    writer_ = std::move(opened.writer);
    return Status::kOk;
  }
  Status WriteRows(int y0, const Image& rows, std::string* message) override {
    return writer_->WriteRows(y0, rows, message);
  }
  // Codes of the file's type go to the file unchanged.
  Status WriteCodeRows(int y0,
                       int /*width_px*/,
                       int rows,
                       int /*channels*/,
                       PixelFormat format,
                       const void* codes,
                       std::string* message) override {
    return writer_->WriteCodeRows(y0, rows, format, codes, message);
  }
  // The writer rounds to the file's integer type: the compositor may buffer rows in it.
  std::optional<PixelFormat> quantized_format() const override {
    if (!writer_ || writer_->written_format() == PixelFormat::kFloat32) return std::nullopt;
    return writer_->written_format();
  }
  Status Finish(std::string* message) {
    if (!writer_) {
      *message = path_ + ": nothing was written";
      return Status::kIoError;
    }
    return writer_->Finish(message);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  ImageWriterOptions options_;
  std::unique_ptr<ImageWriter> writer_;
};

// Parses the stitch options shared by `stitch` and `batch`; returns false if `token` is not
// one of them.
bool ParseStitchOption(const std::string& token, Args* args, StitchCliOptions* o) {
  StitchOptions& s = o->stitch;
  if (token == "--model") {
    const std::string v = args->Value(token);
    if (v == "auto") {
      s.alignment.auto_model = true;
    } else if (MotionModelFromString(v, &s.alignment.model)) {
      s.alignment.auto_model = false;
    } else {
      throw UsageError("unknown --model '" + v + "'");
    }
  } else if (token == "--projection") {
    ProjectionKind kind;
    const std::string v = args->Value(token);
    if (!ProjectionKindFromString(v, &kind)) throw UsageError("unknown --projection '" + v + "'");
    s.projection = kind;
  } else if (token == "--estimator") {
    const std::string v = args->Value(token);
    // Stitching always needs a robust estimator: "none" is refused like an unknown name.
    RobustMethod method = s.estimation.method;
    if (!RobustMethodFromString(v, &method) || method == RobustMethod::kNone) {
      throw UsageError("unknown --estimator '" + v + "'");
    }
    s.estimation.method = method;
  } else if (token == "--solver") {
    ApplySolverName(args->Value(token), &s.estimation);
  } else if (token == "--threads") {
    s.num_threads = static_cast<int>(args->IntValue(token));
    if (s.num_threads < 1) throw UsageError("--threads must be >= 1");
  } else if (token == "--seed") {
    const long long v = args->IntValue(token);
    if (v < 0) throw UsageError("--seed must be >= 0");
    s.seed = static_cast<std::uint64_t>(v);
  } else if (token == "--max-megapixels") {
    s.max_megapixels = args->DoubleValue(token);
    if (!(s.max_megapixels > 0)) throw UsageError("--max-megapixels must be > 0");
  } else if (token == "--max-input-megapixels") {
    s.max_input_megapixels = args->DoubleValue(token);
    if (!(s.max_input_megapixels >= 0)) throw UsageError("--max-input-megapixels must be >= 0");
  } else if (token == "--work-megapixels") {
    s.work_megapixels = args->DoubleValue(token);
    if (!(s.work_megapixels > 0)) throw UsageError("--work-megapixels must be > 0");
  } else if (token == "--match-neighbors") {
    s.match_neighbors = static_cast<int>(args->IntValue(token));
    if (s.match_neighbors < 0) throw UsageError("--match-neighbors must be >= 0");
  } else if (token == "--match-candidates") {
    s.match_candidates = static_cast<int>(args->IntValue(token));
    if (s.match_candidates < 0) throw UsageError("--match-candidates must be >= 0");
  } else if (token == "--min-confidence") {
    s.min_pair_confidence = args->DoubleValue(token);
    if (!(s.min_pair_confidence >= 0)) throw UsageError("--min-confidence must be >= 0");
  } else if (token == "--blend") {
    const std::string v = args->Value(token);
    if (!BlendModeFromString(v, &s.compose.blend)) throw UsageError("unknown --blend '" + v + "'");
  } else if (token == "--seam") {
    const std::string v = args->Value(token);
    if (!SeamModeFromString(v, &s.compose.seam)) throw UsageError("unknown --seam '" + v + "'");
  } else if (token == "--no-gain") {
    s.compose.gain_compensation = false;
  } else if (token == "--crop") {
    s.compose.crop = true;
  } else if (token == "--jpeg-quality") {
    o->writer.jpeg_quality = static_cast<int>(args->IntValue(token));
    if (o->writer.jpeg_quality < 1 || o->writer.jpeg_quality > 100) {
      throw UsageError("--jpeg-quality: 1..100");
    }
  } else if (token == "--deflate-level") {
    o->writer.deflate_level = static_cast<int>(args->IntValue(token));
    if (o->writer.deflate_level < 1 || o->writer.deflate_level > 9) {
      throw UsageError("--deflate-level: 1..9");
    }
  } else if (token == "--matcher") {
    const std::string v = args->Value(token);
    if (!MatcherKindFromString(v, &s.matching.matcher)) {
      throw UsageError("unknown --matcher '" + v + "' (bruteforce or kdforest)");
    }
  } else if (token == "--memory-budget") {
    s.memory_budget_mb = args->DoubleValue(token);
    if (!(s.memory_budget_mb >= 64)) throw UsageError("--memory-budget must be >= 64 (MB)");
  } else if (token == "--depth") {
    const std::string v = args->Value(token);
    if (v == "auto")
      o->writer.format.reset();
    else if (v == "8")
      o->writer.format = PixelFormat::kUInt8;
    else if (v == "16")
      o->writer.format = PixelFormat::kUInt16;
    else if (v == "float")
      o->writer.format = PixelFormat::kFloat32;
    else
      throw UsageError("unknown --depth '" + v + "' (auto, 8, 16 or float)");
  } else if (token == "--tiled") {
    o->writer.tiled = true;
  } else if (token == "--bigtiff") {
    o->writer.bigtiff = true;
  } else if (token == "--pyramid") {
    o->writer.pyramid = true;
    o->writer.tiled = true;
  } else if (token == "--masks") {
    o->masks_dir = args->Value(token);
  } else if (token == "--quiet") {
    o->quiet = true;
  } else {
    return false;
  }
  return true;
}

// Why an input that the run would write over is refused (CollectInputs).
std::string OverwrittenInputMessage(const std::string& path) {
  return path +
         " is an input and an output of this run (-o, --report, or a panorama "
         "OUTPUT.N): it would be overwritten; choose another output path";
}

// Expands folders into their image files (sorted by name); warns about skipped files. A
// folder's files that this run writes (the panoramas, the report, their temporaries) are never
// inputs, so a second run into the same folder sees the same inputs; an explicit input that the
// run would overwrite is a usage error (*usage set).
bool CollectInputs(const std::vector<std::string>& inputs,
                   const RunOutputs& outputs,
                   std::vector<std::string>* images,
                   std::string* error,
                   bool* usage,
                   bool quiet) {
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      std::vector<std::string> files;
      for (const auto& entry : fs::directory_iterator(input, ec)) {
        if (!entry.is_regular_file()) continue;
        const std::string path = entry.path().string();
        if (ParseTemporaryFileName(entry.path().filename().string())) continue;
        if (outputs.Contains(path)) {
          // A panorama of an earlier run into this folder is skipped; any other image there
          // would be overwritten by the run: a source photo given as the output path.
          if (HasImageFileExtension(path) &&
              ImageFileSoftware(path).rfind("convexstitch", 0) != 0) {
            *error = OverwrittenInputMessage(path);
            *usage = true;
            return false;
          }
          if (!quiet)
            std::cerr << "convexstitch: skipping " << path << " (an output of this run)\n";
        } else if (HasImageFileExtension(path)) {
          files.push_back(path);
        } else if (!quiet) {
          std::cerr << "convexstitch: skipping " << path << " (not an image file)\n";
        }
      }
      if (ec) {
        *error = input + ": cannot list the folder: " + ec.message();
        return false;
      }
      std::sort(files.begin(), files.end());
      images->insert(images->end(), files.begin(), files.end());
    } else if (fs::exists(input, ec)) {
      if (outputs.Contains(input)) {
        *error = OverwrittenInputMessage(input);
        *usage = true;
        return false;
      }
      images->push_back(input);
    } else {
      *error = input + ": no such file or folder";
      return false;
    }
  }
  return true;
}

// The feature mask of every image: the image file in `dir` with the image's stem (the first
// by name if several extensions exist; never the image itself), or "" when there is none.
bool FindMasks(const std::string& dir,
               const std::vector<std::string>& images,
               std::vector<std::string>* masks,
               std::string* error) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    *error = dir + ": no such folder (--masks)";
    return false;
  }
  std::vector<fs::path> candidates;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && HasImageFileExtension(entry.path().string())) {
      candidates.push_back(entry.path());
    }
  }
  if (ec) {
    *error = dir + ": cannot list the folder (--masks): " + ec.message();
    return false;
  }
  std::sort(candidates.begin(), candidates.end());
  masks->assign(images.size(), "");
  for (size_t i = 0; i < images.size(); ++i) {
    const fs::path image(images[i]);
    for (const fs::path& candidate : candidates) {
      if (candidate.stem() != image.stem() || fs::equivalent(candidate, image, ec)) continue;
      (*masks)[i] = candidate.string();
      break;
    }
  }
  return true;
}

// "out/pano.jpg" + ".1" -> "out/pano.1.jpg".
std::string ComponentPath(const std::string& output, const std::string& suffix) {
  if (suffix.empty()) return output;
  const fs::path p(output);
  return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

double PeakRssMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux reports kilobytes.
}

nlohmann::ordered_json MatrixJson(const Eigen::Matrix3d& M) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2)});
  return rows;
}

nlohmann::ordered_json ReportJson(const StitchResult& result,
                                  const std::vector<std::string>& written) {
  nlohmann::ordered_json j;
  j["status"] = StatusToString(result.status);
  j["message"] = result.message;
  for (const StitchInputReport& in : result.inputs) {
    j["inputs"].push_back({{"path", in.path},
                           {"width", in.size.width_px},
                           {"height", in.size.height_px},
                           {"used", in.used},
                           {"features", in.num_features},
                           {"reason", in.reason},
                           {"decoded_in_strips", in.decoded_in_strips},
                           {"warnings", in.warnings}});
  }
  j["pair_selection"] = PairSelectionToString(result.pair_selection);
  j["num_candidate_pairs"] = result.pairs.size();
  j["pairs"] = nlohmann::ordered_json::array();
  for (const StitchPairReport& p : result.pairs) {
    j["pairs"].push_back({{"a", p.image_a},
                          {"b", p.image_b},
                          {"matches", p.num_matches},
                          {"inliers", p.num_inliers},
                          {"confidence", p.confidence},
                          {"accepted", p.accepted},
                          {"reason", p.reason}});
  }
  for (size_t k = 0; k < result.panoramas.size(); ++k) {
    const StitchPanorama& pano = result.panoramas[k];
    nlohmann::ordered_json pj;
    pj["output"] = k < written.size() ? written[k] : "";
    pj["rendered"] = pano.rendered;
    pj["message"] = pano.status_message;
    pj["images"] = pano.images;
    pj["model"] = MotionModelToString(pano.alignment.model);
    pj["model_reason"] = pano.alignment.model_reason;
    pj["projection"] = ProjectionKindToString(pano.mapping.projection);
    pj["reference_image"] =
        pano.images.empty()
            ? -1
            : pano.images[std::min<size_t>(pano.alignment.reference_image, pano.images.size() - 1)];
    // The colour profile the output carries (null: none), and whether the images disagree.
    const ImageAttribute* icc = FindAttribute(pano.attributes, kIccProfileAttribute);
    if (icc != nullptr && pano.icc_profile_image >= 0) {
      nlohmann::ordered_json profile = {{"from_image", pano.icc_profile_image},
                                        {"bytes", icc->value.size()}};
      const std::string description = DescribeIccProfile(icc->value).description;
      if (!description.empty()) profile["description"] = description;
      pj["icc_profile"] = profile;
    } else {
      pj["icc_profile"] = nullptr;
    }
    pj["icc_profiles_differ"] = pano.icc_profiles_differ;
    pj["warnings"] = pano.warnings;
    pj["rms_error_initial_px"] = pano.alignment.rms_error_initial_px;
    pj["rms_error_final_px"] = pano.alignment.rms_error_final_px;
    if (pano.rendered) {
      pj["width"] = pano.composed.canvas.width_px;
      pj["height"] = pano.composed.canvas.height_px;
      pj["tiles"] = pano.composed.num_tiles;
      pj["concurrent_tiles"] = pano.composed.concurrent_tiles;
      pj["estimated_compose_mb"] = pano.composed.estimated_peak_mb;
      pj["inputs_mb"] = pano.inputs_mb;
      pj["inputs_kept"] = pano.inputs_kept;
      pj["inputs_decoded_mb"] = pano.inputs_decoded_mb;
      pj["num_bands"] = pano.composed.num_bands;
      pj["fine_levels"] = pano.composed.fine_levels;
      pj["tile_px"] = pano.composed.tile_px;
      pj["compose_timings_s"] = {{"seams", pano.composed.seams_s},
                                 {"pass1", pano.composed.pass1_s},
                                 {"coarse", pano.composed.coarse_s},
                                 {"pass2", pano.composed.pass2_s}};
      // Per image, the transform into OUTPUT pixel coordinates.
      const CanvasBounds& c = pano.composed.canvas;
      Eigen::Matrix3d T_pano_from_surface = Eigen::Matrix3d::Identity();
      T_pano_from_surface(0, 2) = -c.x0;
      T_pano_from_surface(1, 2) = -c.y0;
      for (size_t i = 0; i < pano.images.size(); ++i) {
        const ImageCamera& cam = pano.mapping.cameras[i];
        nlohmann::ordered_json ij;
        ij["image"] = pano.images[i];
        if (pano.mapping.projection == ProjectionKind::kPlane &&
            pano.mapping.model == MotionModel::kPlanar) {
          Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
          S(0, 0) = S(1, 1) = pano.mapping.scale;
          ij["H_pano_from_image"] = MatrixJson(T_pano_from_surface * S * cam.H_ref_from_image);
        } else {
          ij["K"] = MatrixJson(cam.K());
          ij["R_camera_from_ref"] = MatrixJson(cam.R_camera_from_ref);
          ij["surface_scale"] = pano.mapping.scale;
          ij["surface_origin"] = {c.x0, c.y0};
        }
        if (i < pano.composed.gains.size()) ij["gains"] = pano.composed.gains[i];
        pj["transforms"].push_back(ij);
      }
    }
    j["panoramas"].push_back(pj);
  }
  for (const StitchStageTiming& t : result.timings) {
    j["timings_s"].push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  }
  j["peak_rss_mb"] = PeakRssMegabytes();
  return j;
}

// Runs one stitch job; returns the exit code. `log` receives progress and messages.
int StitchJob(const StitchCliOptions& o, std::ostream& log, std::string* summary) {
  std::vector<std::string> images;
  std::string error;
  const auto fail = [&](int code, const std::string& why) {
    *summary = why;
    log << "convexstitch: " << why << '\n';
    return code;
  };
  if (!o.report.empty() && RunOutputs(o.output, "").Contains(o.report)) {
    return fail(kExitUsage, "--report " + o.report +
                                " is the panorama path (or one of its .N "
                                "components); choose another report path");
  }
  const RunOutputs outputs(o.output, o.report);
  bool usage = false;
  if (!CollectInputs(o.inputs, outputs, &images, &error, &usage, o.quiet)) {
    return fail(usage ? kExitUsage : kExitIo, error);
  }
  if (images.size() < 2) {
    *summary = images.empty() ? "no image files found" : "a single image: nothing to stitch";
    log << "convexstitch: " << *summary << '\n';
    return kExitInvalidInput;
  }
  StitchOptions stitch_options = o.stitch;
  if (!o.masks_dir.empty() && !FindMasks(o.masks_dir, images, &stitch_options.mask_paths, &error)) {
    *summary = error;
    log << "convexstitch: " << error << '\n';
    return kExitIo;
  }
  if (!CanWriteImageFile(o.output, &error)) {
    *summary = error;
    log << "convexstitch: " << error << '\n';
    return kExitIo;
  }
  const fs::path out_dir = fs::absolute(o.output).parent_path();
  std::error_code ec;
  if (!fs::is_directory(out_dir, ec) || ::access(out_dir.c_str(), W_OK) != 0) {
    *summary = o.output + ": the output folder does not exist or is not writable";
    log << "convexstitch: " << *summary << '\n';
    return kExitIo;
  }
  // Output options the format cannot honour (--tiled for PNG, --depth float for JPEG, ...) are
  // a usage error before any work, not an I/O error after it; a format that cannot store an
  // RGBA panorama (HDR, PNM) or whose writer leaves an unreadable file (JPEG 2000) is an I/O
  // error before any work: a tiny panorama is written and read back (nothing is left behind).
  const Status probed = ImageWriter::Probe(o.output, 4, PixelFormat::kUInt8, o.writer, &error);
  if (probed != Status::kOk) {
    return fail(probed == Status::kInvalidOptions ? kExitUsage : kExitIo,
                error + " (checked before any work)");
  }
  // A run killed with SIGKILL cannot remove its temporaries: the next run on the same output
  // does, for the processes that are gone.
  const int stale = outputs.RemoveStaleTemporaries();
  if (stale > 0 && !o.quiet) {
    log << "convexstitch: removed " << stale << " temporary file(s) of an earlier run that "
        << "did not finish\n";
  }
  const bool tty = !o.quiet && ::isatty(STDERR_FILENO) && &log == &std::cerr;
  StitchProgress progress;
  if (!o.quiet) {
    progress = [&log, tty](const std::string& stage, int done, int total) {
      if (tty) {
        log << "\r" << stage << " " << done << "/" << total << "      " << std::flush;
        if (done == total) log << '\n';
      } else if (done == 0 || done == total) {
        log << "convexstitch: " << stage << " " << done << "/" << total << '\n';
      }
    };
  }
  // Every panorama streams into its file while it is composed (never whole in memory).
  std::map<std::string, std::unique_ptr<FileSink>> sinks;  // By panorama name.
  const StitchSinkFactory factory = [&](const StitchPanorama& pano) -> PanoramaSink* {
    ImageWriterOptions writer = o.writer;
    writer.attributes = pano.attributes;
    writer.metadata = pano.metadata;
    auto& sink = sinks[pano.name];
    sink = std::make_unique<FileSink>(ComponentPath(o.output, pano.name), writer);
    return sink.get();
  };
  const StitchResult result = Stitch(images, stitch_options, progress, factory);
  std::vector<std::string> written;
  int code = result.ok() ? kExitOk : (result.status == Status::kIoError ? kExitIo : kExitFailed);
  for (const StitchPanorama& pano : result.panoramas) {
    const auto found = sinks.find(pano.name);
    FileSink* sink = found == sinks.end() ? nullptr : found->second.get();
    if (!pano.rendered) {
      written.emplace_back("");
      if (!o.quiet) log << "convexstitch: panorama not rendered: " << pano.status_message << '\n';
      if (pano.composed.status == Status::kIoError) code = kExitIo;
      continue;
    }
    std::string finish_error;
    if (sink == nullptr || sink->Finish(&finish_error) != Status::kOk) {
      log << "convexstitch: " << finish_error << '\n';
      written.emplace_back("");
      code = kExitIo;
      continue;
    }
    written.push_back(sink->path());
  }
  sinks.clear();  // Removes the temporaries of panoramas that failed.
  for (const StitchInputReport& in : result.inputs) {
    if (o.quiet) continue;
    for (const std::string& warning : in.warnings)
      log << "convexstitch: warning: " << warning << '\n';
    if (!in.used) log << "convexstitch: left out " << in.path << ": " << in.reason << '\n';
  }
  for (const StitchPanorama& pano : result.panoramas) {
    if (o.quiet) break;
    for (const std::string& warning : pano.warnings)
      log << "convexstitch: warning: " << warning << '\n';
  }
  if (!result.ok()) log << "convexstitch: " << result.message << '\n';
  if (!o.report.empty()) {
    if (WriteFileAtomically(o.report, ReportJson(result, written).dump(2) + "\n", &error) !=
        Status::kOk) {
      log << "convexstitch: " << error << '\n';
      code = kExitIo;
    }
  }
  const size_t num_written = std::count_if(written.begin(), written.end(),
                                           [](const std::string& s) { return !s.empty(); });
  *summary = result.ok() ? std::to_string(num_written) + " panorama(s)" : result.message;
  return code;
}

StitchCliOptions ParseStitchArgs(const std::vector<std::string>& argv,
                                 bool batch,
                                 int* jobs,
                                 std::string* format) {
  StitchCliOptions o;
  Args args(argv);
  while (!args.Done()) {
    const std::string token = args.Next();
    if (token == "-o" || token == "--output") {
      o.output = args.Value(token);
    } else if (!batch && token == "--report") {
      o.report = args.Value(token);
    } else if (batch && token == "--jobs") {
      *jobs = static_cast<int>(args.IntValue(token));
      if (*jobs < 1) throw UsageError("--jobs must be >= 1");
    } else if (batch && token == "--format") {
      *format = args.Value(token);
    } else if (ParseStitchOption(token, &args, &o)) {
    } else if (args.IsFlag(token)) {
      throw UsageError("unknown option " + token);
    } else {
      o.inputs.push_back(token);
    }
  }
  if (o.output.empty()) throw UsageError(batch ? "missing -o OUTDIR" : "missing -o OUTPUT");
  if (o.inputs.empty()) throw UsageError(batch ? "missing ROOT" : "missing INPUT");
  if (batch && o.inputs.size() != 1) throw UsageError("batch takes exactly one ROOT folder");
  return o;
}

bool HasHelp(const std::vector<std::string>& args) {
  return std::any_of(args.begin(), args.end(),
                     [](const std::string& a) { return a == "-h" || a == "--help"; });
}

}  // namespace

int RunStitchCommand(const std::vector<std::string>& args) {
  if (HasHelp(args)) {
    std::cout << kStitchUsage;
    return kExitOk;
  }
  const StitchCliOptions o = ParseStitchArgs(args, false, nullptr, nullptr);
  std::string summary;
  return StitchJob(o, std::cerr, &summary);
}

int RunBatchCommand(const std::vector<std::string>& args) {
  if (HasHelp(args)) {
    std::cout << kBatchUsage;
    return kExitOk;
  }
  int jobs = 1;
  std::string format = "png";
  StitchCliOptions base = ParseStitchArgs(args, true, &jobs, &format);
  const std::string root = base.inputs[0];
  const std::string outdir = base.output;
  std::string why;
  if (format.empty() || format.find_first_of("/\\.") != std::string::npos ||
      !CanWriteImageFile("panorama." + format, &why)) {
    throw UsageError("--format '" + format + "': no image writer for that extension");
  }
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    std::cerr << "convexstitch: " << root << ": no such folder\n";
    return kExitIo;
  }
  fs::create_directories(outdir, ec);
  if (!fs::is_directory(outdir, ec)) {
    std::cerr << "convexstitch: " << outdir << ": cannot create the output folder\n";
    return kExitIo;
  }
  {
    // The format with every option, before any folder is stitched (see StitchJob).
    const std::string probe_path = (fs::path(outdir) / ("panorama." + format)).string();
    const Status probed = ImageWriter::Probe(probe_path, 4, PixelFormat::kUInt8, base.writer, &why);
    if (probed != Status::kOk) {
      std::cerr << "convexstitch: " << why << " (checked before any work)\n";
      return probed == Status::kInvalidOptions ? kExitUsage : kExitIo;
    }
  }
  std::vector<std::string> folders;
  for (const auto& entry : fs::directory_iterator(root, ec)) {
    if (!entry.is_directory()) continue;
    // An OUTDIR inside ROOT holds this batch's panoramas: never a folder to stitch.
    std::error_code same_ec;
    if (fs::equivalent(entry.path(), outdir, same_ec)) continue;
    bool has_image = false;
    for (const auto& f : fs::directory_iterator(entry.path(), ec)) {
      if (f.is_regular_file() && HasImageFileExtension(f.path().string())) {
        has_image = true;
        break;
      }
    }
    if (has_image) folders.push_back(entry.path().string());
  }
  std::sort(folders.begin(), folders.end());
  struct JobResult {
    int code = 0;
    std::string summary;
    std::string log;
    double seconds = 0.0;
  };
  std::vector<JobResult> results(folders.size());
  std::atomic<size_t> next{0};
  const auto worker = [&]() {
    for (size_t k = next++; k < folders.size(); k = next++) {
      StitchCliOptions o = base;
      const std::string name = fs::path(folders[k]).filename().string();
      o.inputs = {folders[k]};
      o.output = (fs::path(outdir) / (name + "." + format)).string();
      o.report = (fs::path(outdir) / (name + ".json")).string();
      o.quiet = true;
      std::ostringstream log;
      const auto start = std::chrono::steady_clock::now();
      try {
        results[k].code = StitchJob(o, log, &results[k].summary);
      } catch (const std::exception& e) {
        results[k].code = kExitFailed;
        results[k].summary = std::string("internal error: ") + e.what();
      }
      results[k].seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      results[k].log = log.str();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(jobs, static_cast<int>(folders.size())); ++t) {
    pool.emplace_back(worker);
  }
  worker();
  for (std::thread& t : pool) t.join();

  nlohmann::ordered_json summary;
  summary["root"] = root;
  int failed = 0;
  std::cerr << "folder                           exit  seconds  result\n";
  for (size_t k = 0; k < folders.size(); ++k) {
    const std::string name = fs::path(folders[k]).filename().string();
    failed += results[k].code != 0;
    char line[512];
    std::snprintf(line, sizeof(line), "%-32s %4d %8.2f  %s\n", name.c_str(), results[k].code,
                  results[k].seconds, results[k].summary.c_str());
    std::cerr << line;
    summary["folders"].push_back({{"folder", name},
                                  {"exit_code", results[k].code},
                                  {"ok", results[k].code == 0},
                                  {"seconds", results[k].seconds},
                                  {"summary", results[k].summary},
                                  {"log", results[k].log}});
  }
  summary["num_folders"] = folders.size();
  summary["num_failed"] = failed;
  std::string error;
  if (WriteFileAtomically((fs::path(outdir) / "summary.json").string(), summary.dump(2) + "\n",
                          &error) != Status::kOk) {
    std::cerr << "convexstitch: " << error << '\n';
    return kExitIo;
  }
  if (folders.empty()) {
    std::cerr << "convexstitch: no subfolder of " << root << " contains images\n";
    return kExitInvalidInput;
  }
  return failed == 0 ? kExitOk : kExitFailed;
}

int RunCompareCommand(const std::vector<std::string>& argv) {
  if (HasHelp(argv)) {
    std::cout << kCompareUsage;
    return kExitOk;
  }
  CompareOptions options;
  std::string diff;
  std::vector<std::string> files;
  Args args(argv);
  while (!args.Done()) {
    const std::string token = args.Next();
    if (token == "--fail") {
      options.fail_threshold = args.DoubleValue(token);
    } else if (token == "--failpercent") {
      options.fail_percent = args.DoubleValue(token);
    } else if (token == "--hardfail") {
      options.hard_fail = args.DoubleValue(token);
    } else if (token == "--diff") {
      diff = args.Value(token);
    } else if (args.IsFlag(token)) {
      throw UsageError("unknown option " + token);
    } else {
      files.push_back(token);
    }
  }
  if (files.size() != 2) throw UsageError("compare needs exactly two images A B");
  std::string why;
  if (!options.Validate(&why)) throw UsageError(why);
  nlohmann::ordered_json out;
  LoadImageResult a = LoadImage(files[0]);
  LoadImageResult b = a.ok() ? LoadImage(files[1]) : LoadImageResult{};
  if (!a.ok() || !b.ok()) {
    out["status"] = "io_error";
    out["message"] = !a.ok() ? a.message : b.message;
    PrintJson(out);
    return kExitIo;
  }
  const CompareResult r = CompareImages(a.image, b.image, options);
  out["status"] = StatusToString(r.status);
  out["message"] = r.message;
  out["agree"] = r.agree;
  out["same_size"] = r.same_size;
  out["a"] = {{"path", files[0]},
              {"width", a.image.width_px},
              {"height", a.image.height_px},
              {"channels", a.image.channels}};
  out["b"] = {{"path", files[1]},
              {"width", b.image.width_px},
              {"height", b.image.height_px},
              {"channels", b.image.channels}};
  if (r.same_size) {
    out["mean_error"] = r.mean_error;
    out["max_error"] = r.max_error;
    out["rms_error"] = r.rms_error;
    out["psnr_db"] = std::isfinite(r.psnr_db) ? nlohmann::ordered_json(r.psnr_db)
                                              : nlohmann::ordered_json("inf");
    out["failing_samples"] = r.num_failing;
    out["failing_percent"] = r.failing_percent;
    out["max_error_at"] = {r.max_error_x, r.max_error_y, r.max_error_channel};
    if (!diff.empty()) {
      const SaveImageResult saved = SaveImage(diff, AbsoluteDifference(a.image, b.image));
      if (!saved.ok()) {
        out["diff_error"] = saved.message;
        PrintJson(out);
        return kExitIo;
      }
      out["diff"] = diff;
    }
  }
  PrintJson(out);
  return r.agree ? kExitOk : kExitFailed;
}

}  // namespace convexstitch::cli
