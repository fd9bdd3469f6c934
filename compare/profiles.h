// Vertical profiles from a samples table in height bins above the bed, each with a time-block
// bootstrap percentile interval (blocks of `block_length` consecutive frames; each sample goes
// to the block of its frame).
//
// Per bin [z_k, z_k + dz) (in d): number density n = N / (frames * dz) (samples per frame per d
// of height), <v_x>, T_xx = <v_x^2> - <v_x>^2, T_zz = <v_z^2> - <v_z>^2, <v_z^2>, <v_z^3> and
// gamma(z) = -(g~/2) <v_z^3>/<v_z^2>. Averages are weighted (number or mass). Velocities in the
// calibration's units. Thread-safe.
#pragma once

#include <string>
#include <vector>

#include "compare/gamma_estimator.h"
#include "core/table.h"

namespace splash::compare {

struct ProfileOptions {
  double bin_width = 1.0;  // d
  double z_min = 0.0;      // d
  double z_max = 30.0;     // d
  int block_length = 0;    // frames; 0: use the gamma estimate's L
  int resamples = 1999;
  uint64_t seed = 20150122;
  int threads = 0;
  Weighting weighting = Weighting::kNumber;
  double confidence = 0.95;
  core::Status Validate() const;
};

// Returns a table with columns z_lo, z_hi, z_mid (d), n_samples, and for each quantity q of
// {number_density, vx_mean, T_xx, T_zz, vz2_mean, vz3_mean, gamma}: q, q_lo, q_hi.
// Bins without samples hold NaN. kData for a mass weighting without a mass column.
core::Result<core::Table> ComputeProfiles(const core::SamplesFile& samples,
                                          const ProfileOptions& options);

}  // namespace splash::compare
