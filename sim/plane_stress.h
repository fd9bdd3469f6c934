// Method-of-planes momentum fluxes (docs/model.md 6.7, T1 and T3) at horizontal planes
// z_e = z_first + k dz, k < count (DEM coordinates, d). It accumulates (the contact part over the
// steps whose contacts are sampled, the others over every step)
//   contact part  (1/A) sum over mobile-mobile contacts whose branch segment crosses z_e of
//                 F_i sign(z_m - z_n)  (the force on the upper grain from the lower one),
//   kinetic part  (1/(A t)) sum over centre crossings of z_e of m v_i sign(dz),
//   external part (1/A) sum over mobile grains above z_e of the external force (drag - m g~ z^),
// with A = L_x W. P_zi = contact + kinetic (positive in compression); in steady state the
// identity T1 reads P_zi(z_e) = -external_i(z_e), and T3: tau_f(z_e) - P_zx(z_e) = tau.
// Not thread-safe per object, except AddContact on disjoint plane ranges.
#pragma once

#include <cmath>
#include <limits>

#include <vector>

#include "sim/dem_system.h"

namespace splash::sim {

class PlaneStress {
 public:
  PlaneStress() = default;
  PlaneStress(double z_first, double dz, int count, double area);

  // One contact (a recorded DemSystem contact slot) given the particle positions. Only the planes
  // in [own_lo, own_hi) are touched (threads owning disjoint ranges give the one-thread sums).
  void AddContact(int m, int n, Vec2 force_on_m, const std::vector<Particle>& p, int own_lo = 0,
                  int own_hi = std::numeric_limits<int>::max());
  // The index of the first plane at or above height z (may lie outside [0, count)).
  int PlaneAtOrAbove(double z) const { return static_cast<int>(std::ceil((z - z_first_) / dz_)); }
  // After a step: `z_before` the centre heights before the step. `contacts_sampled`: the step's
  // contacts were added (AddContact); the contact stress is their average over such steps,
  // while crossings and external forces are counted at every step.
  void AddStep(const DemSystem& sys, const std::vector<double>& z_before, double g_reduced,
               bool contacts_sampled = true);
  // Fluid stress at the planes (one sample per call).
  void AddFluidStress(const std::vector<double>& tau_f_at_planes);

  std::vector<double> heights() const;
  // Averages (NaN-free only after >= 1 step).
  std::vector<double> P(int component) const;  // 0: P_zx, 1: P_zz
  std::vector<double> contact(int component) const;
  std::vector<double> kinetic(int component) const;
  std::vector<double> external(int component) const;
  std::vector<double> tau_f() const;
  long steps() const { return steps_; }

  // Flat state for checkpoints.
  std::vector<double> Serialise() const;
  bool Deserialise(const std::vector<double>& v);

 private:
  double z_first_ = 0, dz_ = 1, area_ = 1, dt_sum_ = 0;
  int count_ = 0;
  long steps_ = 0, fluid_samples_ = 0, contact_samples_ = 0;
  std::vector<double> contact_[2], kinetic_[2], external_[2], tau_f_;
};

}  // namespace splash::sim
