// One stitch run as `stitch` and each folder of `batch` do it: checks, inputs, the library's
// Stitch into streaming file sinks, messages, the report.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "convexstitch/stitching/compose.h"
#include "convexstitch/stitching/stages.h"
#include "stitch_options.h"

namespace convexstitch::cli {

class RunOutputs;

// Expands folders into their image files (sorted by name); warns about skipped files (unless
// `quiet`). A folder's files that this run writes (the panoramas, the report, their
// temporaries) are never inputs, so a second run into the same folder sees the same inputs; an
// explicit input that the run would overwrite is a usage error (*usage set). False with *error
// for a missing input or an unreadable folder.
bool CollectInputs(const std::vector<std::string>& inputs,
                   const RunOutputs& outputs,
                   std::vector<std::string>* images,
                   std::string* error,
                   bool* usage,
                   bool quiet);

// What a caller other than the CLI (the Python package) adds to a stitch job, and gets back.
struct StitchJobHooks {
  // Inputs given as pixels: used instead of the files of options.inputs (no masks).
  std::vector<StitchInput> views;
  // Called besides the progress printer; it may cancel (status kCancelled, no file written).
  StitchProgress progress;
  // Results: the status and message of the library's Stitch, the report (what --report
  // writes) and, without an output path (options.output empty), each rendered panorama in
  // memory at options.writer.format's depth (unset: the inputs' highest), in the order of
  // the report's panoramas.
  Status status = Status::kInvalidInput;
  std::string message;
  nlohmann::ordered_json report;
  std::vector<std::unique_ptr<CodedPanoramaSink>> panoramas;
};

// Runs one stitch job; returns the exit code. `log` receives progress and messages (the notes
// on skipped folder files go to stderr); *summary gets a one-line outcome for batch's table.
// `hooks` (optional): see StitchJobHooks; with hooks, an empty options.output keeps the
// panoramas in memory instead of writing them.
int StitchJob(const StitchCliOptions& options,
              std::ostream& log,
              std::string* summary,
              StitchJobHooks* hooks = nullptr);

// Renders `alignment` (a project's, ComposeAlignment) with o.stitch's options into o.output as
// StitchJob does (output checks, streaming sinks, messages, --report); returns the exit code.
int ComposeJob(const StitchCliOptions& o, const StitchAlignment& alignment, std::ostream& log);

}  // namespace convexstitch::cli
