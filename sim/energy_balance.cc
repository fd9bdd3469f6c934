#include "sim/energy_balance.h"

#include "core/check.h"
#include "core/window_gamma.h"

#include <algorithm>
#include <cmath>

namespace splash::sim {

EnergyBalance::EnergyBalance(double dz, int bins, double area, int refine)
    : dz_(dz / refine),
      area_(area),
      bins_(bins * refine),
      refine_(refine),
      band_(static_cast<int>(std::ceil(1.5 * refine / dz)) + 1),
      kin_(static_cast<size_t>(bins_) * kKinetic, 0.0),
      con_(static_cast<size_t>(bins_) * kContact, 0.0),
      fx_band_(static_cast<size_t>(bins_) * (2 * band_ + 1), 0.0),
      hq_band_(static_cast<size_t>(bins_) * (2 * band_ + 1), 0.0) {}

void EnergyBalance::AddKineticSample(const DemSystem& sys) {
  const auto& p = sys.particles();
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].fixed) continue;
    const int b = static_cast<int>(std::floor(p[i].z / dz_));
    if (b < 0 || b >= bins_) continue;
    const double m = sys.mass(i), vx = p[i].vx, vz = p[i].vz;
    const Vec2 fd = sys.drag_force(i);
    double* k = &kin_[static_cast<size_t>(b) * kKinetic];
    k[kS0] += m;
    k[kS1x] += m * vx;
    k[kS1z] += m * vz;
    k[kS2xx] += m * vx * vx;
    k[kS2xz] += m * vx * vz;
    k[kS2zz] += m * vz * vz;
    k[kS3xxz] += m * vx * vx * vz;
    k[kS3zzz] += m * vz * vz * vz;
    k[kSAx] += fd.x;
    k[kSAz] += fd.z;
    k[kSAVxx] += fd.x * vx;
    k[kSAVzz] += fd.z * vz;
    k[kN0] += 1;
    k[kN2zz] += vz * vz;
    k[kN3zzz] += vz * vz * vz;
  }
  ++kinetic_samples_;
}

void EnergyBalance::AddContact(int m, int n, Vec2 r, Vec2 f, const std::vector<Particle>& p,
                               int own_lo, int own_hi) {
  const Particle& a = p[m];
  const Particle& b = p[n];
  if (a.fixed || b.fixed) return;
  const int km = SubBinOf(a.z), kn = SubBinOf(b.z);
  // Every row written lies between km and kn (line bins, both ends, the band rows).
  if (std::max(km, kn) < own_lo || std::min(km, kn) >= own_hi) return;
  const int lo_own = std::max(own_lo, 0), hi_own = std::min(own_hi, bins_);
  auto own = [&](int k) { return k >= lo_own && k < hi_own; };
  const int width = 2 * band_ + 1;
  // Per-contact products; the delta-line weights w_k of the branch segment spread them over the
  // line bins k (model.md 6.3).
  const double pxx = f.x * r.x, pzx = f.x * r.z, pzz = f.z * r.z;
  const double raw_x = pzx * 0.5 * (a.vx + b.vx), raw_z = pzz * 0.5 * (a.vz + b.vz);
  // Every line bin lies between the two ends, so both ends are within the band of every line bin
  // when the ends are (branch vectors are shorter than 1.5 d).
  const bool banded = std::abs(km - kn) <= band_;
  auto add_line = [&](int k, double w) {
    if (!own(k)) return;
    double* c = &con_[static_cast<size_t>(k) * kContact];
    c[kPcxx] += w * pxx;
    c[kPczx] += w * pzx;
    c[kPczz] += w * pzz;
    c[kRawZxx] += w * raw_x;
    c[kRawZzz] += w * raw_z;
    if (!banded) return;
    double* h = &hq_band_[static_cast<size_t>(k) * width + band_ - k];
    const double half = 0.5 * w * pzx;
    if (km >= 0 && km < bins_) h[km] += half;
    if (kn >= 0 && kn < bins_) h[kn] += half;
  };
  if (own(km) && kn >= 0 && kn < bins_ && banded) {
    fx_band_[static_cast<size_t>(km) * width + (kn - km + band_)] += f.x;
  }
  const double lo = std::min(a.z, b.z), hi = std::max(a.z, b.z);
  if (hi - lo < 1e-12) {
    add_line(SubBinOf(0.5 * (lo + hi)), 1.0);
  } else {
    const int k0 = std::max(lo_own, SubBinOf(lo));
    const int k1 = std::min(hi_own - 1, SubBinOf(hi));
    const double inv = 1.0 / (hi - lo);
    for (int k = k0; k <= k1; ++k) {
      const double top = std::min(hi, (k + 1) * dz_), bot = std::max(lo, k * dz_);
      if (top > bot) add_line(k, (top - bot) * inv);
    }
  }
  // Collisional dissipation with the full velocities, half to each grain's bin.
  const double gx = -0.5 * f.x * (a.vx - b.vx), gz = -0.5 * f.z * (a.vz - b.vz);
  for (const int k : {km, kn}) {
    if (!own(k)) continue;
    con_[static_cast<size_t>(k) * kContact + kGxx] += gx;
    con_[static_cast<size_t>(k) * kContact + kGzz] += gz;
  }
}

