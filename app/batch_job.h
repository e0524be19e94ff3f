// The pieces of `convexstitch batch`, shared by the CLI (batch_command.cc) and the Python
// package (python/convexstitch_ext.cc, whose batch runs one folder per Dask task): parse the
// options, prepare OUTDIR, find the folders, stitch one folder, write the summary. Every
// folder's files come from StitchFolder alone, so any scheduler gives the same files.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "option_table.h"
#include "stitch_options.h"

namespace convexstitch::cli {

CommandText BatchText();

struct BatchOptions {
  StitchCliOptions base;  // inputs = {ROOT}, output = OUTDIR.
  int jobs = 1;
  std::string format = "png";
  // --html: OUTDIR/index.html and a page per folder, OUTDIR/<folder>.html.
  bool html = false;
  const std::string& root() const { return base.inputs[0]; }
  const std::string& outdir() const { return base.output; }
};

// Adds batch's rows (-o, --jobs, --format, the stitch options, ROOT) to `table`.
void AddBatchOptions(OptionTable* table, BatchOptions* b);
// Parses batch's arguments (without the command name); throws UsageError. *help: --help or
// --version was given and printed (nothing else is done then).
BatchOptions ParseBatch(const std::vector<std::string>& args, bool* help);

// ROOT exists, OUTDIR is made, and the format takes every output option, before any folder is
// stitched (see StitchJob). Returns the exit code of a failure, with *error saying why.
std::optional<int> PrepareBatch(const BatchOptions& b, std::string* error);

// A folder to stitch and the stem of its files in OUTDIR: <stem>.<format> (then <stem>.1.<format>,
// ... for further panoramas), <stem>.json and, with --html, <stem>.html.
struct BatchFolder {
  std::string path;
  std::string stem;
};

// The output stems of the folders `names` (distinct, in any order), in that order: a folder's
// own name, unless its files could overwrite another's: the names "summary" and "index"
// (OUTDIR/summary.json, OUTDIR/index.html) and a name "P.k" (k digits) when P is also a folder
// (P.k.<format> is P's panorama k) become "<name>~N", the smallest N >= 1 that is no folder's
// name, no other stem and no folder's "<stem>.k" either. Depends only on the set of names, so
// every scheduler of the folders gets the same files.
std::vector<std::string> OutputStems(const std::vector<std::string>& names);

// The subfolders of ROOT with images, sorted by name (never OUTDIR), with their OutputStems.
std::vector<BatchFolder> FindFolders(const BatchOptions& b);

struct FolderResult {
  int code = 0;
  std::string summary;
  std::string log;
  double seconds = 0.0;
  // From the folder's report: panoramas written, images used of those offered.
  int panoramas = 0;
  int images_used = 0;
  int images_offered = 0;
};

// Stitches `folder` into OUTDIR/<stem>.<format> with its report OUTDIR/<stem>.json, quietly
// (StitchJob); an internal error is a failed result. Throws std::invalid_argument for a stem
// that is not a file name (empty or with a path separator: a caller's bug).
FolderResult StitchFolder(const BatchOptions& b, const BatchFolder& folder);

// Writes OUTDIR/summary.json for `results` (one per folder, in the order of `folders`), with
// --html OUTDIR/index.html from the same data, and, if `table` is not null, the summary
// table; returns batch's exit code.
int Summarize(const BatchOptions& b,
              const std::vector<BatchFolder>& folders,
              const std::vector<FolderResult>& results,
              std::ostream* table);

}  // namespace convexstitch::cli
