// The drag law shared by the DEM (sim/) and the synthetic recordings (tracking/), unit-agnostic
// (docs/model.md 4.2):  |F_d| = (pi/8) rho_f d^2 C_d u^2,  C_d = (sqrt(C_inf) + sqrt(A/Re_r))^2,
// Re_r = u d / nu. Inputs in any consistent units (SI at the edges, the DEM's units inside sim/).
// Pure function, thread-safe.
#pragma once

#include <cmath>

namespace splash::core {

// Magnitude of the drag force for relative speed u >= 0 on a sphere of diameter d.
// Written as (sqrt(C_inf) u + sqrt(A nu u / d))^2 so that it stays finite as u -> 0.
inline double DragForceMagnitude(double u, double d, double rho_f, double nu, double c_inf = 0.5,
                                 double a = 24.0) {
  if (u <= 0) return 0.0;
  const double root = std::sqrt(c_inf) * u + std::sqrt(a * nu * u / d);
  return M_PI / 8.0 * rho_f * d * d * root * root;
}

}  // namespace splash::core
