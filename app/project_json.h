// The project file (`stitch --project`, `compose`): StitchProject (stitching/project.h) and the
// output options as JSON, and back. Schema: docs/cli.md "Project file".
#pragma once

#include <ostream>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "convexstitch/io/image_stream.h"
#include "convexstitch/stitching/project.h"

namespace convexstitch::cli {

// The project's JSON (doubles with 17 significant digits: they read back exactly).
nlohmann::json ProjectToJson(const StitchProject& project, const ImageWriterOptions& writer);

// Parses a project file's text into *project and *writer. False, with *error naming the field
// ("panoramas[0].cameras[2].H_ref_from_image: expected a 3x3 array of numbers"), for
// malformed JSON, a newer format version, a missing or mistyped field, a non-finite number, an
// index out of range or invalid options; never throws.
bool ProjectFromJson(std::string_view text,
                     StitchProject* project,
                     ImageWriterOptions* writer,
                     std::string* error);

// Reads the project file `path` (ProjectFromJson); on failure prints "convexstitch: PATH: why"
// on `err` and returns kExitIo (cannot be read) or kExitInvalidInput (malformed), else kExitOk.
int ReadProjectFile(const std::string& path,
                    StitchProject* project,
                    ImageWriterOptions* writer,
                    std::ostream& err);

// Writes the project of a Stitch run with `options` and `writer` to `path` atomically: input
// paths relative to the project file's folder (absolute where no relative path exists), each
// input's content hash. False with *error if an input cannot be read or the file written.
bool WriteProjectFile(const std::string& path,
                      const StitchResult& result,
                      const StitchOptions& options,
                      const ImageWriterOptions& writer,
                      std::string* error);

// The path of a project's input `path` (as stored) for opening: relative to the project file's
// folder unless absolute.
std::string ResolveProjectPath(const std::string& project_path, const std::string& path);

// 64-bit FNV-1a of the file's bytes as 16 hex digits; "" (with *error) if it cannot be read.
std::string FileContentHash(const std::string& path, std::string* error);

}  // namespace convexstitch::cli
