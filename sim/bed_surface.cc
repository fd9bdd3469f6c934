#include "sim/bed_surface.h"

#include <algorithm>
#include <cmath>

namespace splash::sim {
namespace {

// Highest crossing of phi = level from above: the last k with phi[k] >= level and phi[k+1] <
// level; interpolated. NaN if none.
double Crossing(const std::vector<double>& z, const std::vector<double>& phi, double level) {
  for (size_t k = phi.size() - 1; k-- > 0;) {
    if (phi[k] >= level && phi[k + 1] < level) {
      return z[k] + (level - phi[k]) / (phi[k + 1] - phi[k]) * (z[k + 1] - z[k]);
    }
  }
  return NAN;
}

double MeanIn(const std::vector<double>& z, const std::vector<double>& phi, double lo, double hi) {
  double s = 0;
  int n = 0;
  for (size_t k = 0; k < z.size(); ++k) {
    if (z[k] >= lo && z[k] <= hi) {
      s += phi[k];
      ++n;
    }
  }
  return n > 0 ? s / n : NAN;
}

}  // namespace

core::Result<BedSurface> FindBedSurface(const std::vector<double>& z_centre,
                                        const std::vector<double>& phi, double z_glue_top) {
  if (z_centre.size() != phi.size() || phi.size() < 3) {
    return core::Fail(core::ErrorCode::kData, "bed surface: need a solid-fraction profile");
  }
  // First guess: phi_b from the maximum, then the window of model.md 5.3, iterated once.
  double phi_b = *std::max_element(phi.begin(), phi.end());
  double z0 = Crossing(z_centre, phi, phi_b / 2);
  for (int iter = 0; iter < 2 && std::isfinite(z0); ++iter) {
    const double m = MeanIn(z_centre, phi, z_glue_top + 2, z0 - 2);
    if (!std::isfinite(m)) break;  // bed too thin for the window: keep the previous phi_b
    phi_b = m;
    z0 = Crossing(z_centre, phi, phi_b / 2);
  }
  if (!std::isfinite(z0) || !(phi_b > 0)) {
    return core::Fail(core::ErrorCode::kData,
                      "bed surface: the solid fraction never falls to half its bed value");
  }
  return BedSurface{z0, phi_b};
}

}  // namespace splash::sim
