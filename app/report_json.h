// The JSON report of a stitch run (--report, and OUTDIR/<folder>.json of batch): a formatting of
// the library's StitchResult.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "convexstitch/stitching/pipeline.h"

namespace convexstitch::cli {

// `written[k]` is the file of panorama k ("" if it was not written).
nlohmann::ordered_json ReportJson(const StitchResult& result,
                                  const std::vector<std::string>& written);

}  // namespace convexstitch::cli
