// Reading and writing correspondence files: one match per line, "x1 y1 x2 y2" separated by
// spaces, tabs or commas; '#' starts a comment; blank lines are ignored. x2 ~ H x1.
#pragma once

#include <iosfwd>
#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/geometry/homography.h"

namespace convexstitch::cli {

struct Correspondences {
  Points2 src;                    // x1 y1, image 1.
  Points2 dst;                    // x2 y2, image 2.
  std::vector<int> line_numbers;  // 1-based source line of each correspondence.
};

struct ReadCorrespondencesResult {
  Status status = Status::kIoError;
  std::string message;
  Correspondences correspondences;
  bool ok() const { return status == Status::kOk; }
};

// Parses a stream. A malformed line (not exactly four numbers, or a non-finite number) gives
// kInvalidInput with its line number in the message.
ReadCorrespondencesResult ParseCorrespondences(std::istream& in, const std::string& name);

// Reads a file, or stdin for "-". A missing or unreadable file gives kIoError.
ReadCorrespondencesResult ReadCorrespondences(const std::string& path);

}  // namespace convexstitch::cli