EnergyBalance::Profiles EnergyBalance::ComputeFine(double g_reduced) const {
  Profiles pr;
  const double vol = area_ * dz_;
  const double ns = std::max<long>(kinetic_samples_, 1), nc = std::max<long>(contact_steps_, 1);
  for (int b = 0; b < bins_; ++b) {
    const double* k = &kin_[static_cast<size_t>(b) * kKinetic];
    const double* c = &con_[static_cast<size_t>(b) * kContact];
    const double s0 = k[kS0];
    const double rho = s0 / (ns * vol);
    const double vx = s0 > 0 ? k[kS1x] / s0 : 0, vz = s0 > 0 ? k[kS1z] / s0 : 0;
    const double exx = s0 > 0 ? k[kS2xx] / s0 : 0, exz = s0 > 0 ? k[kS2xz] / s0 : 0;
    const double ezz = s0 > 0 ? k[kS2zz] / s0 : 0;
    const double exxz = s0 > 0 ? k[kS3xxz] / s0 : 0, ezzz = s0 > 0 ? k[kS3zzz] / s0 : 0;
    const double txx = exx - vx * vx, tzz = ezz - vz * vz, txz = exz - vx * vz;
    pr.z.push_back((b + 0.5) * dz_);
    pr.rho.push_back(rho);
    pr.vx.push_back(vx);
    pr.T_xx.push_back(txx);
    pr.T_zz.push_back(tzz);
    pr.T.push_back(0.5 * (txx + tzz));
    pr.P_t_zx.push_back(rho * txz);
    pr.P_t_zz.push_back(rho * tzz);
    // <c_z c_x c_x> and <c_z^3> from raw moments (model.md 6.2).
    const double cxxz = exxz - vz * exx - 2 * vx * exz + 2 * vx * vx * vz;
    const double czzz = ezzz - 3 * vz * ezz + 2 * vz * vz * vz;
    pr.q_t_zxx.push_back(0.5 * rho * cxxz);
    pr.q_t_zzz.push_back(0.5 * rho * czzz);
    const double sax = s0 > 0 ? k[kSAx] / s0 : 0, saz = s0 > 0 ? k[kSAz] / s0 : 0;
    pr.gamma_drag_xx.push_back(-rho * ((s0 > 0 ? k[kSAVxx] / s0 : 0) - sax * vx));
    pr.gamma_drag_zz.push_back(-rho * ((s0 > 0 ? k[kSAVzz] / s0 : 0) - saz * vz));
    const double pczx = c[kPczx] / (nc * vol), pczz = c[kPczz] / (nc * vol);
    pr.P_c_zx.push_back(pczx);
    pr.P_c_zz.push_back(pczz);
    pr.P_c_xx.push_back(c[kPcxx] / (nc * vol));
    pr.q_c_zxx.push_back(c[kRawZxx] / (nc * vol) - pczx * vx);
    pr.q_c_zzz.push_back(c[kRawZzz] / (nc * vol) - pczz * vz);
    pr.gamma_coll_xx.push_back(c[kGxx] / (nc * vol));
    pr.gamma_coll_zz.push_back(c[kGzz] / (nc * vol));
    pr.gamma_z.push_back(k[kS2zz] > 0 ? -0.5 * g_reduced * k[kS3zzz] / k[kS2zz] : NAN);
  }
  // Shear work with the total stress, central differences.
  for (int b = 0; b < bins_; ++b) {
    const int lo = std::max(0, b - 1), hi = std::min(bins_ - 1, b + 1);
    const double dvdz = hi > lo ? (pr.vx[hi] - pr.vx[lo]) / ((hi - lo) * dz_) : 0;
    pr.w_shear.push_back(-(pr.P_t_zx[b] + pr.P_c_zx[b]) * dvdz);
  }
  // The [c] pairing (model.md 6.5), with <v_x> of each bin.
  {
    const int width = 2 * band_ + 1;
    const double nc = std::max<long>(contact_steps_, 1), vol = area_ * dz_;
    for (int k = 0; k < bins_; ++k) {
      double extra = 0, hq = 0;
      for (int j = -band_; j <= band_; ++j) {
        const int o = k + j;
        if (o < 0 || o >= bins_) continue;
        // Contacts with m in k, n in o, and with m in o, n in k: +-F_x (<v>_m - <v>_n) / 2.
        extra +=
            0.5 * fx_band_[static_cast<size_t>(k) * width + (j + band_)] * (pr.vx[k] - pr.vx[o]);
        extra +=
            0.5 * fx_band_[static_cast<size_t>(o) * width + (-j + band_)] * (pr.vx[o] - pr.vx[k]);
        hq += hq_band_[static_cast<size_t>(k) * width + (j + band_)] * pr.vx[o];
      }
      pr.gamma_coll_xx_c.push_back(pr.gamma_coll_xx[k] + extra / (nc * vol));
      const double raw = con_[static_cast<size_t>(k) * kContact + kRawZxx];
      pr.q_c_zxx_centre.push_back((raw - hq) / (nc * vol));
      const int lo = std::max(0, k - 1), hi = std::min(bins_ - 1, k + 1);
      const double dvdz = hi > lo ? (pr.vx[hi] - pr.vx[lo]) / ((hi - lo) * dz_) : 0;
      pr.w_shear_kinetic.push_back(-pr.P_t_zx[k] * dvdz);
      pr.w_shear_contact.push_back(-pr.P_c_zx[k] * dvdz);
    }
    pr.e2c_rhs.assign(bins_, 0.0);
    double sc = 0;
    for (int b = bins_ - 1; b >= 0; --b) {
      const double src = pr.gamma_drag_xx[b] + pr.gamma_coll_xx_c[b] - pr.w_shear_kinetic[b];
      pr.e2c_rhs[b] = sc + 0.5 * src * dz_;
      sc += src * dz_;
    }
  }
  // Integrated closures from the top (fluxes vanish above the transport layer). The flux at a
  // bin centre is compared with the integral of the sources above that centre.
  pr.e1_rhs.assign(bins_, 0.0);
  pr.e2_rhs.assign(bins_, 0.0);
  double s1 = 0, s2 = 0;
  for (int b = bins_ - 1; b >= 0; --b) {
    const double src1 = pr.gamma_drag_zz[b] + pr.gamma_coll_zz[b];
    const double src2 = pr.gamma_drag_xx[b] + pr.gamma_coll_xx[b] - pr.w_shear[b];
    pr.e1_rhs[b] = s1 + 0.5 * src1 * dz_;
    pr.e2_rhs[b] = s2 + 0.5 * src2 * dz_;
    s1 += src1 * dz_;
    s2 += src2 * dz_;
  }
  double pa = 0, ma = 0;
  pr.p_above.assign(bins_, 0.0);
  pr.m_above.assign(bins_, 0.0);
  pr.gamma_e3.assign(bins_, NAN);
  for (int b = bins_ - 1; b >= 0; --b) {
    pa -= (pr.gamma_coll_zz[b] + pr.gamma_drag_zz[b]) * dz_;
    ma += pr.rho[b] * dz_;
    pr.p_above[b] = pa;
    pr.m_above[b] = ma;
    pr.gamma_e3[b] = ma > 0 ? pa / ma : NAN;
  }
  return pr;
}

