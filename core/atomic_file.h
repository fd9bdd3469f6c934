// Atomic output: write to a temporary name in the destination folder, rename when complete.
//
// A reader never sees a half-written file and a file that already exists under the final name is
// untouched until the new one is complete. The temporary keeps the final extension (some writers,
// such as OpenCV's imwrite, choose the format from it). Not thread-safe per object.
#pragma once

#include <filesystem>
#include <functional>

#include "core/error.h"

namespace splash::core {

class AtomicOutput {
 public:
  // `final_path`: where the file must appear. Nothing touches the disk yet.
  explicit AtomicOutput(std::filesystem::path final_path);
  // Removes the temporary file when Commit() was not called or failed.
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }

  // Renames the temporary to the final name (atomic on POSIX within one file system).
  // Fails with kIo naming both paths when the temporary is missing or the rename fails.
  Status Commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Calls `writer(temp_path)`, then renames on success. On failure (writer error or exception) the
// temporary is removed, the final path is untouched and the error is returned (exceptions are
// converted to kIo errors naming the file).
Status WriteAtomically(const std::filesystem::path& final_path,
                       const std::function<Status(const std::filesystem::path&)>& writer);

// Writes `text` to `path` atomically.
Status WriteTextAtomically(const std::filesystem::path& path, const std::string& text);

// The whole content of `path` (bytes as they are); kIo naming the path when it cannot be read.
Result<std::string> ReadWholeFile(const std::filesystem::path& path);

}  // namespace splash::core
