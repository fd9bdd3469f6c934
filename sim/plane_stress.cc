#include "sim/plane_stress.h"

#include <algorithm>
#include <cmath>

namespace splash::sim {

PlaneStress::PlaneStress(double z_first, double dz, int count, double area)
    : z_first_(z_first), dz_(dz), area_(area), count_(count) {
  for (int c = 0; c < 2; ++c) {
    contact_[c].assign(count, 0.0);
    kinetic_[c].assign(count, 0.0);
    external_[c].assign(count, 0.0);
  }
  tau_f_.assign(count, 0.0);
}

void PlaneStress::AddContact(int m, int n, Vec2 force_on_m, const std::vector<Particle>& p,
                             int own_lo, int own_hi) {
  if (p[m].fixed || p[n].fixed || count_ == 0) return;
  const double zm = p[m].z, zn = p[n].z;
  const double lo = std::min(zm, zn), hi = std::max(zm, zn);
  const int k0 = std::max({0, own_lo, static_cast<int>(std::ceil((lo - z_first_) / dz_))});
  const int k1 =
      std::min({count_ - 1, own_hi - 1, static_cast<int>(std::floor((hi - z_first_) / dz_))});
  if (k0 > k1) return;
  const double sign = zm > zn ? 1.0 : -1.0;
  for (int k = k0; k <= k1; ++k) {
    const double ze = z_first_ + k * dz_;
    if (!(lo < ze && ze < hi)) continue;
    contact_[0][k] += sign * force_on_m.x;
    contact_[1][k] += sign * force_on_m.z;
  }
}

void PlaneStress::AddStep(const DemSystem& sys, const std::vector<double>& z_before,
                          double g_reduced, bool contacts_sampled) {
  if (count_ == 0) return;
  contact_samples_ += contacts_sampled ? 1 : 0;
  const auto& p = sys.particles();
  std::vector<double> ext_x(count_ + 1, 0.0), ext_z(count_ + 1, 0.0);
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].fixed) continue;
    const double m = sys.mass(i);
    // Kinetic crossings.
    const double z0 = z_before[i], z1 = p[i].z;
    if (z0 != z1) {
      const double lo = std::min(z0, z1), hi = std::max(z0, z1);
      const int k0 = std::max(0, static_cast<int>(std::ceil((lo - z_first_) / dz_)));
      const int k1 = std::min(count_ - 1, static_cast<int>(std::floor((hi - z_first_) / dz_)));
      const double sign = z1 > z0 ? 1.0 : -1.0;
      for (int k = k0; k <= k1; ++k) {
        const double ze = z_first_ + k * dz_;
        if (!(lo < ze && ze <= hi)) continue;
        kinetic_[0][k] += sign * m * p[i].vx;
        kinetic_[1][k] += sign * m * p[i].vz;
      }
    }
    // External force of grains above each plane: bin by the highest plane below the centre.
    const int k = static_cast<int>(std::floor((p[i].z - z_first_) / dz_));
    if (k < 0) continue;
    const Vec2 f = sys.drag_force(i);
    const int b = std::min(k, count_ - 1);
    ext_x[b] += f.x;
    ext_z[b] += f.z - m * g_reduced;
  }
  double cx = 0, cz = 0;
  for (int k = count_ - 1; k >= 0; --k) {
    cx += ext_x[k];
    cz += ext_z[k];
    external_[0][k] += cx;
    external_[1][k] += cz;
  }
  ++steps_;
  dt_sum_ += sys.dt();
}

void PlaneStress::AddFluidStress(const std::vector<double>& tau_f_at_planes) {
  for (int k = 0; k < count_; ++k) tau_f_[k] += tau_f_at_planes[k];
  ++fluid_samples_;
}

std::vector<double> PlaneStress::heights() const {
  std::vector<double> z(count_);
  for (int k = 0; k < count_; ++k) z[k] = z_first_ + k * dz_;
  return z;
}

std::vector<double> PlaneStress::contact(int c) const {
  std::vector<double> v(count_);
  for (int k = 0; k < count_; ++k) v[k] = contact_[c][k] / (area_ * contact_samples_);
  return v;
}
std::vector<double> PlaneStress::kinetic(int c) const {
  std::vector<double> v(count_);
  for (int k = 0; k < count_; ++k) v[k] = kinetic_[c][k] / (area_ * dt_sum_);
  return v;
}
std::vector<double> PlaneStress::external(int c) const {
  std::vector<double> v(count_);
  for (int k = 0; k < count_; ++k) v[k] = external_[c][k] / (area_ * steps_);
  return v;
}
std::vector<double> PlaneStress::P(int c) const {
  std::vector<double> a = contact(c), b = kinetic(c);
  for (int k = 0; k < count_; ++k) a[k] += b[k];
  return a;
}
std::vector<double> PlaneStress::tau_f() const {
  std::vector<double> v(count_);
  for (int k = 0; k < count_; ++k) v[k] = tau_f_[k] / fluid_samples_;
  return v;
}

std::vector<double> PlaneStress::Serialise() const {
  std::vector<double> v = {z_first_,
                           dz_,
                           area_,
                           dt_sum_,
                           static_cast<double>(count_),
                           static_cast<double>(steps_),
                           static_cast<double>(fluid_samples_),
                           static_cast<double>(contact_samples_)};
  for (int c = 0; c < 2; ++c) {
    v.insert(v.end(), contact_[c].begin(), contact_[c].end());
    v.insert(v.end(), kinetic_[c].begin(), kinetic_[c].end());
    v.insert(v.end(), external_[c].begin(), external_[c].end());
  }
  v.insert(v.end(), tau_f_.begin(), tau_f_.end());
  return v;
}

bool PlaneStress::Deserialise(const std::vector<double>& v) {
  if (v.size() < 8) return false;
  const int count = static_cast<int>(v[4]);
  if (count < 0 || v.size() != 8 + 7 * static_cast<size_t>(count)) return false;
  *this = PlaneStress(v[0], v[1], count, v[2]);
  dt_sum_ = v[3];
  steps_ = static_cast<long>(v[5]);
  fluid_samples_ = static_cast<long>(v[6]);
  contact_samples_ = static_cast<long>(v[7]);
  size_t at = 8;
  auto take = [&](std::vector<double>& out) {
    for (int k = 0; k < count; ++k) out[k] = v[at++];
  };
  for (int c = 0; c < 2; ++c) {
    take(contact_[c]);
    take(kinetic_[c]);
    take(external_[c]);
  }
  take(tau_f_);
  return true;
}

}  // namespace splash::sim
