#include "sim/dem_system.h"

#include <algorithm>
#include <cmath>

#include "sim/units.h"

namespace splash::sim {

core::Status DemOptions::Validate(double min_diameter) const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(contact.Validate());
  if (!(length_x >= 3)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "domain.length_x must be at least 3 grain diameters, got {}", length_x);
  }
  if (!(g_reduced >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "g_reduced must be >= 0");
  }
  const double m_min = SphereMass(min_diameter);
  const double tc_min = contact.ContactTime(m_min / 2);
  if (dt < 0 || dt > tc_min / 5) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "time.dt = {} is above the stability limit t_c,min/5 = {} (or negative)", dt,
                      tc_min / 5);
  }
  if (!(max_overlap > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "max_overlap must be > 0");
  }
  return core::Ok();
}

core::Result<DemSystem> DemSystem::Create(std::vector<Particle> particles, const DemOptions& o) {
  if (particles.empty()) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "no particles");
  }
  double dmin = INFINITY, dmax = 0;
  for (const Particle& q : particles) {
    dmin = std::min(dmin, q.d);
    dmax = std::max(dmax, q.d);
  }
  if (!(dmin > 0)) return core::Fail(core::ErrorCode::kInvalidArgument, "diameters must be > 0");
  SPLASH_RETURN_IF_ERROR(o.Validate(dmin));
  if (o.length_x < 3 * dmax) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "domain.length_x = {} must be at least 3 times the largest diameter ({})",
                      o.length_x, dmax);
  }
  DemSystem s(std::move(particles), o);
  s.dt_ = o.dt > 0 ? o.dt : o.contact.ContactTime(SphereMass(dmin) / 2) / 20;
  SPLASH_RETURN_IF_ERROR(s.ComputeForces(nullptr));
  return s;
}

DemSystem::DemSystem(std::vector<Particle> p, const DemOptions& o) : o_(o), p_(std::move(p)) {
  const size_t n = p_.size();
  m_.resize(n);
  inertia_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    m_[i] = SphereMass(p_[i].d);
    inertia_[i] = SphereInertia(p_[i].d);
    p_[i].x = std::fmod(std::fmod(p_[i].x, o_.length_x) + o_.length_x, o_.length_x);
  }
  f_.assign(n, {});
  drag_.assign(n, {});
  torque_.assign(n, 0.0);
}

double DemSystem::KineticEnergy() const {
  double e = 0;
  for (size_t i = 0; i < p_.size(); ++i) {
    if (p_[i].fixed) continue;
    e += 0.5 * m_[i] * (p_[i].vx * p_[i].vx + p_[i].vz * p_[i].vz) +
         0.5 * inertia_[i] * p_[i].omega * p_[i].omega;
  }
  return e;
}

