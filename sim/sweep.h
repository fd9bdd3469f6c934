// A sweep of transport cases (`splash dem sweep SWEEP.toml`): a grid and/or a list of cases,
// each a set of `splash dem run` configuration keys laid over a base configuration.
//
//   base = "bedload_theta2.toml"   # optional, relative to the sweep file
//   output_dir = "sweep"           # optional, relative to the working directory
//   jobs = 0                       # cases run at once (0: one per core), one thread each
//   [set]                          # keys applied to every case
//   "time.averaging_time" = 200
//   [grid]                         # every combination; the last key varies fastest
//   "flow.s" = [2, 2000]
//   "flow.theta_ratio" = [1.5, 2, 3, 4]
//   seed = [1, 2]
//   [[case]]                       # explicit cases, after the grid's
//   name = "bedload_6"             # optional folder name (default: from the keys)
//   "flow.s" = 2
//   "flow.theta_ratio" = 6
//
// Each case gets a folder named from its own keys ("s2_theta_ratio1.5_seed1") and a TOML overlay
// (dotted `key = value` lines) that the `dem run` option binder applies after the base file, so
// the keys, types and checks are exactly those of `splash dem run`. Failures (kConfig naming the
// file and key): unreadable TOML, a [grid] entry that is not a non-empty array, values that are
// not numbers, strings or booleans, no case at all, two cases with the same folder name.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/transport_options.h"

namespace splash::sim {

struct SweepCase {
  int index = 0;
  std::string name;     // folder name
  std::string overlay;  // TOML: [set] keys, then the case's own keys
  std::vector<std::pair<std::string, std::string>> keys;  // the case's own keys, TOML literals
};

struct SweepSpec {
  std::filesystem::path source;      // the sweep file
  std::filesystem::path base;        // empty: no base file
  std::filesystem::path output_dir;  // empty: not given
  int jobs = 0;
  std::vector<SweepCase> cases;
};

core::Result<SweepSpec> LoadSweep(const std::filesystem::path& path);

// How a sweep's cases are run (`splash dem sweep`).
struct SweepRunOptions {
  std::filesystem::path output_dir;  // the case folders go here, one per case name
  int jobs = 0;                      // cases at once; 0: the file's jobs, else one per core
  int task_index = -1;               // >= 0: only this case (a Slurm array task)
  long max_steps = 0;                // per case: stop (with a checkpoint) after this many steps
  bool paraview = false;             // ParaView snapshots for every case
  bool run_cases = true;             // false: log the finished cases, run nothing
  std::string command_line;          // for the provenance
};

// One case's resolved options (TransportOptions::Resolved) and their TOML (its config.toml).
struct SweepCaseConfig {
  TransportOptions options;
  std::string toml;
};

// Runs every unfinished case of `spec` (a finished one has its summary.json; one with a
// checkpoint is resumed), `jobs` at once on threads of their own, with `configs[i]` for case i.
// Returns the number of cases that failed (each logged with its error; the others still run).
// kInvalidArgument when `configs` does not hold one entry per case or the task index is out of
// range. Thread-safe for different output folders.
core::Result<int> RunSweep(const SweepSpec& spec, const std::vector<SweepCaseConfig>& configs,
                           const SweepRunOptions& options);

}  // namespace splash::sim
