// The stages of DetectGrains (tracking/detector.h), in the order it runs them:
//   1. noise of the frame (MeasureNoise),
//   2. candidates: maxima of the smoothed image or trackpy's features (MaximaCandidates,
//      TrackpyCandidates), streaks of the oriented filter (AddOrientedCandidates), weak flags
//      (MarkWeak), touching neighbours (FindSeparate),
//   3. refinement of each candidate (CandidateRefiner: centroid, window moments, streak window,
//      spot or streak fit, two-streak split SplitStreak), with a retry over the whole image for
//      images that look like two streaks (RefineCandidates),
//   4. one detection per image (SuppressDuplicates).
// Internal to tracking/: for the detector and its tests. Units: pixels; image origin at the
// centre of the top-left pixel, y down; (row, col) pairs are pixel indices. Intensities in the
// frame's full scale. Thread-safe as DetectGrains is (per-thread buffers only).
#pragma once

#include <ceres/tiny_solver.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <limits>
#include <utility>
#include <vector>

#include "tracking/detector.h"
#include "tracking/spot_models.h"

namespace splash::tracking::detector_internal {

// The fit window's half-size: DetectorOptions::radius_px, or round(2.5 spot sigmas) + 1.
int FitRadius(const DetectorOptions& o);

// Robust noise of `img` (CV_32F) from every `stride`-th pixel of every `stride`-th row: 1.4826 x
// the median absolute deviation (at least 1e-6); the median itself in *median if given.
// `sample` is a reused buffer.
double MadNoise(const cv::Mat& img, int stride, std::vector<float>* sample, double* median);

// The median and MAD noise of the smoothed image and the MAD noise of the unsmoothed one, from a
// subsample: every 4th pixel in each direction, sparser on large frames so that ~16 000 values
// are sorted (the MAD's relative standard error is then ~1 %).
FrameNoise MeasureNoise(const cv::Mat& sub, const cv::Mat& smooth, std::vector<float>* sample);

// One frame's candidates, in raster order, with what their refinement needs.
struct Candidates {
  std::vector<std::pair<int, int>> pos;  // (row, col)
  // An oriented filter's streak found at the candidate (length px, angle deg); 0: none.
  std::vector<double> hint_len, hint_angle;
  std::vector<char> is_weak;  // below threshold_sigma (DetectorOptions::weak_threshold_sigma)
  // Touching neighbours (indices into pos): pixels nearer to one of them are not this grain's.
  std::vector<std::vector<int>> separate;
  size_t size() const { return pos.size(); }
};

// Candidates from the maxima of the smoothed image: pixels at least `thr` that are a maximum of
// their 3 x 3 neighbourhood (a grey dilation tested only where the threshold is passed), at least
// `margin` from the frame edge (the first and last rows and columns take the bounds-checked
// test), in raster order; with trackpy's `separation` (> 0), of candidates closer than it only
// the brightest in the smoothed image (ties: the first in raster order) is kept. Appended to
// *out.
void MaximaCandidates(const cv::Mat& smooth, float thr, int margin, double separation_px,
                      std::vector<std::pair<int, int>>* out);

// Candidates at trackpy's features (tracking/trackpy_locate.h, its diameter by default the fit
// window of half-size `radius`), at their nearest pixels, in raster order. Appended to *out.
void TrackpyCandidates(const cv::Mat& frame, const DetectorOptions& o, int radius,
                       std::vector<std::pair<int, int>>* out);

// Sets every candidate's hints to none, then adds the streaks too faint for the spot threshold
// whose integrated signal passes it (tracking/oriented_filter.h, with DetectorOptions::oriented_*):
// each becomes a candidate with its filter's length and angle as hints, unless a spot candidate
// already lies within `radius` of its segment (that one measures the streak). Then all
// candidates are in raster order again. Adds none unless o.streaks, o.oriented_max_length_px > 0
// and candidates "maxima".
void AddOrientedCandidates(const cv::Mat& smooth, const FrameNoise& noise, const DetectorOptions& o,
                           int radius, int margin, Candidates* c);

// Flags the candidates whose smoothed value lies below `threshold` as weak (where
// o.weak_threshold_sigma > 0; none otherwise).
void MarkWeak(const cv::Mat& smooth, double threshold, const DetectorOptions& o, Candidates* c);

// Touching grains: two candidates closer than the fit window (2 `radius`) whose smoothed image
// dips between them below `split_saddle` x the lower peak are separate (along one streak the
// smoothed image stays high between its maxima). A strong candidate takes no weak one as
// separate, so that its measurement is that of the frame without the weak threshold.
void FindSeparate(const cv::Mat& smooth, double split_saddle, int radius, Candidates* c);

// Fits the cost's parameters p in place (Levenberg-Marquardt, at most `iterations` steps) until
// the cost changes by less than `rel_tol` x `scale` (the sum of squared pixel values:
// TinySolver's function tolerance is absolute); returns the final cost 1/2 sum r^2, NaN when the
// solution is not finite. Spots and streaks use rel_tol 1e-5: the positions are then settled far
// below their noise.
template <typename Cost>
double Fit(const Cost& cost, double scale, double rel_tol, int iterations, double* p) {
  constexpr int kN = Cost::NUM_PARAMETERS;
  thread_local ceres::TinySolver<Cost> solver;
  solver.options.max_num_iterations = iterations;
  solver.options.function_tolerance = rel_tol * std::max(scale, 1e-30);
  solver.options.gradient_tolerance = 1e-14 * std::max(scale, 1e-30);
  Eigen::Matrix<double, kN, 1> pv(p);
  const auto& sum = solver.Solve(cost, &pv);
  for (int i = 0; i < kN; ++i) p[i] = pv[i];
  return pv.allFinite() ? sum.final_cost : std::numeric_limits<double>::quiet_NaN();
}

// trackpy's static error (Savin & Doyle 2005 as trackpy computes it, uncertainty.py): the noise
// over the mass times the root of the sum of x^2 over a disc of radius `reach` (px), the mask
// the mass is integrated over. Units of noise and mass cancel; NaN for a mass <= 0.
double StaticError(double noise, double mass, double reach);

// Two grains' streaks fitted as one streak q = (x, y, A, s, L, theta, b) over `pixels`, where
// the best one-grain model (Gaussian or flat streak) left 1/2 RSS `cost1`: fits two streaks
// (GaussianStreakPairCost) started from the moments of the pixels on either side of the single
// streak's centre (across and along its axis), and keeps them in out[0..1] (with `det`'s other
// fields) when the evidence for two grains, 2 (cost1 - cost2) / noise2 (the log-likelihood ratio
// against the pixel noise `noise2`), exceeds o.split_evidence, they leave at most
// o.split_streak_chi2 x `noise2` per pixel, and are two distinct streaks (DetectorOptions).
// False (out untouched) otherwise.
bool SplitStreak(const std::vector<StreakPixel>& pixels, const double* q, double cost1,
                 double noise2, const DetectorOptions& o, int radius, const Detection& det,
                 Detection* out);

// Refines one frame's candidates into detections (DetectorOptions for what each step does).
// Holds references to the images and candidates: they must outlive it. Thread-safe (const).
class CandidateRefiner {
 public:
  // `frame` raw, `sub` background-subtracted, `smooth` smoothed (CV_32F, one size); `noise` of
  // the frame (MeasureNoise); `keep`: refined centres must stay this far inside the frame.
  CandidateRefiner(const cv::Mat& frame, const cv::Mat& sub, const cv::Mat& smooth,
                   const FrameNoise& noise, const Candidates& candidates, const DetectorOptions& o,
                   int index, int radius, int keep);

