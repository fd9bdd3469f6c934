// Synthetic PTV-like samples tables with exactly known gamma, for the coverage study and tests.
//
// Each track has D consecutive in-window samples (D uniform in [min_track, max_track]) starting at
// a uniform frame, plus two out-of-window samples (below 8 d and above 18 d, with wild
// velocities) that a correct window must ignore. Vertical velocity of track c in frame t:
//
//   v_z = mu + a_c + e_{c,t} + f_t + g_t
//   a_c     = sigma_track (Gamma(k) - k)/sqrt(k)   trajectory effect, skewed: third central
//             moment 2 sigma_track^3 / sqrt(k) (k = track_shape; k = 1 is the exponential,
//             a heavy-tailed stress case for sums of cubes)
//   e_{c,t} = AR(1) along the track, coefficient phi, stationary sd sigma_ar (Gaussian)
//   f_t     = frame-wide forcing, iid per frame, sd sigma_frame (Gaussian)
//   g_t     = slow gust, AR(1) over frames, coefficient phi_gust, stationary sd sigma_gust
//
// All terms are independent and stationary, so every sample has the same moments and the
// estimand of the ratio-of-sums estimator is exactly
//   gamma = -(g~/2) E[v^3]/E[v^2],  E[v^2] = mu^2 + V,  E[v^3] = mu^3 + 3 mu V + 2 sigma_track^3,
// with V the sum of the four variances and 2 sigma_track^3 read as 2 sigma_track^3/sqrt(k). Output
// in SI units (calibration of 230 um sand). Pure function of the options (deterministic for a
// seed).
#pragma once

#include <cstdint>

#include "core/samples.h"

namespace splash::compare {

struct SyntheticSamplesOptions {
  int tracks = 300;
  int frames = 1000;
  int min_track = 3;  // in-window samples per track
  int max_track = 11;
  double mu = 0.0;            // m/s
  double sigma_track = 0.25;  // m/s
  double track_shape = 16.0;  // k of the Gamma-distributed trajectory effect (skewness 2/sqrt(k))
  double sigma_ar = 0.15;     // m/s
  double phi = 0.8;
  double sigma_frame = 0.0;  // m/s
  double sigma_gust = 0.0;   // m/s
  double phi_gust = 0.97;
  uint64_t seed = 1;
  core::Status Validate() const;
};

// The exact gamma of the generating process (m^2/s^3) for the calibration used by
// GenerateSyntheticSamples.
double SyntheticTrueGamma(const SyntheticSamplesOptions& o);

core::Result<core::SamplesFile> GenerateSyntheticSamples(const SyntheticSamplesOptions& o);

}  // namespace splash::compare
