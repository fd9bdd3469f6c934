// Renders a frame of the synthetic recording as the camera sees it (`splash synth`).
//
// A grain is a Gaussian spot of standard deviation sqrt((spot_scale d_p/px)^2 + psf^2) pixels
// and peak A = peak_intensity * reflectivity * exp(-y^2 / (2 sheet_sigma^2)) (zero beyond
// sheet_cutoff sigmas), integrated over the exposure along x(tau) = x + v tau + a tau^2/2,
// tau in [-e/2, e/2] (fast grains become streaks with the flux of a spot); overlapping images
// add. The static background holds a non-uniform illumination, a bright textured bed band below
// the bed line and a few static reflections. Noise: Gaussian approximation of Poisson shot noise
// (photons_at_full_scale photons at 1.0; at least ~100 photons everywhere, where it is accurate)
// plus read noise of sd peak_intensity/snr, drawn with OpenCV's seeded cv::RNG. Intensities are in
// [0, 1] of full scale until quantised to 8 or 16 bits. Deterministic for (seed, frame); Render is
// const and thread-safe.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "tracking/saltation_scene.h"
#include "tracking/scene_options.h"

namespace splash::tracking {

struct GrainImage {
  long id = 0;
  double x_px = 0, y_px = 0;  // image position at the frame time (mid-exposure)
  double brightness = 0;      // peak amplitude A (0 when outside the sheet)
  bool in_sheet = false;
  bool in_image = false;
};

class Renderer {
 public:
  explicit Renderer(const SceneOptions& o);  // builds the static background

  // Image position of a point at streamwise x (m) and height z (m) above the bed.
  void ToImage(double x, double z, double* x_px, double* y_px) const;
  double BedRow(double x_px) const { return o_.camera.bed_row_px + o_.camera.bed_tilt * x_px; }

  // The grains' images (truth) at the frame time.
  std::vector<GrainImage> Project(const std::vector<Grain>& grains) const;
  // The noiseless signal: background + grains, CV_32F.
  cv::Mat RenderSignal(const std::vector<Grain>& grains, const FlightModel& model) const;
  // Adds noise (seeded by seed and frame) and quantises to CV_8U or CV_16U.
  cv::Mat Finish(const cv::Mat& signal, int frame) const;

  const cv::Mat& background() const { return background_; }
  double SpotSigmaPx(double d_p) const;

 private:
  void AddSpot(cv::Mat& img, double cx, double cy, double sigma, double amplitude) const;
  SceneOptions o_;
  cv::Mat background_;
};

}  // namespace splash::tracking
