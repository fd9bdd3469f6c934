// Fluid drag on a sphere (docs/model.md 4.2):
//   F_d = (pi/8) rho_f d_p^2 C_d |u_r| u_r,  C_d = (sqrt(C_inf) + sqrt(A/Re_r))^2,
//   Re_r = |u_r| d_p / nu,  u_r = fluid velocity minus particle velocity.
// Defaults C_inf = 0.5, A = 24 (spheres; Ambiguity A3: natural sand C_inf ~ 1 as an option).
// Second law, for the sensitivity of Theta_t to the drag (issue 25 item 5): natural sand grains
// after Ferguson & Church (2004, J. Sediment. Res. 74:933, "A simple universal equation for grain
// settling velocity"), whose settling law w = R g D^2 / (C1 nu + sqrt(0.75 C2 R g D^3)) is the
// drag law C_d = (sqrt(C2)/2 + sqrt(C2/4 + 4 C1/(3 Re_r)))^2 (Stokes' 24/Re_r for C1 = 18 as
// Re_r -> 0, C2 as Re_r -> infinity); C1 = 18, C2 = 1.0 for natural grains' sieve diameters.
// Units: the DEM's (docs/model.md 1.4). Pure functions, thread-safe.
#pragma once

#include <cmath>

#include "core/error.h"
#include "sim/units.h"

namespace splash::sim {

enum class DragLaw { kSphere, kNatural };

struct DragOptions {
  double c_inf = 0.5;  // sphere law
  double a = 24.0;
  DragLaw law = DragLaw::kSphere;
  double c1 = 18.0;  // natural law (Ferguson & Church 2004)
  double c2 = 1.0;
  core::Status Validate() const;
  // lim_{Re_r -> 0} C_d Re_r: A, or 4 C1 / 3 (both 24 by default).
  double StokesA() const { return law == DragLaw::kSphere ? a : 4.0 * c1 / 3.0; }
};

struct Vec2 {
  double x = 0;
  double z = 0;
};

// The law for one sphere with its constants taken out: F_d = c (sqrt(C_inf) sqrt|u_r| + s)^2 u_r,
// c = (pi/8) rho_f d_p^2, s = sqrt(A nu / d_p) (|F_d|/|u_r| = c C_d |u_r|, written without a
// division, finite at u_r = 0). The DEM's inner loop: two dependent square roots per call.
//
// The natural law: C_d |u_r| = (sqrt(C2/4) sqrt|u_r| + sqrt(C2/4 |u_r| + k))^2 with
// k = 4 C1 nu / (3 d_p): root_c_inf = sqrt(C2/4), b = C2/4, s = k (one more square root).
struct DragCoefficients {
  double c = 0, s = 0, root_c_inf = 0, b = 0;
  bool natural = false;
  static DragCoefficients For(double d_p, double rho_f, double nu, const DragOptions& o) {
    if (o.law == DragLaw::kNatural) {
      return {M_PI / 8.0 * rho_f * d_p * d_p, 4.0 * o.c1 * nu / (3.0 * d_p), 0.5 * std::sqrt(o.c2),
              0.25 * o.c2, true};
    }
    return {M_PI / 8.0 * rho_f * d_p * d_p, std::sqrt(o.a * nu / d_p), std::sqrt(o.c_inf), 0,
            false};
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
  Vec2 Force(Vec2 u_rel) const {
    const double f = PerSpeed(u_rel.x * u_rel.x + u_rel.z * u_rel.z);
    return {f * u_rel.x, f * u_rel.z};
  }
};

// Drag force on the particle for relative velocity `u_rel` (fluid minus particle).
Vec2 DragForce(Vec2 u_rel, double d_p, double rho_f, double nu, const DragOptions& o);

// Magnitude of the drag force for relative speed `u` >= 0.
double DragMagnitude(double u, double d_p, double rho_f, double nu, const DragOptions& o);

// Terminal settling velocity (positive, in U) of a sphere of diameter d_p under g~ = 1/s, from
// the balance m g~ = |F_d|, solved with GSL's Brent root finder. 0.345 U at Re = 10 for d_p = 1.
core::Result<double> SettlingVelocity(double d_p, const FlowParameters& flow, const DragOptions& o);

}  // namespace splash::sim
