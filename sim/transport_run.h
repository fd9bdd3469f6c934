// A steady sediment-transport run of the Duran et al. (2012) model (docs/model.md 5): the bed is
// built by random loose placement over a glued row and settled without flow; then the flow is
// switched on (the quasi-steady fluid column of sim/fluid_column.h, driven by the particles'
// drag averaged over `drag_average_time`), top-layer grains get an upward kick to seed
// saltation, and after the spin-up the averages are accumulated: observables every
// `series_interval`, kinetic profiles every `sample_every` steps, plane crossings and external
// forces every step and the contact terms every `contact_every` steps (sim/plane_stress.h).
// Steady state is tested as model.md 5.2 prescribes (sim/steady_state.h) and reported, never
// assumed.
//
// Everything is in the DEM's code units (model.md 1.4): lengths d, velocities U = sqrt((s-1)gd),
// times d/U, densities rho_p; heights in DEM coordinates (glued-row centres at z = 0) unless named
// "above the bed". Runs are deterministic for a fixed seed and thread count (and the DEM's sums do
// not depend on the thread count). Checkpoints hold the complete state: a resumed run gives the
// same result, bit for bit, as an uninterrupted one. Not thread-safe per object.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/dem_system.h"
#include "sim/energy_balance.h"
#include "sim/fluid_column.h"
#include "sim/plane_stress.h"
#include "sim/steady_state.h"
#include "sim/units.h"

namespace splash::sim {

// The reference cessation thresholds of the paper at Re = 10 (model.md 5.4): 0.12 at s = 2,
// 0.004 at s = 2000; 0 for any other (s, Re).
double ReferenceThetaT(double s, double Re);

// The box length that would hold `target` grains in flight where a box of `length_x` holds
// `n_fly` (N_fly scales with L_x); infinity when n_fly <= 0.
inline double LengthXForFlying(double length_x, double n_fly, double target) {
  return n_fly > 0 ? length_x * target / n_fly : INFINITY;
}

struct TransportOptions {
  // Flow (TOML [flow]). Theta > 0 is used as given; otherwise Theta = theta_ratio * Theta_t with
  // Theta_t = theta_t (> 0) or the paper's reference value.
  double s = 2000, Re = 10, theta = 0, theta_ratio = 2, theta_t = 0;
  // Domain ([domain]); 0 = the model.md 5.2 default for the regime (s >= 100: saltation).
  double length_x = 0;      // d; saltation 1000, bedload 100
  double bed_depth = 10;    // d of mobile grains over the glued row
  double fluid_height = 0;  // H, d; saltation 2000, bedload 100
  double d_min = 0.8, d_max = 1.2;
  // Contacts ([contact]).
  double stiffness_multiplier = 1;
  std::string tangential = "coulomb";  // "coulomb" (regularised) or "cundall-strack"
  double mu = 0.5;
  double nu_t_ratio = 1;  // tangential damping nu_t / nu_n (both laws; Cundall-Strack's dashpot)
  // Normal restitution: 0 = the cited constants (nu_n fixed: e = 0.82-0.90 by the pair's
  // masses, model.md 2.3); in (0, 1): this e for every pair (per-pair damping, ContactOptions::
  // DampingForRestitution).
  double restitution = 0;
  std::string drag_law = "sphere";  // [drag] law: "sphere" (model.md 4.2) or "natural" (sim/drag.h)
  // Time ([time]); 0 = automatic.
  double dt = 0;              // t_c,min / 20
  double settle_time = 0;     // 3 sqrt(2 h_loose / g~)
  double spinup_time = 0;     // saltation 1e4, bedload 1e3
  double averaging_time = 0;  // saltation 5e4, bedload 5e3
  // Fluid ([fluid]).
  // "quasi-steady" (default): the steady limit with the averaged drag f and its linear response
  // f + beta (u - u_now) implicit (stable in dense beds, exact momentum balance at steady state);
  // "quasi-steady-explicit": tau_f = tau - int f marched upward (oscillates and diverges in
  // dense beds at large s); "transient": backward-Euler steps of the same (model.md 3.5).
  std::string fluid_solver = "quasi-steady";
  int fluid_every = 10;           // DEM steps per fluid update
  double drag_average_time = 10;  // exponential average of the drag fed to the fluid
  double seed_kick = -1;          // upward kick of top-layer grains, U; -1: 0.5 (saltation), 0
  // Output ([output]); 0 = automatic.
  double series_interval = 0;  // observables; saltation 10, bedload 1
  double snapshot_interval =
      0;  // particle snapshots; max(averaging, (spin-up + averaging) / 5) / 20
  double checkpoint_interval = 0;  // (spin-up + averaging) / 10
  int sample_every = 10;           // DEM steps between kinetic profile samples
  // DEM steps between samples of the contact terms of the averages (energy balance, the planes'
  // contact stress); plane crossings and the external forces are counted every step. Default 1:
  // every step, as model.md 5.2 prescribes. A contact lasts t_c = 20-28 steps (dt = t_c,min/20),
  // so with 10 every contact is still seen 2-3 times: on a 48 d bedload run over 240 d/U, E1
  // 1.38 / 1.28 % beyond 3 se, T1 0.25 / 0.27 %, T3 1.42 / 1.41 %, P^coll 0.3221 / 0.3219
  // (+- 0.0064) with 1 / 10, and the averaging phase of a saltation run 1.8-2.4x faster
  // (bench/results/2026-12-17-contact-sampling.md): an option for long saltation runs.
  int contact_every = 1;
  double profile_dz = 0.25;   // profile bins, d
  int balance_refine = 0;     // energy-balance sub-bins per profile bin (6.9); 4 / 1
  double profile_height = 0;  // top of the profiles above the glued row; 150 / 40
  double plane_dz = 0.5;      // spacing of the method-of-planes planes, d
  // Verlet-list skin of the DEM's neighbour search, d (DemOptions::skin); 0: 0.5 in saltation,
  // 0.2 in bedload. The results do not depend on it (pairs out of contact add nothing; see
  // sim/dem_system.h), only the speed, so checkpoints do not store it: a resumed run uses the
  // automatic value. Saltation's fast grains make the list be rebuilt every few steps; 0.5
  // against 0.2: 1.03-1.08x faster on the reference domain, bedload 1.02-1.05x slower
  // (bench/results/2026-12-17-dem-kernel-restrict.md).
  double neighbour_skin = 0;
  // Growth of a fast grain's half-skin per unit speed, d/U (DemOptions::skin_horizon: a grain
  // moving at v gets the half-skin skin/2 + v x this, at most 2 d); negative: automatic, 2 in
  // saltation and off in bedload; 0: off. Speed only, like the skin, and not stored in
  // checkpoints. On the reference saltation run (resumed at 60 %, two threads) 0 / 0.5 / 1 / 2
  // rebuild the list every 7.4 / 14 / 26 / 47 steps: 1.65 / 1.50 / 1.45 / 1.42 ms per step
  // (bench/results/2026-12-17-neighbour-horizon.md).
  double neighbour_horizon = -1;
  uint64_t seed = 1;
  int threads = 0;