EnergyBalance EnergyBalance::Coarsened() const {
  if (refine_ == 1) return *this;
  EnergyBalance c(dz_ * refine_, bins_ / refine_, area_, 1);
  c.kinetic_samples_ = kinetic_samples_;
  c.contact_steps_ = contact_steps_;
  for (int b = 0; b < bins_; ++b) {
    const size_t to = static_cast<size_t>(b / refine_), from = static_cast<size_t>(b);
    for (int k = 0; k < kKinetic; ++k) c.kin_[to * kKinetic + k] += kin_[from * kKinetic + k];
    for (int k = 0; k < kContact; ++k) c.con_[to * kContact + k] += con_[from * kContact + k];
  }
  // The pair-bin bands are not carried over: the [c] pairing is taken from the sub-bins.
  return c;
}

EnergyBalance::Profiles EnergyBalance::Compute(double g_reduced, double z_from) const {
  // Everything on the profile bins, then the x-balance terms (shear work, the xx dissipation and
  // heat flux, T_xx, both pairings) replaced by their sub-bin values: the mean over the sub-bins
  // for densities, fluxes and sources, the mass-weighted mean for T_xx. The vertical balance
  // (E1) stays on the profile bins: <v_z> = 0 leaves it no sub-bin structure to resolve, while
  // the sub-bin <v_z> noise times the large bed pressure P^c_zz would enter q^c_zzz.
  Profiles pr = refine_ == 1 ? ComputeFine(g_reduced) : Coarsened().ComputeFine(g_reduced);
  const int nb = bins_ / refine_;
  const double dzc = dz_ * refine_;
  if (refine_ > 1) {
    const Profiles f = ComputeFine(g_reduced);
    using V = std::vector<double> Profiles::*;
    for (V c : {&Profiles::P_t_zx, &Profiles::q_t_zxx, &Profiles::q_c_zxx, &Profiles::gamma_drag_xx,
                &Profiles::w_shear, &Profiles::e2_rhs, &Profiles::gamma_coll_xx_c,
                &Profiles::q_c_zxx_centre, &Profiles::w_shear_kinetic, &Profiles::w_shear_contact,
                &Profiles::e2c_rhs}) {
      std::vector<double>& out = pr.*c;
      out.assign(nb, 0.0);
      for (int b = 0; b < bins_; ++b) out[b / refine_] += (f.*c)[b] / refine_;
    }
    for (int k = 0; k < nb; ++k) {
      double w = 0, sum = 0;
      for (int b = k * refine_; b < (k + 1) * refine_; ++b) {
        w += f.rho[b];
        sum += f.rho[b] * f.T_xx[b];
      }
      pr.T_xx[k] = w > 0 ? sum / w : 0;
      pr.T[k] = 0.5 * (pr.T_xx[k] + pr.T_zz[k]);
    }
  }
  for (int b = 0; b < nb; ++b) {
    const int lo = std::max(0, b - 1), hi = std::min(nb - 1, b + 1);
    const double dvdz = hi > lo ? (pr.vx[hi] - pr.vx[lo]) / ((hi - lo) * dzc) : 0;
    pr.shear_ratio.push_back(pr.T[b] > 0 ? dvdz / std::sqrt(pr.T[b]) : NAN);
    pr.anisotropy.push_back(pr.T_zz[b] > 0 ? pr.T_xx[b] / pr.T_zz[b] : NAN);
    pr.gamma_coll_ii.push_back(pr.gamma_coll_xx[b] + pr.gamma_coll_zz[b]);
    pr.gamma_drag_ii.push_back(pr.gamma_drag_xx[b] + pr.gamma_drag_zz[b]);
    pr.q_c_zii.push_back(pr.q_c_zxx[b] + pr.q_c_zzz[b]);
    pr.q_zii.push_back(pr.q_t_zxx[b] + pr.q_t_zzz[b] + pr.q_c_zii.back());
    pr.vx_over_sqrt_T.push_back(pr.T[b] > 0 ? pr.vx[b] / std::sqrt(pr.T[b]) : NAN);
  }
  double peak1 = 0, peak2 = 0, peak2c = 0, r1 = 0, r2 = 0, r2c = 0;
  for (int b = 0; b < nb; ++b) {
    if (pr.z[b] < z_from) continue;
    const double q1 = pr.q_t_zzz[b] + pr.q_c_zzz[b], q2 = pr.q_t_zxx[b] + pr.q_c_zxx[b];
    const double q2c = pr.q_t_zxx[b] + pr.q_c_zxx_centre[b];
    peak1 = std::max(peak1, std::fabs(q1));
    peak2 = std::max(peak2, std::fabs(q2));
    peak2c = std::max(peak2c, std::fabs(q2c));
    r1 = std::max(r1, std::fabs(q1 - pr.e1_rhs[b]));
    r2 = std::max(r2, std::fabs(q2 - pr.e2_rhs[b]));
    r2c = std::max(r2c, std::fabs(q2c - pr.e2c_rhs[b]));
  }
  pr.e1_residual = peak1 > 0 ? r1 / peak1 : NAN;
  pr.e2_residual = peak2 > 0 ? r2 / peak2 : NAN;
  pr.e2c_residual = peak2c > 0 ? r2c / peak2c : NAN;
  return pr;
}

