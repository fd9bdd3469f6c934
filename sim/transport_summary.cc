#include "sim/transport_summary.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/window_gamma.h"
#include "sim/bed_surface.h"
#include "sim/transport_run.h"

namespace splash::sim {
namespace {

// The series over the averaging window (from t_avg0) and over the second half of the run (from
// t_half: model.md 5.2's trend test).
struct SeriesWindows {
  std::vector<double> ta, qa, ma, mma;  // averaging window: t, Q, M, M_moving
  std::vector<double> th, qh, mh;       // second half: t, Q, M
};

SeriesWindows SplitSeries(const TransportRun::Series& series, double t_avg0, double t_half) {
  SeriesWindows w;
  for (size_t k = 0; k < series.time.size(); ++k) {
    if (series.time[k] >= t_avg0) {
      w.ta.push_back(series.time[k]);
      w.qa.push_back(series.Q[k]);
      w.ma.push_back(series.M[k]);
      w.mma.push_back(series.M_moving[k]);
    }
    if (series.time[k] >= t_half) {
      w.th.push_back(series.time[k]);
      w.qh.push_back(series.Q[k]);
      w.mh.push_back(series.M[k]);
    }
  }
  return w;
}

// Means and block errors of Q, M, M_moving; the trends of Q and M; Q's fluctuation, its
// autocorrelations up to kOscillationLag with the series sampled every `interval` (d/U).
void SummariseSeries(const SeriesWindows& w, double interval, TransportSummary* s) {
  const TrendTest qa_t = TestTrend(w.ta, w.qa), ma_t = TestTrend(w.ta, w.ma);
  s->Q = qa_t.mean;
  s->Q_se = qa_t.mean_se;
  s->M = ma_t.mean;
  s->M_se = ma_t.mean_se;
  const TrendTest mm_t = TestTrend(w.ta, w.mma);
  s->M_moving = mm_t.mean;
  s->M_moving_se = mm_t.mean_se;
  s->Q_trend = TestTrend(w.th, w.qh);
  const SeriesFluctuation f = MeasureFluctuation(
      w.qa, static_cast<int>(std::max(1L, std::lround(kOscillationLag / interval))));
  s->Q_sd = f.sd;
  s->Q_acf_min = f.acf_min;
  s->Q_acf_min_lag = f.acf_min_lag * interval;
  s->M_trend = TestTrend(w.th, w.mh);
}

// The mobile grains' mean mass (1 without mobile grains).
double MeanMobileMass(const DemSystem& sys) {
  double m_mean = 0;
  long n = 0;
  for (size_t i = 0; i < sys.particles().size(); ++i) {
    if (!sys.particles()[i].fixed) m_mean += sys.mass(i), ++n;
  }
  return n > 0 ? m_mean / static_cast<double>(n) : 1.0;
}

// Transport-layer height: mass-weighted mean height of the grains above the bed z0 (NaN: none).
double TransportHeight(const TransportRun::Profiles& pr, double z0) {
  double mz = 0, mm = 0;
  for (size_t b = 0; b < pr.z.size(); ++b) {
    if (pr.z[b] > z0 && std::isfinite(pr.density[b])) {
      mz += pr.density[b] * (pr.z[b] - z0);
      mm += pr.density[b];
    }
  }
  return mm > 0 ? mz / mm : NAN;
}

// Stress closure T3 at planes >= 1 d above the bed surface; T1 (zx) and T2 (zz) over every plane.
void SummariseStress(const PlaneStress& planes, double tau, TransportSummary* s) {
  const auto zp = planes.heights();
  const auto pzx = planes.P(0);
  const auto ext = planes.external(0);
  const auto tf = planes.tau_f();
  std::vector<double> z3, tf3, tp3;
  const auto pzz = planes.P(1);
  const auto extz = planes.external(1);
  double pzz_peak = 0;
  for (double v : pzz) pzz_peak = std::max(pzz_peak, std::fabs(v));
  for (size_t k = 0; k < zp.size(); ++k) {
    s->t1_max_error = std::max(s->t1_max_error, std::fabs(pzx[k] + ext[k]) / tau);
    if (pzz_peak > 0) {
      s->t2_max_error = std::max(s->t2_max_error, std::fabs(pzz[k] + extz[k]) / pzz_peak);
    }
    if (zp[k] >= s->z0 + 1) {
      z3.push_back(zp[k]);
      tf3.push_back(tf[k]);
      tp3.push_back(-pzx[k]);
    }
  }
  s->closure = TestStressClosure(z3, tf3, tp3, tau, kStressTolerance);
}

// The energy balance over the whole window (`eb`: its profiles above `exclusion`): gamma in the
// 13d +- 5d window, P^coll, the closure residuals and T_xx/T_zz over 0 < z - z0 < 2 d.
void SummariseEnergy(const EnergyBalance& energy, const EnergyBalance::Profiles& eb, double g,
                     double exclusion, TransportSummary* s) {
  const double z0 = s->z0;
  s->gamma_window_mass =
      energy.WindowGamma(z0 + core::kGammaWindowLo, z0 + core::kGammaWindowHi, g, true);
  s->gamma_window_number =
      energy.WindowGamma(z0 + core::kGammaWindowLo, z0 + core::kGammaWindowHi, g, false);
  s->p_coll_above_minus4 = energy.CollisionalFraction(std::max(z0 - 4, exclusion), g);
  s->p_coll_all = energy.CollisionalFraction(exclusion, g);
  s->e1_residual = eb.e1_residual;
  s->e2_residual = eb.e2_residual;
  s->e2c_residual = eb.e2c_residual;
  double sx = 0, sz = 0;
  for (size_t b = 0; b < eb.z.size(); ++b) {
    if (eb.z[b] <= z0 || eb.z[b] >= z0 + 2 || !std::isfinite(eb.T_xx[b])) continue;
    sx += eb.rho[b] * eb.T_xx[b];
    sz += eb.rho[b] * eb.T_zz[b];
  }
  s->anisotropy_near_bed = sz > 0 ? sx / sz : NAN;
}

// Closure terms at height bin b. which: 1 = E1 (zzz), 2 = E2 (xx, the paper's pairing), 3 = E2[c]
// (xx, the c pairing).
double ClosureResidual(const EnergyBalance::Profiles& p, size_t b, int which) {
  if (which == 1) return p.q_t_zzz[b] + p.q_c_zzz[b] - p.e1_rhs[b];
  if (which == 2) return p.q_t_zxx[b] + p.q_c_zxx[b] - p.e2_rhs[b];
  return p.q_t_zxx[b] + p.q_c_zxx_centre[b] - p.e2c_rhs[b];
}
double ClosureFlux(const EnergyBalance::Profiles& p, size_t b, int which) {
  if (which == 1) return p.q_t_zzz[b] + p.q_c_zzz[b];
  if (which == 2) return p.q_t_zxx[b] + p.q_c_zxx[b];
  return p.q_t_zxx[b] + p.q_c_zxx_centre[b];
}

// A closure beyond kEnergySe block SEs of its residual: max over the heights above `exclusion`
// of (|residual| - kEnergySe se) / peak |flux| (NaN without a flux).
double ClosureExcess(const EnergyBalance::Profiles& eb,
                     const std::vector<EnergyBalance::Profiles>& blocks, double exclusion,
                     int which) {
  double peak = 0, worst = 0;
  for (size_t b = 0; b < eb.z.size(); ++b) {
    if (eb.z[b] < exclusion) continue;
    peak = std::max(peak, std::fabs(ClosureFlux(eb, b, which)));
    std::vector<double> d;
    for (const auto& p : blocks) d.push_back(ClosureResidual(p, b, which));
    const double sd = StandardErrorOfMean(d);
    worst = std::max(worst, std::fabs(ClosureResidual(eb, b, which)) -
                                kEnergySe * (std::isfinite(sd) ? sd : 0.0));
  }
  return peak > 0 ? worst / peak : NAN;
}

// Block standard errors of the energy-balance figures and the closures beyond them.
void SummariseEnergyBlocks(const std::vector<EnergyBalance>& blocks,
                           const EnergyBalance::Profiles& eb, double g, double exclusion,
                           TransportSummary* s) {
  const double z0 = s->z0;
  s->energy_blocks = static_cast<int>(blocks.size());
  auto se = [](const std::vector<double>& v) { return StandardErrorOfMean(v); };
  std::vector<double> gm, gn, pc4, pca;
  std::vector<EnergyBalance::Profiles> bp;
  for (const EnergyBalance& b : blocks) {
    gm.push_back(b.WindowGamma(z0 + core::kGammaWindowLo, z0 + core::kGammaWindowHi, g, true));
    gn.push_back(b.WindowGamma(z0 + core::kGammaWindowLo, z0 + core::kGammaWindowHi, g, false));
    pc4.push_back(b.CollisionalFraction(std::max(z0 - 4, exclusion), g));
    pca.push_back(b.CollisionalFraction(exclusion, g));
    bp.push_back(b.Compute(g, exclusion));
  }
  s->gamma_window_mass_se = se(gm);
  s->gamma_window_number_se = se(gn);
  s->p_coll_above_minus4_se = se(pc4);
  s->p_coll_all_se = se(pca);
  s->e1_excess = ClosureExcess(eb, bp, exclusion, 1);
  s->e2_excess = ClosureExcess(eb, bp, exclusion, 2);
  s->e2c_excess = ClosureExcess(eb, bp, exclusion, 3);
  s->energy_closed = s->e1_excess <= kEnergyTolerance && s->e2_excess <= kEnergyTolerance &&
                     s->e2c_excess <= kEnergyTolerance;
}

// Sustained: at least kSustainedFraction of the reference flux (model.md 7.3), or (far above
// threshold, where the reference's quadratic term overshoots and the bed fluidises) a flux
// kSustainedSe se above zero that is not falling. A run whose transport died out fails both.
void CheckSustained(double length_x, TransportSummary* s) {
  const bool above_reference = s->Q_reference > 0 && s->Q > kSustainedFraction * s->Q_reference;
  const bool not_falling = s->Q_trend.no_trend || s->Q_trend.slope > 0;
  s->sustained = above_reference || (s->Q > kSustainedSe * s->Q_se && not_falling);
  if (!s->sustained) {
    s->health.push_back("transport not sustained");
    if (s->theta_t > 0 && s->theta > s->theta_t && s->n_fly_expected < kMinFlying) {
      // model.md 5.4 revision 2: a handful of grains dies out by fluctuation.
      s->health.push_back(fmt::format(
          "the transport-load law expects {:.3g} grains in flight on this box (N_fly < {:g}): "
          "here a dying run says nothing about the threshold; L_x >= {:.0f} d would hold {:g}",
          s->n_fly_expected, kMinFlying, LengthXForFlying(length_x, s->n_fly_expected, kMinFlying),
          kMinFlying));
    }
  } else if (!above_reference && s->Q_reference > 0) {
    s->health.push_back(fmt::format(
        "Q is only {:.1f} % of the reference flux (model.md 7.3) though transport is sustained: "
        "far above threshold (Theta/Theta_t = {:.3g}) the bed fluidises and the model's "
        "reference no longer holds",
        100 * s->Q / s->Q_reference, s->theta_t > 0 ? s->theta / s->theta_t : NAN));
  }
}

// Trends, oscillation and the stress and energy closures, in words.
void CheckClosures(TransportSummary* s) {
  if (!s->Q_trend.no_trend) s->health.push_back("Q has a trend (not steady)");
  if (s->Q_acf_min < kOscillationAcf) {
    s->health.push_back(fmt::format(
        "Q oscillates: autocorrelation {:.2f} at a lag of {:g} d/U (a whole-bed shear oscillation? "
        "spring-only tangential contacts give one, model.md 2.4)",
        s->Q_acf_min, s->Q_acf_min_lag));
  }
  if (!s->M_trend.no_trend) s->health.push_back("M has a trend (not steady)");
  const double st = 100 * kStressTolerance, en = 100 * kEnergyTolerance;
  if (!s->closure.closed) {
    s->health.push_back(fmt::format("T3 stress closure off by {:.1f} % (> {:g} %)",
                                    100 * s->closure.max_relative_error, st));
  }
  if (!(s->t1_max_error <= kStressTolerance)) {
    s->health.push_back(
        fmt::format("T1 method of planes off by {:.1f} % (> {:g} %)", 100 * s->t1_max_error, st));
  }
  if (!(s->t2_max_error <= kStressTolerance)) {
    s->health.push_back(fmt::format("T2 method of planes (zz) off by {:.1f} % (> {:g} %)",
                                    100 * s->t2_max_error, st));
  }
  if (!(s->e1_excess <= kEnergyTolerance)) {
    s->health.push_back(
        fmt::format("E1 residual {:.1f} % beyond {:g} se (> {:g} % of the peak q_zzz)",
                    100 * s->e1_excess, kEnergySe, en));
  }
  if (!(s->e2_excess <= kEnergyTolerance)) {
    s->health.push_back(
        fmt::format("E2 residual {:.1f} % beyond {:g} se (> {:g} % of the peak q_zxx)",
                    100 * s->e2_excess, kEnergySe, en));
  }
  if (!(s->e2c_excess <= kEnergyTolerance)) {
    s->health.push_back(fmt::format(
        "E2[c] residual {:.1f} % beyond {:g} se (> {:g} % of the peak q_zxx, c pairing)",
        100 * s->e2c_excess, kEnergySe, en));
  }
}

}  // namespace

void ApplyReferenceLaw(double length_x, double m_mean, TransportSummary* s) {
  const double excess = s->theta - s->theta_t;
  if (s->theta_t > 0) {
    s->M_reference = excess / kReferenceMu;
    s->n_fly_expected = std::max(0.0, s->M_reference) * length_x / m_mean;
    s->Q_reference = 2 * std::sqrt(s->theta_t) / (kReferenceKappa * kReferenceMu) * excess *
                     (1 + kReferenceCm / kReferenceMu * excess);
  }
}

void ApplyHealthChecks(double length_x, TransportSummary* s) {
  s->steady = s->Q_trend.no_trend && s->M_trend.no_trend && s->closure.closed;
  CheckSustained(length_x, s);
  CheckClosures(s);
}

core::Result<TransportSummary> TransportRun::Summarise() const {
  TransportSummary s;
  s.theta = o_.theta;
  s.theta_t = o_.theta_t;
  s.s = o_.s;
  s.Re = o_.Re;
  long mobile = 0;
  for (const Particle& q : sys_->particles()) mobile += q.fixed ? 0 : 1;
  s.particles = mobile;
  s.steps = step_;
  s.dt = sys_->dt();
  s.time = sys_->time();
  if (profile_samples_ < 2) {
    return core::Fail(core::ErrorCode::kRuntime,
                      "the run has no averaging window yet (step {} of {})", step_, total_steps_);
  }
  const Profiles pr = AveragedProfiles();
  auto bed = FindBedSurface(pr.fluid_z, pr.solid_fraction, z_glue_top());
  if (!bed) return tl::unexpected(bed.error());
  s.z0 = bed->z0;
  s.phi_b = bed->phi_b;
  // Observables: trends over the second half of the run, means and block errors over the whole
  // averaging window.
  const double t_avg0 = (settle_steps_ + spin_steps_) * sys_->dt();
  const double t_half = 0.5 * (settle_steps_ * sys_->dt() + sys_->time());
  SummariseSeries(SplitSeries(series_, t_avg0, t_half),
                  static_cast<double>(series_every_) * sys_->dt(), &s);
  const double m_mean = MeanMobileMass(*sys_);
  s.n_fly = s.M_moving * o_.length_x / m_mean;
  s.transport_height = TransportHeight(pr, s.z0);
  ApplyReferenceLaw(o_.length_x, m_mean, &s);
  SummariseStress(planes_, flow_.tau(), &s);
  const double g = flow_.g_reduced();
  const auto eb = energy_.Compute(g, exclusion_top());
  SummariseEnergy(energy_, eb, g, exclusion_top(), &s);
  SummariseEnergyBlocks(EnergyBlocks(), eb, g, exclusion_top(), &s);
  ApplyHealthChecks(o_.length_x, &s);
  return s;
}

}  // namespace splash::sim
