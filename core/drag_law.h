// The drag law, once for the DEM (sim/) and the synthetic recordings (synth/), unit-agnostic
// (docs/model.md 4.2):  F_d = (pi/8) rho_f d^2 C_d |u_r| u_r,  Re_r = |u_r| d / nu, u_r the fluid
// velocity minus the grain's. Inputs in any consistent units (SI at the edges, the DEM's units
// inside sim/). Pure functions, thread-safe.
//
// Two laws (model.md open choice A3):
//   sphere (default):  C_d = (sqrt(C_inf) + sqrt(A / Re_r))^2, C_inf = 0.5, A = 24;
//   natural sand grains after Ferguson & Church (2004, J. Sediment. Res. 74:933, "A simple
//   universal equation for grain settling velocity"), whose settling law
//   w = R g D^2 / (C1 nu + sqrt(0.75 C2 R g D^3)) is the drag law
//   C_d = (sqrt(C2)/2 + sqrt(C2/4 + 4 C1/(3 Re_r)))^2 (Stokes' 24/Re_r for C1 = 18 as Re_r -> 0,
//   C2 as Re_r -> infinity); C1 = 18, C2 = 1.0 for natural grains' sieve diameters.
//
// Two evaluations of the same law, each written so that it stays finite as u_r -> 0:
// DragCoefficients (|F_d| / |u_r| from |u_r|^2 with the grain's constants taken out: no division,
// the DEM's inner loop) and DragForceMagnitude (|F_d| from |u_r|). They agree to rounding
// (core/drag_law_test.cc: 1e-13 relative from the Stokes to the Newton regime); each caller keeps
// the one its results were computed with.
#pragma once

#include <cmath>

namespace splash::core {

enum class DragLaw { kSphere, kNatural };

struct DragConstants {
  double c_inf = 0.5;  // sphere law
  double a = 24.0;
  DragLaw law = DragLaw::kSphere;
  double c1 = 18.0;  // natural law (Ferguson & Church 2004)
  double c2 = 1.0;
  // lim_{Re_r -> 0} C_d Re_r: A, or 4 C1 / 3 (both 24 by default).
  double StokesA() const { return law == DragLaw::kSphere ? a : 4.0 * c1 / 3.0; }
};

// The law for one sphere with its constants taken out: |F_d| / |u_r| = c (sqrt(C_inf)
// sqrt|u_r| + s)^2, c = (pi/8) rho_f d^2, s = sqrt(A nu / d): two dependent square roots per call.
// The natural law: C_d |u_r| = (sqrt(C2/4) sqrt|u_r| + sqrt(C2/4 |u_r| + k))^2 with
// k = 4 C1 nu / (3 d): root_c_inf = sqrt(C2/4), b = C2/4, s = k (one more square root).
struct DragCoefficients {
  double c = 0, s = 0, root_c_inf = 0, b = 0;
  bool natural = false;
  static DragCoefficients For(double d, double rho_f, double nu, const DragConstants& o) {
    if (o.law == DragLaw::kNatural) {
      return {M_PI / 8.0 * rho_f * d * d, 4.0 * o.c1 * nu / (3.0 * d), 0.5 * std::sqrt(o.c2),
              0.25 * o.c2, true};
    }
    return {M_PI / 8.0 * rho_f * d * d, std::sqrt(o.a * nu / d), std::sqrt(o.c_inf), 0, false};
  }
  // |F_d| / |u_r| for relative speed squared `u2`.
  double PerSpeed(double u2) const {
    if (natural) {
      const double q = std::sqrt(u2);
      const double root = root_c_inf * std::sqrt(q) + std::sqrt(b * q + s);
      return c * root * root;
    }
    const double root = root_c_inf * std::sqrt(std::sqrt(u2)) + s;
    return c * root * root;
  }
};

// |F_d| for relative speed u >= 0 on a sphere of diameter d (0 for u <= 0). The sphere law as
// (sqrt(C_inf) u + sqrt(A nu u / d))^2 (pi/8) rho_f d^2; the natural law through
// DragCoefficients.
inline double DragForceMagnitude(double u, double d, double rho_f, double nu,
                                 const DragConstants& o = {}) {
  if (u <= 0) return 0.0;
  if (o.law == DragLaw::kNatural) return DragCoefficients::For(d, rho_f, nu, o).PerSpeed(u * u) * u;
  const double root = std::sqrt(o.c_inf) * u + std::sqrt(o.a * nu * u / d);
  return M_PI / 8.0 * rho_f * d * d * root * root;
}

}  // namespace splash::core