double EnergyBalance::WindowGamma(double lo, double hi, double g_reduced,
                                  bool mass_weighted) const {
  core::GammaMoments m;
  for (int b = 0; b < bins_; ++b) {
    const double w = std::max(0.0, std::min(hi, (b + 1) * dz_) - std::max(lo, b * dz_)) / dz_;
    if (w <= 0) continue;
    const double* k = &kin_[static_cast<size_t>(b) * kKinetic];
    m.AddMoments(w * (mass_weighted ? k[kS2zz] : k[kN2zz]),
                 w * (mass_weighted ? k[kS3zzz] : k[kN3zzz]));
  }
  return m.Gamma(g_reduced);
}

double EnergyBalance::CollisionalFraction(double lo, double g_reduced) const {
  const Profiles pr = Compute(g_reduced, lo);
  double coll = 0, drag = 0;
  for (size_t b = 0; b < pr.z.size(); ++b) {
    if (pr.z[b] < lo) continue;
    coll += pr.gamma_coll_xx[b] + pr.gamma_coll_zz[b];
    drag += pr.gamma_drag_xx[b] + pr.gamma_drag_zz[b];
  }
  return coll + drag != 0 ? coll / (coll + drag) : NAN;
}

std::vector<double> EnergyBalance::Serialise() const {
  std::vector<double> v = {dz_,
                           area_,
                           static_cast<double>(bins_),
                           static_cast<double>(kinetic_samples_),
                           static_cast<double>(contact_steps_),
                           static_cast<double>(refine_)};
  v.insert(v.end(), kin_.begin(), kin_.end());
  v.insert(v.end(), con_.begin(), con_.end());
  v.insert(v.end(), fx_band_.begin(), fx_band_.end());
  v.insert(v.end(), hq_band_.begin(), hq_band_.end());
  return v;
}