  // kInvalidArgument naming the TOML key (flow.s, flow.theta, domain.length_x, time.dt, ...).
  core::Status Validate() const;
  // Fills every automatic value (idempotent). Call after Validate().
  TransportOptions Resolved() const;
  bool saltation() const { return s >= 100; }
  // The contact law these options give (the cited constants for this s and stiffness, with mu,
  // the tangential law, nu_t and the restitution applied).
  ContactOptions Contact() const;
  DragOptions Drag() const;
  double Theta() const;
  double ThetaT() const;
};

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
  bool steady = false;      // Q and M trend-free and the stress closure within 2 %
  bool sustained = false;   // transport alive: Q > 5 % of the model.md 7.3 rate (or > 5 se)
  // Fluctuation-energy balance (sim/energy_balance.h; issue 7 in progress).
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
  bool energy_closed = false;       // E1, E2 and E2[c] within 5 % of the peak flux beyond 3 se
  std::vector<std::string> health;  // every failed check, in words (empty: all passed)
};

class TransportRun {
 public:
  struct Series {
    // M: mass with centres above z0; M_moving: of those, the grains faster than 0.05 U (the
    // static top layer alone gives M ~ 0.08 rho_p d, comparable to saltation loads).
    std::vector<double> time, Q, M, M_moving, kinetic_energy, tau_f_bed, bed_height;
    std::vector<int64_t> step;
  };
  // Particle samples for gamma with intervals (`splash gamma DIR/samples.h5`): every kinetic
  // sample of every grain 6-20 d above the instantaneous bed (margins around 8-18 d). `particle`
  // is a passage id: a grain gets a new id each time it re-enters the band, so one hop is one
  // "track" for the trajectory bootstrap.
  struct Samples {
    std::vector<double> particle, frame, t, x, z, vx, vz, mass;
  };
  struct Snapshot {
    int64_t step = 0;
    double time = 0;
    std::vector<double> x, z, vx, vz, omega;
  };

  // Builds and validates; does not run yet. `options` must already be validated.
  static core::Result<TransportRun> Create(const TransportOptions& options);
  // Loads a checkpoint written by WriteCheckpoint (kData naming the file if corrupted).
  static core::Result<TransportRun> LoadCheckpoint(const std::filesystem::path& path);
  core::Status WriteCheckpoint(const std::filesystem::path& path) const;