core::Status DemSystem::ComputeForces(const std::function<double(double)>& fluid_u) {
  const size_t n = p_.size();
  double dmax = 0, zmin = INFINITY;
  for (const Particle& q : p_) {
    dmax = std::max(dmax, q.d);
    zmin = std::min(zmin, q.z);
  }
  for (size_t i = 0; i < n; ++i) {
    f_[i] = {0, -m_[i] * o_.g_reduced};
    torque_[i] = 0;
    drag_[i] = {};
    if (o_.drag && fluid_u && !p_[i].fixed) {
      drag_[i] = DragForce({fluid_u(p_[i].z) - p_[i].vx, -p_[i].vz}, p_[i].d, o_.rho_f, o_.nu,
                           o_.drag_law);
      f_[i].x += drag_[i].x;
      f_[i].z += drag_[i].z;
    }
  }
  // Cell list: columns periodic in x, rows from the lowest particle up.
  const int ncx = std::max(3, static_cast<int>(std::floor(o_.length_x / dmax)));
  const double cw = o_.length_x / ncx;
  std::unordered_map<long long, std::vector<int>> cells;
  auto cell_key = [](long cx, long cz) { return (static_cast<long long>(cz) << 32) + cx; };
  std::vector<std::pair<long, long>> where(n);
  for (size_t i = 0; i < n; ++i) {
    const long cx = std::min<long>(ncx - 1, static_cast<long>(p_[i].x / cw));
    const long cz = static_cast<long>(std::floor((p_[i].z - zmin) / dmax));
    where[i] = {cx, cz};
    cells[cell_key(cx, cz)].push_back(static_cast<int>(i));
  }
  std::unordered_map<long long, ContactHistory> new_history;
  for (size_t i = 0; i < n; ++i) {
    const auto [cx, cz] = where[i];
    for (long dz = -1; dz <= 1; ++dz) {
      for (long dx = -1; dx <= 1; ++dx) {
        const long nx = ((cx + dx) % ncx + ncx) % ncx;
        auto it = cells.find(cell_key(nx, cz + dz));
        if (it == cells.end()) continue;
        for (int j : it->second) {
          if (static_cast<size_t>(j) <= i) continue;  // each pair once
          if (p_[i].fixed && p_[j].fixed) continue;
          double rx = p_[i].x - p_[j].x;
          rx -= o_.length_x * std::round(rx / o_.length_x);  // minimum image
          const double rz = p_[i].z - p_[j].z;
          const double reach = 0.5 * (p_[i].d + p_[j].d);
          if (rx * rx + rz * rz >= reach * reach) continue;
          const long long key = static_cast<long long>(i) * static_cast<long long>(n) + j;
          ContactHistory* h = nullptr;
          if (o_.contact.tangential == TangentialLaw::kCundallStrack) {
            auto old = history_.find(key);
            h = &new_history[key];
            if (old != history_.end()) *h = old->second;
          }
          const Body bm{{p_[i].vx, p_[i].vz}, p_[i].omega, 0.5 * p_[i].d};
          const Body bn{{p_[j].vx, p_[j].vz}, p_[j].omega, 0.5 * p_[j].d};
          const ContactForce cf = ComputeContact(bm, bn, {rx, rz}, o_.contact, dt_, h);
          if (cf.overlap > o_.max_overlap) {
            return core::Fail(core::ErrorCode::kRuntime,
                              "step {}: overlap {:.3g} d between particles {} at ({:.4g}, {:.4g}) "
                              "and {} at ({:.4g}, {:.4g}) exceeds max_overlap {}",
                              step_, cf.overlap, i, p_[i].x, p_[i].z, j, p_[j].x, p_[j].z,
                              o_.max_overlap);
          }
          f_[i].x += cf.on_m.x;
          f_[i].z += cf.on_m.z;
          f_[j].x -= cf.on_m.x;
          f_[j].z -= cf.on_m.z;
          torque_[i] += cf.torque_m;
          torque_[j] += cf.torque_n;
          if (observer_) observer_({static_cast<int>(i), j, {rx, rz}, cf});
        }
      }
    }
  }
  history_.swap(new_history);
  return core::Ok();
}

core::Status DemSystem::Step(const std::function<double(double)>& fluid_u) {
  const double h = 0.5 * dt_;
  for (size_t i = 0; i < p_.size(); ++i) {
    Particle& q = p_[i];
    if (q.fixed) continue;
    q.vx += h * f_[i].x / m_[i];
    q.vz += h * f_[i].z / m_[i];
    q.omega += h * torque_[i] / inertia_[i];
    q.x += dt_ * q.vx;
    q.z += dt_ * q.vz;
    q.x = std::fmod(std::fmod(q.x, o_.length_x) + o_.length_x, o_.length_x);
  }
  SPLASH_RETURN_IF_ERROR(ComputeForces(fluid_u));
  for (size_t i = 0; i < p_.size(); ++i) {
    Particle& q = p_[i];
    if (q.fixed) continue;
    q.vx += h * f_[i].x / m_[i];
    q.vz += h * f_[i].z / m_[i];
    q.omega += h * torque_[i] / inertia_[i];
    if (!std::isfinite(q.x) || !std::isfinite(q.z) || !std::isfinite(q.vx) ||
        !std::isfinite(q.vz)) {
      return core::Fail(core::ErrorCode::kRuntime, "step {}: particle {} is not finite", step_, i);
    }
  }
  time_ += dt_;
  ++step_;
  return core::Ok();
}

core::Status DemSystem::Run(long steps, const std::function<double(double)>& fluid_u) {
  for (long k = 0; k < steps; ++k) SPLASH_RETURN_IF_ERROR(Step(fluid_u));
  return core::Ok();
}

}  // namespace splash::sim
