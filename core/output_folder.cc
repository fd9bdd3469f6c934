#include "core/output_folder.h"

#include <fnmatch.h>
#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <system_error>

namespace splash::core {
namespace fs = std::filesystem;

std::vector<fs::path> MatchingEntries(const fs::path& dir,
                                      const std::vector<std::string>& patterns) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    for (const std::string& p : patterns) {
      if (::fnmatch(p.c_str(), name.c_str(), FNM_PERIOD) == 0) {
        out.push_back(e.path());
        break;
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

int RemoveStaleTemporaries(const fs::path& dir) {
  int removed = 0;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  std::vector<fs::path> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".tmp-", 0) != 0) continue;
    const size_t dash = name.find('-', 5);
    if (dash == std::string::npos || dash == 5) continue;
    long pid = 0;
    try {
      size_t used = 0;
      pid = std::stol(name.substr(5, dash - 5), &used);
      if (used != dash - 5) continue;
    } catch (const std::exception&) {
      continue;
    }
    if (pid <= 0) continue;
    const bool alive = ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
    if (!alive) stale.push_back(e.path());
  }
  for (const fs::path& p : stale) {
    std::error_code rec;
    fs::remove_all(p, rec);
    if (!rec) ++removed;
  }
  return removed;
}

Status CheckOutputFolder(const fs::path& dir, const std::vector<std::string>& outputs,
                         const OutputFolderOptions& options) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    return Fail(ErrorCode::kInvalidArgument, "{}: output folder is a file; give another {}",
                dir.string(), options.folder_flag);
  }
  if (options.overwrite) return Ok();
  const std::vector<fs::path> earlier = MatchingEntries(dir, outputs);
  if (!earlier.empty()) {
    return Fail(ErrorCode::kInvalidArgument,
                "{} holds an earlier run ({}); give another {} or --overwrite (which removes that "
                "run's files first)",
                dir.string(), earlier.front().filename().string(), options.folder_flag);
  }
  return Ok();
}

Status PrepareOutputFolder(const fs::path& dir, const std::vector<std::string>& outputs,
                           const OutputFolderOptions& options) {
  SPLASH_RETURN_IF_ERROR(CheckOutputFolder(dir, outputs, options));
  std::error_code ec;
  for (const fs::path& p : MatchingEntries(dir, outputs)) {
    fs::remove_all(p, ec);
    if (ec) {
      return Fail(ErrorCode::kIo, "{}: cannot remove the earlier run's file: {}", p.string(),
                  ec.message());
    }
  }
  RemoveStaleTemporaries(dir);
  fs::create_directories(dir, ec);
  if (ec) {
    return Fail(ErrorCode::kIo, "{}: cannot create output folder: {}", dir.string(), ec.message());
  }
  return Ok();
}

}  // namespace splash::core
