// Steady-state tests of a transport run (docs/model.md 5.2):
//  (a) no trend: the least-squares slope of a time series over a window, fitted to `blocks`
//      block means (so that autocorrelation inside a block does not shrink the error), must be
//      zero within 2 standard errors;
//  (b) stress closure: fluid plus granular shear stress equals the imposed stress within a
//      tolerance (2 % of tau by default) at every plane above the exclusion zone.
// Pure functions, thread-safe.
#pragma once

#include <cmath>
#include <vector>

namespace splash::sim {

struct TrendTest {
  double mean = 0;      // of the series over the window
  double mean_se = 0;   // standard error of the mean from the block means
  double slope = 0;     // per unit time
  double slope_se = 0;  // standard error of the slope from the block means
  double change = 0;    // slope x window length, relative to |mean| (NaN if mean = 0)
  int blocks = 0;
  bool no_trend = false;  // |slope| <= 2 slope_se
};

// Fits y(t) over all samples given (call with the second half of the run). Needs >= 3 blocks
// with at least one sample each; otherwise blocks = 0 and no_trend = false.
TrendTest TestTrend(const std::vector<double>& t, const std::vector<double>& y, int blocks = 20);

// Fluctuation of an evenly sampled series (the averaging window's Q): its standard deviation
// and the most negative autocorrelation over lags 1 .. max_lag samples. A whole-bed shear
// oscillation shows as a strongly negative value at half its period (spring-only Cundall-Strack
// in bedload: -0.97 at 4 d/U); uncorrelated noise gives values within a few 1/sqrt(n) of zero.
// Fewer than 4 samples, or max_lag < 1: sd as far as defined, acf_min = NaN, lag = 0.
struct SeriesFluctuation {
  double sd = 0;         // sample standard deviation (n - 1)
  double acf_min = NAN;  // min over the lags of the autocorrelation (biased estimator)
  int acf_min_lag = 0;   // samples
};
SeriesFluctuation MeasureFluctuation(const std::vector<double>& y, int max_lag);

struct StressClosure {
  double max_relative_error = 0;  // max over planes of |tau_f + tau_p - tau| / tau
  double at_height = 0;           // plane where the maximum occurs, d
  bool closed = false;            // max_relative_error <= tolerance
};

StressClosure TestStressClosure(const std::vector<double>& z, const std::vector<double>& tau_f,
                                const std::vector<double>& tau_p, double tau,
                                double tolerance = 0.02);

}  // namespace splash::sim
