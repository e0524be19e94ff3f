// convexstitch._convexstitch: the C++ side of the Python package (python/convexstitch/). It
// runs the CLI's own jobs (app/: the option tables, StitchJob, the batch's per-folder job,
// the homography command's estimation), so that keyword options are checked and named exactly
// as the CLI's long options, and a panorama or a batch folder written from Python is the file
// the CLI writes. The GIL is released while C++ works; the progress callback takes it back.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "batch_job.h"
#include "cli_util.h"
#include "convexstitch/core/status.h"
#include "convexstitch/core/version.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/compose.h"
#include "convexstitch/stitching/pipeline.h"
#include "homography_job.h"
#include "option_table.h"
#include "stitch_job.h"
#include "stitch_options.h"

namespace nb = nanobind;

namespace convexstitch::python {
namespace {

using cli::UsageError;

cli::CommandText PythonStitchText() {
  return {.name = "stitch", .usage = "convexstitch.stitch(inputs, output=None, **options)"};
}

// The options of stitch() (the CLI's stitch options, without -o and --report).
void AddPythonStitchRows(cli::OptionTable* table, cli::StitchCliOptions* o) {
  table->Text("-o,--output", &o->output, "FILE", "output panorama");
  cli::AddStitchOptions(table, o);
  table->Positionals("INPUT", &o->inputs);
}

// [(name, takes_value)] of a table's long options, without those in `hidden`.
nb::list OptionList(const cli::OptionTable& table, const std::vector<std::string>& hidden) {
  nb::list names;
  for (const cli::OptionTable::LongOption& option : table.LongOptions()) {
    bool skip = false;
    for (const std::string& h : hidden) skip = skip || option.name == h;
    if (!skip) names.append(nb::make_tuple(option.name, option.takes_value));
  }
  return names;
}

nb::list StitchOptionNames() {
  cli::StitchCliOptions o;
  cli::OptionTable table(PythonStitchText());
  AddPythonStitchRows(&table, &o);
  return OptionList(table, {"--output"});
}

nb::list BatchOptionNames() {
  cli::BatchOptions b;
  cli::OptionTable table(cli::BatchText());
  cli::AddBatchOptions(&table, &b);
  return OptionList(table, {"--output", "--format"});
}

// A UsageError is the caller's mistake: ValueError with the CLI's message.
[[noreturn]] void ThrowValueError(const std::string& what) { throw nb::value_error(what.c_str()); }

// ---------------------------------------------------------------------------------------
// Arrays in and out.

// One (H, W), (H, W, C) array as an ImageView; ValueError for what a view cannot describe.
ImageView ViewOf(const nb::ndarray<nb::ro, nb::device::cpu>& a, std::size_t index) {
  const std::string which = "inputs[" + std::to_string(index) + "]";
  ImageView view;
  if (a.dtype() == nb::dtype<std::uint8_t>()) {
    view.format = PixelFormat::kUInt8;
  } else if (a.dtype() == nb::dtype<std::uint16_t>()) {
    view.format = PixelFormat::kUInt16;
  } else if (a.dtype() == nb::dtype<float>()) {
    view.format = PixelFormat::kFloat32;
  } else {
    ThrowValueError(which + ": dtype must be uint8, uint16 or float32");
  }
  if (a.ndim() != 2 && a.ndim() != 3) {
    ThrowValueError(which + ": shape must be (H, W), (H, W, 3) or (H, W, 4), got " +
                    std::to_string(a.ndim()) + " dimensions");
  }
  const std::int64_t channels = a.ndim() == 3 ? static_cast<std::int64_t>(a.shape(2)) : 1;
  if (channels != 1 && channels != 3 && channels != 4) {
    ThrowValueError(which + ": shape must be (H, W), (H, W, 3) or (H, W, 4), got " +
                    std::to_string(channels) + " channels");
  }
  if (a.shape(0) < 2 || a.shape(1) < 2) {
    ThrowValueError(which + ": the image is empty (" + std::to_string(a.shape(0)) + " x " +
                    std::to_string(a.shape(1)) + " px)");
  }
  // Pixels and samples must be packed; rows may be apart (a crop of a larger array is read in
  // place). Strides are in elements.
  const bool packed_pixels =
      a.stride(1) == channels && (a.ndim() == 2 || a.stride(2) == 1 || channels == 1);
  if (!packed_pixels || a.stride(0) < static_cast<std::int64_t>(a.shape(1)) * channels) {
    ThrowValueError(which +
                    ": non-contiguous view (pixels or channels not adjacent in memory); pass "
                    "numpy.ascontiguousarray(...) of it");
  }
  view.data = a.data();
  view.height_px = static_cast<int>(a.shape(0));
  view.width_px = static_cast<int>(a.shape(1));
  view.channels = static_cast<int>(channels);
  view.row_stride_bytes = static_cast<std::ptrdiff_t>(a.stride(0)) *
                          static_cast<std::ptrdiff_t>(BytesPerSample(view.format));
  std::string why;
  if (!view.Validate(&why)) ThrowValueError(which + ": " + why);
  return view;
}

// The panorama of a CodedPanoramaSink as an (H, W, C) array of its depth (no copy: the array
// owns the sink's samples).
nb::object PanoramaArray(std::unique_ptr<CodedPanoramaSink> sink) {
  auto* samples = new std::vector<unsigned char>(std::move(sink->samples));
  nb::capsule owner(samples,
                    [](void* p) noexcept { delete static_cast<std::vector<unsigned char>*>(p); });
  const std::size_t shape[3] = {static_cast<std::size_t>(sink->height_px),
                                static_cast<std::size_t>(sink->width_px),
                                static_cast<std::size_t>(sink->channels)};
  switch (sink->format) {
    case PixelFormat::kUInt8:
      return nb::cast(nb::ndarray<nb::numpy, std::uint8_t>(samples->data(), 3, shape, owner));
    case PixelFormat::kUInt16:
      return nb::cast(nb::ndarray<nb::numpy, std::uint16_t>(
          reinterpret_cast<std::uint16_t*>(samples->data()), 3, shape, owner));
    case PixelFormat::kFloat32:
      break;
  }
  return nb::cast(
      nb::ndarray<nb::numpy, float>(reinterpret_cast<float*>(samples->data()), 3, shape, owner));
}

// ---------------------------------------------------------------------------------------
// Progress: the Python callable, called with the GIL; False cancels, an exception cancels and
// is raised again when Stitch returns.
// The callable is borrowed (a handle, no reference count of its own): StitchPy's argument
// keeps it alive, and the copies of this object that the job makes and destroys while the GIL
// is released then touch no Python object.
struct PythonProgress {
  nb::handle callable;
  std::shared_ptr<std::exception_ptr> error = std::make_shared<std::exception_ptr>();
  bool operator()(const std::string& stage, int done, int total) const {
    nb::gil_scoped_acquire gil;
    try {
      const nb::object go_on = callable(stage, done, total);
      return !(go_on.is(nb::bool_(false)));
    } catch (...) {
      if (!*error) *error = std::current_exception();
      return false;
    }
  }
};

// stitch(args, arrays, progress) -> (exit_code, status, message, report_json, panoramas).
// `args` is a command line of the CLI's stitch (INPUT... [-o OUTPUT] options); with arrays,
// they are the inputs and args has no INPUT.
nb::tuple StitchPy(const std::vector<std::string>& args,
                   const std::vector<nb::ndarray<nb::ro, nb::device::cpu>>& arrays,
                   nb::object progress) {
  cli::StitchCliOptions o;
  cli::OptionTable table(PythonStitchText());
  AddPythonStitchRows(&table, &o);
  try {
    table.Parse(args);
  } catch (const UsageError& e) {
    ThrowValueError(e.what());
  }
  cli::StitchJobHooks hooks;
  for (std::size_t i = 0; i < arrays.size(); ++i) {
    hooks.views.push_back({.path = "array:" + std::to_string(i), .view = ViewOf(arrays[i], i)});
  }
  if (!arrays.empty() && !o.inputs.empty()) ThrowValueError("pass either paths or arrays");
  if (arrays.empty() && o.inputs.empty()) ThrowValueError("no inputs given");
  if (!arrays.empty() && arrays.size() < 2) {
    ThrowValueError("need at least 2 images, got " + std::to_string(arrays.size()));
  }
  if (!arrays.empty() && !o.masks_dir.empty()) {
    ThrowValueError("masks: only for file inputs (masks are found by the files' names)");
  }
  o.quiet = true;
  PythonProgress python_progress{progress};
  if (!progress.is_none()) hooks.progress = python_progress;
  std::ostringstream log;
  std::string summary;
  int code = 0;
  {
    nb::gil_scoped_release released;
    code = cli::StitchJob(o, log, &summary, &hooks);
  }
  if (*python_progress.error) std::rethrow_exception(*python_progress.error);
  nb::list panoramas;
  for (std::unique_ptr<CodedPanoramaSink>& sink : hooks.panoramas) {
    panoramas.append(PanoramaArray(std::move(sink)));
  }
  const std::string report =
      hooks.report.is_null()
          ? std::string()
          : hooks.report.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  return nb::make_tuple(code, std::string(StatusToString(hooks.status)), hooks.message, report,
                        panoramas, log.str());
}

// read_image(path) -> (H, W, C) array of the file's own samples (uint8, uint16 codes or
// float32), upright (EXIF orientation applied), as the pipeline reads the file. OSError if it
// cannot be read.
nb::object ReadImagePy(const std::string& path) {
  LoadImageOptions options;
  options.max_megapixels = 1e12;  // No downscaling; keeps the integer codes (full_resolution).
  options.keep_full_resolution = true;
  LoadImageResult loaded;
  {
    nb::gil_scoped_release released;
    loaded = LoadImage(path, options);
  }
  if (!loaded.ok()) {
    PyErr_SetString(PyExc_OSError, loaded.message.c_str());
    throw nb::python_error();
  }
  auto sink = std::make_unique<CodedPanoramaSink>();
  sink->width_px = loaded.full_size.width_px;
  sink->height_px = loaded.full_size.height_px;
  sink->channels = loaded.image.channels;
  if (loaded.full_resolution) {
    const CodedImageSource& codes = *loaded.full_resolution;
    sink->format = codes.format();
    sink->samples.resize(codes.size_bytes());
    codes.ReadRegionNative(0, 0, codes.width_px(), codes.height_px(), sink->samples.data(),
                           nullptr);
  } else {  // Float files: the values.
    sink->format = PixelFormat::kFloat32;
    sink->samples.resize(loaded.image.pixels.size() * sizeof(float));
    std::memcpy(sink->samples.data(), loaded.image.pixels.data(), sink->samples.size());
  }
  return PanoramaArray(std::move(sink));
}

// estimate_homography(src, dst, args) -> the homography command's JSON object (text).
std::string EstimateHomographyPy(
    const nb::ndarray<const double, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>& src,
    const nb::ndarray<const double, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>& dst,
    const std::vector<std::string>& args) {
  cli::HomographyCommandOptions options;
  try {
    cli::ParseHomographyArgs(args, false, &options);
  } catch (const UsageError& e) {
    ThrowValueError(e.what());
  }
  if (src.shape(0) != dst.shape(0)) {
    ThrowValueError("src and dst must have the same number of points (" +
                    std::to_string(src.shape(0)) + " and " + std::to_string(dst.shape(0)) + ")");
  }
  cli::Correspondences data;
  const std::size_t n = src.shape(0);
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a(src(i, 0), src(i, 1)), b(dst(i, 0), dst(i, 1));
    if (!a.allFinite() || !b.allFinite()) {
      ThrowValueError("point " + std::to_string(i) + " is not finite (NaN or infinity)");
    }
    data.src.push_back(a);
    data.dst.push_back(b);
    data.line_numbers.push_back(static_cast<int>(i) + 1);
  }
  nlohmann::ordered_json out;
  {
    nb::gil_scoped_release released;
    int code = 0;
    out = cli::HomographyJson(options, data, &code);
  }
  return out.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

// ---------------------------------------------------------------------------------------
// Batch: the CLI's pieces, so that one Dask task per folder writes exactly the CLI's files.

cli::BatchOptions ParseBatchArgs(const std::vector<std::string>& args) {
  try {
    bool help = false;
    return cli::ParseBatch(args, &help);
  } catch (const UsageError& e) {
    ThrowValueError(e.what());
  }
}

// batch_prepare(args) -> the folders to stitch as (path, stem) pairs (OUTDIR made; the stem
// names the folder's files, cli::OutputStems); ValueError / OSError otherwise.
std::vector<std::pair<std::string, std::string>> BatchPreparePy(
    const std::vector<std::string>& args) {
  const cli::BatchOptions b = ParseBatchArgs(args);
  std::string error;
  if (const std::optional<int> failed = cli::PrepareBatch(b, &error)) {
    if (*failed == cli::kExitUsage) ThrowValueError(error);
    PyErr_SetString(PyExc_OSError, error.c_str());
    throw nb::python_error();
  }
  std::vector<std::pair<std::string, std::string>> folders;
  for (cli::BatchFolder& f : cli::FindFolders(b)) {
    folders.emplace_back(std::move(f.path), std::move(f.stem));
  }
  return folders;
}

std::vector<cli::BatchFolder> BatchFoldersOf(
    const std::vector<std::pair<std::string, std::string>>& folders) {
  std::vector<cli::BatchFolder> out;
  for (const auto& [path, stem] : folders) out.push_back({path, stem});
  return out;
}

nb::dict RowOf(const std::string& folder, const std::string& stem, const cli::FolderResult& r) {
  nb::dict row;
  row["folder"] = nb::str(std::filesystem::path(folder).filename().string().c_str());
  row["stem"] = stem;
  row["exit_code"] = r.code;
  row["ok"] = r.code == 0;
  row["seconds"] = r.seconds;
  row["summary"] = r.summary;
  row["log"] = r.log;
  row["panoramas"] = r.panoramas;
  row["images_used"] = r.images_used;
  row["images_offered"] = r.images_offered;
  return row;
}

// batch_folder(args, folder, stem) -> its summary row (a dict). Never raises for a failed
// folder.
nb::dict BatchFolderPy(const std::vector<std::string>& args,
                       const std::string& folder,
                       const std::string& stem) {
  const cli::BatchOptions b = ParseBatchArgs(args);
  cli::FolderResult r;
  {
    nb::gil_scoped_release released;
    r = cli::StitchFolder(b, cli::BatchFolder{folder, stem});
  }
  return RowOf(folder, stem, r);
}

// batch_summarize(args, folders, rows) -> batch's exit code; writes OUTDIR/summary.json.
int BatchSummarizePy(const std::vector<std::string>& args,
                     const std::vector<std::pair<std::string, std::string>>& folders,
                     const nb::list& rows) {
  const cli::BatchOptions b = ParseBatchArgs(args);
  std::vector<cli::FolderResult> results;
  for (nb::handle row : rows) {
    cli::FolderResult r;
    r.code = nb::cast<int>(row["exit_code"]);
    r.summary = nb::cast<std::string>(row["summary"]);
    r.log = nb::cast<std::string>(row["log"]);
    r.seconds = nb::cast<double>(row["seconds"]);
    r.panoramas = nb::cast<int>(row["panoramas"]);
    r.images_used = nb::cast<int>(row["images_used"]);
    r.images_offered = nb::cast<int>(row["images_offered"]);
    results.push_back(std::move(r));
  }
  if (results.size() != folders.size()) ThrowValueError("one row per folder is needed");
  return cli::Summarize(b, BatchFoldersOf(folders), results, nullptr);
}

}  // namespace
}  // namespace convexstitch::python

