// The pieces of `convexstitch batch` (batch_job.h).
#include "batch_job.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

#include "cli_util.h"
#include "convexstitch/core/version.h"
#include "convexstitch/io/files.h"
#include "convexstitch/io/formats.h"
#include "convexstitch/io/image_stream.h"
#include "html_report.h"
#include "stitch_job.h"

namespace convexstitch::cli {

namespace fs = std::filesystem;

CommandText BatchText() {
  return {
      .name = "batch",
      .usage =
          "usage: convexstitch batch ROOT -o OUTDIR [--jobs N] [--format EXT] [stitch options]",
      .description =
          R"(Stitches every subfolder of ROOT that contains images into OUTDIR/<subfolder>.<EXT> (default
EXT png). One failing folder does not stop the others. Prints a summary table on stderr and
writes OUTDIR/summary.json. --jobs runs that many folders at once (default 1), each with
--threads threads (default all cores): J jobs use up to J x N threads, so with --jobs J pass
--threads (cores / J). Accepts every option of 'convexstitch stitch' listed below except -o and
--report (each folder's report is written as OUTDIR/<subfolder>.json). A subfolder whose files
could overwrite others (named summary or index, or P.1 beside P) is written as <name>~1.)",
      .footer = "exit codes: 0 only if every folder succeeded, 1 if any failed, 2 usage, 3 I/O."};
}

void AddBatchOptions(OptionTable* table, BatchOptions* b) {
  table->Text("-o,--output", &b->base.output, "OUTDIR", "output folder (required; created)");
  table->Integer("--jobs", &b->jobs, AtLeast(1), "N", "folders stitched at once (default 1)");
  table->Text("--format", &b->format, "EXT", "panorama file extension (default png)");
  table->Flag("--html", &b->html,
              "write OUTDIR/index.html (a sortable table of the folders) and a page per folder, "
              "OUTDIR/<folder>.html");
  AddStitchOptions(table, &b->base);
  table->Positionals("ROOT", &b->base.inputs);
}

BatchOptions ParseBatch(const std::vector<std::string>& args, bool* help) {
  BatchOptions b;
  OptionTable table(BatchText());
  AddBatchOptions(&table, &b);
  *help = table.PrintHelpIfAsked(args);
  if (*help) return b;
  table.Parse(args);
  b.base.command_line = args;
  b.base.command_line.insert(b.base.command_line.begin(), "batch");
  if (b.base.output.empty()) throw UsageError("missing -o OUTDIR");
  if (b.base.inputs.empty()) throw UsageError("missing ROOT");
  if (b.base.inputs.size() != 1) throw UsageError("batch takes exactly one ROOT folder");
  std::string why;
  if (b.format.empty() || b.format.find_first_of("/\\.") != std::string::npos ||
      !CanWriteImageFile("panorama." + b.format, &why)) {
    throw UsageError("--format '" + b.format + "': no image writer for that extension");
  }
  return b;
}

std::optional<int> PrepareBatch(const BatchOptions& b, std::string* error) {
  std::error_code ec;
  if (!fs::is_directory(b.root(), ec)) {
    *error = b.root() + ": no such folder";
    return kExitIo;
  }
  fs::create_directories(b.outdir(), ec);
  if (!fs::is_directory(b.outdir(), ec)) {
    *error = b.outdir() + ": cannot create the output folder";
    return kExitIo;
  }
  std::string why;
  const std::string probe_path = (fs::path(b.outdir()) / ("panorama." + b.format)).string();
  const Status probed = ImageWriter::Probe(probe_path, 4, PixelFormat::kUInt8, b.base.writer, &why);
  if (probed != Status::kOk) {
    *error = why + " (checked before any work)";
    return probed == Status::kInvalidOptions ? kExitUsage : kExitIo;
  }
  return std::nullopt;
}

namespace {

// The image files directly in `folder` (by extension), counted up to `stop_at`.
int CountImageFiles(const fs::path& folder, int stop_at = std::numeric_limits<int>::max()) {
  int count = 0;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(folder, ec)) {
    count += f.is_regular_file() && HasImageFileExtension(f.path().string());
    if (count >= stop_at) break;
  }
  return count;
}

bool HasImageFile(const fs::path& folder) { return CountImageFiles(folder, 1) > 0; }

}  // namespace

namespace {

// "P.k" with k all digits: the prefix P, else "".
std::string NumberedPrefix(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == name.size()) return "";
  for (std::size_t i = dot + 1; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return "";
  }
  return name.substr(0, dot);
}

}  // namespace

std::vector<std::string> OutputStems(const std::vector<std::string>& names) {
  const std::set<std::string> all(names.begin(), names.end());
  // The prefixes P of every folder name "P.k": a stem P would write that folder's files.
  std::set<std::string> numbered_prefixes;
  for (const std::string& name : names) {
    if (std::string prefix = NumberedPrefix(name); !prefix.empty()) {
      numbered_prefixes.insert(std::move(prefix));
    }
  }
  std::set<std::string> taken = all;
  std::vector<std::string> stems(names.size());
  // Escaped stems are decided in sorted order, so that they depend on the set alone.
  std::vector<std::size_t> order(names.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return names[a] < names[b]; });
  for (const std::size_t k : order) {
    const std::string& name = names[k];
    const std::string prefix = NumberedPrefix(name);
    const bool clashes =
        name == "summary" || name == "index" || (!prefix.empty() && all.count(prefix) > 0);
    if (!clashes) {
      stems[k] = name;
      continue;
    }
    for (int n = 1;; ++n) {
      std::string stem = name + "~" + std::to_string(n);
      if (taken.count(stem) == 0 && numbered_prefixes.count(stem) == 0) {
        taken.insert(stem);
        stems[k] = std::move(stem);
        break;
      }
    }
  }
  return stems;
}

