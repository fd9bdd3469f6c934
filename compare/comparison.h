// `splash compare`: gamma(13d +- 5d) against Theta/Theta_t, experiment beside simulation (the
// reference paper's Figure 5), with the numbers, the tracking quality of every run and the
// closure health of every DEM case, as figures, CSV/HDF5 tables and a report (Markdown and HTML
// with the figures embedded).
//
// Units: every point carries gamma in its own units (m^2/s^3 for the experiment, U^3/d for the
// DEM) and the dimensionless gamma / (g~ sqrt((s-1) g d)) that puts both on one axis.
// DEM points that are not steady or whose closures failed are flagged and drawn hollow, never
// mixed silently with good ones. Experiment samples must be in SI (a dimensionless experiment
// file is a "mixed units" kData error naming the run).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "compare/campaign.h"
#include "compare/dem_cases.h"
#include "compare/gamma_options.h"
#include "core/error.h"
#include "core/provenance.h"

namespace splash::compare {

struct ComparePoint {
  std::string series;  // the sand label, or "DEM, mass-weighted" / "DEM, number-weighted"
  std::string name;    // run or case name
  std::string source;  // samples file or case folder
  bool model = false;
  double theta_ratio = NAN;
  double gamma = NAN, lo = NAN, hi = NAN;  // 95 % time-block bootstrap-t, native units
  std::string unit;
  double gamma_dimensionless = NAN, lo_dimensionless = NAN, hi_dimensionless = NAN;
  long samples = 0, tracks = 0, blocks = 0;
  bool flagged = false;  // drawn hollow (DEM: not steady or closure failed)
  std::string note;      // flags and estimator warnings
};

// An experiment run ready for estimation: its samples file (tracked or given) and, when it was
// tracked, the track folder's summary.json (tracking quality).
struct ExperimentInput {
  CampaignRun run;
  std::filesystem::path samples;
  std::filesystem::path track_summary;  // empty: not available
};

struct TrackingQuality {
  std::string name;
  long frames = 0, detections = 0, tracks = 0, tracks_kept = 0, samples = 0, flagged = 0;
  long links = 0, gap_links = 0;
  double median_sigma_vz = NAN;  // m/s
  bool available = false;
};

struct Comparison {
  std::vector<ComparePoint> points;
  std::vector<TrackingQuality> tracking;
  std::vector<DemCaseRow> dem;
};

// Estimates every point. `gamma` gives window, resamples and seed (weighting is set per point).
core::Result<Comparison> BuildComparison(const std::vector<ExperimentInput>& experiments,
                                         const std::vector<std::filesystem::path>& dem_cases,
                                         const GammaOptions& gamma);

// Writes into `dir`: gamma_vs_theta.{png,svg,pdf}, compare_points.csv, compare_points.h5,
// dem_figures/ (when there are DEM cases: compare/dem_cases.h), report.md and report.html.
core::Status WriteComparison(const std::filesystem::path& dir, const std::string& title,
                             const Comparison& c, const core::Provenance& provenance);

}  // namespace splash::compare