bool EnergyBalance::Deserialise(const std::vector<double>& v) {
  // Header: dz (of the sub-bins), area, sub-bins, kinetic samples, contact steps, sub-bins per
  // profile bin. Accumulators written before the sub-bins existed (a 5-value header) load with
  // one sub-bin per bin.
  if (v.size() < 6) return false;
  const int bins = static_cast<int>(v[2]);
  if (bins < 0 || !(v[0] > 0)) return false;
  auto layout = [&](int refine) {
    return EnergyBalance(v[0] * refine, bins / refine, v[1], refine);
  };
  for (const size_t header : {size_t{6}, size_t{5}}) {
    const int refine = header == 6 ? static_cast<int>(v[5]) : 1;
    if (refine < 1 || bins % refine != 0) continue;
    EnergyBalance e = layout(refine);
    const size_t need =
        header + e.kin_.size() + e.con_.size() + e.fx_band_.size() + e.hq_band_.size();
    if (v.size() != need || e.bins_ != bins) continue;
    e.dz_ = v[0];
    e.kinetic_samples_ = static_cast<long>(v[3]);
    e.contact_steps_ = static_cast<long>(v[4]);
    auto it = v.begin() + static_cast<std::ptrdiff_t>(header);
    for (std::vector<double>* a : {&e.kin_, &e.con_, &e.fx_band_, &e.hq_band_}) {
      std::copy(it, it + static_cast<std::ptrdiff_t>(a->size()), a->begin());
      it += static_cast<std::ptrdiff_t>(a->size());
    }
    *this = std::move(e);
    return true;
  }
  return false;
}