  // Advances up to `max_steps` steps (or to the end). `on_progress` (may be null) is called
  // every ~1 % of the run.
  core::Status Advance(long max_steps, const std::function<void(const TransportRun&)>& on_progress);
  bool done() const { return step_ >= total_steps_; }
  long step() const { return step_; }
  long total_steps() const { return total_steps_; }
  const char* phase() const;

  // Continues a finished run at another Shields number (a threshold ladder): the grains, their
  // contact springs and the fluid carry over, every average restarts; spin-up `spinup_time`
  // then averaging `averaging_time` (d/U) at the new Theta. kInvalidArgument when the run has
  // not finished or the values are not positive.
  core::Status ContinueAt(double theta, double spinup_time, double averaging_time);

  // Averages and tests; needs at least a few series samples in the averaging window.
  core::Result<TransportSummary> Summarise() const;

  const TransportOptions& options() const { return o_; }
  // Changes the thread count (0: automatic) of a run, e.g. one resumed on another machine; the
  // results do not depend on it (tested bit for bit).
  void set_threads(int threads) {
    o_.threads = std::max(threads, 0);
    sys_->set_threads(o_.threads);
  }
  const DemSystem& system() const { return *sys_; }
  const FluidColumn& fluid() const { return column_; }
  const Series& series() const { return series_; }
  const std::vector<Snapshot>& snapshots() const { return snapshots_; }
  const Samples& samples() const { return samples_; }
  long sample_every() const { return o_.sample_every; }
  const PlaneStress& planes() const { return planes_; }
  const EnergyBalance& energy() const { return energy_; }
  // The averaging window cut into kErrorBlocks consecutive blocks (the last absorbs the
  // remainder), each block's own accumulation: block means and their spread give the error bars
  // (SE = sd over blocks / sqrt(blocks)). Only the blocks completed so far.
  static constexpr int kErrorBlocks = 10;
  // The Q oscillation check of the summary: autocorrelations up to this lag (d/U), flagged
  // below this value.
  static constexpr double kOscillationLag = 50, kOscillationAcf = -0.5;
  // Grains in flight below which a run's death is fluctuation, not cessation (model.md 5.4).
  static constexpr double kMinFlying = 10;
  // The contact terms of a step go parallel (each thread a height range) from this many
  // contacts per thread.
  static constexpr size_t kContactsPerThread = 128;
  std::vector<EnergyBalance> EnergyBlocks() const;
  // Lowest analysed height: glued top + 1.2 d_max (model.md A9), DEM coordinates.
  double exclusion_top() const { return 0.5 + 1.2 * o_.d_max; }
  double z_glue_top() const { return 0.5; }
  // Time-averaged profiles over the averaging window.
  struct Profiles {
    std::vector<double> z;                        // bin centres, d
    std::vector<double> density, velocity_x;      // rho (rho_p), <v_x> (U)
    std::vector<double> fluid_z, solid_fraction;  // fluid cell centres and phi
    std::vector<double> fluid_node_z, fluid_u;    // fluid nodes and <u>
  };
  Profiles AveragedProfiles() const;

 private:
  TransportRun() = default;
  core::Status StartFlow();
  void UpdateFluid(double alpha = -1);  // < 0: from drag_average_time
  core::Status SolveFluid(bool steady);
  void RecordSeries();
  void AddContactTerms();  // the contacts of the step to the energy balance and planes
  void SampleProfiles();
  void TakeSnapshot();
  double CurrentBedHeight() const;

  TransportOptions o_;
  FlowParameters flow_;
  std::unique_ptr<DemSystem> sys_;
  FluidColumn column_{FluidOptions{}};
  std::vector<double> f_avg_;               // explicit solver: averaged drag per volume
  std::vector<double> beta_avg_, src_avg_;  // implicit drag: f = beta u - src (averaged)
  long step_ = 0, settle_steps_ = 0, spin_steps_ = 0, avg_steps_ = 0, total_steps_ = 0;
  long series_every_ = 1, snapshot_every_ = 1;
  double last_bed_ = 0;
  Series series_;
  std::vector<Snapshot> snapshots_;
  Samples samples_;
  std::vector<double> last_in_band_, passage_;  // per grain: last sample index in band, its id
  double passages_ = 0;
  PlaneStress planes_;
  EnergyBalance energy_;
  std::vector<std::vector<double>> energy_marks_;  // energy_ serialised at each block end
  std::vector<int32_t> touching_;  // scratch: the touching contact slots of the step
  std::vector<double> contact_z_;  // scratch: the lower ends of the touching contacts
  // Profile accumulators (centre binning) and fluid-grid accumulators.
  std::vector<double> acc_mass_, acc_mvx_, acc_phi_, acc_u_;
  long profile_samples_ = 0, fluid_samples_ = 0;
};

}  // namespace splash::sim
