// Renders a frame of the synthetic recording as the camera sees it (`splash synth`).
//
// A grain is a Gaussian spot of standard deviation sqrt((spot_scale d_p/px)^2 + psf^2) pixels
// and peak A = peak_intensity * reflectivity * exp(-y^2 / (2 sheet_sigma^2)) (zero beyond
// sheet_cutoff sigmas), or (optics.grain_image = "disc", not the detector's model) a uniform disc
// of radius R = disc_scale d_p / (2 px) and surface brightness A convolved with the Gaussian PSF
// and with the pixel's box (variance psf^2 + 1/12 px^2): the radial profile
// I(r) = A int_0^R (rho / s^2) exp(-(r - rho)^2 / 2s^2) I0_scaled(r rho / s^2) d rho, tabulated
// per radius (R rounded to 0.02 px); either image is integrated over the exposure along x(tau) = x
// + v tau + a tau^2/2, tau in [-e/2, e/2] (fast grains become streaks with the flux of a spot);
// overlapping images add. The static background holds a non-uniform illumination, a bright textured
// bed band below the bed line and a few static reflections. Noise: Gaussian approximation of
// Poisson shot noise (photons_at_full_scale photons at 1.0; at least ~100 photons everywhere, where
// it is accurate) plus read noise of sd peak_intensity/snr, drawn with OpenCV's seeded cv::RNG.
// Intensities are in [0, 1] of full scale until quantised to 8 or 16 bits. Deterministic for (seed,
// frame); Render is const and thread-safe.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "synth/saltation_scene.h"
#include "synth/scene_options.h"

namespace splash::synth {

struct GrainImage {
  long id = 0;
  double x_px = 0, y_px = 0;  // image position at the frame time (mid-exposure)
  double brightness = 0;      // peak amplitude A (0 when outside the sheet)
  double snr = 0;  // ideal matched-filter SNR of the image (IdealSnr; 0 outside the sheet)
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
  // The image's rms radius per axis, px: the Gaussian's sigma, or for a disc
  // sqrt(R^2 / 4 + psf^2 + 1/12) (the Gaussian of the same second moment).
  double SpotSigmaPx(double d_p) const;
  // The blurred disc's radial profile for unit surface brightness at distance r (px) from its
  // centre, for a grain of diameter d_p (m); 0 beyond its table. Disc mode only.
  double DiscProfile(double d_p, double r) const;
  // SNR of an ideal matched filter (one that knows the grain's position, size and streak) for a
  // grain image of peak `brightness`, diameter d_p (m) and speed (m/s) at pixel (x_px, y_px):
  // SNR^2 = sum over pixels of the noise-free image^2 / noise variance. The image is the
  // exposure-integrated spot, a straight streak of length L = speed * exposure / pixel size:
  //   sum I^2 = brightness^2 pi s^2 R,  R = 2 [L sqrt(pi) s erf(L/2s) - 2 s^2 (1 - e^(-L^2/4s^2))]
  //   / L^2
  // (R -> 1 as L -> 0; s = SpotSigmaPx). The variance is the read noise (peak_intensity/snr)^2
  // plus the shot noise of the static background at the grain's pixel plus the quantisation's
  // 1/(12 full^2); the grain's own shot noise is left out (the weak-signal limit, where the SNR
  // decides detection), and so is the clipping of the noise at 0 on dark backgrounds (at the
  // presets' level 0.04, 1.3 noise sigmas, it lowers the variance to 0.85x and a weak signal's
  // response to 0.91x: the SNR is 1.4 % lower than this). A per-frame detector of unknown grains
  // needs an SNR of ~4-5 (one false alarm per frame among ~1e4 spot-sized cells), so this says
  // which grains can be found at all. For discs, sum I^2 is the sum over the pixels of a
  // straight streak of discs rendered as RenderSignal does (cached per radius and length).
  double IdealSnr(double brightness, double d_p, double speed, double x_px, double y_px) const;

 private:
  void AddSpot(cv::Mat& img, double cx, double cy, double sigma, double amplitude) const;
  struct DiscTable {
    double step = 0.02;        // px between entries
    std::vector<float> value;  // I(k step) for unit surface brightness
    double reach() const { return step * (value.size() - 1); }
  };
  const DiscTable& Disc(double d_p) const;  // the table of this grain's radius (cached)
  void AddDisc(cv::Mat& img, double cx, double cy, const DiscTable& t, double amplitude) const;
  double DiscSumSquares(double d_p, double len_px) const;  // unit brightness, straight streak
  // Sub-exposure positions of a streak of `path_px`, spaced a quarter of `sigma`: StepSigma(d_p),
  // the image's rms radius, or for a disc its rim's blur.
  static int SubSteps(double path_px, double sigma);
  double StepSigma(double d_p) const;
  long DiscKey(double d_p) const;  // the disc radius in 0.02 px steps (the tables' key)
  SceneOptions o_;
  bool disc_ = false;
  cv::Mat background_;
  mutable std::mutex cache_mu_;  // the disc tables and sums are filled lazily, from any thread
  mutable std::map<long, std::unique_ptr<DiscTable>> disc_tables_;
  mutable std::map<std::pair<long, long>, double> disc_sums_;
};

}  // namespace splash::synth
