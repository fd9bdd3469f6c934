// The gamma(13d +- 5d) estimator with cluster-bootstrap intervals (docs/statistics.md).
//
//   gamma = -(g~/2) sum_p w_p v_z,p^3 / sum_p w_p v_z,p^2
//
// over every sample whose height above the bed, z/d, lies in the open window (z_lo, z_hi).
// Default interval: time-block cluster bootstrap-t (blocks of L consecutive frames, each
// trajectory in the block of its first in-window frame; L = max(Politis-White circular block
// length of the per-frame influence series u_t = Y_t - R X_t, the longest in-window track
// duration)). Also reported: trajectory bootstrap-t, percentile intervals, BCa (optional),
// delta-method SEs (iid, trajectory, frame, two-way, time-block).
//
// Units: gamma is in the calibration's units (m/s^2 * m/s = m^2/s^3 in SI, U^3/d in the DEM's
// units); gamma_dimensionless = gamma / (g~ sqrt((s-1) g d)). Thread-safe; parallel inside.
// Failures (kData): no samples in the window, fewer than 2 tracks, zero denominator, NaN rows
// (unless drop_nan), mass weighting without a mass column, noise correction without sigma_vz.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "compare/gamma_options.h"
#include "core/error.h"
#include "core/samples.h"

namespace splash::compare {

struct Interval {
  double lo = NAN;
  double hi = NAN;
  bool available = false;
  bool Contains(double v) const { return available && lo <= v && v <= hi; }
};

struct GammaResult {
  // The estimate.
  double gamma = NAN;                // in velocity^3 / length units of the calibration
  double gamma_dimensionless = NAN;  // gamma / (g~ sqrt((s-1) g d))
  double gamma_scale = NAN;          // g~ sqrt((s-1) g d)
  double g_reduced = NAN;
  double sum_w_vz2 = 0, sum_w_vz3 = 0, sum_w = 0;
  double mean_vz2 = NAN, mean_vz3 = NAN;  // weighted means in the window

  // Intervals on gamma (same units as gamma).
  Interval time_block_t;  // the default
  Interval trajectory_t;
  Interval time_block_percentile;
  Interval trajectory_percentile;
  Interval time_block_bca;  // when options.bca
  Interval iid_normal;      // gamma +- z se_iid: what the textbook assumption would give

  // Delta-method standard errors of gamma.
  // se_time_block includes block_se_factor (it scales the default interval).
  double se_iid = NAN, se_trajectory = NAN, se_frame = NAN, se_two_way = NAN, se_time_block = NAN;

  // Sample accounting.
  size_t n_rows = 0;             // rows in the input
  size_t n_samples = 0;          // used (in the window, finite)
  size_t n_rejected_nan = 0;     // rows with NaN z or velocity (dropped only with drop_nan)
  size_t n_tracks = 0;           // trajectories with at least one sample in the window
  size_t n_blocks = 0;           // non-empty time blocks
  size_t n_frames = 0;           // frames spanned by the in-window samples
  int block_length = 0;          // L used, frames
  double block_length_pw = NAN;  // Politis-White value before the longest-track floor
  double block_lag1 = NAN;       // lag-1 autocorrelation of the block influence totals
  double block_se_factor = 1;    // factor applied to the block SE (options.block_se)
  int longest_track = 0;         // longest in-window track duration, frames
  double sigma_vz_rms = NAN;     // rms velocity uncertainty in the window (if given)
  bool noise_corrected = false;

  GammaOptions options;                   // as used
  std::map<std::string, uint64_t> seeds;  // one stream per method
  std::vector<std::string> warnings;
};

core::Result<GammaResult> EstimateGamma(const core::SamplesFile& samples,
                                        const GammaOptions& options);

// Concatenates sample files for a pooled estimate: particle ids and frames are offset so that
// tracks and time blocks never span two files. kData when the calibrations differ.
core::Result<core::SamplesFile> PoolSamples(const std::vector<core::SamplesFile>& files);

}  // namespace splash::compare
