// Output of `splash gamma`: a short text table for the terminal and the full results as JSON
// (gamma.json) and HDF5 (gamma.h5), with provenance. Formats: docs/formats/gamma.md.
// Files are written atomically. Not thread-safe (HDF5).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "compare/gamma_estimator.h"
#include "core/provenance.h"
#include "core/samples.h"
#include "core/table.h"

namespace splash::compare {

struct GammaEntry {
  std::string label;   // file stem, or "pooled"
  std::string source;  // input path(s)
  core::Calibration calibration;
  GammaResult result;
  core::Table profiles;
};

std::string FormatGammaSummary(const std::vector<GammaEntry>& entries);
std::string GammaJson(const std::vector<GammaEntry>& entries, const core::Provenance& p);
// Writes profiles_<label>.csv, gamma.h5 and, last (the file that marks the folder complete),
// gamma.json into `dir` (created), each atomically. The caller refuses a folder holding an earlier
// run first (core::PrepareOutputFolder with GammaOutputs()).
core::Status WriteGammaOutputs(const std::filesystem::path& dir,
                               const std::vector<GammaEntry>& entries, const core::Provenance& p);
// The names WriteGammaOutputs writes (wildcards: core/output_folder.h).
const std::vector<std::string>& GammaOutputs();

}  // namespace splash::compare
