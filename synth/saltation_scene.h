// A steady saltation layer: a fixed number of grains hopping over the bed in a streamwise
// domain wider than the field of view. Grains are launched from the bed with random speeds
// (Gamma distribution, shape 2) and angles (normal), re-launched as a new hop when they land,
// and replaced (new id) when they drift out of the domain or across the sheet region; so grains
// enter and leave through the frame edges and the laser sheet, and the concentration decays with
// height. Deterministic for a seed. Not thread-safe.
#pragma once

#include <gsl/gsl_rng.h>

#include <memory>
#include <vector>

#include "synth/grain_flight.h"
#include "synth/scene_options.h"

namespace splash::synth {

struct Grain {
  long id = 0;  // one id per hop (a track)
  GrainState state;
  double d_p = 0;  // m
  double reflectivity = 1;
  double gust_u = 0, gust_w = 0;  // turbulent wind fluctuation at the grain, m/s (wind.turbulence)
};

class SaltationScene {
 public:
  explicit SaltationScene(const SceneOptions& o);  // CHECKs o.Validate()
  ~SaltationScene();

  // Advances to absolute time t (s); frame f is at t = f / frame_rate.
  void AdvanceTo(double t);
  double time() const { return t_; }
  const std::vector<Grain>& grains() const { return grains_; }
  const FlightModel& model() const { return model_; }

  // Field of view in m: x in [0, width), and the sheet region |y| <= y_half.
  double fov_width_m() const { return fov_width_; }

 private:
  void Launch(Grain* g, bool fresh);
  SceneOptions o_;
  FlightModel model_;
  gsl_rng* rng_;
  std::vector<Grain> grains_;
  double t_ = 0;
  long next_id_ = 0;
  double fov_width_, x_lo_, x_hi_, y_half_;
};

}  // namespace splash::synth