std::span<const ProfileColumn> ProfileColumns() {
  using P = EnergyBalance::Profiles;
  static const ProfileColumn cols[] = {
      {"rho", "rho_p", "rho_p", 0, &P::rho},
      {"velocity_x", "U", "U", 0, &P::vx},
      {"T_xx", "U^2", "U^2", 0, &P::T_xx},
      {"T_zz", "U^2", "U^2", 0, &P::T_zz},
      {"T", "U^2", "U^2", 0, &P::T},
      {"P_t_zx", "rho_p U^2", "rho_p g~ d", 1, &P::P_t_zx},
      {"P_t_zz", "rho_p U^2", "rho_p g~ d", 1, &P::P_t_zz},
      {"P_c_zx", "rho_p U^2", "rho_p g~ d", 1, &P::P_c_zx},
      {"P_c_zz", "rho_p U^2", "rho_p g~ d", 1, &P::P_c_zz},
      {"P_c_xx", "rho_p U^2", "rho_p g~ d", 1, &P::P_c_xx},
      {"q_t_zxx", "rho_p U^3", "rho_p g~ d U", 1, &P::q_t_zxx},
      {"q_t_zzz", "rho_p U^3", "rho_p g~ d U", 1, &P::q_t_zzz},
      {"q_c_zxx", "rho_p U^3", "rho_p g~ d U", 1, &P::q_c_zxx},
      {"q_c_zzz", "rho_p U^3", "rho_p g~ d U", 1, &P::q_c_zzz},
      {"gamma_drag_xx", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_drag_xx},
      {"gamma_drag_zz", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_drag_zz},
      {"gamma_coll_xx", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_coll_xx},
      {"gamma_coll_zz", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_coll_zz},
      {"w_shear", "rho_p U^3/d", "rho_p g~ U", 1, &P::w_shear},
      {"gamma_z", "U^3/d", "g~ U", 1, &P::gamma_z},
      {"e1_source_integral", "rho_p U^3", "rho_p g~ d U", 1, &P::e1_rhs},
      {"e2_source_integral", "rho_p U^3", "rho_p g~ d U", 1, &P::e2_rhs},
      {"P_above", "rho_p U^3", "rho_p g~ d U", 1, &P::p_above},
      {"M_above", "rho_p d", "rho_p d", 0, &P::m_above},
      {"gamma_e3", "U^3/d", "g~ U", 1, &P::gamma_e3},
      {"shear_ratio_R", "1", "1", 0, &P::shear_ratio},
      {"T_xx_over_T_zz", "1", "1", 0, &P::anisotropy},
      {"gamma_coll_ii", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_coll_ii},
      {"gamma_drag_ii", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_drag_ii},
      {"q_zii", "rho_p U^3", "rho_p g~ d U", 1, &P::q_zii},
      {"q_c_zii", "rho_p U^3", "rho_p g~ d U", 1, &P::q_c_zii},
      {"velocity_x_over_sqrt_T", "1", "1", 0, &P::vx_over_sqrt_T},
      {"gamma_coll_xx_c", "rho_p U^3/d", "rho_p g~ U", 1, &P::gamma_coll_xx_c},
      {"q_c_zxx_centre", "rho_p U^3", "rho_p g~ d U", 1, &P::q_c_zxx_centre},
      {"w_shear_kinetic", "rho_p U^3/d", "rho_p g~ U", 1, &P::w_shear_kinetic},
      {"w_shear_contact", "rho_p U^3/d", "rho_p g~ U", 1, &P::w_shear_contact},
      {"e2c_source_integral", "rho_p U^3", "rho_p g~ d U", 1, &P::e2c_rhs},
  };
  return cols;
}

