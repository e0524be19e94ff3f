#include "convexstitch/io/files.h"

#include <signal.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include "temporary_path.h"

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

// True if `pid` may still be running: kill(pid, 0) succeeds, or fails only for lack of
// permission (another user's live process). Only ESRCH proves that the process is gone.
bool MayBeRunning(long pid) {
  if (pid <= 0) return true;  // Never a writer of ours: keep the file.
  if (::kill(static_cast<pid_t>(pid), 0) == 0) return true;
  return errno != ESRCH;
}

}  // namespace

std::optional<TemporaryFileName> ParseTemporaryFileName(std::string_view file_name) {
  const std::string_view marker = internal::kTemporaryMarker;
  if (file_name.size() < 2 || file_name.front() != '.') return std::nullopt;
  // The target name may itself contain the marker's text only in theory; the last occurrence
  // is the one the writer appended.
  const std::size_t at = file_name.rfind(marker);
  if (at == std::string_view::npos || at < 2) return std::nullopt;
  std::string_view rest = file_name.substr(at + marker.size());
  TemporaryFileName parsed;
  parsed.target_name = std::string(file_name.substr(1, at - 1));
  const char* end = rest.data() + rest.size();
  auto [after_pid, ec] = std::from_chars(rest.data(), end, parsed.pid);
  if (ec != std::errc() || after_pid == end || *after_pid != '-') return std::nullopt;
  unsigned long counter = 0;
  auto [after_counter, ec2] = std::from_chars(after_pid + 1, end, counter);
  if (ec2 != std::errc() || after_counter == after_pid + 1) return std::nullopt;
  const std::string_view suffix(after_counter, static_cast<std::size_t>(end - after_counter));
  if (!suffix.empty()) {
    // Only a pyramid level's scratch file: ".level<k>".
    constexpr std::string_view kLevel = ".level";
    if (suffix.substr(0, kLevel.size()) != kLevel || suffix.size() == kLevel.size()) {
      return std::nullopt;
    }
    for (const char c : suffix.substr(kLevel.size())) {
      if (c < '0' || c > '9') return std::nullopt;
    }
  }
  return parsed;
}

int RemoveStaleTemporaries(const std::string& directory,
                           const std::function<bool(const std::string& target_name)>& is_target) {
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(directory.empty() ? "." : directory, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::optional<TemporaryFileName> parsed =
        ParseTemporaryFileName(it->path().filename().string());
    if (!parsed || !is_target(parsed->target_name) || MayBeRunning(parsed->pid)) continue;
    std::error_code remove_ec;
    if (it->is_regular_file(remove_ec) && fs::remove(it->path(), remove_ec)) ++removed;
  }
  return removed;
}

Status WriteFileAtomically(const std::string& path, std::string_view bytes, std::string* message) {
  const fs::path temporary = internal::TemporaryPathFor(path);
  const auto fail = [&](const std::string& why) {
    std::error_code ec;
    fs::remove(temporary, ec);
    if (message != nullptr) *message = path + ": cannot write: " + why;
    return Status::kIoError;
  };
  {
    struct Closer {
      void operator()(std::FILE* f) const { std::fclose(f); }
    };
    std::unique_ptr<std::FILE, Closer> file(std::fopen(temporary.c_str(), "wb"));
    if (file == nullptr) return fail(std::strerror(errno));
    if (std::fwrite(bytes.data(), 1, bytes.size(), file.get()) != bytes.size() ||
        std::fflush(file.get()) != 0) {
      return fail(std::strerror(errno));
    }
    if (std::fclose(file.release()) != 0) return fail(std::strerror(errno));
  }
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) return fail(ec.message());
  if (message != nullptr) *message = "ok";
  return Status::kOk;
}

}  // namespace convexstitch