std::vector<BatchFolder> FindFolders(const BatchOptions& b) {
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(b.root(), ec)) {
    if (!entry.is_directory()) continue;
    // An OUTDIR inside ROOT holds this batch's panoramas: never a folder to stitch.
    std::error_code same_ec;
    if (fs::equivalent(entry.path(), b.outdir(), same_ec)) continue;
    if (HasImageFile(entry.path())) paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  std::vector<std::string> names;
  names.reserve(paths.size());
  for (const std::string& path : paths) names.push_back(fs::path(path).filename().string());
  const std::vector<std::string> stems = OutputStems(names);
  std::vector<BatchFolder> folders;
  folders.reserve(paths.size());
  for (std::size_t k = 0; k < paths.size(); ++k) folders.push_back({paths[k], stems[k]});
  return folders;
}

FolderResult StitchFolder(const BatchOptions& b, const BatchFolder& batch_folder) {
  StitchCliOptions o = b.base;
  const std::string& folder = batch_folder.path;
  const std::string& stem = batch_folder.stem;
  if (stem.empty() || stem.find_first_of("/\\") != std::string::npos) {
    throw std::invalid_argument("StitchFolder: the stem '" + stem + "' is not a file name");
  }
  o.inputs = {folder};
  o.output = (fs::path(b.outdir()) / (stem + "." + b.format)).string();
  o.report = (fs::path(b.outdir()) / (stem + ".json")).string();
  o.quiet = true;
  if (b.html) o.html = (fs::path(b.outdir()) / (stem + ".html")).string();
  FolderResult r;
  std::ostringstream log;
  const auto start = std::chrono::steady_clock::now();
  try {
    // The hooks only bring the report back (no views; the panoramas go to their files).
    StitchJobHooks hooks;
    r.code = StitchJob(o, log, &r.summary, &hooks);
    if (!hooks.report.is_object()) {  // The job stopped before any work: no report.
      r.images_offered = CountImageFiles(folder);
    } else {
      for (const auto& pano : hooks.report.value("panoramas", nlohmann::ordered_json::array())) {
        r.panoramas += !pano.value("output", std::string()).empty();
      }
      for (const auto& in : hooks.report.value("inputs", nlohmann::ordered_json::array())) {
        ++r.images_offered;
        r.images_used += in.value("used", false);
      }
    }
  } catch (const std::exception& e) {
    r.code = kExitFailed;
    r.summary = std::string("internal error: ") + e.what();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.log = log.str();
  return r;
}

int Summarize(const BatchOptions& b,
              const std::vector<BatchFolder>& folders,
              const std::vector<FolderResult>& results,
              std::ostream* table) {
  std::ostringstream discarded;
  std::ostream& out = table != nullptr ? *table : discarded;
  nlohmann::ordered_json summary;
  summary["version"] = FullVersion();
  summary["root"] = b.root();
  int failed = 0;
  out << "folder                           exit  seconds  result\n";
  for (size_t k = 0; k < folders.size(); ++k) {
    const std::string name = fs::path(folders[k].path).filename().string();
    const FolderResult& r = results[k];
    failed += r.code != 0;
    char line[512];
    std::snprintf(line, sizeof(line), "%-32s %4d %8.2f  %s\n", name.c_str(), r.code, r.seconds,
                  r.summary.c_str());
    out << line;
    summary["folders"].push_back({{"folder", name},
                                  {"stem", folders[k].stem},
                                  {"exit_code", r.code},
                                  {"ok", r.code == 0},
                                  {"seconds", r.seconds},
                                  {"summary", r.summary},
                                  {"panoramas", r.panoramas},
                                  {"images_used", r.images_used},
                                  {"images_offered", r.images_offered},
                                  {"log", r.log}});
  }
  summary["num_folders"] = folders.size();
  summary["num_failed"] = failed;
  std::string error;
  if (WriteFileAtomically((fs::path(b.outdir()) / "summary.json").string(), summary.dump(2) + "\n",
                          &error) != Status::kOk) {
    out << "convexstitch: " << error << '\n';
    return kExitIo;
  }
  if (b.html && !WriteHtmlPage((fs::path(b.outdir()) / "index.html").string(),
                               BatchHtmlPage(summary, b.base.command_line), &error)) {
    out << "convexstitch: " << error << '\n';
    return kExitIo;
  }
  if (folders.empty()) {
    out << "convexstitch: no subfolder of " << b.root() << " contains images\n";
    return kExitInvalidInput;
  }
  return failed == 0 ? kExitOk : kExitFailed;
}

}  // namespace convexstitch::cli
