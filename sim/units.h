// The DEM's dimensionless units (docs/model.md 1.4): length d (number-mean diameter), velocity
// U = sqrt((s-1) g d), mass density rho_p, time d/U. A run at (s, Re, Theta) has
//   g = 1/(s-1), g~ = 1/s, rho_f = 1/s, nu = 1/Re, tau = Theta/s, u* = sqrt(Theta).
// Value type, thread-compatible.
#pragma once

#include <cmath>

#include "core/error.h"

namespace splash::sim {

struct FlowParameters {
  double s = 2000;       // density ratio rho_p / rho_f
  double Re = 10;        // (d/nu) sqrt((s-1) g d)
  double Theta = 0.008;  // Shields number tau / ((rho_p - rho_f) g d)

  double g() const { return 1.0 / (s - 1); }
  double g_reduced() const { return 1.0 / s; }
  double rho_f() const { return 1.0 / s; }
  double nu() const { return 1.0 / Re; }
  double tau() const { return Theta / s; }
  double u_star() const { return std::sqrt(Theta); }

  // kInvalidArgument naming the field: s <= 1, Re <= 0, Theta <= 0.
  core::Status Validate() const {
    if (!(s > 1) || !std::isfinite(s)) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "s must be > 1, got {}", s);
    }
    if (!(Re > 0) || !std::isfinite(Re)) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "Re must be > 0, got {}", Re);
    }
    if (!(Theta > 0) || !std::isfinite(Theta)) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "Theta must be > 0, got {}", Theta);
    }
    return core::Ok();
  }
};

// Mass and moment of inertia of a sphere of diameter d_p (rho_p = 1): m = pi d^3/6, I = m d^2/10.
inline double SphereMass(double d_p) { return M_PI * d_p * d_p * d_p / 6.0; }
inline double SphereInertia(double d_p) { return SphereMass(d_p) * d_p * d_p / 10.0; }

}  // namespace splash::sim
