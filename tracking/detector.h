// Grain detection in one background-subtracted frame (trackpy-style locate, Crocker & Grier 1996):
// Gaussian smoothing matched to the spot width, candidates at local maxima above a noise-based
// threshold (median + threshold_sigma * MAD of the smoothed image), touching grains split where
// the smoothed image dips between two maxima (each grain then uses only the pixels nearer to it),
// iterative intensity centroid, then a least-squares fit (Ceres TinySolver, analytic Jacobians,
// tracking/spot_models.h): a Gaussian spot for round images (it removes the centroid's pixel
// locking) or, for elongated ones (see streak_ecc), a Gaussian streak started from the second
// moments (length sqrt(12 (l1 - l2)), angle), which gives centre, length, angle, width and
// amplitude; where a fit fails its sanity checks the centroid and moments are kept. With a weak
// threshold (hysteresis), candidates between it and the main threshold come out flagged `weak`
// for the linker; strong candidates ignore them (no Voronoi split against a weak neighbour,
// suppression of weak detections only after all strong ones), so the strong detections are
// those without the weak threshold. Units: pixels;
// image origin at the centre of the top-left pixel, y down. Thread-safe (per-thread work buffers,
// reused across calls).
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/table.h"

namespace splash::tracking {

struct DetectorOptions {
  double spot_sigma_px = 1.2;    // expected image sigma (smoothing and fit start)
  double threshold_sigma = 6.0;  // candidates above median + this many MADs (smoothed image)
  // Hysteresis, in the same units (MADs of the smoothed image above its median): candidates
  // between weak_threshold_sigma and threshold_sigma are refined the same way and returned
  // flagged `weak`; the linker lets them only continue established tracks, never start one
  // (LinkerOptions). The strong detections are the same as without it. 0: off; otherwise it
  // must lie in (0, threshold_sigma) (Validate).
  double weak_threshold_sigma = 0;
  int radius_px = 0;  // half-size of the fit window; 0: round(2.5 sigma) + 1
  // trackpy's `separation` (its default is the diameter + 1): of candidate maxima closer than
  // this (px), only the brightest is refined. 0: off (touching grains are separated by
  // split_saddle instead).
  double separation_px = 0;
  // Candidates this far from the frame edge (px); -1: the fit radius (whole windows). Smaller
  // margins find grains cut by the edge (clipped windows) at some cost in link purity there:
  // 2 px found 1 point more of the presets' bright grain-frames than the fit radius at the same
  // purity (fine 91.8 % against 90.9 %, fast 77.7 % against 76.6 %); 0 px cost 0.2-0.6 points of
  // purity.
  int edge_margin_px = 2;
  int centroid_iterations = 10;
  // Touching grains are split when the smoothed image between two maxima dips below this
  // fraction of the lower one (0: never split).
  double split_saddle = 0.7;
  bool gaussian_fit = true;  // false: centroid and moments only
  // Images more eccentric than streak_ecc in the fit window are measured again on a window
  // grown along them; at least min_streak_sigmas spot sigmas long, they are streaks.
  double streak_ecc = 0.3;
  double min_streak_sigmas = 2.0;
  // ... and only when the eccentricity is also beyond streak_noise_sigmas x the rms that pixel
  // noise alone gives a round image (0: the streak_ecc rule alone, the default: in a recording
  // with streaks the dim ones are not significantly elongated in the round window, and 2 sigmas
  // lost 4 points of the fast preset's in-sheet completeness; `splash track` counts the streaks
  // with Detection::ecc_sigmas > 2 to decide whether a recording has streaks at all). `streaks`
  // false: no image is measured or fitted as a streak, and no two-streak split is tried
  // (recordings of round particles).
  double streak_noise_sigmas = 0;
  bool streaks = true;
  // Two grains' streaks fitted as one (side by side or crossing): where the streak fit leaves
  // more than split_streak_chi2 x the noise variance per pixel (the raw image's noise plus 1 %
  // of the peak for the model's own mismatch), or a round fit is poor, and with flat_grains, one
  // grain's flat-topped streak (a disc swept along its path; tracking/spot_models.h
  // FlatStreakCost) is fitted too and kept where it fits better; where no one-grain model
  // explains the image, a fit of two
  // streaks with a shared width is tried. It is kept only on evidence: when it lowers the
  // residual by more than split_evidence x the noise variance (the log-likelihood ratio 2 ln L2 /
  // L1 against the pixel noise; the pair has 4 parameters more than the flat streak, so under
  // one grain the ratio is about chi^2 with 4 degrees of freedom), leaves at most
  // split_streak_chi2 x the noise itself, and the two streaks are distinct (not one streak cut
  // in two: axes more than 15 degrees apart or a centre more than 1.5 widths off the other's
  // axis). split_evidence 0: never split.
  double split_streak_chi2 = 1.5;
  double split_evidence = 30;
  // Grains large enough to be imaged as blurred discs (flat-topped), not as Gaussian spots: the
  // flat streak is then a one-grain model above. Without it, two Gaussian streaks closer than
  // two widths (no valley between them) are split; with it, they are one flat-topped grain, as
  // single discs' streaks are (`splash track` decides from the first frames,
  // TrackOptions::flat_grains).
  bool flat_grains = false;
  // Streaks found by their integrated signal (tracking/oriented_filter.h): with
  // oriented_max_length_px > 0 (and streaks, and candidates "maxima"), the spot-smoothed image is
  // also filtered along segments of lengths 4 spot sigmas, 8, ... up to this length at
  // oriented_angles orientations, and maxima of the best noise-normalised response above the
  // threshold (the weak one where set) that no spot candidate lies on become candidates whose
  // streak fit starts from that filter's length and angle. 0: off (the default).
  double oriented_max_length_px = 0;
  int oriented_angles = 12;
  // Where candidates come from: "maxima" (maxima of the smoothed image above threshold_sigma,
  // with separation_px), or "trackpy": exactly the features trackpy's locate finds
  // (tracking/trackpy_locate.h, with trackpy_diameter, trackpy_minmass, trackpy_percentile and
  // separation_px as its separation, 0: diameter + 1), each then refined by this detector's own
  // fits; threshold_sigma and weak_threshold_sigma do not apply.
  std::string candidates = "maxima";
  int trackpy_diameter = 0;        // odd, px; 0: 2 radius_px + 1 (the fit window)
  double trackpy_minmass = 0;      // trackpy's minmass, in the camera's counts
  double trackpy_percentile = 64;  // trackpy's percentile
  double full_scale = 1;           // the frames' full scale in counts (set by splash track)
  double min_mass = 0;  // filters: mass in full-scale units (splash track converts counts)
  // Of Detection::size (the per-axis width, not the table's Rg), px; 0: max(6, 3 spot sigmas)
  // (MaxSize). A fixed 6 px dropped faint grains several px across: on the disc preset (spot
  // sigma 3.7 px) their noisy window moments exceed it, and 8 points of the window's SNR >= 5
  // grain-frames were lost, more of the rising ones (bench/results/2026-12-24-tracking-
  // selection-stages.md).
  double max_size_px = 0;
  double MaxSize() const {
    return max_size_px > 0 ? max_size_px : std::max(6.0, 3 * spot_sigma_px);
  }
  double max_fit_rms = 1e9;  // relative rms residual of the fit (fit_rms / amplitude)
  core::Status Validate() const;
};

struct Detection {
  int frame = 0;
  double x = 0, y = 0;  // px
  // Intensities in full scale of the input (1 = the brightest value the format holds); the
  // detections table gives them in the camera's counts (DetectionsTable).
  double mass = 0;           // integrated background-subtracted intensity in the window
  double size = 0;           // width: per-axis rms radius of a round image, sigma across a streak
  double ecc = 0;            // 0 round .. 1 line
  double signal = 0;         // peak of the smoothed image
  double raw_mass = 0;       // integrated raw intensity
  double ep = 0;             // static position error, px (trackpy's: noise / mass x sqrt(sum x^2))
  double amplitude = 0;      // fitted peak (of a streak: of its middle part)
  double sigma_fit = 0;      // fitted width, px
  double streak_length = 0;  // px (0 for round images)
  double streak_angle = 0;   // deg, from +x towards +y (image)
  double fit_rms = 0;        // rms residual of the fit
  bool weak = false;         // signal below threshold_sigma (DetectorOptions::weak_threshold_sigma)
  // The round window's eccentricity in units of the rms pixel noise alone gives a round image
  // (DetectorOptions::streak_noise_sigmas); not in the table.
  double ecc_sigmas = 0;
};

struct FrameNoise {
  double median = 0, sigma = 0;  // of the smoothed background-subtracted image
  double raw_sigma = 0;          // of the background-subtracted image itself
};

// `frame` and `background` are CV_32F of the same size.
std::vector<Detection> DetectGrains(const cv::Mat& frame, const cv::Mat& background, int index,
                                    const DetectorOptions& options, FrameNoise* noise = nullptr);

// The residual variance per pixel a fit of peak `amplitude` is held to: the raw image's noise
// (FrameNoise::raw_sigma) squared, plus kGaussianMismatch2 x the peak squared (1 % of the peak)
// for the model's own mismatch (a camera's spot is not exactly Gaussian). Full-scale units.
constexpr double kGaussianMismatch2 = 1e-4;  // (1 %)^2
double FitNoise2(double raw_sigma, double amplitude);

// trackpy's `size`: the radius of gyration sqrt(<r^2>) of the fitted image, sqrt(2 s^2 + L^2 /
// 12) for a width s (sigma_fit, or the moments' width where there was no fit) and a streak
// length L (0 for a round spot: sqrt(2) s), px. (The moments' own <r^2> over the window is
// biased up by the noise in its outer pixels, 7 % at a peak SNR of 100.)
double RadiusOfGyration(const Detection& d);

// Detections as a table with trackpy's columns and conventions (frame, x, y, mass, size, ecc,
// signal, raw_mass, ep; mass, signal and raw_mass in the camera's counts: full scale x
// `full_scale`, 255 for 8-bit frames; size the radius of gyration) plus amplitude, sigma_fit,
// streak_length, streak_angle, fit_rms (counts), weak.
core::Table DetectionsTable(const std::vector<Detection>& d, double full_scale = 1);

// The inverse: detections from such a table (or trackpy's features), masses in counts as given
// (full scale 1). Required: frame, x, y; the other columns default to 0 where absent; `size` (the
// radius of gyration) gives back the width it implies, so that DetectionsTable writes the same
// size again (exactly where sigma_fit is given, to rounding where not). kData naming `name` and
// the row for a missing column, a frame that is no non-negative integer, or a non-finite position.
core::Result<std::vector<Detection>> DetectionsFromTable(const core::Table& t,
                                                         const std::string& name);

}  // namespace splash::tracking