  // Refines candidate k into result[0] (and result[1] when its image is two grains' streaks);
  // returns the number of detections (0: rejected). `poor` (if given) is set when the single
  // detection's fit is doubtful: a round spot much wider than spot_sigma_px, or a streak whose
  // fit failed or left a residual above split_streak_chi2 x the noise. With `voronoi` false the
  // separate neighbours' pixels are used too; with `force_streak` the image is measured as a
  // streak however round it looks in the window.
  int Refine(int k, Detection* result, bool voronoi, bool force_streak, bool* poor) const;

 private:
  struct State;
  // Pixel (row, col) belongs to the candidate unless it is nearer to a separate neighbour.
  bool Mine(const State& st, int row, int col) const;
  bool Inside(int cx, int cy) const;
  void Centroid(State* st) const;
  bool WindowMoments(State* st) const;
  void StreakMoments(State* st) const;
  void FitSpot(State* st, bool* poor) const;
  int FitStreak(State* st, bool voronoi, bool* poor, Detection* result) const;
  bool PoorFit(double cost, double noise2, int used) const;
  void FitFlatStreak(State* st, const std::vector<StreakPixel>& pixels, double data2, double len,
                     int half, double* q_one, double* cost_one, bool* bad_fit) const;
  int SplitInTwo(const State& st, const std::vector<StreakPixel>& pixels, const double* q_one,
                 double cost_one, double floor2, Detection* result) const;
  int Finish(State* st, Detection* result) const;

  const cv::Mat& frame_;
  const cv::Mat& sub_;
  const cv::Mat& smooth_;
  const FrameNoise noise_;
  const Candidates& c_;
  const DetectorOptions& o_;
  const int index_, radius_, keep_;
  const double max_size_;
};

// Refines every candidate (in parallel; the result does not depend on the thread count) into
// refined[k] with count[k] detections, retrying over the whole image (voronoi off, measured as a
// streak) where a round fit is poor or a streak has a separate neighbour beside it, and keeping
// that split into two streaks where it is one. Resizes both outputs.
void RefineCandidates(const CandidateRefiner& refiner, const Candidates& c,
                      const DetectorOptions& o, std::vector<std::array<Detection, 2>>* refined,
                      std::vector<char>* count);

// One detection per image from the refined candidates: split streaks first, brightest first,
// then single ones; weak candidates' detections (flagged weak) after all strong ones. A
// detection is dropped when its centre lies within max(0.5 radius, 1.5 spot sigmas) of a kept
// one's segment or the kept one's centre on its segment (the two streaks of one split never drop
// each other). Sorted by y, then x.
std::vector<Detection> SuppressDuplicates(std::vector<std::array<Detection, 2>>& refined,
                                          const std::vector<char>& count,
                                          const std::vector<char>& is_weak,
                                          const DetectorOptions& o, int radius);

}  // namespace splash::tracking::detector_internal
