// The 2D DEM particle system (docs/model.md 1-2, 4): spheres (or, for the DEM2D benchmark, disks)
// moving in the x-z plane with one rotational degree of freedom, periodic in x with period L_x,
// open top, optional fixed (glued) particles. Velocity Verlet (kick-drift-kick): forces at step
// n+1 use the new positions and the half-step velocities. Code units of model.md 1.4.
//
// Neighbour search: a Verlet pair list with a skin, built in O(N) from columns one reach (the
// largest diameter + skin) wide, each sorted by height, and rebuilt when a particle has moved
// more than its half-skin (skin/2). With skin_horizon > 0, a particle moving at speed v at a
// rebuild gets the half-skin h = skin/2 + v skin_horizon (at most skin_max) when that at least
// doubles it: pair (i, j) is listed within 0.5 (d_i + d_j) + h_i + h_j and the list is rebuilt
// when some particle has moved more than its own h, so no contact is missed (it needs
// |dx_i| + |dx_j| > h_i + h_j). A few fast grains in a dilute layer then stop forcing a rebuild
// every few steps. Pairs are kept sorted by (i, j), so the forces do not depend on when the list
// was rebuilt or on the skins. Forces: every listed pair's contact force goes into its pair slot
// (sim/contact_batch.h: AVX2 four pairs at a time where the processor has it, bit-identical to
// the law pair by pair), split over the threads by pair range; then on one thread each pair's
// force is added to its two particles in pair order, on several every particle sums its pairs in
// pair order, so results are bit-identical for any thread count and instruction set. Integration is
// parallel per particle. Body forces: gravity + buoyancy -m g~ z^, drag in a prescribed fluid
// profile u(z) (sim/drag.h) and/or a body-force callback.
//
// Observing: with recording on, every active contact of the last step (pair, branch vector, force)
// is readable in place through contact_slots(), so the fluctuation-energy diagnostics accumulate
// contact terms without copying the loop; the per-particle drag of the last step is visible
// through drag_force().
// Physics guards: a NaN, an overlap beyond `max_overlap` or a grain above `escape_height` stops
// the run with the step, particle ids and positions (kRuntime). Not thread-safe per object.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/error.h"
#include "sim/contact.h"
#include "sim/drag.h"
#include "sim/particle.h"

namespace splash::sim {

// Mass and inertia of the bodies: spheres of density 1 (the model) or disks of areal density 1
// with I = m r^2/2 (the DEM2D-BED-4k benchmark only).
enum class BodyShape { kSphere, kDisk };

struct DemOptions {
  double length_x = 20;    // periodic length L_x, d
  double dt = 0;           // time step; 0: t_c,min / 20
  double g_reduced = 0.5;  // g~ (code units: 1/s)
  ContactOptions contact;  // k_n etc. (ContactOptions::Cited(g))
  BodyShape shape = BodyShape::kSphere;
  bool drag = false;
  double rho_f = 0.5, nu = 0.1;  // for drag (code units: 1/s, 1/Re)
  DragOptions drag_law;
  double skin = 0.2;           // Verlet-list skin, d
  double skin_horizon = 0;     // time (1/U d): fast particles' half-skin grows by v x this; 0: off
  double skin_max = 2;         // d: the largest half-skin of a fast particle
  double max_overlap = 0.5;    // d: physics guard
  double escape_height = 1e6;  // d: a grain above this stops the run
  // OpenMP threads; 0: one per DemSystem::kParticlesPerThread particles, at most OpenMP's default.
  int threads = 0;
  core::Status Validate(double min_diameter) const;
};

// Everything that determines the future of a system: with the same options, a system restored
// from a State continues bit for bit as the original would have.
struct DemState {
  std::vector<Particle> particles;
  std::vector<Vec2> force, drag;
  std::vector<double> torque;
  struct Spring {
    int32_t i, j;
    Vec2 spring;
  };
  std::vector<Spring> springs;  // Cundall-Strack history of the touching pairs
  double dt = 0, time = 0;
  int64_t step = 0;
};

class DemSystem {
 public:
  static constexpr long kParticlesPerThread = 2500;  // automatic thread count (threads = 0)
  // Body force on mobile particle i, written to *f (added to gravity and drag, reported in
  // drag_force()).
  using BodyForce = std::function<void(size_t i, const Particle& p, Vec2* f)>;

  // Validates options against the particles (kInvalidArgument naming the field).
  static core::Result<DemSystem> Create(std::vector<Particle> particles, const DemOptions& o);
  // Restores a saved state (same validation; the forces of the state are used as they are).
  static core::Result<DemSystem> Restore(DemState state, const DemOptions& o);
  DemState SaveState() const;

