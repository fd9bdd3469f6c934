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

double ContactOptions::DampingForRestitution(double e) {
  const double l = std::log(e);
  return -2 * l / std::sqrt(M_PI * M_PI + l * l);
}

core::Status ContactOptions::Validate() const {
  using core::ErrorCode;
  if (!(k_n > 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.k_n must be > 0");
  if (!(nu_n >= 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.nu_n must be >= 0");
  if (!(mu >= 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.mu must be >= 0");
  if (!(damping_alpha >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "contact.damping_alpha must be >= 0");
  }
  if (!(nu_t >= 0)) return core::Fail(ErrorCode::kInvalidArgument, "contact.nu_t must be >= 0");
  if (tangential == TangentialLaw::kCundallStrack && !(k_t > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "contact.k_t must be > 0 for Cundall-Strack");
  }
  return core::Ok();
}

double ContactOptions::ContactTime(double m_eff) const {
  const double nu = damping_alpha > 0 ? damping_alpha * std::sqrt(m_eff * k_n) : nu_n;
  const double w2 = k_n / m_eff - std::pow(nu / (2 * m_eff), 2);
  return w2 > 0 ? M_PI / std::sqrt(w2) : INFINITY;
}

double ContactOptions::LinearRestitution(double m_eff) const {
  const double nu = damping_alpha > 0 ? damping_alpha * std::sqrt(m_eff * k_n) : nu_n;
  const double zeta = nu / (2 * std::sqrt(k_n * m_eff));
  return zeta < 1 ? std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)) : 0.0;
}

ContactForce ComputeContact(const Body& m, const Body& n, Vec2 r, const ContactOptions& o,
                            double dt, ContactHistory* history, double m_eff) {
  const double dist = std::sqrt(r.x * r.x + r.z * r.z);
  if (m.radius + n.radius - dist <= 0 || dist == 0) {
    if (history) *history = ContactHistory{};
    return {};
  }
  SPLASH_CHECK(o.tangential != TangentialLaw::kCundallStrack || history != nullptr,
               "Cundall-Strack needs a contact history");
  const double nu_n = o.damping_alpha > 0 ? o.damping_alpha * std::sqrt(m_eff * o.k_n) : o.nu_n;
  return ContactKernel(m, n, r, dist, o, nu_n, dt, history ? &history->spring : nullptr);
}

}  // namespace splash::sim
