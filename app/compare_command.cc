// `convexstitch compare`: two images sample by sample, one JSON object on stdout.
#include <cmath>

#include "cli_util.h"
#include "commands.h"
#include "convexstitch/io/compare.h"
#include "convexstitch/io/image_io.h"
#include "option_table.h"

namespace convexstitch::cli {
namespace {

CommandText CompareText() {
  return {
      .name = "compare",
      .usage = "usage: convexstitch compare A B [options]",
      .description =
          R"(Compares two images sample by sample (OpenImageIO; integer files are scaled to [0, 1]) and
prints one JSON object. Exit 0 when they agree: same size and channels, at most P percent of
samples differ by more than T, and none by more than H.)",
      .footer = "exit codes: 0 agree, 1 differ, 2 usage, 3 I/O."};
}

struct CompareCommandOptions {
  CompareOptions compare;
  std::string diff;
  std::vector<std::string> files;
};

CompareCommandOptions ParseCompare(const std::vector<std::string>& args, bool* help) {
  CompareCommandOptions o;
  OptionTable table(CompareText());
  table.Real("--fail", &o.compare.fail_threshold, {}, "T", "per-sample threshold (default 1e-6)");
  table.Real("--failpercent", &o.compare.fail_percent, {}, "P",
             "allowed percentage of samples over T (default 0)");
  table.Real("--hardfail", &o.compare.hard_fail, {}, "H",
             "no sample may differ by more than H (default: no limit)");
  table.Text("--diff", &o.diff, "FILE", "write |A - B| to FILE");
  table.Positionals("FILES", &o.files);
  *help = table.PrintHelpIfAsked(args);
  if (*help) return o;
  table.Parse(args);
  if (o.files.size() != 2) throw UsageError("compare needs exactly two images A B");
  std::string why;
  if (!o.compare.Validate(&why)) throw UsageError(why);
  return o;
}

nlohmann::ordered_json ImageJson(const std::string& path, const Image& image) {
  return {{"path", path},
          {"width", image.width_px},
          {"height", image.height_px},
          {"channels", image.channels}};
}

// The error statistics of same-size images into `out`.
void AddErrors(const CompareResult& r, nlohmann::ordered_json* out) {
  (*out)["mean_error"] = r.mean_error;
  (*out)["max_error"] = r.max_error;
  (*out)["rms_error"] = r.rms_error;
  (*out)["psnr_db"] =
      std::isfinite(r.psnr_db) ? nlohmann::ordered_json(r.psnr_db) : nlohmann::ordered_json("inf");
  (*out)["failing_samples"] = r.num_failing;
  (*out)["failing_percent"] = r.failing_percent;
  (*out)["max_error_at"] = {r.max_error_x, r.max_error_y, r.max_error_channel};
}

}  // namespace

int RunCompareCommand(const std::vector<std::string>& args) {
  bool help = false;
  const CompareCommandOptions o = ParseCompare(args, &help);
  if (help) return kExitOk;
  nlohmann::ordered_json out;
  LoadImageResult a = LoadImage(o.files[0]);
  LoadImageResult b = a.ok() ? LoadImage(o.files[1]) : LoadImageResult{};
  if (!a.ok() || !b.ok()) {
    out["status"] = "io_error";
    out["message"] = !a.ok() ? a.message : b.message;
    PrintJson(out);
    return kExitIo;
  }
  const CompareResult r = CompareImages(a.image, b.image, o.compare);
  out["status"] = StatusToString(r.status);
  out["message"] = r.message;
  out["agree"] = r.agree;
  out["same_size"] = r.same_size;
  out["a"] = ImageJson(o.files[0], a.image);
  out["b"] = ImageJson(o.files[1], b.image);
  if (r.same_size) {
    AddErrors(r, &out);
    if (!o.diff.empty()) {
      const SaveImageResult saved = SaveImage(o.diff, AbsoluteDifference(a.image, b.image));
      if (!saved.ok()) {
        out["diff_error"] = saved.message;
        PrintJson(out);
        return kExitIo;
      }
      out["diff"] = o.diff;
    }
  }
  PrintJson(out);
  return r.agree ? kExitOk : kExitFailed;
}

}  // namespace convexstitch::cli
