// Options of a synthetic wind-tunnel PTV recording (`splash synth`): sand, wind, launch
// distributions, camera, optics, background and noise. SI units throughout (m, s, kg);
// pixel quantities carry a _px suffix. Image convention: origin at the centre of the top-left
// pixel, columns x_px to the right (downstream), rows y_px down; the bed surface is the row
// bed_row_px + bed_tilt * x_px; heights z are measured up from it. Each struct's Validate()
// returns kInvalidArgument naming the field by its config key ("camera.frame_rate_hz must be > 0,
// got 0"); SceneOptions::Validate checks the sections in the order of its members, then its own.
#pragma once

#include <cstdint>
#include <string>

#include "core/error.h"

namespace splash::synth {

struct SandOptions {
  double d_m = 230e-6;    // mean grain diameter
  double d_spread = 0.2;  // "uniform": diameters uniform in d (1 +- spread)
  // "uniform" (d_spread) or "lognormal": ln d_p normal with sd d_sigma_log and mean d_m (the
  // median is d_m exp(-d_sigma_log^2 / 2)), clamped to [d_m / 3, 3 d_m].
  std::string d_distribution = "uniform";
  double d_sigma_log = 0.25;
  double rho_p = 2650;  // kg/m^3
  double rho_f = 1.2;   // kg/m^3
  double nu = 1.5e-5;   // m^2/s
  double g = 9.81;      // m/s^2
  bool drag = true;     // false: ballistic flight (tests)

  core::Status Validate() const;
};

struct WindOptions {
  double u_star = 0.3;  // friction velocity, m/s
  double kappa = 0.4;
  double z0_m = 0;  // roughness length; 0: d/30
  // Turbulence seen by each grain: Ornstein-Uhlenbeck fluctuations added to the log-law wind,
  // streamwise sd turbulence * u*, vertical sd 0.6 turbulence * u*, correlation time
  // max(kappa z / u*, 0.1 ms) at the grain's height (0: the steady log law, no random draws).
  double turbulence = 0;

  core::Status Validate() const;
};

struct LaunchOptions {
  double grains_in_flight = 60;  // mean number of grains in the simulated domain
  double speed_mean = 0.6;       // m/s, launch speeds exponential-like (Gamma shape 2)
  double angle_mean_deg = 50;    // launch angle from the bed, normal distribution
  double angle_sd_deg = 15;
  // sd of the launch velocity across the sheet per launch speed: drift through the laser sheet
  // (grains brighten and fade along their flight).
  double vy_ratio = 0.02;

  core::Status Validate() const;
};

struct CameraOptions {
  double pixel_size_m = 20e-6;
  int width_px = 512;
  int height_px = 512;
  double frame_rate_hz = 2000;
  double exposure_s = 100e-6;
  double bed_row_px = 460;      // bed surface row at x_px = 0
  double bed_tilt = 0;          // rows per column
  int bit_depth = 8;            // 8 or 16
  std::string format = "png";   // png | tiff
  bool multipage_tiff = false;  // also write frames.tif
  bool video = false;           // also write frames.avi (MJPG, 8 bit)

  core::Status Validate() const;
};

struct OpticsOptions {
  double psf_sigma_px = 0.7;  // optical blur
  double spot_scale = 0.25;   // image sigma from the grain: spot_scale * d_p / pixel size
  // "gaussian": the Gaussian spot above (the detector's own model); "disc": a uniform disc of
  // diameter disc_scale * d_p / pixel size (surface brightness = the grain's brightness) blurred
  // by the Gaussian psf_sigma_px and integrated over each pixel, as real grains of several pixels
  // image (synth/renderer.h).
  std::string grain_image = "gaussian";
  double disc_scale = 1.0;
  double peak_intensity =
      0.6;  // peak of a centred, in-sheet grain of reflectivity 1 (0..1 of full scale)
  double sheet_sigma_m = 0.5e-3;  // laser sheet Gaussian profile, standard deviation across it
  double sheet_cutoff = 3.0;      // grains beyond cutoff * sigma are invisible
  double reflectivity_sd = 0.2;   // per-grain reflectivity ~ 1 +- sd (clamped >= 0.2)

  core::Status Validate() const;
};

struct BackgroundOptions {
  double level = 0.04;                  // mean background (0..1 of full scale)
  double illumination_variation = 0.5;  // relative variation across the image
  double bed_brightness = 0.5;          // mean level of the bed band below the bed surface
  double bed_texture = 0.25;            // relative texture of the bed band
  int reflections = 3;                  // static bright spots

  core::Status Validate() const;
};

struct NoiseOptions {
  bool enabled = true;
  double snr = 20;                      // peak grain signal / read-noise standard deviation
  double photons_at_full_scale = 4000;  // shot noise: Poisson with this many photons at 1.0

  core::Status Validate() const;
};

struct SceneOptions {
  SandOptions sand;
  WindOptions wind;
  LaunchOptions launch;
  CameraOptions camera;
  OpticsOptions optics;
  BackgroundOptions background;
  NoiseOptions noise;
  int frames = 50;
  double spinup_s = 0.2;  // simulated time before frame 0 (a steady layer)
  double dt_s = 0;        // integration step; 0: min(frame interval / 10, 0.1 ms)
  uint64_t seed = 1;

  // kInvalidArgument naming the field (e.g. "camera.frame_rate_hz must be > 0").
  core::Status Validate() const;
  double z0() const { return wind.z0_m > 0 ? wind.z0_m : sand.d_m / 30; }
  double g_reduced() const { return sand.g * (1 - sand.rho_f / sand.rho_p); }
  double step() const;
};

}  // namespace splash::synth
