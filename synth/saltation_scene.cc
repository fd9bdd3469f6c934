#include "synth/saltation_scene.h"

#include <gsl/gsl_randist.h>

#include <algorithm>
#include <cmath>

#include "core/check.h"

namespace splash::synth {

SaltationScene::SaltationScene(const SceneOptions& o) : o_(o), model_(o) {
  SPLASH_CHECK(o_.Validate().has_value(), "invalid SceneOptions");
  rng_ = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng_, o_.seed);
  fov_width_ = o_.camera.width_px * o_.camera.pixel_size_m;
  x_lo_ = -0.5 * fov_width_;
  x_hi_ = 1.5 * fov_width_;
  y_half_ = 1.5 * o_.optics.sheet_cutoff * o_.optics.sheet_sigma_m;
  const int n = static_cast<int>(std::lround(o_.launch.grains_in_flight));
  grains_.resize(n);
  for (Grain& g : grains_) Launch(&g, /*fresh=*/true);
  t_ = -o_.spinup_s;
}

SaltationScene::~SaltationScene() { gsl_rng_free(rng_); }

void SaltationScene::Launch(Grain* g, bool fresh) {
  g->id = next_id_++;
  if (o_.sand.d_distribution == "lognormal") {
    const double s = o_.sand.d_sigma_log;
    const double d = o_.sand.d_m * std::exp(s * gsl_ran_gaussian(rng_, 1.0) - 0.5 * s * s);
    g->d_p = std::clamp(d, o_.sand.d_m / 3, 3 * o_.sand.d_m);
  } else {
    const double spread = o_.sand.d_spread;
    g->d_p = o_.sand.d_m * (1 - spread + 2 * spread * gsl_rng_uniform(rng_));
  }
  g->reflectivity = std::max(0.2, 1 + o_.optics.reflectivity_sd * gsl_ran_gaussian(rng_, 1.0));
  if (fresh) {
    g->state.x = x_lo_ + (x_hi_ - x_lo_) * gsl_rng_uniform(rng_);
    g->state.y = y_half_ * (2 * gsl_rng_uniform(rng_) - 1);
  }
  const double speed = gsl_ran_gamma(rng_, 2.0, o_.launch.speed_mean / 2.0);
  double angle = o_.launch.angle_mean_deg + o_.launch.angle_sd_deg * gsl_ran_gaussian(rng_, 1.0);
  angle = std::clamp(angle, 5.0, 85.0) * M_PI / 180;
  g->state.z = g->d_p / 2;
  g->state.vx = speed * std::cos(angle);
  g->state.vz = speed * std::sin(angle);
  g->state.vy = o_.launch.vy_ratio * speed * gsl_ran_gaussian(rng_, 1.0);
  if (fresh) {
    // A fresh grain starts at a random phase of its hop, so the layer is steady at once.
    const double hop = 2 * g->state.vz / o_.g_reduced();
    const double phase = hop * gsl_rng_uniform(rng_);
    const double dt = o_.step();
    for (double s = 0; s < phase; s += dt) g->state = model_.Step(g->state, g->d_p, dt);
    g->gust_u = g->gust_w = 0;
    if (g->state.z < g->d_p / 2) g->state.z = g->d_p / 2;
  }
}

void SaltationScene::AdvanceTo(double t) {
  const double dt_max = o_.step();
  while (t_ < t - 1e-15) {
    const double dt = std::min(dt_max, t - t_);
    const double turb = o_.wind.turbulence * o_.wind.u_star;
    for (Grain& g : grains_) {
      if (turb > 0) {  // Ornstein-Uhlenbeck gusts, exact update over dt
        const double T = std::max(o_.wind.kappa * std::max(g.state.z, 0.0) / o_.wind.u_star, 1e-4);
        const double a = std::exp(-dt / T), b = std::sqrt(1 - a * a);
        g.gust_u = a * g.gust_u + b * turb * gsl_ran_gaussian(rng_, 1.0);
        g.gust_w = a * g.gust_w + b * 0.6 * turb * gsl_ran_gaussian(rng_, 1.0);
      }
      g.state = model_.Step(g.state, g.d_p, dt, g.gust_u, g.gust_w);
      if (g.state.z < g.d_p / 2 && g.state.vz < 0) {
        // Landed: the impact ejects or rebounds a grain here (a new hop, a new track).
        const double x = g.state.x, y = g.state.y;
        Launch(&g, /*fresh=*/false);
        g.state.x = x;
        g.state.y = y;
      } else if (g.state.x > x_hi_ || g.state.x < x_lo_ || std::fabs(g.state.y) > y_half_) {
        // Left the domain: replaced by a grain entering upstream.
        Launch(&g, /*fresh=*/false);
        g.state.x = x_lo_;
        g.state.y = y_half_ * (2 * gsl_rng_uniform(rng_) - 1);
      }
    }
    t_ += dt;
  }
}

}  // namespace splash::synth
