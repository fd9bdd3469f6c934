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

}  // namespace splash::sim
