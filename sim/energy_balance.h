// Fluctuation-energy balance accumulators (docs/model.md 6.1-6.8; the reference paper's
// balances). Horizontal bins of height dz from z = 0 (the glued row's centres) up to `height`, in
// DEM coordinates; heights above the bed are z - z0 at analysis time. Fixed (glued) particles
// and contacts with them are excluded (model.md A9).
//
//  * Kinetic sums (AddKineticSample, every few steps): S0 = sum m, S1_i, S2_ij, S3 (xxz, zzz),
//    drag sums SA^d_i = sum F^d_i and SAV_ii = sum F^d_i v_i, number sums for gamma; particles
//    binned by centre.
//  * Contact sums (AddContact, at every sampled step, with the velocities at the end of the
//    step; normalised by the number of sampled steps, EndContactStep): the
//    delta-line weights f_k of the branch segment give P^c_ij(k) += F_j r_i f_k and the
//    field-point heat-flux raw sums F_j r_z f_k (v^m_k + v^n_k)/2; Gamma^coll_ii[v] adds
//    -F_i (v^m_i - v^n_i)/2 to the bins of m and of n (model.md 6.3, default pair of 6.5).
//  * Derived (Profiles): rho, <v_x>, T_xx, T_zz, P^t, P^c, q^t, q^c (zxx, zzz), Gamma^drag_ii,
//    Gamma^coll_ii, W^shear (total stress, central difference), gamma(z), and the closures
//    E1 (q_zzz = int_z (Gamma^drag_zz + Gamma^coll_zz)) and E2 (q_zxx = int_z (Gamma^drag_xx +
//    Gamma^coll_xx - W^shear)), each as the largest residual over the peak flux.
// Code units (model.md 1.4). Not thread-safe per object.
#pragma once

#include <cmath>
#include <limits>

#include <span>
#include <vector>

#include "sim/dem_system.h"

namespace splash::sim {

class EnergyBalance {
 public:
  EnergyBalance() = default;
  // `bins` profile bins of height `dz`; the sums are kept on `refine` sub-bins per bin (height
  // dz/refine) and the balance terms are computed there before they are averaged to the profile
  // bins for the x balance: the shear work, the xx drag dissipation, the heat flux q_zxx and T_xx
  // contain products of sub-bin fields (mean velocity gradient times stress, drag-velocity
  // covariance) whose bin-averaging error is O(dz^2) and large at a bed surface where <v_x> rises
  // within a fraction of d (model.md 6.9). The vertical balance stays on the profile bins.
  EnergyBalance(double dz, int bins, double area, int refine = 1);

  void AddKineticSample(const DemSystem& sys);
  // One contact (indices into `p`), with the velocities at the end of the step. Only the sums of
  // sub-bins in [own_lo, own_hi) are touched: threads that own disjoint ranges can add the same
  // contacts in the same order at once, and every sum is the same as on one thread.
  void AddContact(int m, int n, Vec2 r, Vec2 force, const std::vector<Particle>& p, int own_lo = 0,
                  int own_hi = std::numeric_limits<int>::max());
  // The sub-bin of height z (may lie outside [0, sub_bins())).
  int SubBinOf(double z) const { return static_cast<int>(std::floor(z / dz_)); }
  int sub_bins() const { return bins_; }
  // Marks the end of one DEM step of contact accumulation.
  void EndContactStep() { ++contact_steps_; }

  struct Profiles {
    std::vector<double> z;  // bin centres, DEM coordinates
    std::vector<double> rho, vx, T_xx, T_zz, T;
    std::vector<double> P_t_zx, P_t_zz, P_c_zx, P_c_zz, P_c_xx;
    std::vector<double> q_t_zxx, q_t_zzz, q_c_zxx, q_c_zzz;
    std::vector<double> gamma_drag_xx, gamma_drag_zz, gamma_coll_xx, gamma_coll_zz;
    std::vector<double> w_shear, gamma_z;
    std::vector<double> e1_rhs, e2_rhs;  // int_z^top of the sources (compare with q_zzz, q_zxx)
    // E3 (model.md 6.8): P(>z) = -int_z (Gamma^coll_zz + Gamma^drag_zz), M(>z) = int_z rho,
    // gamma_e3 = P(>z)/M(>z) (the paper's approximation of gamma(z), same units); the shear ratio
    // R = (d<v_x>/dz)/sqrt(T) (d = 1) and the anisotropy T_xx/T_zz.
    std::vector<double> p_above, m_above, gamma_e3, shear_ratio, anisotropy;
    // Sums and ratios plotted by the reference paper: Gamma^coll_ii, Gamma^drag_ii, q_zii (total
    // and contact part) and <v_x>/sqrt(T).
    std::vector<double> gamma_coll_ii, gamma_drag_ii, q_zii, q_c_zii, vx_over_sqrt_T;
    // The second exact pairing of model.md 6.5 (diagnostic): Gamma^coll_xx[c] with the
    // fluctuation velocities c = v - <v_x>(bin) x^, the particle-centre contact heat flux
    // q^c_zxx (1/2 (c^m + c^n) along the branch line), the kinetic and contact shear work, and
    // E2[c]: q^t_zxx + q^c_zxx(centre) = int_z (Gamma^drag_xx + Gamma^coll_xx[c] - W^shear,t).
    std::vector<double> gamma_coll_xx_c, q_c_zxx_centre, w_shear_kinetic, w_shear_contact;
    std::vector<double> e2c_rhs;
    double e2c_residual = 0;
    double e1_residual = 0, e2_residual = 0;  // max |q - rhs| / max |q| over z >= z_from
  };
  // The profiles on the profile bins. `z_from`: lower limit of the closure check (above the
  // exclusion zone), DEM coordinates. E2 and E2[c] compare the sub-bin fluxes with the sub-bin
  // source integrals, averaged over each profile bin.
  Profiles Compute(double g_reduced, double z_from) const;
  int refine() const { return refine_; }

