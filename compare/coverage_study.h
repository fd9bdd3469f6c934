// The coverage study of the gamma intervals: synthetic correlated data with exactly
// known gamma (compare/synthetic_samples.h) in several scenarios and sizes, many replications,
// and the fraction of nominal 95 % intervals that contain the truth, per method.
// Deterministic for a seed and independent of the thread count. Thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "compare/gamma_options.h"
#include "compare/synthetic_samples.h"

namespace splash::compare {

struct CoverageCell {
  std::string scenario;  // "trajectory", "frame", "gust", "stress: ..."
  bool stress = false;   // a stress case: reported, not held to the 93-97 % target
  SyntheticSamplesOptions data;
};

struct CoverageOptions {
  std::vector<CoverageCell> cells;  // empty: DefaultCoverageCells()
  int replications = 400;           // per cell (2.5x this in cells below 5 000 samples)
  int resamples = 9999;
  uint64_t seed = 7;
  int threads = 0;              // over replications
  int block_se_lags = 2;        // GammaOptions::block_se_lags of the estimates
  std::string scenario_filter;  // only cells whose scenario contains it ("": all)
  int min_tracks = 0;           // only cells with at least this many tracks
};

struct CoverageRow {
  std::string scenario;
  bool stress = false;
  int tracks = 0, frames = 0;
  double mean_samples = 0, mean_blocks = 0, mean_block_length = 0;
  int replications = 0;
  double true_gamma = 0;
  double cover_time_block_t = 0, cover_trajectory_t = 0, cover_time_block_percentile = 0,
         cover_iid = 0;
  double mean_width_time_block_t = 0, mean_width_iid = 0;
  double cover_se = 0;  // binomial SE of a 95 % coverage estimate at this replication count
};

// Scenarios trajectory / frame / gust at n ~ 200, 2 000 and 20 000 samples, plus stress cells.
std::vector<CoverageCell> DefaultCoverageCells();

std::vector<CoverageRow> RunCoverageStudy(const CoverageOptions& options);

// A Markdown table of the rows.
std::string CoverageMarkdown(const std::vector<CoverageRow>& rows);

}  // namespace splash::compare
