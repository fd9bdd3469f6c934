// Contact law between two spheres moving in the x-z plane (docs/model.md 2.2-2.4).
//
// Normal: linear spring-dashpot F_n = k_n delta + nu_n d(delta)/dt, clamped at F_n >= 0 (no
// attraction; the unclamped law is an option). Tangential, default: regularised Coulomb
// (Luding 1998 eq. 48) F_t = -min(nu_t |v_t|, mu F_n) t^; option: Cundall-Strack (1979) spring
// k_t = 2/7 k_n with history, capped at mu F_n. Constants from Duran et al. 2012 as cited by
// Campmans & Wijnberg 2022: k_n = 5000 m g/d, nu_n = 4.7 m sqrt(g/d), m the mean-sphere mass.
//
// Conventions (model.md 2.4): x right, z up, +y into the page, omega > 0 clockwise;
// n^ = (x_m - x_n)/|x_m - x_n| points from n to m; the tangential velocity at the contact is
// v_c = v_m - v_n - (omega_m r_m + omega_n r_n)(n_z, -n_x). Pure functions, thread-safe.
#pragma once

#include "core/error.h"
#include "sim/drag.h"

namespace splash::sim {

enum class TangentialLaw { kRegularisedCoulomb, kCundallStrack };

struct ContactOptions {
  double k_n = 0;   // normal stiffness
  double nu_n = 0;  // normal damping
  double mu = 0.5;  // Coulomb friction coefficient
  double nu_t = 0;  // tangential damping (regularised Coulomb)
  double k_t = 0;   // tangential stiffness (Cundall-Strack)
  TangentialLaw tangential = TangentialLaw::kRegularisedCoulomb;
  bool clamp_normal = true;

  // The cited constants for gravity g (code units: 1/(s-1)) with the stiffness multiplied by
  // `stiffness_multiplier` and nu_n by its square root, which keeps the restitution.
  // nu_t = nu_n, k_t = 2/7 k_n.
  static ContactOptions Cited(double g, double stiffness_multiplier = 1.0);
  core::Status Validate() const;

  // Luding's contact time pi / sqrt(k_n/m_eff - (nu_n/(2 m_eff))^2) for reduced mass m_eff.
  double ContactTime(double m_eff) const;
  // Restitution of the unclamped law, exp(-pi zeta/sqrt(1-zeta^2)), zeta = nu_n/(2 sqrt(k m_eff)).
  double LinearRestitution(double m_eff) const;
};

struct Body {
  Vec2 v;            // velocity
  double omega = 0;  // angular velocity, clockwise positive
  double radius = 0.5;
};

struct ContactForce {
  Vec2 on_m;            // total contact force on m (on n: the opposite)
  double torque_m = 0;  // torques about the y axis, clockwise positive
  double torque_n = 0;
  double normal = 0;   // F_n after clamping
  Vec2 tangential;     // F_t on m
  double overlap = 0;  // delta
};

// Tangential spring state of one contact (Cundall-Strack only).
struct ContactHistory {
  Vec2 spring;  // accumulated tangential displacement
};

// Force between m and n with branch vector `r` = x_m - x_n (minimum image). Returns zeros when
// the spheres do not overlap. `history` may be null for the regularised Coulomb law; with
// Cundall-Strack it is updated with time step `dt`.
ContactForce ComputeContact(const Body& m, const Body& n, Vec2 r, const ContactOptions& o,
                            double dt = 0, ContactHistory* history = nullptr);

}  // namespace splash::sim
