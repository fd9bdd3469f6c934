// A comparison campaign (`splash compare CAMPAIGN.toml`): the experiment runs and the DEM cases
// that go on one gamma(13d +- 5d) against Theta/Theta_t figure.
//
//   title = "Wind tunnel, March 2026"
//   [thresholds]                 # u*_t of each sand, m/s (or u_star_t in a run)
//   fine = 0.21
//   coarse = 0.27
//   [[run]]
//   label = "fine"               # the series (one per sand)
//   name = "fine_u030"           # optional; default: label + index
//   samples = "runs/f030/track.h5"   # an already tracked samples file (SI), or:
//   frames = "runs/f030/frames"      # frames (folder, glob, multipage TIFF or video) and
//   calibration = "runs/f030/calibration.toml"   # their calibration: tracked, cached
//   u_star = 0.30                # m/s; default: the calibration's u_star
//   [dem]
//   sweep = "sweep_reference"    # a `splash dem sweep` output folder (every finished case), and/or
//   cases = ["runs/dem_a", "runs/dem_b"]   # `splash dem run` folders
//
// Paths are relative to the campaign file. Theta/Theta_t = (u*/u*_t)^2 for the experiment; the
// DEM's own Theta/Theta_t for the model. Errors (kConfig / kData naming the file, line and run):
// unreadable TOML, unknown keys, a run with neither samples nor frames (or both), frames without
// a calibration, a missing file or folder, a run without u*_t, u* <= 0, a sweep folder without
// finished cases.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"

namespace splash::compare {

struct CampaignRun {
  std::string label, name;
  std::filesystem::path samples;  // empty when tracked from frames
  std::filesystem::path frames, calibration;
  double u_star = 0;    // m/s; 0: from the calibration
  double u_star_t = 0;  // m/s
  int line = 0;         // in the campaign file
};

struct Campaign {
  std::filesystem::path source;
  std::string title;
  std::vector<CampaignRun> runs;
  std::vector<std::filesystem::path> dem_cases;  // finished case folders (sweep cases expanded)
  std::filesystem::path dem_sweep;               // empty: none
};

core::Result<Campaign> LoadCampaign(const std::filesystem::path& path);

}  // namespace splash::compare
