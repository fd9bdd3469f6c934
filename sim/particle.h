// One grain of the 2D DEM (docs/model.md 1): a sphere (or, for the DEM2D benchmark, a disk) in
// the x-z plane with one rotational degree of freedom. Code units of model.md 1.4. A plain value
// type: the DEM system (sim/dem_system.h) and its contact kernels (sim/contact_batch.h) share it.
#pragma once

namespace splash::sim {

struct Particle {
  double x = 0, z = 0;    // centre, d (x in [0, L_x))
  double vx = 0, vz = 0;  // U
  double omega = 0;       // clockwise positive, U/d
  double d = 1;           // diameter, d
  bool fixed = false;     // glued: never moves, never integrated
  // Explicit, zeroed padding: checkpoints hold particles as raw bytes, which are then the same
  // for the same state (implicit padding carried whatever the heap held).
  char padding[7] = {};
};
static_assert(sizeof(Particle) == 56, "Particle is written raw to checkpoints");

}  // namespace splash::sim
