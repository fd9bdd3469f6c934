// Fluid drag on a grain in the DEM's units (docs/model.md 1.4, 4.2): the law itself (sphere or
// natural grains, its constants and its two evaluations) is core/drag_law.h; here are its options
// with their validation, the force vector the DEM integrates, and the settling velocity.
// Pure functions, thread-safe.
#pragma once

#include <cmath>

#include "core/drag_law.h"
#include "core/error.h"
#include "sim/units.h"

namespace splash::sim {

using core::DragLaw;

struct DragOptions : core::DragConstants {
  core::Status Validate() const;
};

struct Vec2 {
  double x = 0;
  double z = 0;
};

// core::DragCoefficients of a grain, with the force vector F_d = (|F_d| / |u_r|) u_r.
struct DragCoefficients : core::DragCoefficients {
  static DragCoefficients For(double d_p, double rho_f, double nu, const DragOptions& o) {
    return {core::DragCoefficients::For(d_p, rho_f, nu, o)};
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