  // Pooled gamma over centres with z in (lo, hi): -(g~/2) sum w v_z^3 / sum w v_z^2, mass or
  // number weighted; bins cut by the window edges are taken in proportion to their overlap.
  double WindowGamma(double lo, double hi, double g_reduced, bool mass_weighted) const;
  // Collisional fraction int Gamma^coll_ii / int (Gamma^coll_ii + Gamma^drag_ii) over z >= lo.
  double CollisionalFraction(double lo, double g_reduced) const;

  long kinetic_samples() const { return kinetic_samples_; }
  long contact_steps() const { return contact_steps_; }
  std::vector<double> Serialise() const;
  bool Deserialise(const std::vector<double>& v);
  // The accumulation since `earlier`, an earlier state of this same object (same bins): block
  // averages come from differences of the cumulative sums, at no cost per step.
  EnergyBalance Minus(const EnergyBalance& earlier) const;

 private:
  enum K {
    kS0,
    kS1x,
    kS1z,
    kS2xx,
    kS2xz,
    kS2zz,
    kS3xxz,
    kS3zzz,
    kSAx,
    kSAz,
    kSAVxx,
    kSAVzz,
    kN0,
    kN2zz,
    kN3zzz,
    kKinetic
  };
  enum C { kPcxx, kPczx, kPczz, kRawZxx, kRawZzz, kGxx, kGzz, kContact };
  // The profiles on the sub-bins (no closure residuals, no derived ratios).
  Profiles ComputeFine(double g_reduced) const;
  // The same sums on the profile bins (refine 1; without the pair-bin bands).
  EnergyBalance Coarsened() const;

  double dz_ = 0.25, area_ = 1;  // dz_ and bins_: the sub-bins
  int bins_ = 0;
  int refine_ = 1;
  int band_ = 0;  // half-width in bins of the pair-bin bands (a contact spans < 1.5 d)
  long kinetic_samples_ = 0, contact_steps_ = 0;
  std::vector<double> kin_;  // bins x kKinetic
  std::vector<double> con_;  // bins x kContact
  // Banded pair-bin sums for the [c] pairing: fx_band_[a][b - a + band_] = sum F_x over
  // contacts with m in bin a and n in bin b; hq_band_[k][a - k + band_] = sum over line bins k
  // of 1/2 w_k F_x r_z for each end a (m and n) of the branch.
  std::vector<double> fx_band_, hq_band_;
};

// Every profile column of EnergyBalance::Profiles with its name (as written to dem.h5), its unit
// in code units, and its power of s in the plot units of model.md 6.6 (Gamma in rho_p g~ U, P in
// rho_p g~ d, q in rho_p g~ d U, gamma in g~ U, with g~ = U^2/(s d): value_plot = value_code *
// s^plot_power).
struct ProfileColumn {
  const char* name;
  const char* unit;
  const char* plot_unit;
  int plot_power;
  std::vector<double> EnergyBalance::Profiles::*member;
};
std::span<const ProfileColumn> ProfileColumns();

// Standard error of the mean of the finite values: sample sd / sqrt(n); NaN with fewer than 2.
double StandardErrorOfMean(std::span<const double> values);

// Standard error per bin of every column over block profiles: sample sd / sqrt(n) over the
// blocks with a finite value (NaN with fewer than 2). The z column holds the bin centres.
EnergyBalance::Profiles BlockStandardErrors(const std::vector<EnergyBalance::Profiles>& blocks);

}  // namespace splash::sim
