// Inverse-probability (Horvitz-Thompson) weights for gamma from a measured selection
// (docs/statistics.md, "Selection correction"; selection.h5 of `splash track --selection`,
// tracking/selection.h).
//
// The injected grain-frames in the window z_lo < z/d < z_hi give the probability p that a
// grain-frame ends in a sample as a smooth function of its velocity and brightness: a logistic
// regression of `found` on polynomial terms of the scaled covariates t = vz / vz_max,
// u = (vx - mid) / half-range, f = (ln flux - mid) / half-range (1, t, t^2, t^3, u, u^2, f, f^2,
// t f, t^2 f, u f, t u), fitted by iteratively reweighted least squares. A sample of the real run
// gets the weight 1 / p(its vz, vx, flux / flux_scale), so that
//
//   gamma_w = -(g~/2) sum_i v_z,i^3 / p_i / sum_i v_z,i^2 / p_i
//
// estimates gamma over all grain-frames of the fluxes the injection covers, whatever their
// speed (the selection is assumed to depend on the grain only through these covariates, and
// the flux to be independent of the velocity). A probability below `min_probability` is raised
// to it and its sample counted as uncovered; samples outside the injection's box are counted as
// outside (their covariates are clamped to the box).
//
// The weights are fixed inside the cluster bootstrap of EstimateGamma; the injection's own
// uncertainty is the spread of gamma_w over `injection_draws` redraws of the regression's
// coefficients from their asymptotic normal distribution (inverse Fisher information), added
// in quadrature to each side of the default (time-block bootstrap-t) interval.
//
// Failures (kData): a selection file without /injected or its columns, fewer than 100 injected
// grain-frames in the window, a regression that does not converge, a samples table without a
// flux column. Thread-compatible.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "compare/gamma_estimator.h"
#include "core/error.h"
#include "core/samples.h"

namespace splash::compare {

struct SelectionWeightOptions {
  double min_probability = 0.05;
  int injection_draws = 200;
  uint64_t seed = 20261221;
  core::Status Validate() const;  // names the selection.* key
};

struct SelectionModel {
  static constexpr int kTerms = 12;
  double vz_max = 0, vx_lo = 0, vx_hi = 0, flux_lo = 0, flux_hi = 0;  // the injection's box
  SelectionWeightOptions options;
  std::vector<double> beta;        // kTerms coefficients
  std::vector<double> covariance;  // kTerms x kTerms, row-major
  long injected_in_window = 0, found_in_window = 0;
  // Measured / true flux of the found injected grain-frames in the window, as a function of
  // the speed: a sample's flux column is a measurement (the detections' integrated intensity,
  // which loses more of a longer streak), the model is of the true flux, so a sample's flux is
  // divided by FluxScale(its speed) first. Medians in speed sextiles, interpolated linearly
  // between their median speeds (constant beyond); 1 without measured fluxes.
  std::vector<double> scale_speed, scale_ratio;
  double FluxScale(double speed) const;
  // The regression terms of a grain-frame (covariates clamped to the box; *outside set when
  // one was outside it).
  void Terms(double vx, double vz, double flux, double* phi, bool* outside = nullptr) const;
  // p at these terms with coefficients `b` (beta when null).
  double Probability(const double* phi, const double* b = nullptr) const;
};

// From the /injected table of `path`, its grain-frames in (z_lo, z_hi) (grain diameters).
core::Result<SelectionModel> ReadSelectionModel(const std::filesystem::path& path, double z_lo,
                                                double z_hi, const SelectionWeightOptions& o);
// The same from a table with columns z_over_d, vx, vz, flux, found (and optionally
// measured_flux) and the box.
core::Result<SelectionModel> BuildSelectionModel(const core::Table& injected, double z_lo,
                                                 double z_hi, double vz_max, double vx_lo,
                                                 double vx_hi, double flux_lo, double flux_hi,
                                                 const SelectionWeightOptions& o);

struct WeightedGamma {
  GammaResult result;               // with the weights; time_block_t widened by the injection's sd
  Interval time_block_fixed;        // the interval with the weights held fixed
  double injection_sd = 0;          // sd of gamma over the injection redraws
  long uncovered = 0, outside = 0;  // window samples with p < min_probability / outside the box
  long window_samples = 0;
};

// The selection-weighted gamma of `samples` (a flux column required) under `model`.
core::Result<WeightedGamma> EstimateWeightedGamma(const core::SamplesFile& samples,
                                                  const SelectionModel& model,
                                                  const GammaOptions& options);

}  // namespace splash::compare
