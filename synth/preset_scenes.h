// Scenes for tests. The synth presets of data_samples/ as SceneOptions, for the validation tests
// (the TOML files are read by tools/ only): "fine" (synth_fine.toml), "fast" (synth_fast.toml)
// and "disc" (synth_disc.toml: not the detector's model); and a quiet scene for unit tests.
// Header-only, test helpers.
#pragma once

#include <string>

#include "synth/scene_options.h"

namespace splash::synth::testing {

inline SceneOptions PresetScene(const std::string& name) {
  SceneOptions o;
  o.frames = 400;
  if (name == "fine") {
    o.sand.d_m = 230e-6;
    o.wind.u_star = 0.35;
    o.launch.grains_in_flight = 300;
    o.camera.pixel_size_m = 60e-6;
    o.camera.width_px = 512;
    o.camera.height_px = 256;
    o.camera.bed_row_px = 230;
    o.camera.bed_tilt = 0.005;
    o.camera.exposure_s = 50e-6;
    o.seed = 230;
  } else if (name == "fast") {
    o.sand.d_m = 630e-6;
    o.wind.u_star = 0.7;
    o.launch.grains_in_flight = 150;
    o.launch.speed_mean = 1.2;
    o.launch.angle_mean_deg = 40;
    o.camera.pixel_size_m = 100e-6;
    o.camera.width_px = 512;
    o.camera.height_px = 320;
    o.camera.bed_row_px = 295;
    o.camera.frame_rate_hz = 1000;
    o.camera.exposure_s = 500e-6;
    o.optics.sheet_sigma_m = 1e-3;
    o.seed = 11;
  } else {  // disc
    o.seed = 400;
    o.sand.d_m = 400e-6;
    o.sand.d_distribution = "lognormal";
    o.sand.d_sigma_log = 0.25;
    o.wind.u_star = 0.45;
    o.wind.turbulence = 1.5;
    o.launch.grains_in_flight = 250;
    o.launch.speed_mean = 0.9;
    o.launch.angle_mean_deg = 45;
    o.launch.angle_sd_deg = 15;
    o.launch.vy_ratio = 0.08;
    o.camera.pixel_size_m = 40e-6;
    o.camera.width_px = 512;
    o.camera.height_px = 320;
    o.camera.frame_rate_hz = 2000;
    o.camera.exposure_s = 200e-6;
    o.camera.bed_row_px = 300;
    o.camera.bed_tilt = 0.003;
    o.optics.grain_image = "disc";
    o.optics.psf_sigma_px = 0.8;
    o.optics.reflectivity_sd = 0.35;
    o.optics.sheet_sigma_m = 0.8e-3;
    o.background.bed_texture = 0.4;
    o.noise.snr = 15;
  }
  return o;
}

// A 200 x 200 px scene without noise, background, bed band or reflections (bed at row 190):
// a grain's image alone, for the renderer's and the scene's unit tests.
inline SceneOptions QuietScene() {
  SceneOptions o;
  o.noise.enabled = false;
  o.background.level = 0;
  o.background.bed_brightness = 0;
  o.background.reflections = 0;
  o.camera.width_px = 200;
  o.camera.height_px = 200;
  o.camera.bed_row_px = 190;
  return o;
}

}  // namespace splash::synth::testing
