// Flight of one grain through the wind above the bed, for synthetic recordings.
//
// Forces: gravity + buoyancy (-m g~ z^) and drag (core/drag_law.h, docs/model.md 4.2) in the
// log-law wind u(z) = (u*/kappa) ln(z/z0) for z > z0 (0 below), x downstream, z up from the bed
// surface, y across the tunnel (the laser-sheet direction). SI units. Integrated with classical
// RK4 (exact to round-off for ballistic flight). Pure functions, thread-safe.
#pragma once

#include "synth/scene_options.h"

namespace splash::synth {

struct GrainState {
  double x = 0, y = 0, z = 0;     // m (centre; z above the bed surface)
  double vx = 0, vy = 0, vz = 0;  // m/s
};

struct Acceleration {
  double x = 0, y = 0, z = 0;  // m/s^2
};

class FlightModel {
 public:
  explicit FlightModel(const SceneOptions& o);
  double WindSpeed(double z) const;
  // `gust_u`, `gust_w`: turbulent fluctuation of the wind at the grain (m/s, streamwise and
  // vertical), added to the log law; held constant over the step.
  Acceleration Accelerate(const GrainState& s, double d_p, double gust_u = 0,
                          double gust_w = 0) const;
  GrainState Step(const GrainState& s, double d_p, double dt, double gust_u = 0,
                  double gust_w = 0) const;  // one RK4 step

 private:
  double g_reduced_, rho_p_, rho_f_, nu_, u_star_, kappa_, z0_;
  bool drag_;
};

}  // namespace splash::synth
