// The options of a steady sediment-transport run (sim/transport_run.h), their checks and the
// automatic values of docs/model.md 5.2, in the DEM's code units (model.md 1.4: lengths d,
// velocities U = sqrt((s-1)gd), times d/U). Each field has a TOML key ([flow], [domain],
// [contact], [drag], [time], [fluid], [output]); Fields() lists them for the command line and
// the checkpoints. Plain values, thread-compatible.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/option_fields.h"
#include "sim/contact.h"
#include "sim/drag.h"

namespace splash::sim {

// The reference cessation thresholds of the paper at Re = 10 (model.md 5.4): 0.12 at s = 2,
// 0.004 at s = 2000; 0 for any other (s, Re).
double ReferenceThetaT(double s, double Re);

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
  // so with 10 every contact is still seen 2-3 times and the closures stay within their errors
  // (bench/results/2026-12-17-contact-sampling.md): an option for long saltation runs.
  int contact_every = 1;
  double profile_dz = 0.25;   // profile bins, d
  int balance_refine = 0;     // energy-balance sub-bins per profile bin (6.9); 4 / 1
  double profile_height = 0;  // top of the profiles above the glued row; 150 / 40
  double plane_dz = 0.5;      // spacing of the method-of-planes planes, d
  // Verlet-list skin of the DEM's neighbour search, d (DemOptions::skin); 0: 0.5 in saltation,
  // 0.2 in bedload. The results do not depend on it (pairs out of contact add nothing; see
  // sim/dem_system.h), only the speed, so checkpoints do not store it: a resumed run uses the
  // automatic value. Saltation's fast grains make the list be rebuilt every few steps, hence the
  // larger skin there (bench/results/2026-12-17-dem-kernel-restrict.md).
  double neighbour_skin = 0;
  // Growth of a fast grain's half-skin per unit speed, d/U (DemOptions::skin_horizon: a grain
  // moving at v gets the half-skin skin/2 + v x this, at most 2 d); negative: automatic, 2 in
  // saltation and off in bedload; 0: off. Speed only, like the skin, and not stored in
  // checkpoints (bench/results/2026-12-17-neighbour-horizon.md).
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

  // Every field bound to its TOML key (the keys of `splash dem run`, docs/formats/dem.md), with a
  // one-line description: the one list that the command's option binder and the checkpoints use.
  // `in_checkpoint` is false for the speed-only keys (neighbour_skin, neighbour_horizon).
  struct Field {
    const char* key;
    core::OptionTarget target;
    const char* help;
    bool in_checkpoint = true;
  };
  std::vector<Field> Fields();
  // The checkpointed fields as TOML (core::OptionFields), and back: every one of them must be
  // there with its type (kConfig naming the source, line and key); the others keep their
  // defaults. ToToml then FromToml restores every checkpointed field bit for bit.
  std::string CheckpointToml() const;
  static core::Result<TransportOptions> FromCheckpointToml(const std::string& text,
                                                           const std::string& source_name);
};

}  // namespace splash::sim
