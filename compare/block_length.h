// Automatic block length for the circular (and stationary) block bootstrap of a time series:
// Politis & White (2004), "Automatic block-length selection for the dependent bootstrap",
// Econometric Reviews 23, 53-70, with the correction of Patton, Politis & White (2009),
// Econometric Reviews 28, 372-375 (D_SB = 2 g(0)^2).
//
// Flat-top lag window (Politis & Romano 1995); the bandwidth M = 2 m_hat where m_hat is the
// smallest lag after which K_N = max(5, sqrt(log10 n)) autocorrelations are all below
// 2 sqrt(log10(n)/n). Pure function, thread-safe.
#pragma once

#include <span>

namespace splash::compare {

struct BlockLengthResult {
  double circular = 1;    // b_opt for the circular bootstrap (frames), capped at b_max
  double stationary = 1;  // mean block length for the stationary bootstrap
  int bandwidth = 0;      // M
};

// `series`: one value per equally spaced time step (frames without samples hold 0).
// Series shorter than 8 or with zero variance give block length 1.
BlockLengthResult PolitisWhiteBlockLength(std::span<const double> series);

}  // namespace splash::compare