  // One time step. `fluid_u(z)` gives the fluid velocity for drag (ignored without drag).
  core::Status Step(const std::function<double(double)>& fluid_u = nullptr);
  core::Status Run(long steps, const std::function<double(double)>& fluid_u = nullptr);

  // Recording: every force evaluation keeps its pair slots, read in place (no per-contact call
  // or copy): slot k is the pair (i[k] < j[k], j may be fixed) with branch vector (rx[k], rz[k])
  // = x_i - x_j (minimum image) and force (fx[k], fz[k]) on i, which touched when overlap[k] > 0
  // (a separate pair's force is zero). Slots are in pair order.
  struct ContactSlots {
    std::span<const int32_t> i, j;
    std::span<const double> rx, rz;
    std::span<const double> fx, fz;
    std::span<const double> overlap;
    Vec2 r(size_t k) const { return {rx[k], rz[k]}; }
    Vec2 force(size_t k) const { return {fx[k], fz[k]}; }
  };
  void set_record_contacts(bool on) { record_contacts_ = on; }
  ContactSlots contact_slots() const {
    return {pi_, pj_, pair_rx_, pair_rz_, pair_fx_, pair_fz_, pair_overlap_};
  }
  void set_body_force(BodyForce f) { body_force_ = std::move(f); }
  const std::vector<Particle>& particles() const { return p_; }
  // Changing positions by more than skin/2 requires invalidate_neighbours(); diameters (and so
  // masses and drag constants) are fixed at creation.
  std::vector<Particle>& mutable_particles() { return p_; }
  void invalidate_neighbours() { list_valid_ = false; }
  double dt() const { return dt_; }
  double time() const { return time_; }
  long step() const { return step_; }
  const DemOptions& options() const { return o_; }
  double mass(size_t i) const { return m_[i]; }
  // Kinetic energy (translation + rotation) of the mobile particles.
  double KineticEnergy() const;
  // Drag (plus body-force callback) force on particle i from the last step.
  Vec2 drag_force(size_t i) const { return drag_[i]; }
  long neighbour_rebuilds() const { return rebuilds_; }
  size_t num_pairs() const { return pi_.size(); }
  // The OpenMP threads the system uses (DemOptions::threads resolved). The thread count may be
  // changed at any time: the results do not depend on it.
  int threads() const;
  void set_threads(int threads) { o_.threads = std::max(threads, 0); }

 private:
  DemSystem(std::vector<Particle> p, const DemOptions& o);
  core::Status ComputeForces(const std::function<double(double)>& fluid_u);
  // The neighbour-list rebuild in its stages (dem_system.cc).
  void BuildNeighbourList();
  struct Columns {
    double reach = 0;  // the largest reach: dmax + skin
    long count = 0;    // columns across L_x
    double width = 0;  // L_x / count >= reach
  };
  Columns SortIntoColumns();
  double GrowHalfSkins();
  void ConsiderPair(int32_t i, int32_t j);
  void SweepColumns(const Columns& g);
  void SearchWide(const Columns& g, double h_wide);
  void AdoptSortedPairs();
  void IndexPairs();
  DemOptions o_;
  std::vector<Particle> p_;
  std::vector<double> m_, inertia_, inv_m_, inv_i_;
  std::vector<DragCoefficients> drag_coef_;  // per particle (diameters are fixed)
  std::vector<Vec2> f_, drag_;
  std::vector<double> torque_;
  // Verlet list: pairs (i < j) sorted, with their tangential springs and per-pair results.
  std::vector<int32_t> pi_, pj_;
  std::vector<Vec2> spring_;
  // Per-pair results of the last force evaluation (sim/contact_batch.h): force on i, torques on
  // i and j, overlap; the branch vector only while recording.
  std::vector<double> pair_fx_, pair_fz_, pair_ti_, pair_tj_, pair_overlap_, pair_rx_, pair_rz_;
  std::vector<double> pair_nu_;                     // per-pair normal damping (damping_alpha > 0)
  std::vector<int32_t> csr_start_, csr_pair_;       // per particle: 2k (+1 if second member)
  std::vector<double> x_ref_, z_ref_;               // positions at the last rebuild
  std::vector<double> half_skin_, inv_half_skin2_;  // per particle, from the last rebuild
  std::vector<int32_t> wide_;                       // particles with a grown half-skin
  // Rebuild scratch: columns (counting sort), candidate pairs, pair counts per first member.
  std::vector<int32_t> col_start_, col_of_, col_order_, pair_start_;
  std::vector<std::pair<int32_t, int32_t>> pair_buf_;
  bool list_valid_ = false;
  long rebuilds_ = 0;
  double dmax_ = 1, dmin_ = 1;
  bool record_contacts_ = false;
  BodyForce body_force_;
  double dt_ = 0, time_ = 0;
  long step_ = 0;
};

}  // namespace splash::sim
