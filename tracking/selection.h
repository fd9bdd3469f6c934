// The selection of a tracked recording, measured by injection (the method in
// docs/statistics.md, "Selection correction"): synthetic grains are added to the recording's own
// frames, and the same detector, linker and velocity fit, with the settings the real run
// resolved, decide which of their grain-frames end in a sample. The result is a table of
// injected grain-frames with their true height, velocity and brightness (flux) and whether a
// sample found them: the selection probability p(z, vx, vz, flux) that compare/selection_weights.h
// turns into inverse-probability weights for gamma.
//
// Injected grains fly ballistically (constant horizontal velocity, vertical velocity under the
// calibration's reduced gravity g~) for `lifetime_frames` frames, born at random frames (a
// Poisson number per frame, so that `per_frame` are in view on average), with their mid-life
// height uniform in [z_min_d, z_max_d] grain diameters above the bed line, streamwise position
// uniform over the frame, velocities uniform in the box the real samples of the window span
// (widened by `velocity_margin`) and fluxes log-uniform over the range of the real samples'
// fluxes (widened by `flux_margin` either way). Each is drawn as the detector's own one-grain
// model at the run's measured spot size (a Gaussian spot or streak; with flat grains, the flat
// streak at its widest offset) integrated over the exposure, added to the frame before the
// background is subtracted (so injected grains also crowd the real ones and the background). The
// grains' own shot noise is not added (the frames' noise is). Deterministic for `seed`. Drawn
// with the detector's model (tracking/spot_models.h), not with synth/'s renderer, so tracking/
// needs no synth/ code (it depends on core/ only).
//
// Units: pixels and frames in the image, SI (m, m/s) for the covariates, counts for the flux
// (the camera's units, as the samples' flux column). A found grain-frame is one with a sample in
// the same frame within `match_px` of its true position (a real grain within that distance would
// count too: at match_px = 1.5 and tens of grains per frame, rare).
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/calibration_file.h"
#include "core/error.h"
#include "core/provenance.h"
#include "core/samples.h"

namespace splash::tracking {

struct SelectionOptions {
  double per_frame = 0;  // injected grains in view per frame on average; 0: no measurement
  int lifetime_frames = 12;
  double z_min_d = 6, z_max_d = 20;  // mid-life heights, grain diameters above the bed line
  double velocity_margin = 0.2;      // the real samples' velocity box widened by this fraction
  double flux_margin = 2;            // and their flux range by this factor either way
  double match_px = 1.5;
  uint64_t seed = 1;
  core::Status Validate() const;  // names the selection.* key
};

struct InjectedPoint {
  long grain = 0;
  int frame = 0;
  double x_px = 0, y_px = 0;
  double z = 0, vx = 0, vz = 0;  // m above the bed line, m/s
  double flux = 0;               // counts
  bool found = false;
  double measured_flux = NAN;  // the flux column of the sample that found it (counts)
};

// The box injected grains are drawn from: velocities (m/s) and fluxes (counts).
struct InjectionBox {
  double vx_lo = 0, vx_hi = 0, vz_max = 0, flux_lo = 0, flux_hi = 0;
};

// The box of `samples` (z in metres above the bed, with a flux column) in the window
// (z_lo_d, z_hi_d): the 0.5-99.5 % quantiles of vx, the 99.5 % quantile of |vz|, the 1-99 %
// quantiles of the flux, widened as `o` says. kData when fewer than 20 samples are in the window
// or the table has no flux column.
core::Result<InjectionBox> InjectionBoxOf(const core::SamplesFile& samples, double z_lo_d,
                                          double z_hi_d, const SelectionOptions& o);

// Draws injected grains frame by frame (Inject must be called in increasing frame order).
class Injector {
 public:
  // `flat`: draw the flat one-grain model (tracking/spot_models.h FlatStreakCost at its widest
  // offset, width spot_sigma_px / sqrt(2) so that its rms width is spot_sigma_px).
  Injector(const SelectionOptions& o, const InjectionBox& box, const core::CameraCalibration& cal,
           double spot_sigma_px, bool flat, double full_scale);
  // Adds the grains in view at `frame` to `img` (CV_32F, full scale 1) and records them.
  void Inject(int frame, cv::Mat& img);
  std::vector<InjectedPoint>& points() { return points_; }

 private:
  struct Grain {
    long id;
    int birth;
    double x_mid, z_mid, vx, vz_mid, flux;  // px, m, m/s, m/s, counts
  };
  void Draw(cv::Mat& img, double x, double y, double vx_px, double vy_px, double flux_fs) const;
  SelectionOptions o_;
  InjectionBox box_;
  core::CameraCalibration cal_;
  double sigma_, full_scale_;
  bool flat_;
  std::mt19937_64 rng_;
  std::vector<Grain> live_;
  std::vector<InjectedPoint> points_;
  long next_id_ = 0;
};

// Marks each injected point found when `samples` (SI, from the injected run) has a sample in its
// frame within match_px of it. Returns the number found.
long MatchInjected(const core::SamplesFile& samples, const core::CameraCalibration& cal,
                   double match_px, std::vector<InjectedPoint>* points);

// selection.h5 (docs/formats/selection.md): /injected/<column> (grain, frame, x_px, y_px, z,
// z_over_d, vx, vz, flux, found, measured_flux) with units, /calibration, /provenance, and the box
// and options as attributes. Written atomically.
core::Status WriteSelectionFile(const std::filesystem::path& path,
                                const std::vector<InjectedPoint>& points,
                                const core::CameraCalibration& cal, const InjectionBox& box,
                                const SelectionOptions& o, const core::Provenance& prov);

}  // namespace splash::tracking
