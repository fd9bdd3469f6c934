// One run's output folder: never two runs' files mixed, no stale temporaries of killed writes.
//
// A writer (splash track, synth, gamma, compare) names the files and folders it writes, relative to
// its output folder; a name may hold shell wildcards (`profiles_*.csv`, fnmatch(3)).
// PrepareOutputFolder() then
//   - refuses a folder that holds any of them (kInvalidArgument, exit 2: it names the folder and
//     the file and says to give another folder or `--overwrite`), unless `overwrite`, in which case
//     those files are removed first (only those: other files in the folder are kept);
//   - removes `.tmp-PID-*` temporaries (core/atomic_file.h) left by killed processes (PID no longer
//     running); temporaries of a running process are kept;
//   - creates the folder (kIo naming it when it cannot).
// Not thread-safe with respect to other writers of the same folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"

namespace splash::core {

struct OutputFolderOptions {
  bool overwrite = false;
  // How the refusal tells the user to choose another folder ("--output-dir").
  std::string folder_flag = "--output-dir";
};

// The refusal alone (no file touched): kInvalidArgument when `dir` is a file or, without
// `overwrite`, holds any of `outputs`. For writers that refuse before hours of work and prepare
// the folder only when they write.
Status CheckOutputFolder(const std::filesystem::path& dir, const std::vector<std::string>& outputs,
                         const OutputFolderOptions& options = {});

Status PrepareOutputFolder(const std::filesystem::path& dir,
                           const std::vector<std::string>& outputs,
                           const OutputFolderOptions& options = {});

// The entries of `dir` whose names match one of `patterns` (fnmatch(3)), sorted; empty when `dir`
// does not exist.
std::vector<std::filesystem::path> MatchingEntries(const std::filesystem::path& dir,
                                                   const std::vector<std::string>& patterns);

// Removes the `.tmp-PID-*` files of `dir` whose PID is not a running process; returns how many.
int RemoveStaleTemporaries(const std::filesystem::path& dir);

}  // namespace splash::core
