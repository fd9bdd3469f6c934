// Fluid drag on a sphere (docs/model.md 4.2):
//   F_d = (pi/8) rho_f d_p^2 C_d |u_r| u_r,  C_d = (sqrt(C_inf) + sqrt(A/Re_r))^2,
//   Re_r = |u_r| d_p / nu,  u_r = fluid velocity minus particle velocity.
// Defaults C_inf = 0.5, A = 24 (spheres; Ambiguity A3: natural sand C_inf ~ 1 as an option).
// Units: the DEM's (docs/model.md 1.4). Pure functions, thread-safe.
#pragma once

#include <cmath>

#include "core/error.h"
#include "sim/units.h"

namespace splash::sim {

struct DragOptions {
  double c_inf = 0.5;
  double a = 24.0;
  core::Status Validate() const;
};

struct Vec2 {
  double x = 0;
  double z = 0;
};

// The law for one sphere with its constants taken out: F_d = c (sqrt(C_inf) sqrt|u_r| + s)^2 u_r,
// c = (pi/8) rho_f d_p^2, s = sqrt(A nu / d_p) (|F_d|/|u_r| = c C_d |u_r|, written without a
// division, finite at u_r = 0). The DEM's inner loop: two dependent square roots per call.
struct DragCoefficients {
  double c = 0, s = 0, root_c_inf = 0;
  static DragCoefficients For(double d_p, double rho_f, double nu, const DragOptions& o) {
    return {M_PI / 8.0 * rho_f * d_p * d_p, std::sqrt(o.a * nu / d_p), std::sqrt(o.c_inf)};
  }
  // |F_d| / |u_r| for relative speed squared `u2`.
  double PerSpeed(double u2) const {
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
