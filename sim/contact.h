// Contact law between two spheres moving in the x-z plane (docs/model.md 2.2-2.4).
//
// Normal: linear spring-dashpot F_n = k_n delta + nu_n d(delta)/dt, clamped at F_n >= 0 (no
// attraction; the unclamped law is an option). Tangential, default: regularised Coulomb
// (Luding 1998 eq. 48) F_t = -min(nu_t |v_t|, mu F_n) t^; option: damped Cundall-Strack (1979,
// model.md 2.4 revision 2) F_t = -k_t xi - nu_t v_t with the spring xi integrated from the slip,
// k_t = 2/7 k_n, capped at mu F_n; while sliding the spring is reset to the cap, k_t |xi| <= mu F_n
// (it is shortened, never lengthened: the law never gains energy). nu_t = 0 gives a spring-only
// law close to earlier versions'. Constants from Duran et al. 2012 as cited by
// Campmans & Wijnberg 2022: k_n = 5000 m g/d, nu_n = 4.7 m sqrt(g/d), m the mean-sphere mass.
//
// Conventions (model.md 2.4): x right, z up, +y into the page, omega > 0 clockwise;
// n^ = (x_m - x_n)/|x_m - x_n| points from n to m; the tangential velocity at the contact is
// v_c = v_m - v_n - (omega_m r_m + omega_n r_n)(n_z, -n_x). Pure functions, thread-safe.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "sim/drag.h"

namespace splash::sim {

enum class TangentialLaw { kRegularisedCoulomb, kCundallStrack };

struct ContactOptions {
  double k_n = 0;   // normal stiffness
  double nu_n = 0;  // normal damping
  double mu = 0.5;  // Coulomb friction coefficient
  double nu_t = 0;  // tangential damping (both laws)
  double k_t = 0;   // tangential stiffness (Cundall-Strack)
  TangentialLaw tangential = TangentialLaw::kRegularisedCoulomb;
  bool clamp_normal = true;
  // > 0: normal damping per pair nu_n = alpha sqrt(m_eff k_n), which gives the same restitution
  // for every pair (the DEM2D-BED-4k benchmark); 0: the constant nu_n above (the model).
  double damping_alpha = 0;

  // The cited constants for gravity g (code units: 1/(s-1)) with the stiffness multiplied by
  // `stiffness_multiplier` and nu_n by its square root, which keeps the restitution.
  // nu_t = nu_n, k_t = 2/7 k_n.
  static ContactOptions Cited(double g, double stiffness_multiplier = 1.0);
  // damping_alpha = 2 zeta with zeta = -ln e / sqrt(pi^2 + ln^2 e): the unclamped linear law's
  // restitution is e for every pair (the clamped law's is slightly higher, model.md 2.3).
  static double DampingForRestitution(double e);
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
// Cundall-Strack it is updated with time step `dt`. `m_eff` is used only with damping_alpha > 0.
ContactForce ComputeContact(const Body& m, const Body& n, Vec2 r, const ContactOptions& o,
                            double dt = 0, ContactHistory* history = nullptr, double m_eff = 0);

// The same law for overlapping bodies at distance `dist` > 0 (the DEM's inner loop): `nu_n` is
// the pair's normal damping, `spring` the Cundall-Strack state (unused otherwise).
inline ContactForce ContactKernel(const Body& m, const Body& n, Vec2 r, double dist,
                                  const ContactOptions& o, double nu_n, double dt, Vec2* spring);

inline ContactForce ContactKernel(const Body& m, const Body& n, Vec2 r, double dist,
                                  const ContactOptions& o, double nu_n, double dt, Vec2* spring) {
  ContactForce out;
  const double delta = m.radius + n.radius - dist;
  const double inv = 1.0 / dist;
  const Vec2 nh{r.x * inv, r.z * inv};
  const Vec2 dv{m.v.x - n.v.x, m.v.z - n.v.z};
  const double delta_dot = -(dv.x * nh.x + dv.z * nh.z);
  double fn = o.k_n * delta + nu_n * delta_dot;
  if (o.clamp_normal && fn < 0) fn = 0;
  // Tangential relative velocity at the contact point (model.md 2.4): with the tangent
  // t^ = (n_z, -n_x), v_c = dv - spin t^, so its tangential part is (dv . t^ - spin) t^.
  const double spin = m.omega * m.radius + n.omega * n.radius;
  const Vec2 th{nh.z, -nh.x};
  const double vts = dv.x * th.x + dv.z * th.z - spin;
  const double fmax = o.mu * (fn > 0 ? fn : 0.0);
  double fts;  // F_t = fts t^
  if (o.tangential == TangentialLaw::kRegularisedCoulomb) {
    // -min(nu_t |v_t|, mu F_n) sign(v_t), in 2D a clamp of the scalar: no square root.
    fts = -o.nu_t * vts;
    fts = fts > fmax ? fmax : (fts < -fmax ? -fmax : fts);
  } else {
    Vec2& s = *spring;
    // Keep the spring in the current tangent plane, then integrate the slip.
    const double sn = s.x * nh.x + s.z * nh.z;
    s = {s.x - sn * nh.x + vts * th.x * dt, s.z - sn * nh.z + vts * th.z * dt};
    // Sliding (Cundall & Strack 1979): the spring alone beyond the cap is shrunk to it; then
    // spring and dashpot together are capped. The spring is only ever shortened here, never
    // loaded to the cap by the dashpot's share: resetting it to the cap whenever the sum
    // exceeds it would store elastic energy out of nothing (ContactTest.ObliqueImpact...).
    const double fmax2 = fmax * fmax;
    Vec2 fs{-o.k_t * s.x, -o.k_t * s.z};
    const double fs2 = fs.x * fs.x + fs.z * fs.z;
    if (fs2 > fmax2) {  // fs2 > 0 here
      const double scale = fmax / std::sqrt(fs2);
      s = {s.x * scale, s.z * scale};
      fs = {fs.x * scale, fs.z * scale};
    }
    const double dash = o.nu_t * vts;
    Vec2 ft{fs.x - dash * th.x, fs.z - dash * th.z};
    const double f2 = ft.x * ft.x + ft.z * ft.z;
    if (f2 > fmax2) {
      const double scale = fmax / std::sqrt(f2);
      ft = {ft.x * scale, ft.z * scale};
    }
    fts = ft.x * th.x + ft.z * th.z;  // the spring lies in the tangent plane
  }
  const Vec2 ft{fts * th.x, fts * th.z};
  out.normal = fn;
  out.tangential = ft;
  out.overlap = delta;
  out.on_m = {fn * nh.x + ft.x, fn * nh.z + ft.z};
  // Torque of F_t about each centre: (-r n^) x F_t for m, whose y component is -r_m fts; the
  // same for n (its contact point is at +r_n n^, its force -F_t).
  out.torque_m = -m.radius * fts;
  out.torque_n = -n.radius * fts;
  return out;
}

}  // namespace splash::sim
