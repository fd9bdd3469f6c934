// One transport case run to the end in its own folder, with checkpoints: the engine behind
// `splash dem run` and every case of `splash dem sweep`.
//
// Folder layout (docs/formats/dem.md): config.toml (the resolved options), checkpoint.bin (after
// every checkpoint interval), dem.h5 (H5MD, rewritten at each checkpoint), and at the end
// summary.json, samples.h5, figures/ (the profile figures, sim/dem_figures.h) and, with
// `paraview`, dem.pvd + snapshots/. Every file is written
// atomically. A case is finished when summary.json exists.
//
// Failure: the TransportRun's error (physics guard naming step and grains, I/O naming the
// path); the last checkpoint stays readable, so ResumeCase can continue after a fix or a kill.
// Thread-safe for different folders (`splash dem sweep` runs several cases at once).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "core/error.h"
#include "core/provenance.h"
#include "sim/transport_run.h"

namespace splash::sim {

struct CaseOptions {
  std::filesystem::path dir;
  std::string config_toml;   // resolved options as TOML (written to dir/config.toml)
  std::string command_line;  // for provenance
  long max_steps = 0;        // > 0: stop after this many steps in this call (with a checkpoint)
  bool paraview = true;      // write dem.pvd + snapshots at the end
  bool figures = true;       // write figures/fig1-4 (sim/dem_figures.h) at the end
  std::string log_name;      // prefix of progress log lines ("dem" by default)
  int threads = -1;          // ResumeCase: >= 0 overrides the run's thread count (0: automatic)
  // ResumeCase: the options of the folder's config.toml (resolved). The checkpoint's must match
  // them in every field that changes the physics (seed, s, Re, Theta, box, contact, times,
  // solver), else kData naming the field and both values: a checkpoint copied from another run.
  std::optional<TransportOptions> expected;
};

struct CaseOutcome {
  bool finished = false;  // false: stopped by max_steps; continue with ResumeCase
  long step = 0, total_steps = 0;
  std::optional<TransportSummary> summary;  // when finished
  size_t samples = 0;                       // particle samples written to samples.h5
};

// Folder files.
inline std::filesystem::path CheckpointPath(const std::filesystem::path& dir) {
  return dir / "checkpoint.bin";
}
inline std::filesystem::path SummaryPath(const std::filesystem::path& dir) {
  return dir / "summary.json";
}

// A fresh case: `resolved` must be validated and resolved (TransportOptions::Resolved). Fails
// (kInvalidArgument) when the folder already holds a checkpoint.
core::Result<CaseOutcome> RunCase(const TransportOptions& resolved, const CaseOptions& options);

// Continues the case in options.dir from its checkpoint (config.toml is read back for the
// provenance; options.config_toml is ignored).
core::Result<CaseOutcome> ResumeCase(const CaseOptions& options);

}  // namespace splash::sim
