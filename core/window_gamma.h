// gamma(13d +- 5d), the statistic this project exists for: -(g~/2) sum(v_z^3) / sum(v_z^2) over the
// grains whose height above the bed lies in the window 8 d < z < 18 d (the paper's eq. 27 at
// 13 d, Pahtz et al. 2015). One point estimate and one window for every place that computes it:
// the synthetic truth (synth/synth.h), a rendered DEM run's samples (synth/dem_render.h),
// the tracking scores (tracking/track_evaluation.h) and the DEM's own balance
// (sim/energy_balance.h). The interval estimator with its configurable window is compare/'s
// (compare/gamma_estimator.h). Header-only, value types.
#pragma once

#include <cmath>
#include <cstddef>

namespace splash::core {

// The window, in grain diameters above the bed surface (open at both ends).
inline constexpr double kGammaWindowLo = 8, kGammaWindowHi = 18;
inline bool InGammaWindow(double z_over_d) {
  return z_over_d > kGammaWindowLo && z_over_d < kGammaWindowHi;
}

// Running sums of v_z^2 and v_z^3 (number-weighted, or weighted sums of moments given
// directly) and the estimate from them.
struct GammaMoments {
  double s2 = 0, s3 = 0;
  size_t n = 0;
  void Add(double vz) {
    s2 += vz * vz;
    s3 += vz * vz * vz;
    ++n;
  }
  void AddMoments(double w2, double w3) {
    s2 += w2;
    s3 += w3;
  }
  // -(g~/2) s3 / s2 in the units of g_reduced x velocity; NaN without any v_z^2.
  double Gamma(double g_reduced) const { return s2 > 0 ? -0.5 * g_reduced * s3 / s2 : NAN; }
};

}  // namespace splash::core
