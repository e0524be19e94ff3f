// `convexstitch compose`: renders a project file (stitch --project) again, without matching
// or aligning: byte-identical to the stitch run's output unless compositing options change.
#include <iostream>

#include "cli_util.h"
#include "commands.h"
#include "project_json.h"
#include "stitch_job.h"

namespace convexstitch::cli {
namespace {

CommandText ComposeText() {
  return {
      .name = "compose",
      .usage = "usage: convexstitch compose PROJECT -o OUTPUT [options]",
      .description =
          R"(Renders the panoramas of a project file (written by stitch --project) into OUTPUT, then
OUTPUT with ".1", ".2", ... before the extension, as stitch did, without matching or aligning
again. The inputs are read from the paths in the project (relative to its folder) and must
have the sizes and content hashes it records. Every option defaults to the project's value:
with none, the output is byte-identical to the stitch run's.)",
      .footer =
          R"(exit codes: 0 ok, 1 compositing failed, 2 usage, 3 I/O (a missing or unreadable input,
unwritable output), 4 invalid input (a malformed or newer project, an input whose size or
content differs from the project's).)"};
}

// The command line's rows writing into *o (its current values are the defaults).
void AddRows(OptionTable* table, StitchCliOptions* o, std::vector<std::string>* positionals) {
  table->Text("-o,--output", &o->output, "FILE", "output panorama (required)");
  table->Text("--report", &o->report, "FILE", "write a JSON report, as stitch --report");
  AddComposeCommandOptions(table, o);
  table->Positionals("PROJECT", positionals);
}

// The inputs' paths (resolved against the project's folder), each with the content hash the
// project records; the exit code of the first that is missing or differs.
int CheckInputs(const std::string& project_path,
                const StitchProject& project,
                std::vector<std::string>* paths) {
  for (std::size_t i = 0; i < project.inputs.size(); ++i) {
    const ProjectInput& in = project.inputs[i];
    paths->push_back(ResolveProjectPath(project_path, in.path));
    if (in.content_hash.empty()) continue;
    std::string error;
    const std::string hash = FileContentHash(paths->back(), &error);
    if (hash.empty()) {
      std::cerr << "convexstitch: inputs[" << i << "]: " << error << '\n';
      return kExitIo;
    }
    if (hash != in.content_hash) {
      std::cerr << "convexstitch: inputs[" << i << "]: " << paths->back()
                << " is not the file of the project (content hash " << hash << ", the project's "
                << in.content_hash << "); checked before any work\n";
      return kExitInvalidInput;
    }
  }
  return kExitOk;
}

}  // namespace

int RunComposeCommand(const std::vector<std::string>& args) {
  // First pass: the command line's own errors and the project's path.
  StitchCliOptions first;
  std::vector<std::string> positionals;
  {
    OptionTable table(ComposeText());
    AddRows(&table, &first, &positionals);
    if (table.PrintHelpIfAsked(args)) return kExitOk;
    table.Parse(args);
  }
  if (positionals.size() != 1) throw UsageError("expected one PROJECT file");
  if (first.output.empty()) throw UsageError("missing -o OUTPUT");
  const std::string project_path = positionals.front();
  StitchProject project;
  StitchCliOptions o;
  if (const int code = ReadProjectFile(project_path, &project, &o.writer, std::cerr)) {
    return code;
  }
  // Second pass: the project's values, then the command line's over them.
  o.stitch = project.options;
  o.stitch.align_only = false;
  positionals.clear();
  OptionTable table(ComposeText());
  AddRows(&table, &o, &positionals);
  table.Parse(args);
  std::vector<std::string> paths;
  if (const int code = CheckInputs(project_path, project, &paths)) return code;
  for (std::string& mask : o.stitch.mask_paths) {
    if (!mask.empty()) mask = ResolveProjectPath(project_path, mask);
  }
  return ComposeJob(o, ToStitchAlignment(project, paths), std::cerr);
}

}  // namespace convexstitch::cli
