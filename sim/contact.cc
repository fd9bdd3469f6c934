#include "sim/contact.h"

#include <algorithm>
#include <cmath>

#include "core/check.h"
#include "sim/units.h"

namespace splash::sim {

ContactOptions ContactOptions::Cited(double g, double stiffness_multiplier) {
  const double m = SphereMass(1.0);
  ContactOptions o;
  o.k_n = 5000.0 * m * g * stiffness_multiplier;
  o.nu_n = 4.7 * m * std::sqrt(g) * std::sqrt(stiffness_multiplier);
  o.nu_t = o.nu_n;
  o.k_t = 2.0 / 7.0 * o.k_n;
  return o;
}

core::Status ContactOptions::Validate() const {
  using core::ErrorCode;
  if (!(k_n > 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.k_n must be > 0");
  if (!(nu_n >= 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.nu_n must be >= 0");
  if (!(mu >= 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.mu must be >= 0");
  if (!(nu_t >= 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.nu_t must be >= 0");
  if (tangential == TangentialLaw::kCundallStrack && !(k_t > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "contact.k_t must be > 0 for Cundall-Strack");
  }
  return core::Ok();
}

double ContactOptions::ContactTime(double m_eff) const {
  const double w2 = k_n / m_eff - std::pow(nu_n / (2 * m_eff), 2);
  return w2 > 0 ? M_PI / std::sqrt(w2) : INFINITY;
}

double ContactOptions::LinearRestitution(double m_eff) const {
  const double zeta = nu_n / (2 * std::sqrt(k_n * m_eff));
  return zeta < 1 ? std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)) : 0.0;
}

ContactForce ComputeContact(const Body& m, const Body& n, Vec2 r, const ContactOptions& o,
                            double dt, ContactHistory* history) {
  ContactForce out;
  const double dist = std::hypot(r.x, r.z);
  const double delta = m.radius + n.radius - dist;
  if (delta <= 0 || dist == 0) {
    if (history) *history = ContactHistory{};
    return out;
  }
  const Vec2 nh{r.x / dist, r.z / dist};
  const Vec2 dv{m.v.x - n.v.x, m.v.z - n.v.z};
  const double delta_dot = -(dv.x * nh.x + dv.z * nh.z);
  double fn = o.k_n * delta + o.nu_n * delta_dot;
  if (o.clamp_normal) fn = std::max(fn, 0.0);
  // Tangential relative velocity at the contact point (model.md 2.4).
  const double spin = m.omega * m.radius + n.omega * n.radius;
  Vec2 vc{dv.x - spin * nh.z, dv.z + spin * nh.x};
  const double vcn = vc.x * nh.x + vc.z * nh.z;
  const Vec2 vt{vc.x - vcn * nh.x, vc.z - vcn * nh.z};
  const double fmax = o.mu * std::max(fn, 0.0);
  Vec2 ft;
  if (o.tangential == TangentialLaw::kRegularisedCoulomb) {
    const double vt_abs = std::hypot(vt.x, vt.z);
    if (vt_abs > 0) {
      const double f = std::min(o.nu_t * vt_abs, fmax);
      ft = {-f * vt.x / vt_abs, -f * vt.z / vt_abs};
    }
  } else {
    SPLASH_CHECK(history != nullptr, "Cundall-Strack needs a contact history");
    Vec2& s = history->spring;
    // Keep the spring in the current tangent plane, then integrate the slip.
    const double sn = s.x * nh.x + s.z * nh.z;
    s = {s.x - sn * nh.x + vt.x * dt, s.z - sn * nh.z + vt.z * dt};
    ft = {-o.k_t * s.x, -o.k_t * s.z};
    const double f = std::hypot(ft.x, ft.z);
    if (f > fmax) {  // sliding: cap the force and the spring (Cundall & Strack 1979)
      const double scale = f > 0 ? fmax / f : 0.0;
      ft = {ft.x * scale, ft.z * scale};
      s = {-ft.x / o.k_t, -ft.z / o.k_t};
    }
  }
  out.normal = fn;
  out.tangential = ft;
  out.overlap = delta;
  out.on_m = {fn * nh.x + ft.x, fn * nh.z + ft.z};
  const double lever = nh.z * ft.x - nh.x * ft.z;
  out.torque_m = -m.radius * lever;
  out.torque_n = -n.radius * lever;
  return out;
}

}  // namespace splash::sim
