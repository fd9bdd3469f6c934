// The summary of a transport run (TransportRun::Summarise): its averages with block errors, the
// model.md 7.3 reference transport law, and the health checks (steady state, stress and energy
// closures, sustained transport) with their tolerances named below. Code units (model.md 1.4).
// Pure functions, thread-safe.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "sim/steady_state.h"

namespace splash::sim {

// The reference transport law of model.md 7.3 (Duran et al. 2012): M = (Theta - Theta_t)/mu,
// Q = 2 sqrt(Theta_t)/(kappa mu) (Theta - Theta_t)(1 + c_M/mu (Theta - Theta_t)).
inline constexpr double kReferenceKappa = 0.4;  // von Karman constant
inline constexpr double kReferenceMu = 0.63;    // bed friction coefficient
inline constexpr double kReferenceCm = 1.7;     // the law's quadratic coefficient c_M

// Health tolerances of the summary.
inline constexpr double kStressTolerance = 0.02;    // T1, T2, T3: relative stress closure error
inline constexpr double kEnergyTolerance = 0.05;    // E1, E2, E2[c]: residual / peak flux
inline constexpr double kEnergySe = 3;              // ... beyond this many block standard errors
inline constexpr double kSustainedFraction = 0.05;  // Q over the reference rate: transport alive
inline constexpr double kSustainedSe = 5;           // or Q this many se above zero, not falling
// The Q oscillation check: autocorrelations up to this lag (d/U), flagged below this value.
inline constexpr double kOscillationLag = 50, kOscillationAcf = -0.5;
// Grains in flight below which a run's death is fluctuation, not cessation (model.md 5.4).
inline constexpr double kMinFlying = 10;

// The box length that would hold `target` grains in flight where a box of `length_x` holds
// `n_fly` (N_fly scales with L_x); infinity when n_fly <= 0.
inline double LengthXForFlying(double length_x, double n_fly, double target) {
  return n_fly > 0 ? length_x * target / n_fly : INFINITY;
}

struct TransportSummary {
  double theta = 0, theta_t = 0, s = 0, Re = 0;
  long particles = 0, steps = 0;
  double dt = 0, time = 0;
  double z0 = 0, phi_b = 0;  // bed surface (DEM coordinates) and bed solid fraction
  double Q = 0, Q_se = 0;    // rho_p d U, block standard error
  // The Q series over the averaging window: its sd and its most negative autocorrelation up to
  // a lag of 50 d/U (sim/steady_state.h MeasureFluctuation); < -0.5 is flagged as an oscillation.
  double Q_sd = 0, Q_acf_min = NAN, Q_acf_min_lag = NAN;  // lag in d/U
  double M = 0, M_se = 0;                // rho_p d (mass above z0 per unit bed area)
  double M_moving = 0, M_moving_se = 0;  // moving (> 0.05 U) grains above z0: transport load
  // Grains in flight, N_fly = M_moving L_x W / m_mean (W = 1 d, m_mean the mobile grains' mean
  // mass): a run with N_fly < 10 measures the fate of a handful of grains (model.md 5.4 rev. 2).
  double n_fly = 0;
  // N_fly of the transport-load law's M, (Theta - Theta_t)/0.63 (model.md 7.3; 0 below Theta_t).
  double n_fly_expected = 0;
  double M_reference = 0, Q_reference = 0;  // model.md 7.3
  double transport_height = 0;              // mass-weighted mean height of grains above the bed, d
  TrendTest Q_trend, M_trend, M_moving_trend;
  StressClosure closure;    // T3 over the planes >= 1 d above the bed surface
  double t1_max_error = 0;  // max |P_zx + ext_x| / tau over the planes above the exclusion
  double t2_max_error = 0;  // max |P_zz + ext_z| / max |P_zz| over the same planes
  bool steady = false;      // Q and M trend-free and the stress closure within kStressTolerance
  // Transport alive: Q > kSustainedFraction of the model.md 7.3 rate (or > kSustainedSe se).
  bool sustained = false;
  // Fluctuation-energy balance (sim/energy_balance.h).
  double gamma_window_mass = 0, gamma_window_number = 0;  // gamma(13d +- 5d), U^3/d
  // P^coll over z - z0 >= -4 d and over the whole column above the glued row's exclusion zone
  // (the headline: the reference paper integrates from -inf, model.md 6.6 revision 2).
  double p_coll_above_minus4 = 0, p_coll_all = 0;
  double e1_residual = 0, e2_residual = 0;  // max residual / peak flux above the exclusion
  double anisotropy_near_bed = NAN;  // T_xx/T_zz from the mass-weighted sums over 0-2 d above z0
  // Block standard errors (TransportRun::kErrorBlocks blocks of the averaging window) and the
  // closures beyond their statistical error: max over heights of (|q - rhs| - 3 se) / peak, >= 0.
  int energy_blocks = 0;
  double gamma_window_mass_se = NAN, gamma_window_number_se = NAN;
  double p_coll_above_minus4_se = NAN, p_coll_all_se = NAN;
  double e1_excess = NAN, e2_excess = NAN;
  // E2 with the second exact pairing of model.md 6.5 (Gamma^coll[c], W^shear,t, centre q^c).
  double e2c_residual = NAN, e2c_excess = NAN;
  // E1, E2 and E2[c] within kEnergyTolerance of the peak flux beyond kEnergySe se.
  bool energy_closed = false;
  std::vector<std::string> health;  // every failed check, in words (empty: all passed)
};

// The reference law at (theta, theta_t) into s.M_reference, s.Q_reference and the grains in
// flight it expects on a box of `length_x` grains of mean mass `m_mean`, s.n_fly_expected (all 0
// when theta_t <= 0).
void ApplyReferenceLaw(double length_x, double m_mean, TransportSummary* s);

// The verdicts from the measured fields of `s`: steady, sustained and `health` (every failed
// check, in words; `length_x` names the box that would hold kMinFlying grains in flight).
void ApplyHealthChecks(double length_x, TransportSummary* s);

}  // namespace splash::sim
