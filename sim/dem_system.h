// The 2D DEM particle system (docs/model.md 1-2, 4): spheres moving in the x-z plane with one
// rotational degree of freedom, periodic in x with period L_x, open top, optional fixed (glued)
// particles. Velocity Verlet (kick-drift-kick): forces at step n+1 use the new positions and the
// half-step velocities. Contacts from a cell-list neighbour search (cells >= the largest
// diameter), forces from sim/contact.h; gravity + buoyancy -g~ z^ and, optionally, drag in a
// prescribed fluid profile u(z) (sim/drag.h). Code units of model.md 1.4.
//
// Observers: a callback sees every active contact of every step (pair, branch vector, force), so
// the fluctuation-energy diagnostics can accumulate contact terms without copying the loop.
// Physics guards: a NaN or an overlap beyond `max_overlap` stops the run with the step, particle
// ids and positions (kRuntime). Not thread-safe.
#pragma once

#include <functional>
#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "sim/contact.h"
#include "sim/drag.h"

namespace splash::sim {

struct Particle {
  double x = 0, z = 0;    // centre, d (x in [0, L_x))
  double vx = 0, vz = 0;  // U
  double omega = 0;       // clockwise positive, U/d
  double d = 1;           // diameter, d
  bool fixed = false;     // glued: never moves, never integrated
};

struct DemOptions {
  double length_x = 20;    // periodic length L_x, d
  double dt = 0;           // time step; 0: t_c,min / 20
  double g_reduced = 0.5;  // g~ (code units: 1/s)
  ContactOptions contact;  // k_n etc. (ContactOptions::Cited(g))
  bool drag = false;
  double rho_f = 0.5, nu = 0.1;  // for drag (code units: 1/s, 1/Re)
  DragOptions drag_law;
  double max_overlap = 0.5;  // d: physics guard
  core::Status Validate(double min_diameter) const;
};

struct ContactEvent {
  int m, n;            // particle indices (n may be fixed)
  Vec2 r;              // x_m - x_n (minimum image)
  ContactForce force;  // on m
};

class DemSystem {
 public:
  // Validates options against the particles (kInvalidArgument naming the field).
  static core::Result<DemSystem> Create(std::vector<Particle> particles, const DemOptions& o);

  // One time step. `fluid_u(z)` gives the fluid velocity for drag (ignored without drag).
  core::Status Step(const std::function<double(double)>& fluid_u = nullptr);
  core::Status Run(long steps, const std::function<double(double)>& fluid_u = nullptr);

  void set_contact_observer(std::function<void(const ContactEvent&)> f) {
    observer_ = std::move(f);
  }
  const std::vector<Particle>& particles() const { return p_; }
  std::vector<Particle>& mutable_particles() { return p_; }
  double dt() const { return dt_; }
  double time() const { return time_; }
  long step() const { return step_; }
  // Kinetic energy (translation + rotation) of the mobile particles.
  double KineticEnergy() const;
  // Drag force on particle i from the last step (zero without drag).
  Vec2 drag_force(size_t i) const { return drag_[i]; }

 private:
  DemSystem(std::vector<Particle> p, const DemOptions& o);
  core::Status ComputeForces(const std::function<double(double)>& fluid_u);
  DemOptions o_;
  std::vector<Particle> p_;
  std::vector<double> m_, inertia_;
  std::vector<Vec2> f_, drag_;
  std::vector<double> torque_;
  std::unordered_map<long long, ContactHistory> history_;
  std::function<void(const ContactEvent&)> observer_;
  double dt_ = 0, time_ = 0;
  long step_ = 0;
};

}  // namespace splash::sim
