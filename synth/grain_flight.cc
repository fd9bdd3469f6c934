#include "synth/grain_flight.h"

#include <cmath>

#include "core/drag_law.h"

namespace splash::synth {

FlightModel::FlightModel(const SceneOptions& o)
    : g_reduced_(o.g_reduced()),
      rho_p_(o.sand.rho_p),
      rho_f_(o.sand.rho_f),
      nu_(o.sand.nu),
      u_star_(o.wind.u_star),
      kappa_(o.wind.kappa),
      z0_(o.z0()),
      drag_(o.sand.drag) {}

double FlightModel::WindSpeed(double z) const {
  return z > z0_ ? u_star_ / kappa_ * std::log(z / z0_) : 0.0;
}

Acceleration FlightModel::Accelerate(const GrainState& s, double d_p, double gust_u,
                                     double gust_w) const {
  Acceleration a{0, 0, -g_reduced_};
  if (!drag_) return a;
  const double ux = WindSpeed(s.z) + gust_u - s.vx, uy = -s.vy, uz = gust_w - s.vz;
  const double u = std::sqrt(ux * ux + uy * uy + uz * uz);
  if (u == 0) return a;
  const double m = rho_p_ * M_PI * d_p * d_p * d_p / 6;
  const double f = core::DragForceMagnitude(u, d_p, rho_f_, nu_) / (u * m);
  a.x += f * ux;
  a.y += f * uy;
  a.z += f * uz;
  return a;
}

GrainState FlightModel::Step(const GrainState& s, double d_p, double dt, double gust_u,
                             double gust_w) const {
  auto deriv = [&](const GrainState& q, GrainState* d) {
    Acceleration a = Accelerate(q, d_p, gust_u, gust_w);
    *d = {q.vx, q.vy, q.vz, a.x, a.y, a.z};
  };
  auto add = [](const GrainState& q, const GrainState& d, double h) {
    return GrainState{q.x + h * d.x,   q.y + h * d.y,   q.z + h * d.z,
                      q.vx + h * d.vx, q.vy + h * d.vy, q.vz + h * d.vz};
  };
  GrainState k1, k2, k3, k4;
  deriv(s, &k1);
  deriv(add(s, k1, dt / 2), &k2);
  deriv(add(s, k2, dt / 2), &k3);
  deriv(add(s, k3, dt), &k4);
  GrainState out = s;
  const double h = dt / 6;
  out.x += h * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
  out.y += h * (k1.y + 2 * k2.y + 2 * k3.y + k4.y);
  out.z += h * (k1.z + 2 * k2.z + 2 * k3.z + k4.z);
  out.vx += h * (k1.vx + 2 * k2.vx + 2 * k3.vx + k4.vx);
  out.vy += h * (k1.vy + 2 * k2.vy + 2 * k3.vy + k4.vy);
  out.vz += h * (k1.vz + 2 * k2.vz + 2 * k3.vz + k4.vz);
  return out;
}

}  // namespace splash::synth
