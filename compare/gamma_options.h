// Options of the gamma estimator (compare/gamma_estimator.h). Defaults follow
// docs/statistics.md: window (8d, 18d), number weighting, time-block bootstrap-t with B = 9999.
#pragma once

#include <cstdint>
#include <string>

#include "core/error.h"
#include "core/window_gamma.h"

namespace splash::compare {

enum class Weighting { kNumber, kMass };

struct GammaOptions {
  double z_lo = core::kGammaWindowLo;        // lower window edge, d above the bed (open)
  double z_hi = core::kGammaWindowHi;        // upper window edge, d above the bed (open)
  Weighting weighting = Weighting::kNumber;  // number: experiment; mass: simulation
  // A column of the samples table whose values multiply every sample's weight (finite and > 0;
  // the selection weights of compare/selection_weights.h). "": none.
  std::string weight_column;
  int resamples = 9999;      // B; never below 1999
  uint64_t seed = 20150122;  // documented default seed
  int threads = 0;           // OpenMP threads; 0: all cores
  int block_length = 0;      // frames per time block; 0: Politis-White rule (and >= longest track)
  // Scale of the time-block bootstrap-t interval: the block delta SE times
  // sqrt(max(1, 1 + 2 sum_{k=1..lags} r_k)), r_k the lag-k autocorrelation of the block
  // influence totals in time order. Blocks that share a slow forcing (gusts) are not
  // independent, which the resampling assumes; 0: the plain block SE (docs/statistics.md).
  int block_se_lags = 2;
  bool bca = false;               // also report BCa (cluster-level jackknife)
  bool noise_correction = false;  // subtract w*sigma_vz^2 from the denominator (needs sigma_vz)
  bool drop_nan = false;          // reject and count NaN rows instead of failing
  int min_blocks_warn = 30;
  int min_tracks_warn = 50;
  double confidence = 0.95;

  // kInvalidArgument naming the field.
  core::Status Validate() const;
};

Weighting ParseWeighting(const std::string& s, bool* ok);
const char* WeightingName(Weighting w);

}  // namespace splash::compare