double StandardErrorOfMean(std::span<const double> values) {
  double sum = 0;
  int k = 0;
  for (double x : values) {
    if (!std::isfinite(x)) continue;
    sum += x;
    ++k;
  }
  if (k < 2) return NAN;
  const double mean = sum / k;
  double ss = 0;
  for (double x : values) {
    if (std::isfinite(x)) ss += (x - mean) * (x - mean);
  }
  const double var = ss / (k - 1);
  return std::sqrt(var / k);
}

EnergyBalance::Profiles BlockStandardErrors(const std::vector<EnergyBalance::Profiles>& blocks) {
  EnergyBalance::Profiles se;
  if (blocks.empty()) return se;
  se.z = blocks.front().z;
  for (const ProfileColumn& c : ProfileColumns()) {
    std::vector<double>& out = se.*c.member;
    const size_t n = (blocks.front().*c.member).size();
    out.assign(n, NAN);
    std::vector<double> v(blocks.size());
    for (size_t b = 0; b < n; ++b) {
      for (size_t k = 0; k < blocks.size(); ++k) {
        const std::vector<double>& col = blocks[k].*c.member;
        v[k] = b < col.size() ? col[b] : NAN;
      }
      out[b] = StandardErrorOfMean(v);
    }
  }
  return se;
}

EnergyBalance EnergyBalance::Minus(const EnergyBalance& earlier) const {
  SPLASH_CHECK(earlier.bins_ == bins_ && earlier.dz_ == dz_ && earlier.area_ == area_ &&
               earlier.refine_ == refine_);
  EnergyBalance d = *this;
  d.kinetic_samples_ -= earlier.kinetic_samples_;
  d.contact_steps_ -= earlier.contact_steps_;
  for (size_t i = 0; i < kin_.size(); ++i) d.kin_[i] -= earlier.kin_[i];
  for (size_t i = 0; i < con_.size(); ++i) d.con_[i] -= earlier.con_[i];
  for (size_t i = 0; i < fx_band_.size(); ++i) d.fx_band_[i] -= earlier.fx_band_[i];
  for (size_t i = 0; i < hq_band_.size(); ++i) d.hq_band_[i] -= earlier.hq_band_[i];
  return d;
}

}  // namespace splash::sim
