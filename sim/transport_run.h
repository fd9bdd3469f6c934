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
//
// The run's parts: the integrator (DemSystem); the updaters, fluid coupling (the averaged drag
// fed to the fluid column, sim/fluid_coupling.h) and seeding (the upward kick at flow start, no
// state past it); and the analyzers, the series, the snapshots, the profiles and particle
// samples, PlaneStress and EnergyBalance. Each part with state saves and restores it through one
// pair of functions (sim/transport_checkpoint.cc), so a checkpoint is a loop over the parts: the
// options as TOML (TransportOptions::CheckpointToml), then every part in a fixed order.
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
#include "sim/transport_options.h"
#include "sim/transport_summary.h"
#include "sim/units.h"

namespace splash::sim {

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
  // Loads a checkpoint written by WriteCheckpoint (kData naming the file and the part or option
  // key when corrupted or missing).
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
  friend struct TransportRunParts;  // the checkpointed parts (sim/transport_checkpoint.cc)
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
