#include "compare/synthetic_samples.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <cmath>
#include <memory>

namespace splash::compare {
namespace {

core::Calibration SyntheticCalibration() {
  core::Calibration c;
  c.d = 230e-6;
  c.rho_p = 2650;
  c.rho_f = 1.2;
  c.g = 9.81;
  c.frame_rate = 2000;
  return c;
}

}  // namespace

core::Status SyntheticSamplesOptions::Validate() const {
  using core::ErrorCode;
  if (tracks < 2) return core::Fail(ErrorCode::kInvalidArgument, "tracks must be >= 2");
  if (min_track < 1 || max_track < min_track) {
    return core::Fail(ErrorCode::kInvalidArgument, "need 1 <= min_track <= max_track");
  }
  if (frames < max_track + 2) {
    return core::Fail(ErrorCode::kInvalidArgument, "frames must be >= max_track + 2");
  }
  if (!(std::fabs(phi) < 1 && std::fabs(phi_gust) < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "|phi| and |phi_gust| must be < 1");
  }
  if (!(track_shape > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "track_shape must be > 0, got {}", track_shape);
  }
  if (sigma_track < 0 || sigma_ar < 0 || sigma_frame < 0 || sigma_gust < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "standard deviations must be >= 0");
  }
  return core::Ok();
}

double SyntheticTrueGamma(const SyntheticSamplesOptions& o) {
  const double var = o.sigma_track * o.sigma_track + o.sigma_ar * o.sigma_ar +
                     o.sigma_frame * o.sigma_frame + o.sigma_gust * o.sigma_gust;
  const double m2 = o.mu * o.mu + var;
  const double m3 = o.mu * o.mu * o.mu + 3 * o.mu * var +
                    2 * std::pow(o.sigma_track, 3) / std::sqrt(o.track_shape);
  return -SyntheticCalibration().g_reduced() / 2 * m3 / m2;
}

core::Result<core::SamplesFile> GenerateSyntheticSamples(const SyntheticSamplesOptions& o) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  std::unique_ptr<gsl_rng, void (*)(gsl_rng*)> rng(gsl_rng_alloc(gsl_rng_mt19937), gsl_rng_free);
  gsl_rng_set(rng.get(), o.seed);
  gsl_rng* r = rng.get();
  core::SamplesFile out;
  out.calibration = SyntheticCalibration();
  const double d = out.calibration.d;
  const double fps = out.calibration.frame_rate;
  // Frame-level forcing series.
  std::vector<double> frame_term(o.frames);
  double gust = o.sigma_gust * gsl_ran_ugaussian(r);
  const double gust_innov = o.sigma_gust * std::sqrt(1 - o.phi_gust * o.phi_gust);
  for (int t = 0; t < o.frames; ++t) {
    if (t > 0) gust = o.phi_gust * gust + gust_innov * gsl_ran_ugaussian(r);
    frame_term[t] = o.sigma_frame * gsl_ran_ugaussian(r) + gust;
  }
  core::Table& tab = out.table;
  auto& particle = tab.AddColumn("particle", "1", true).values;
  auto& frame = tab.AddColumn("frame", "frame", true).values;
  auto& time = tab.AddColumn("t", "s").values;
  auto& x = tab.AddColumn("x", "m").values;
  auto& z = tab.AddColumn("z", "m").values;
  auto& vx = tab.AddColumn("vx", "m/s").values;
  auto& vz = tab.AddColumn("vz", "m/s").values;
  auto& sigma_vz = tab.AddColumn("sigma_vz", "m/s").values;
  auto& mass = tab.AddColumn("mass", "kg").values;
  const double ar_innov = o.sigma_ar * std::sqrt(1 - o.phi * o.phi);
  auto push = [&](int id, int f, double zz, double vvx, double vvz, double m) {
    particle.push_back(id);
    frame.push_back(f);
    time.push_back(f / fps);
    x.push_back(vvx * f / fps);
    z.push_back(zz);
    vx.push_back(vvx);
    vz.push_back(vvz);
    sigma_vz.push_back(0.02);
    mass.push_back(m);
  };
  for (int c = 0; c < o.tracks; ++c) {
    const int len =
        o.min_track + static_cast<int>(gsl_rng_uniform_int(
                          r, static_cast<unsigned long>(o.max_track - o.min_track + 1)));
    // Leave one frame on each side for the out-of-window samples.
    const int start = 1 + static_cast<int>(gsl_rng_uniform_int(
                              r, static_cast<unsigned long>(o.frames - len - 1)));
    const double k = o.track_shape;
    const double a = o.sigma_track * (gsl_ran_gamma(r, k, 1.0) - k) / std::sqrt(k);
    const double dp = d * (0.8 + 0.4 * gsl_rng_uniform(r));
    const double m = out.calibration.rho_p * M_PI * dp * dp * dp / 6;
    const double vvx = 2.0 + 0.3 * gsl_ran_ugaussian(r);
    double e = o.sigma_ar * gsl_ran_ugaussian(r);
    push(c, start - 1, d * (4 + 3 * gsl_rng_uniform(r)), vvx, 50.0, m);  // below the window
    for (int k = 0; k < len; ++k) {
      if (k > 0) e = o.phi * e + ar_innov * gsl_ran_ugaussian(r);
      const int f = start + k;
      push(c, f, d * (8.2 + 9.6 * gsl_rng_uniform(r)), vvx, o.mu + a + e + frame_term[f], m);
    }
    push(c, start + len, d * (18.5 + 5 * gsl_rng_uniform(r)), vvx, -50.0, m);  // above it
  }
  return out;
}

}  // namespace splash::compare
