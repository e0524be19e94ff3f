// libFuzzer target: the correspondence-file parser of the CLI (app/correspondences.cc) on
// arbitrary bytes. Beyond "no crash, no sanitizer report", it checks the parser's contract:
//   ok      => src, dst and line_numbers have one entry per correspondence; every coordinate is
//              finite; the line numbers are 1-based, strictly increasing and within the input's
//              lines; printing the result in the file format and parsing it again gives the same
//              numbers bit for bit (the parser is a function of the text, nothing else); and
//              every token of the accepted text is a decimal number (IsDecimalNumber below, a
//              grammar written independently of the parser's std::from_chars).
//   not ok  => kInvalidInput (a string stream cannot fail to read) with a non-empty message
//              that names the input.
// Built as a libFuzzer executable by scripts/fuzz.sh and, with replay_main.cc, as a ctest test
// over tests/fuzz/corpus/correspondences and tests/fuzz/regressions/correspondences.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <string_view>

#include "correspondences.h"

namespace {

using convexstitch::Status;
using convexstitch::cli::ParseCorrespondences;
using convexstitch::cli::ReadCorrespondencesResult;

[[noreturn]] void Fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "correspondences_fuzzer: %s (%s)\n", what, detail.c_str());
  std::abort();
}

void Check(bool condition, const char* what, const std::string& detail = "") {
  if (!condition) Fail(what, detail);
}

// The shortest text that parses back to exactly `v` (std::to_chars' round-trip guarantee).
void AppendNumber(std::string* out, double v) {
  char buffer[64];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof(buffer), v);
  Check(r.ec == std::errc(), "to_chars failed");
  out->append(buffer, r.ptr);
}

// [+-]? (digits [. digits?] | . digits) ([eE] [+-]? digits)?: what the file format calls a
// number. std::from_chars accepts exactly this (apart from inf/nan, which the parser rejects as
// non-finite) once the parser has skipped a leading '+'.
bool IsDecimalNumber(std::string_view t) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t start = i;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i;
    return i > start;
  };
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  bool mantissa = digits();
  if (i < t.size() && t[i] == '.') {
    ++i;
    mantissa = digits() || mantissa;
  }
  if (!mantissa) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    if (!digits()) return false;
  }
  return i == t.size();
}

// Every token of every line, without comments, as the file format defines them.
void CheckTokens(const std::string& text) {
  std::size_t line_start = 0;
  while (line_start < text.size()) {
    std::size_t line_end = text.find('\n', line_start);
    if (line_end == std::string::npos) line_end = text.size();
    std::string_view line(text.data() + line_start, line_end - line_start);
    line = line.substr(0, line.find('#'));
    std::size_t pos = 0;
    while (pos < line.size()) {
      const std::size_t end = std::min(line.find_first_of(" \t,\r", pos), line.size());
      if (end > pos) {
        const std::string_view token = line.substr(pos, end - pos);
        Check(IsDecimalNumber(token), "accepted a token that is not a decimal number",
              std::string(token));
      }
      pos = end + 1;
    }
    line_start = line_end + 1;
  }
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  const ReadCorrespondencesResult r = ParseCorrespondences(in, "fuzz-input");
  if (!r.ok()) {
    Check(r.status == Status::kInvalidInput, "failure other than kInvalidInput", r.message);
    Check(!r.message.empty(), "empty failure message");
    Check(r.message.rfind("fuzz-input:", 0) == 0, "message does not name the input", r.message);
    return 0;
  }
  const auto& c = r.correspondences;
  Check(c.src.size() == c.dst.size() && c.src.size() == c.line_numbers.size(),
        "src, dst and line_numbers differ in size");
  // std::getline counts a last line without '\n' too.
  std::size_t lines = 0;
  for (char ch : text) lines += ch == '\n' ? 1 : 0;
  if (!text.empty() && text.back() != '\n') ++lines;
  std::string printed;
  for (std::size_t i = 0; i < c.src.size(); ++i) {
    Check(std::isfinite(c.src[i].x()) && std::isfinite(c.src[i].y()) &&
              std::isfinite(c.dst[i].x()) && std::isfinite(c.dst[i].y()),
          "non-finite coordinate accepted", "correspondence " + std::to_string(i));
    Check(c.line_numbers[i] >= 1 && static_cast<std::size_t>(c.line_numbers[i]) <= lines,
          "line number outside the input", std::to_string(c.line_numbers[i]));
    Check(i == 0 || c.line_numbers[i] > c.line_numbers[i - 1], "line numbers not increasing");
    for (double v : {c.src[i].x(), c.src[i].y(), c.dst[i].x(), c.dst[i].y()}) {
      AppendNumber(&printed, v);
      printed += ' ';
    }
    printed += '\n';
  }
  CheckTokens(text);
  std::istringstream again(printed);
  const ReadCorrespondencesResult r2 = ParseCorrespondences(again, "printed");
  Check(r2.ok(), "printed correspondences do not parse", r2.message);
  const auto& c2 = r2.correspondences;
  Check(c2.src.size() == c.src.size(), "round trip changed the count");
  for (std::size_t i = 0; i < c.src.size(); ++i) {
    Check(SameBits(c2.src[i].x(), c.src[i].x()) && SameBits(c2.src[i].y(), c.src[i].y()) &&
              SameBits(c2.dst[i].x(), c.dst[i].x()) && SameBits(c2.dst[i].y(), c.dst[i].y()),
          "round trip changed a number", "correspondence " + std::to_string(i));
    Check(c2.line_numbers[i] == static_cast<int>(i) + 1, "round trip changed a line number");
  }
  return 0;
}
