// Fluid drag on a sphere (docs/model.md 4.2):
//   F_d = (pi/8) rho_f d_p^2 C_d |u_r| u_r,  C_d = (sqrt(C_inf) + sqrt(A/Re_r))^2,
//   Re_r = |u_r| d_p / nu,  u_r = fluid velocity minus particle velocity.
// Defaults C_inf = 0.5, A = 24 (spheres; Ambiguity A3: natural sand C_inf ~ 1 as an option).
// Units: the DEM's (docs/model.md 1.4). Pure functions, thread-safe.
#pragma once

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

// Drag force on the particle for relative velocity `u_rel` (fluid minus particle).
Vec2 DragForce(Vec2 u_rel, double d_p, double rho_f, double nu, const DragOptions& o);

// Magnitude of the drag force for relative speed `u` >= 0.
double DragMagnitude(double u, double d_p, double rho_f, double nu, const DragOptions& o);

// Terminal settling velocity (positive, in U) of a sphere of diameter d_p under g~ = 1/s, from
// the balance m g~ = |F_d|, solved with GSL's Brent root finder. 0.345 U at Re = 10 for d_p = 1.
core::Result<double> SettlingVelocity(double d_p, const FlowParameters& flow, const DragOptions& o);

}  // namespace splash::sim
