// Test helpers shared by detector_test.cc and tracking_validation.cc: a scene of isolated static
// spots at random sub-pixel positions and the position error of DetectGrains on it.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "synth/renderer.h"
#include "tracking/detector.h"

namespace splash::tracking::testing {

inline synth::SceneOptions SpotScene(double snr, bool noise) {
  synth::SceneOptions o;
  o.camera.width_px = 400;
  o.camera.height_px = 400;
  o.camera.bed_row_px = 399;
  o.camera.pixel_size_m = 60e-6;
  o.camera.exposure_s = 0;
  o.background.reflections = 0;
  o.background.bed_brightness = 0;
  o.noise.enabled = noise;
  o.noise.snr = snr;
  o.optics.reflectivity_sd = 0;
  return o;
}

struct SpotResult {
  double rms = 0;  // of the 2D distance (sqrt(2) x the per-coordinate error)
  double locking = 0;
  int found = 0, placed = 0;
};

// A grid of isolated static spots at random sub-pixel positions; sigma ~1.2-1.5 px.
inline SpotResult RunSpots(double snr, uint64_t seed, int frames) {
  synth::SceneOptions o = SpotScene(snr, true);
  o.seed = seed;
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  double se = 0;
  int in_mid = 0, n_frac = 0;
  SpotResult res;
  for (int f = 0; f < frames; ++f) {
    std::vector<synth::Grain> grains;
    std::vector<std::pair<double, double>> truth;
    for (int gy = 0; gy < 18; ++gy) {
      for (int gx = 0; gx < 18; ++gx) {
        synth::Grain g;
        g.d_p = 230e-6 * (1.0 + 0.4 * u(rng));
        const double x = 20 + 20 * gx + u(rng), y = 20 + 20 * gy + u(rng);
        g.state.x = x * o.camera.pixel_size_m;
        g.state.z = (o.camera.bed_row_px - y) * o.camera.pixel_size_m;
        grains.push_back(g);
        truth.emplace_back(x, y);
      }
    }
    res.placed += static_cast<int>(grains.size());
    cv::Mat frame;
    r.Finish(r.RenderSignal(grains, m), f).convertTo(frame, CV_32F, 1.0 / 255);
    DetectorOptions d;
    d.spot_sigma_px = 1.3;
    d.threshold_sigma = 8;
    auto dets = DetectGrains(frame, r.background(), f, d);
    for (const auto& [tx, ty] : truth) {
      const Detection* best = nullptr;
      double b2 = 1.0;
      for (const Detection& det : dets) {
        const double d2 = (det.x - tx) * (det.x - tx) + (det.y - ty) * (det.y - ty);
        if (d2 < b2) {
          b2 = d2;
          best = &det;
        }
      }
      if (!best) continue;
      ++res.found;
      se += b2;
      for (double c : {best->x, best->y}) {
        const double frac = c - std::floor(c);
        in_mid += frac >= 0.25 && frac < 0.75;
        ++n_frac;
      }
    }
  }
  res.rms = std::sqrt(se / std::max(res.found, 1));
  res.locking = static_cast<double>(in_mid) / std::max(n_frac, 1);
  return res;
}

}  // namespace splash::tracking::testing
