// `splash synth --from-dem`: renders the grains of a DEM saltation run (its samples.h5, written by
// sim::WriteDemSamples) as the camera of `splash synth` would see them, so that `splash track` +
// `splash gamma` on the frames can be checked against the DEM's own gamma(13d +- 5d) (the
// closed loop). Writes the same layout as RunSynth (synth/synth.h, docs/formats/synth.md):
// frames/frame_NNNNNN.png|tif, calibration.toml, truth.h5, truth.csv and samples_truth.h5 (SI).
//
// Scaling. The DEM file is dimensionless (calibration unit_system "dimensionless", d = 1,
// rho_p = 1, rho_f = 1/s, g = 1/(s-1), frame_rate in U/d). With the grain diameter d_m [m], g
// [m/s^2] and rho_p [kg/m^3] of DemRenderOptions, rho_f = rho_p / s, U = sqrt((s-1) g d_m) [m/s]
// and the time unit is d_m / U [s]: lengths scale by d_m, velocities by U, times by d_m / U, gamma
// by U^3 / d_m. Camera frame j shows DEM frame frame_min + j * frame_stride (frames without grains
// in the band give empty frames) at t = j / camera frame rate, the camera frame rate being the DEM
// frame rate / frame_stride, in Hz.
//
// Field of view. x in the DEM is periodic over the box length L_x (box_length_d; 0: max(x) of the
// samples, a slight underestimate). Along each passage (DEM particle id) x is unwrapped (a jump of
// more than L_x / 2 between consecutive camera frames adds or removes L_x), and the image shows
// x_m = ((x_unwrapped d_m) modulo W) - pixel_size_m / 2, W = width_px * pixel_size_m, so the
// image columns [-0.5, width_px - 0.5) px hold exactly one period W. A grain
// therefore leaves through the right edge and comes back at the left edge, like a new grain
// entering from upstream; each such crossing starts a new truth particle id (ids numbered from 0
// in order of first appearance). Every DEM grain is in the image once per frame (when its height
// fits in the image), so the rendered truth holds the DEM's samples, scaled. Heights:
// z_m = z_dem d_m above the bed line. Across the sheet every passage gets a deterministic
// y uniform in +-min(1, sheet_cutoff) sheet_sigma_m and a reflectivity 1 +- reflectivity_sd
// (clamped >= 0.2), both from (seed, passage id), so brightness varies and all grains are in the
// sheet. All grains get the diameter d_m. Motion blur uses the FlightModel of the scene options
// (exposures are short). samples_truth.h5 carries the DEM's mass column scaled by rho_p d_m^3.
//
// Deterministic: the same file, options and seed give bit-identical outputs. Not thread-safe.
#pragma once

#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/provenance.h"
#include "core/samples.h"
#include "synth/scene_options.h"

namespace splash::synth {

struct DemRenderOptions {
  double d_m = 230e-6;      // grain diameter d, m
  double g = 9.81;          // gravity, m/s^2
  double rho_p = 2650;      // grain density, kg/m^3 (rho_f = rho_p / s, s from the DEM file)
  int frame_stride = 1;     // every k-th DEM sample frame becomes a camera frame
  int max_frames = 0;       // at most this many camera frames (0: all)
  double box_length_d = 0;  // periodic box length L_x, d (0: max(x) of the samples)
  // Camera, optics, background, noise and seed. Ignored (overwritten): frames, sand.d_m,
  // sand.rho_p, sand.rho_f, sand.g, camera.frame_rate_hz (from the DEM and the fields above).
  SceneOptions scene;

  // kInvalidArgument naming the field (d_m, g, rho_p, frame_stride, max_frames, box_length_d).
  core::Status Validate() const;
};

struct DemSynthSummary {
  int frames = 0;             // camera frames written
  size_t truth_rows = 0;      // grain images in the frames
  size_t visible_rows = 0;    // of those, in the sheet (all, by construction)
  size_t gamma_samples = 0;   // visible rows with 8 < z/d < 18
  double truth_gamma = 0;     // gamma(13d +- 5d) of the rendered truth, m^2/s^3
  double dem_gamma = 0;       // the DEM's number-weighted gamma(13d +- 5d), all its rows, m^2/s^3
  double dem_gamma_code = 0;  // the same in U^3/d
  size_t dem_gamma_samples = 0;  // DEM rows with 8 < z < 18
  double s = 0;                  // density ratio of the DEM
  double velocity_scale = 0;     // U, m/s
  double time_scale = 0;         // d_m / U, s
  double frame_rate_hz = 0;      // camera frame rate
  double box_length_d = 0;       // L_x used for unwrapping, d
  double fov_width_d = 0;        // W / d_m
};

// Number-weighted gamma(13d +- 5d) = -(g~/2) sum vz^3 / sum vz^2 over rows with 8 < z/d < 18,
// in the units of `s`'s calibration (g~ = cal.g_reduced()); NAN without such rows.
double SamplesWindowGamma(const core::SamplesFile& s, size_t* samples);

// Renders `dem` into `dir` (created; an earlier run's files are refused, or removed with
// `overwrite`, as in RunSynth). `source` names the file in error messages. Errors:
// kInvalidArgument for options (naming the field); kData for a file that is not a dimensionless
// DEM samples file (naming `source` and calibration.unit_system / .frame_rate / the column),
// holds no samples or x lies outside [0, box_length_d]; kIo from writing.
core::Result<DemSynthSummary> RunDemSynth(const core::SamplesFile& dem, const DemRenderOptions& o,
                                          const std::filesystem::path& dir,
                                          const core::Provenance& provenance,
                                          const std::string& source = "DEM samples",
                                          bool show_progress = false, bool overwrite = false);

}  // namespace splash::synth