NB_MODULE(_convexstitch, m) {
  using namespace convexstitch::python;
  m.doc() = "convexstitch's C++ core (use the convexstitch package's functions instead).";
  m.attr("__version__") = std::string(convexstitch::FullVersion());
  m.def("stitch_option_names", &StitchOptionNames,
        "[(long option, takes a value)] of stitch(), from the CLI's option table");
  m.def("batch_option_names", &BatchOptionNames,
        "[(long option, takes a value)] of batch(), from the CLI's option table");
  m.def("stitch", &StitchPy, nb::arg("args"), nb::arg("arrays"), nb::arg("progress").none(),
        "Runs the CLI's stitch job; returns (exit_code, status, message, report_json, "
        "panoramas, log).");
  m.def("read_image", &ReadImagePy, nb::arg("path"),
        "An image file's samples as an (H, W, C) array of its own type (uint8, uint16, "
        "float32), upright.");
  m.def("estimate_homography", &EstimateHomographyPy, nb::arg("src"), nb::arg("dst"),
        nb::arg("args"), "The homography command's JSON object for these points.");
  m.def("batch_prepare", &BatchPreparePy, nb::arg("args"),
        "Checks batch's options, makes OUTDIR; returns the folders to stitch, (path, stem).");
  m.def("batch_folder", &BatchFolderPy, nb::arg("args"), nb::arg("folder"), nb::arg("stem"),
        "Stitches one folder as the CLI's batch does; returns its summary row.");
  m.def("batch_summarize", &BatchSummarizePy, nb::arg("args"), nb::arg("folders"), nb::arg("rows"),
        "Writes OUTDIR/summary.json; returns batch's exit code.");
}
