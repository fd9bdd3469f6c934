#include "tracking/detector.h"

#include <ceres/tiny_solver.h>
#include <omp.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "tracking/oriented_filter.h"
#include "tracking/small_lm.h"
#include "tracking/spot_models.h"
#include "tracking/trackpy_locate.h"

namespace splash::tracking {
namespace {

double Median(std::vector<float>& v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// Robust noise of `img` (CV_32F) from every `stride`-th pixel of every `stride`-th row: 1.4826 x
// the median absolute deviation (at least 1e-6); the median itself in *median if given.
// `sample` is a reused buffer.
double MadNoise(const cv::Mat& img, int stride, std::vector<float>* sample, double* median) {
  sample->clear();
  for (int r = 0; r < img.rows; r += stride) {
    const float* p = img.ptr<float>(r);
    for (int c = 0; c < img.cols; c += stride) sample->push_back(p[c]);
  }
  const double med = Median(*sample);
  if (median) *median = med;
  for (float& v : *sample) v = std::fabs(v - static_cast<float>(med));
  return std::max(1.4826 * Median(*sample), 1e-6);
}

// Fits the cost's parameters p in place (Levenberg-Marquardt, at most `iterations` steps) until
// the cost changes by less than `rel_tol` x `scale` (the sum of squared pixel values:
// TinySolver's function tolerance is absolute); returns the final cost 1/2 sum r^2, NaN when the
// solution is not finite. Spots and streaks use rel_tol 1e-5: the positions are then settled far
// below their noise (the SNR 5-50 position table, the streak figures and the fine preset's scores
// are the same to their printed digits as at 1e-10 for spots and 1e-7 for streaks, the fast
// preset's completeness 0.2 points higher; 1.1-1.2x faster).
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

// Two grains' streaks fitted as one streak q = (x, y, A, s, L, theta, b) over `pixels`, where
// the best one-grain model (Gaussian or flat streak) left 1/2 RSS `cost1`: fits two streaks
// (GaussianStreakPairCost) started from the moments of the pixels on either side of the single
// streak's centre (across and along its axis), and keeps them in out[0..1] (with `det`'s other
// fields) when the evidence for two grains, 2 (cost1 - cost2) / noise2 (the log-likelihood ratio
// against the pixel noise `noise2`), exceeds o.split_evidence, they leave at most
// o.split_streak_chi2 x `noise2` per pixel, and are two distinct streaks (DetectorOptions).
// A segment's angle (radians, any turn) in degrees in (-90, 90]: a segment's angle is modulo
// 180.
double SegmentAngleDeg(double rad) {
  double deg = std::fmod(rad * 180 / M_PI, 180.0);
  if (deg > 90) deg -= 180;
  if (deg <= -90) deg += 180;
  return deg;
}

// The flat models' own mismatch to a disc's image, as a fraction of the peak (for Gaussian
// grains FitNoise2's 1 %, kGaussianMismatch2 its square).
constexpr double kFlatMismatch = 0.05;
bool SplitStreak(const std::vector<StreakPixel>& pixels, const double* q, double cost1,
                 double noise2, const DetectorOptions& o, int radius, const Detection& det,
                 Detection* out) {
  const int n = static_cast<int>(pixels.size());
  if (n <= 12) return false;
  const double ct = std::cos(q[5]), st = std::sin(q[5]);
  double data2 = 0;
  for (const StreakPixel& e : pixels) data2 += e.v * e.v;
  // Two starts: the pixels split across the single streak's axis (grains flying side by side)
  // and along it (streaks crossing or end to end); the lower residual is kept.
  double p[12], cost2 = std::numeric_limits<double>::infinity();
  for (int start = 0; start < 2; ++start) {
    const double ux = start == 0 ? -st : ct, uy = start == 0 ? ct : st;
    double t[12];
    bool ok = true;
    for (int half = 0; half < 2 && ok; ++half) {
      double m = 0, mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
      for (const StreakPixel& e : pixels) {
        if (((e.x - q[0]) * ux + (e.y - q[1]) * uy >= 0) != (half == 1)) continue;
        const double w = std::max(0.0, e.v - q[6]);
        m += w;
        mx += w * e.x;
        my += w * e.y;
      }
      if (!(m > 0)) {
        ok = false;
        break;
      }
      mx /= m;
      my /= m;
      for (const StreakPixel& e : pixels) {
        if (((e.x - q[0]) * ux + (e.y - q[1]) * uy >= 0) != (half == 1)) continue;
        const double w = std::max(0.0, e.v - q[6]);
        mxx += w * (e.x - mx) * (e.x - mx);
        myy += w * (e.y - my) * (e.y - my);
        mxy += w * (e.x - mx) * (e.y - my);
      }
      mxx /= m;
      myy /= m;
      mxy /= m;
      const double dif = std::sqrt((mxx - myy) * (mxx - myy) + 4 * mxy * mxy);
      double* h = t + 5 * half;
      h[0] = mx;
      h[1] = my;
      h[2] = q[2];
      h[3] = std::max(1.0, std::sqrt(12 * dif));  // the half's own second moments: 12 (l1 - l2)
      h[4] = 0.5 * std::atan2(2 * mxy, mxx - myy);
    }
    if (!ok) continue;
    // Across: the single fit's width spans both grains; start from the expected spot width.
    t[10] = start == 0 ? std::min(q[3], o.spot_sigma_px) : q[3];
    t[11] = q[6];
    const double c = Fit(GaussianStreakPairCost(&pixels), data2, 1e-5, 20, t);
    if (std::isfinite(c) && c < cost2) {
      cost2 = c;
      std::copy(t, t + 12, p);
    }
  }
  if (!std::isfinite(cost2) || !(cost2 > 0)) return false;
  // Each grain as (x, y, A, L, theta, width): the Gaussian pair's, or with flat_grains the pair of
  // flat streaks started from it where that fits better (a disc pair's flat tops leave the
  // Gaussian pair above the noise; its widths are then the second moments across).
  double g[2][6];
  double s = p[10], width[2] = {p[10], p[10]};
  for (int half = 0; half < 2; ++half) std::copy(p + 5 * half, p + 5 * half + 5, g[half]);
  if (o.flat_grains) {
    double f[14] = {p[0], p[1], p[2], p[3], p[4],     M_PI / 2, p[5],
                    p[6], p[7], p[8], p[9], M_PI / 2, p[10],    p[11]};
    const double c = Fit(FlatStreakPairCost(&pixels), data2, 1e-5, 20, f);
    if (std::isfinite(c) && c < cost2 && f[12] > 0.2) {
      cost2 = c;
      s = f[12];
      for (int half = 0; half < 2; ++half) {
        const double* h = f + 6 * half;
        std::copy(h, h + 5, g[half]);
        const double a = FlatStreakCost::Offset(s, h[5]);
        width[half] = std::sqrt(s * s + a * a);
      }
    }
  }
  // Evidence against the noise, not against the pair's own residual: a flat-topped image that
  // no one-grain model fits exactly is fitted better by two streaks too, by far more than the
  // noise explains when measured against the pair's residual (an F statistic split 22-25 % of
  // single disc streaks at a peak SNR of 40). The noise is the pixels' plus the models' own
  // mismatch: 1 % of the peak for Gaussian images, kFlatMismatch where grains are discs (whose
  // images the flat streaks only approach: at a peak SNR of 40, single disc streaks gave up to
  // 115 noise variances of evidence against the raw noise, touching pairs 3 000-6 000).
  const double noise2_eff =
      noise2 +
      (o.flat_grains ? (kFlatMismatch * kFlatMismatch - kGaussianMismatch2) * q[2] * q[2] : 0.0);
  if (!(2 * (cost1 - cost2) > o.split_evidence * noise2_eff)) return false;
  // ... and explain the image: a pair that still leaves more than split_streak_chi2 x the noise is
  // not two grains' streaks (a third grain, a wrong start), and its positions are not to be
  // trusted (kept, it raised the rms vz error of a 10 000-frame fine-sand recording from 1.67 to
  // 2.41 % of sd(vz); rejected, 1.62 %).
  if (!(2 * cost2 <= o.split_streak_chi2 * n * noise2_eff)) return false;
  if (!(s > 0.2 && s < 3 * radius) || !(g[0][2] > 0) || !(g[1][2] > 0)) return false;
  const double wide = std::max(width[0], width[1]);
  const double reach = 0.5 * std::fabs(q[4]) + 1.5 * wide + 1;
  for (int half = 0; half < 2; ++half) {
    const double* h = g[half];
    if (std::hypot(h[0] - q[0], h[1] - q[1]) > reach || std::fabs(h[3]) > 2 * std::fabs(q[4]) + 2) {
      return false;
    }
  }
  // Distinct: axes more than 15 degrees apart (crossing), or a centre off the other's axis.
  double dth = std::fmod(std::fabs(g[0][4] - g[1][4]), M_PI);
  dth = std::min(dth, M_PI - dth);
  auto off_axis = [&](const double* a, const double* b) {
    return std::fabs(-(b[0] - a[0]) * std::sin(a[4]) + (b[1] - a[1]) * std::cos(a[4]));
  };
  if (!(dth > 15 * M_PI / 180 || off_axis(g[0], g[1]) > 1.5 * s ||
        off_axis(g[1], g[0]) > 1.5 * s)) {
    return false;
  }
  const double m1 = g[0][2] * std::sqrt(2 * M_PI) * s * std::fabs(g[0][3]);
  const double m2 = g[1][2] * std::sqrt(2 * M_PI) * s * std::fabs(g[1][3]);
  const double rms = std::sqrt(2 * cost2 / n);
  for (int half = 0; half < 2; ++half) {
    const double* h = g[half];
    Detection e = det;
    e.x = h[0];
    e.y = h[1];
    e.amplitude = h[2];
    e.sigma_fit = width[half];
    e.size = width[half];
    e.streak_length = std::fabs(h[3]);
    e.streak_angle = SegmentAngleDeg(h[4]);
    const double l2 = e.streak_length * e.streak_length / 12;  // along-axis variance
    e.ecc = l2 / (l2 + 2 * width[half] * width[half]);
    e.mass = half == 0 ? m1 : m2;
    e.raw_mass = det.raw_mass * e.mass / std::max(m1 + m2, 1e-12);
    e.fit_rms = rms;
    out[half] = e;
  }
  return true;
}

// trackpy's static error (Savin & Doyle 2005 as trackpy computes it, uncertainty.py): the noise
// over the mass times the root of the sum of x^2 over a disc of radius `reach` (px), the mask
// the mass is integrated over. Units of noise and mass cancel.
double StaticError(double noise, double mass, double reach) {
  const int r = std::max(1, static_cast<int>(std::lround(reach)));
  double sx2 = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy <= r * r) sx2 += dx * dx;
    }
  }
  return mass > 0 ? noise * std::sqrt(sx2) / mass : std::numeric_limits<double>::quiet_NaN();
}

// Per-thread buffers reused across frames: fresh multi-megabyte images each frame cost more in
// page faults than the filtering itself.
struct Workspace {
  cv::Mat sub, smooth;
  std::vector<float> sample;
  std::vector<std::pair<int, int>> candidates;
  std::vector<char> is_weak;
  std::vector<std::vector<int>> separate;
  std::vector<double> hint_len, hint_angle;  // per candidate: an oriented filter's streak (0: none)
};

// Squared distance of the point (dx, dy), relative to a segment's centre, from the segment of
// half-length h along the unit axis (ct, st).
double SegmentDistance2(double dx, double dy, double ct, double st, double h) {
  const double along = std::clamp(dx * ct + dy * st, -h, h);
  const double ex = dx - along * ct, ey = dy - along * st;
  return ex * ex + ey * ey;
}

// Candidates from the maxima of the smoothed image: pixels at least `thr` that are a maximum of
// their 3 x 3 neighbourhood (a grey dilation tested only where the threshold is passed), at least
// `margin` from the frame edge (the first and last rows and columns take the bounds-checked
// test), in raster order; with trackpy's `separation` (> 0), of candidates closer than it only
// the brightest in the smoothed image (ties: the first in raster order) is kept.
void MaximaCandidates(const cv::Mat& smooth, float thr, int margin, double separation_px,
                      std::vector<std::pair<int, int>>* out) {
  std::vector<std::pair<int, int>>& candidates = *out;
  auto border_max = [&](int r, int c) {
    const float v = smooth.at<float>(r, c);
    if (v < thr) return false;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        const int rr = r + dr, cc = c + dc;
        if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= smooth.rows || cc >= smooth.cols) {
          continue;
        }
        const float u = smooth.at<float>(rr, cc);
        if (u > v || (dr == 0 && dc == -1 && u >= v)) return false;  // plateau: first only
      }
    }
    return true;
  };
  for (int r = margin; r < smooth.rows - margin; ++r) {
    if (r == 0 || r == smooth.rows - 1) {
      for (int c = margin; c < smooth.cols - margin; ++c) {
        if (border_max(r, c)) candidates.emplace_back(r, c);
      }
      continue;
    }
    const float* up = smooth.ptr<float>(r - 1);
    const float* s = smooth.ptr<float>(r);
    const float* dn = smooth.ptr<float>(r + 1);
    if (margin == 0 && border_max(r, 0)) candidates.emplace_back(r, 0);
    for (int c = std::max(margin, 1); c < smooth.cols - std::max(margin, 1); ++c) {
      const float v = s[c];
      if (v < thr) continue;
      if (v < s[c + 1] || v < up[c - 1] || v < up[c] || v < up[c + 1] || v < dn[c - 1] ||
          v < dn[c] || v < dn[c + 1]) {
        continue;
      }
      // Plateaus: keep the first maximum only.
      if (s[c - 1] >= v) continue;
      candidates.emplace_back(r, c);
    }
    if (margin == 0 && smooth.cols > 1 && border_max(r, smooth.cols - 1)) {
      candidates.emplace_back(r, smooth.cols - 1);
    }
  }

  // trackpy's `separation`: of candidates closer than separation_px, only the brightest (in the
  // smoothed image; ties: the first in raster order) is kept.
  if (separation_px > 0) {
    const double sep2 = separation_px * separation_px;
    const int reach = static_cast<int>(std::ceil(separation_px));
    std::vector<char> drop(candidates.size(), 0);
    for (size_t i = 0; i < candidates.size(); ++i) {
      const auto [ri, ci] = candidates[i];
      const float vi = smooth.at<float>(ri, ci);
      for (size_t j = i + 1; j < candidates.size() && candidates[j].first - ri <= reach; ++j) {
        const auto [rj, cj] = candidates[j];
        const double d2 = static_cast<double>(rj - ri) * (rj - ri) + (cj - ci) * (cj - ci);
        if (d2 >= sep2) continue;
        if (smooth.at<float>(rj, cj) > vi) {
          drop[i] = 1;
        } else {
          drop[j] = 1;
        }
      }
    }
    size_t n = 0;
    for (size_t i = 0; i < candidates.size(); ++i) {
      if (!drop[i]) candidates[n++] = candidates[i];
    }
    candidates.resize(n);
  }
}

// Candidates at trackpy's features (tracking/trackpy_locate.h, its diameter by default the fit
// window of half-size `radius`), at their nearest pixels, in raster order.
void TrackpyCandidates(const cv::Mat& frame, const DetectorOptions& o, int radius,
                       std::vector<std::pair<int, int>>* out) {
  std::vector<std::pair<int, int>>& candidates = *out;
  TrackpyLocateOptions t;
  t.diameter = o.trackpy_diameter > 0 ? o.trackpy_diameter : 2 * radius + 1;
  t.minmass = o.trackpy_minmass;
  t.separation = o.separation_px;
  t.percentile = o.trackpy_percentile;
  t.full_scale = o.full_scale;
  for (const TrackpyFeature& f : TrackpyLocate(frame, t)) {
    const int r = std::clamp(static_cast<int>(std::lround(f.y)), 0, frame.rows - 1);
    const int c = std::clamp(static_cast<int>(std::lround(f.x)), 0, frame.cols - 1);
    candidates.emplace_back(r, c);
  }
  std::sort(candidates.begin(), candidates.end());
}

}  // namespace

core::Status DetectorOptions::Validate() const {
  using core::ErrorCode;
  if (!(spot_sigma_px > 0.2 && spot_sigma_px < 50)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.spot_sigma_px must be in (0.2, 50), got {}", spot_sigma_px);
  }
  if (!(threshold_sigma > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.threshold_sigma must be > 0");
  }
  if (!(weak_threshold_sigma == 0 ||
        (weak_threshold_sigma > 0 && weak_threshold_sigma < threshold_sigma))) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.weak_threshold_sigma must be 0 (off) or in (0, threshold_sigma = "
                      "{}), got {}",
                      threshold_sigma, weak_threshold_sigma);
  }
  if (!(max_size_px >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.max_size_px must be >= 0 (0: max(6, 3 spot sigmas)), got {}",
                      max_size_px);
  }
  if (!(separation_px >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.separation_px must be >= 0");
  }
  if (radius_px < 0)
    return core::Fail(ErrorCode::kInvalidArgument, "detect.radius_px must be >= 0");
  if (!(split_saddle >= 0 && split_saddle < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.split_saddle must be in [0, 1), got {}",
                      split_saddle);
  }
  if (edge_margin_px < -1) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.edge_margin_px must be >= 0 (or -1: the fit radius), got {}",
                      edge_margin_px);
  }
  if (!(streak_ecc >= 0 && streak_ecc < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.streak_ecc must be in [0, 1), got {}",
                      streak_ecc);
  }
  if (!(streak_noise_sigmas >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.streak_noise_sigmas must be >= 0");
  }
  if (!(min_streak_sigmas >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.min_streak_sigmas must be >= 0");
  }
  if (!(split_streak_chi2 > 0) || !(split_evidence >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.split_streak_chi2 must be > 0 and detect.split_evidence >= 0");
  }
  if (centroid_iterations < 1) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.centroid_iterations must be >= 1");
  }
  if (!(oriented_max_length_px >= 0) || oriented_angles < 1 || oriented_angles > 180) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.oriented_max_length_px must be >= 0 (0: off) and "
                      "detect.oriented_angles in [1, 180], got {} and {}",
                      oriented_max_length_px, oriented_angles);
  }
  if (candidates != "maxima" && candidates != "trackpy") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.candidates must be \"maxima\" or \"trackpy\", got \"{}\"",
                      candidates);
  }
  if (trackpy_diameter < 0 || (trackpy_diameter > 0 && trackpy_diameter % 2 == 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.trackpy_diameter must be odd (trackpy's rule), or 0 for the fit "
                      "window, got {}",
                      trackpy_diameter);
  }
  if (!(trackpy_percentile >= 0 && trackpy_percentile <= 100)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.trackpy_percentile must lie in [0, 100], got {}", trackpy_percentile);
  }
  return core::Ok();
}

std::vector<Detection> DetectGrains(const cv::Mat& frame, const cv::Mat& background, int index,
                                    const DetectorOptions& o, FrameNoise* noise_out) {
  thread_local Workspace ws;
  cv::Mat& sub = ws.sub;
  cv::Mat& smooth = ws.smooth;
  cv::subtract(frame, background, sub);
  cv::GaussianBlur(sub, smooth, cv::Size(0, 0), o.spot_sigma_px);
  // Noise of the smoothed image from a subsample (robust: median and MAD): every 4th pixel in
  // each direction, sparser on large frames so that ~16 000 values are sorted (the MAD's
  // relative standard error is then ~1 %).
  std::vector<float>& sample = ws.sample;
  const int stride =
      std::max(4, static_cast<int>(std::sqrt(static_cast<double>(smooth.total()) / 16384)));
  double med = 0;
  const double sigma_n = MadNoise(smooth, stride, &sample, &med);
  // Noise of the unsmoothed image (on the same subsample), for the fits' residuals.
  const double sigma_raw = MadNoise(sub, stride, &sample, nullptr);
  if (noise_out) *noise_out = {med, sigma_n, sigma_raw};
  auto fit_noise2 = [&](double a) { return FitNoise2(sigma_raw, a); };
  const double threshold = med + o.threshold_sigma * sigma_n;
  const double max_size = o.MaxSize();
  const int radius =
      o.radius_px > 0 ? o.radius_px : static_cast<int>(std::lround(2.5 * o.spot_sigma_px)) + 1;
  // Candidates (MaximaCandidates, or trackpy's: DetectorOptions::candidates), in raster order,
  // then refined independently (in parallel: the result does not depend on the thread count).
  std::vector<std::pair<int, int>>& candidates = ws.candidates;
  candidates.clear();
  // Candidates from the weak threshold where there is one (their detections flagged below).
  const float thr = static_cast<float>(
      o.weak_threshold_sigma > 0 ? med + o.weak_threshold_sigma * sigma_n : threshold);
  // Candidates at least edge_margin from the frame edge (default: the fit radius, so that every
  // window is whole; with a smaller margin the windows are clipped to the image).
  const int margin = o.edge_margin_px >= 0 ? o.edge_margin_px : radius;
  const int keep = std::min(margin, radius);  // refined centres must stay this far inside
  if (o.candidates == "trackpy") {
    TrackpyCandidates(frame, o, radius, &candidates);
  } else {
    MaximaCandidates(smooth, thr, margin, o.separation_px, &candidates);
  }
  // Streaks too faint for the spot threshold whose integrated signal passes it
  // (tracking/oriented_filter.h): each becomes a candidate with its filter's length and angle as
  // the streak's start, unless a spot candidate already lies on its segment (that one measures
  // the streak). Then all candidates in raster order again.
  std::vector<double>& hint_len = ws.hint_len;
  std::vector<double>& hint_angle = ws.hint_angle;
  hint_len.assign(candidates.size(), 0);
  hint_angle.assign(candidates.size(), 0);
  if (o.streaks && o.oriented_max_length_px > 0 && o.candidates == "maxima") {
    OrientedBank bank;
    bank.lengths_px = OrientedLengths(o.spot_sigma_px, o.oriented_max_length_px);
    bank.angles = o.oriented_angles;
    bank.spot_sigma_px = o.spot_sigma_px;
    const double thr_sigma =
        o.weak_threshold_sigma > 0 ? o.weak_threshold_sigma : o.threshold_sigma;
    const size_t n_spot = candidates.size();
    for (const OrientedCandidate& oc :
         OrientedCandidates(smooth, med, sigma_n, bank, thr_sigma, margin)) {
      const double th = oc.angle_deg * M_PI / 180, ct = std::cos(th), st = std::sin(th);
      const double h = 0.5 * oc.length_px;
      bool covered = false;
      for (size_t k = 0; k < n_spot && !covered; ++k) {
        const double dx = candidates[k].second - oc.col, dy = candidates[k].first - oc.row;
        if (std::fabs(dy) > h + radius || std::fabs(dx) > h + radius) continue;
        covered = SegmentDistance2(dx, dy, ct, st, h) < radius * radius;
      }
      if (covered) continue;
      candidates.emplace_back(oc.row, oc.col);
      hint_len.push_back(oc.length_px);
      hint_angle.push_back(oc.angle_deg);
    }
    if (candidates.size() > n_spot) {
      std::vector<size_t> order(candidates.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::sort(order.begin(), order.end(),
                [&](size_t a, size_t b) { return candidates[a] < candidates[b]; });
      std::vector<std::pair<int, int>> c2(order.size());
      std::vector<double> l2(order.size()), a2(order.size());
      for (size_t k = 0; k < order.size(); ++k) {
        c2[k] = candidates[order[k]];
        l2[k] = hint_len[order[k]];
        a2[k] = hint_angle[order[k]];
      }
      candidates.swap(c2);
      hint_len.swap(l2);
      hint_angle.swap(a2);
    }
  }
  // Weak candidates (below the main threshold; DetectorOptions::weak_threshold_sigma). A strong
  // candidate is measured as if they were not there: it takes no weak neighbour as separate
  // (below), and every strong detection comes before every weak one in the suppression, so the
  // strong detections are those of the same frame without a weak threshold.
  const float thr_strong = static_cast<float>(threshold);
  std::vector<char>& is_weak = ws.is_weak;
  is_weak.assign(candidates.size(), 0);
  if (o.weak_threshold_sigma > 0) {
    for (size_t k = 0; k < candidates.size(); ++k) {
      is_weak[k] = smooth.at<float>(candidates[k].first, candidates[k].second) < thr_strong;
    }
  }
  // Touching grains: two candidates closer than the fit window whose smoothed image dips between
  // them below split_saddle x the lower peak are distinct grains (along one streak the smoothed
  // image stays high between its maxima). Each then uses only the pixels nearer to itself than
  // to the other (a Voronoi split of the windows) in its centroid, moments and fit.
  std::vector<std::vector<int>>& separate = ws.separate;
  separate.assign(candidates.size(), {});
  if (o.split_saddle > 0) {
    const int reach = 2 * radius;
    for (size_t i = 0; i < candidates.size(); ++i) {
      const auto [ri, ci] = candidates[i];
      for (size_t j = i + 1; j < candidates.size() && candidates[j].first - ri <= reach; ++j) {
        const auto [rj, cj] = candidates[j];
        if (std::abs(cj - ci) > reach) continue;
        const float pi = smooth.at<float>(ri, ci), pj = smooth.at<float>(rj, cj);
        const int steps = std::max(std::abs(cj - ci), std::abs(rj - ri));
        float low = std::min(pi, pj);
        for (int k = 1; k < steps; ++k) {
          const int rr =
              static_cast<int>(std::lround(ri + (rj - ri) * static_cast<double>(k) / steps));
          const int cc =
              static_cast<int>(std::lround(ci + (cj - ci) * static_cast<double>(k) / steps));
          low = std::min(low, smooth.at<float>(rr, cc));
        }
        if (low < o.split_saddle * std::min(pi, pj)) {
          if (is_weak[i] || !is_weak[j]) separate[i].push_back(static_cast<int>(j));
          if (is_weak[j] || !is_weak[i]) separate[j].push_back(static_cast<int>(i));
        }
      }
    }
  }
  // Refines candidate k_cand into result[0] (and result[1] when its image is two grains'
  // streaks); returns the number of detections. `poor` (if given) is set when the single
  // detection's fit is doubtful: a round spot much wider than spot_sigma_px, or a streak whose
  // fit failed or left a residual above split_streak_chi2 x the noise. With `voronoi` false the
  // separate neighbours' pixels are used too; with `force_streak` the image is measured as a
  // streak however round it looks in the window.
  auto refine = [&](int k_cand, Detection* result, bool voronoi, bool force_streak,
                    bool* poor) -> int {
    const int r = candidates[k_cand].first, c = candidates[k_cand].second;
    if (poor) *poor = false;
    // Pixel (row, col) belongs to this grain unless it is nearer to a separate neighbour.
    static const std::vector<int> kNone;
    const std::vector<int>& others = voronoi ? separate[k_cand] : kNone;
    auto mine = [&](int row, int col) {
      const int d0 = (row - r) * (row - r) + (col - c) * (col - c);
      for (int q : others) {
        const int dr = row - candidates[q].first, dc = col - candidates[q].second;
        if (dr * dr + dc * dc < d0) return false;
      }
      return true;
    };
    const float* s = smooth.ptr<float>(r);
    Detection det;
    det.frame = index;
    det.signal = s[c];
    double x = c, y = r;
    for (int it = 0; it < o.centroid_iterations; ++it) {
      const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
      if (cx < keep || cy < keep || cx >= sub.cols - keep || cy >= sub.rows - keep) break;
      double m = 0, mx = 0, my = 0;
      for (int rr = std::max(-radius, -cy); rr <= std::min(radius, sub.rows - 1 - cy); ++rr) {
        const float* row = sub.ptr<float>(cy + rr);
        for (int cc = std::max(-radius, -cx); cc <= std::min(radius, sub.cols - 1 - cx); ++cc) {
          if (rr * rr + cc * cc > radius * radius || !mine(cy + rr, cx + cc)) continue;
          const double v = std::max(0.0f, row[cx + cc]);
          m += v;
          mx += v * (cx + cc);
          my += v * (cy + rr);
        }
      }
      if (m <= 0) break;
      const double nx = mx / m, ny = my / m;
      const bool done = std::fabs(nx - x) < 1e-3 && std::fabs(ny - y) < 1e-3;
      x = nx;
      y = ny;
      if (done) break;
    }
    const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
    if (cx < keep || cy < keep || cx >= sub.cols - keep || cy >= sub.rows - keep) return false;
    // The window around the refined centre, clipped to the image.
    const int wr0 = std::max(-radius, -cy), wr1 = std::min(radius, sub.rows - 1 - cy);
    const int wc0 = std::max(-radius, -cx), wc1 = std::min(radius, sub.cols - 1 - cx);
    // Moments in the window around the refined centre.
    double m = 0, raw = 0, sxx = 0, syy = 0, sxy = 0, sr4 = 0;
    int npix = 0;
    for (int rr = wr0; rr <= wr1; ++rr) {
      const float* row = sub.ptr<float>(cy + rr);
      const float* rawrow = frame.ptr<float>(cy + rr);
      for (int cc = wc0; cc <= wc1; ++cc) {
        if (rr * rr + cc * cc > radius * radius || !mine(cy + rr, cx + cc)) continue;
        const double v = row[cx + cc];
        const double dx = cx + cc - x, dy = cy + rr - y;
        m += v;
        raw += rawrow[cx + cc];
        const double vp = std::max(0.0, v);
        sxx += vp * dx * dx;
        syy += vp * dy * dy;
        sxy += vp * dx * dy;
        sr4 += (dx * dx + dy * dy) * (dx * dx + dy * dy);
        ++npix;
      }
    }
    if (m <= 0) return false;
    const double mp = std::max(m, 1e-12);
    const double ixx = sxx / mp, iyy = syy / mp, ixy = sxy / mp;
    const double tr = ixx + iyy, dif = std::sqrt((ixx - iyy) * (ixx - iyy) + 4 * ixy * ixy);
    det.mass = m;
    det.raw_mass = raw;
    det.size = std::sqrt(std::max(0.0, tr / 2));
    det.ecc = tr > 0 ? dif / tr : 0;
    // The eccentricity noise alone gives a round image: under pixel noise sigma_raw the two
    // components of (ixx - iyy, 2 ixy) / tr scatter with a combined rms of
    // sigma_raw sqrt(sum r^4) / sum(v r^2), so ecc is Rayleigh-distributed with that rms; an image
    // is elongated only beyond streak_noise_sigmas of it (at 2, one round spot in ~55 is looked
    // at again, where the grown window and the shortest streak decide).
    const double ecc_noise = tr > 0 ? sigma_raw * std::sqrt(sr4) / (tr * mp) : 1.0;
    det.ecc_sigmas = det.ecc / std::max(ecc_noise, 1e-12);
    const bool elongated =
        o.streaks && det.ecc > o.streak_ecc &&
        (o.streak_noise_sigmas == 0 || det.ecc > o.streak_noise_sigmas * ecc_noise);
    if (hint_len[k_cand] > 0 && !force_streak) {
      // An oriented filter's streak: too faint for the moments above 5 noise sigmas, so the
      // filter's centre, length and angle start the streak fit.
      x = c;
      y = r;
      det.streak_length = hint_len[k_cand];
      det.streak_angle = hint_angle[k_cand] >= 90 ? hint_angle[k_cand] - 180 : hint_angle[k_cand];
      det.size = o.spot_sigma_px;
    } else if (elongated || force_streak) {
      // Perhaps a streak (one longer than the window looks round in it): grow the window to
      // cover it and recompute centroid and moments from the smoothed image, using only pixels
      // above 5 noise sigmas. The smoothing widens the image by the same sigma in every
      // direction, so the difference of the two moments, and with it the length
      // sqrt(12 (l1 - l2)), is not changed by it, and the smoothed image's SNR is higher than the
      // raw one's (moments of the raw image above 2 raw-noise sigmas found 0.4 points less of
      // the fast preset's in-sheet grain-frames, seed 12). A streak when it is at least
      // min_streak_sigmas spot sigmas long; otherwise the round-window values stand.
      const double x_round = x, y_round = y, ecc_round = det.ecc, size_round = det.size;
      // (A weak candidate's peak may lie below 5 sigmas: its floor is the weak threshold.)
      const double floor_v =
          (is_weak[k_cand] ? std::min(5.0, o.weak_threshold_sigma) : 5.0) * sigma_n;
      double len = std::sqrt(std::max(0.0, 12 * 0.5 * dif));
      for (int it = 0; it < 6; ++it) {
        const int rr_max = radius + static_cast<int>(std::ceil(0.5 * len)) + 1;
        const int ccx = static_cast<int>(std::lround(x)), ccy = static_cast<int>(std::lround(y));
        // Raw moments of the pixels above the floor in the window, in one pass.
        double sm = 0, smx = 0, smy = 0, smxx = 0, smyy = 0, smxy = 0;
        for (int rr = -rr_max; rr <= rr_max; ++rr) {
          const int row_i = ccy + rr;
          if (row_i < 0 || row_i >= sub.rows) continue;
          const float* row = smooth.ptr<float>(row_i);
          for (int cc = -rr_max; cc <= rr_max; ++cc) {
            const int col_i = ccx + cc;
            if (col_i < 0 || col_i >= sub.cols || rr * rr + cc * cc > rr_max * rr_max ||
                !mine(row_i, col_i)) {
              continue;
            }
            const double v = row[col_i];
            if (v < floor_v) continue;
            const double dx = cc, dy = rr;  // relative to the window centre (precision)
            sm += v;
            smx += v * dx;
            smy += v * dy;
            smxx += v * dx * dx;
            smyy += v * dy * dy;
            smxy += v * dx * dy;
          }
        }
        if (sm <= 0) break;
        const double mx = smx / sm, my = smy / sm;
        x = ccx + mx;
        y = ccy + my;
        const double qxx = smxx / sm - mx * mx;
        const double qyy = smyy / sm - my * my;
        const double qxy = smxy / sm - mx * my;
        const double t2 = qxx + qyy;
        const double d2 = std::sqrt((qxx - qyy) * (qxx - qyy) + 4 * qxy * qxy);
        const double new_len = std::sqrt(std::max(0.0, 12 * d2));  // 12 (l1 - l2)
        det.ecc = t2 > 0 ? d2 / t2 : 0;
        // Across the streak, less the smoothing's sigma^2.
        det.size = std::sqrt(std::max(0.0, 0.5 * (t2 - d2) - o.spot_sigma_px * o.spot_sigma_px));
        det.streak_angle = 0.5 * std::atan2(2 * qxy, qxx - qyy) * 180 / M_PI;
        const bool converged = std::fabs(new_len - len) < 0.05;
        len = new_len;
        if (converged) break;
      }
      if (len >= o.min_streak_sigmas * o.spot_sigma_px) {
        det.streak_length = len;
      } else {
        x = x_round;
        y = y_round;
        det.ecc = ecc_round;
        det.size = size_round;
        det.streak_angle = 0;
      }
    }
    double p[5] = {x, y, std::max<double>(s[c], 1e-6) * 2, o.spot_sigma_px, 0.0};
    if (o.gaussian_fit && det.streak_length == 0) {
      const int w = wc1 - wc0 + 1, h = wr1 - wr0 + 1, c0 = cx + wc0, r0 = cy + wr0;
      thread_local std::vector<unsigned char> use;
      use.assign(static_cast<size_t>(w) * h, 1);
      double data2 = 0;  // scale of the cost, for a relative stopping rule
      int used = 0;
      for (int rr = 0; rr < h; ++rr) {
        const float* row = sub.ptr<float>(r0 + rr);
        for (int cc = 0; cc < w; ++cc) {
          if (!others.empty() && !mine(r0 + rr, c0 + cc)) {
            use[rr * w + cc] = 0;
            continue;
          }
          data2 += row[c0 + cc] * row[c0 + cc];
          ++used;
        }
      }
      SmallLmOptions lm;  // Fit's settings
      lm.max_num_iterations = 25;
      lm.function_tolerance = 1e-5 * std::max(data2, 1e-30);
      lm.gradient_tolerance = 1e-14 * std::max(data2, 1e-30);
      const double final_cost = SolveSmallLm(
          GaussianSpotCost(&sub, c0, r0, w, h, others.empty() ? nullptr : &use), lm, p);
      const bool sane = std::isfinite(final_cost) && std::fabs(p[0] - x) < 1.5 &&
                        std::fabs(p[1] - y) < 1.5 && p[2] > 0 && p[3] > 0.2 && p[3] < 3 * radius;
      // Poor: the fit failed, is much wider than a grain, or leaves more than split_streak_chi2
      // x the noise (as for streaks below): perhaps a piece of two streaks side by side.
      if (poor && (!sane || p[3] > 1.5 * o.spot_sigma_px ||
                   2 * final_cost > o.split_streak_chi2 * used * fit_noise2(p[2]))) {
        *poor = true;
      }
      if (sane) {
        x = p[0];
        y = p[1];
        det.amplitude = p[2];
        det.sigma_fit = p[3];
        det.fit_rms = std::sqrt(2 * final_cost / std::max(used, 1));
      }
    } else if (o.gaussian_fit && det.streak_length > 0) {
      // A streak: least-squares fit of the Gaussian streak, started from the moments, over the
      // pixels within 3 spot sigmas (+1 px) of the segment.
      const double len = det.streak_length, th = det.streak_angle * M_PI / 180;
      const double ct = std::cos(th), st = std::sin(th);
      const int half = radius + static_cast<int>(std::ceil(0.5 * len)) + 1;
      const int ccx = static_cast<int>(std::lround(x)), ccy = static_cast<int>(std::lround(y));
      const int c0 = std::max(0, ccx - half), c1 = std::min(sub.cols - 1, ccx + half);
      const int r0 = std::max(0, ccy - half), r1 = std::min(sub.rows - 1, ccy + half);
      // (Measured over the whole image, as wide as the moments found it: two streaks side by side.)
      const double reach =
          3 * (voronoi ? o.spot_sigma_px : std::max(o.spot_sigma_px, det.size)) + 1;
      thread_local std::vector<StreakPixel> pixels;
      pixels.clear();
      double data2 = 0, peak = 0;
      for (int rr = r0; rr <= r1; ++rr) {
        const float* row = sub.ptr<float>(rr);
        for (int cc = c0; cc <= c1; ++cc) {
          const double dx = cc - x, dy = rr - y;
          const double l = std::clamp(dx * ct + dy * st, -0.5 * len, 0.5 * len);
          if (std::hypot(dx - l * ct, dy - l * st) > reach || !mine(rr, cc)) continue;
          pixels.push_back({static_cast<double>(cc), static_cast<double>(rr), row[cc]});
          data2 += row[cc] * row[cc];
          peak = std::max(peak, static_cast<double>(row[cc]));
        }
      }
      const int used = static_cast<int>(pixels.size());
      double q[7] = {x, y, std::max(peak, 1e-6), o.spot_sigma_px, len, th, 0.0};
      const double final_cost = Fit(GaussianStreakCost(&pixels), data2, 1e-5, 30, q);
      const bool sane = std::isfinite(final_cost) &&
                        std::hypot(q[0] - x, q[1] - y) < 0.5 * len + 1.5 && q[2] > 0 &&
                        q[3] > 0.2 && q[3] < 3 * radius && std::fabs(q[4]) < 2 * len + 2 * half;
      if (sane) {
        x = q[0];
        y = q[1];
        det.amplitude = q[2];
        det.sigma_fit = q[3];
        det.streak_length = std::fabs(q[4]);
        det.streak_angle = SegmentAngleDeg(q[5]);
        det.fit_rms = std::sqrt(2 * final_cost / std::max(used, 1));
      }
      // Two grains' streaks? Where the single streak fits badly: its residual above
      // split_streak_chi2 x fit_noise2, or its fit failed (two ridges side
      // by side, with a valley along the moments' axis; then compared with no grain at all).
      const double floor2 = fit_noise2(sane ? q[2] : std::max(peak, 1e-6));
      // Poor beyond the noise: chi^2 above its mean n by 5 of its sd sqrt(2 n), or above
      // split_streak_chi2 x n (dim images of two grains are not fitted poorly by much more than
      // the noise, bright ones by far more).
      auto poor_fit = [&](double cost, double noise2) {
        return 2 * cost >
               std::min(o.split_streak_chi2 * used, used + 5 * std::sqrt(2.0 * used)) * noise2;
      };
      bool bad_fit = !sane || poor_fit(final_cost, floor2);
      // The best one-grain model: where the Gaussian streak fits badly, a flat-topped streak
      // (a disc's image swept along its path, FlatStreakCost) is fitted too, and kept as the
      // detection where it fits better (its width the second moment across, sqrt(s^2 + a^2)).
      double cost_one = sane ? final_cost : 0.5 * data2;
      double q_one[7] = {x, y, std::max(peak, 1e-6), o.spot_sigma_px, len, th, 0.0};
      if (sane) std::copy(q, q + 7, q_one);
      if (bad_fit && o.flat_grains && used > 8) {
        double f[8] = {q_one[0], q_one[1], q_one[2], q_one[3],
                       q_one[4], q_one[5], q_one[6], M_PI / 2};
        const double cost_flat = Fit(FlatStreakCost(&pixels), data2, 1e-5, 30, f);
        const bool flat_sane = std::isfinite(cost_flat) && cost_flat < cost_one &&
                               std::hypot(f[0] - x, f[1] - y) < 0.5 * len + 1.5 && f[2] > 0 &&
                               f[3] > 0.2 && f[3] < 3 * radius &&
                               std::fabs(f[4]) < 2 * len + 2 * half;
        if (flat_sane) {
          cost_one = cost_flat;
          std::copy(f, f + 7, q_one);
          const double a = FlatStreakCost::Offset(f[3], f[7]);
          x = f[0];
          y = f[1];
          det.amplitude = f[2];
          det.sigma_fit = std::sqrt(f[3] * f[3] + a * a);
          det.streak_length = std::fabs(f[4]);
          det.streak_angle = SegmentAngleDeg(f[5]);
          det.fit_rms = std::sqrt(2 * cost_flat / std::max(used, 1));
          bad_fit = poor_fit(cost_flat, fit_noise2(f[2]));
        }
      }
      if (poor && bad_fit) *poor = true;
      if (o.split_evidence > 0 && used > 24 && bad_fit) {
        Detection pair[2];
        if (SplitStreak(pixels, q_one, cost_one, floor2, o, radius, det, pair)) {
          int kept_pair = 0;
          bool owned = true;  // both centres on this candidate's pixels, not a neighbour's
          for (Detection& e : pair) {
            const int ex = static_cast<int>(std::lround(e.x)),
                      ey = static_cast<int>(std::lround(e.y));
            if (e.x < 0 || e.y < 0 || e.x > sub.cols - 1 || e.y > sub.rows - 1) continue;
            if (!mine(ey, ex)) owned = false;
            e.signal = smooth.at<float>(ey, ex);
            e.ep = StaticError(sigma_raw, e.mass, radius + 0.5 * e.streak_length);
            if (e.mass < o.min_mass || e.size > max_size) continue;
            result[kept_pair++] = e;
          }
          if (owned && kept_pair > 0) return kept_pair;
        }
      }
    }
    // A grain whose centre lies outside the frame (only its flank is in view) is not reported.
    if (x < 0 || y < 0 || x > sub.cols - 1 || y > sub.rows - 1) return 0;
    det.x = x;
    det.y = y;
    if (det.amplitude == 0) {
      det.amplitude = s[c];
      det.sigma_fit = det.size;
    }
    det.ep = StaticError(sigma_raw, det.mass, radius + 0.5 * det.streak_length);
    if (det.mass < o.min_mass || det.size > max_size ||
        det.fit_rms > o.max_fit_rms * std::max(det.amplitude, 1e-12)) {
      return 0;
    }
    *result = det;
    return 1;
  };
  std::vector<std::array<Detection, 2>> refined(candidates.size());
  std::vector<char> count(candidates.size(), 0);
#pragma omp parallel for schedule(dynamic, 16)
  for (size_t k = 0; k < candidates.size(); ++k) {
    bool poor = false;
    count[k] =
        static_cast<char>(refine(static_cast<int>(k), refined[k].data(), true, false, &poor));
    // Two streaks side by side look round in the window (its radius cuts them short while they
    // are wide across: a round fit that is poor), or hold several maxima alternating between the
    // two ridges, found separate (their Voronoi cells then cut across both streaks: a streak
    // with separate neighbours). There the split of two streaks measured over the whole image
    // replaces the detection. (A streak without separate neighbours has had its split tried on
    // the same pixels; round grains touching are split well by their Voronoi cells. Retrying
    // them, or streaks whose separate neighbours lie beyond their ends, cost the benchmark
    // frame 1.5x more detector time and found no more streaks in the tests.)
    const bool round = count[k] == 0 || refined[k][0].streak_length == 0;
    bool beside = false;  // a separate neighbour beside the streak, not beyond its ends
    if (!round) {
      const Detection& d = refined[k][0];
      const double th = d.streak_angle * M_PI / 180, ct = std::cos(th), st = std::sin(th);
      for (int q : separate[k]) {
        const double dx = candidates[q].second - d.x, dy = candidates[q].first - d.y;
        beside = beside || (std::fabs(dx * ct + dy * st) < 0.5 * d.streak_length &&
                            std::fabs(-dx * st + dy * ct) > 1.5 * d.sigma_fit);
      }
    }
    if (((poor && round) || beside) && count[k] <= 1 && o.split_evidence > 0 && o.streaks) {
      std::array<Detection, 2> pair;
      if (refine(static_cast<int>(k), pair.data(), false, true, nullptr) == 2) {
        refined[k] = pair;
        count[k] = 2;
      }
    }
  }
  // Split streaks first in the suppression below, brightest pair first: where one candidate's
  // image was found to be two grains, another candidate's single streak over the same image must
  // not hide them. The two streaks of one split (which may cross) never suppress each other.
  // Weak candidates' detections (flagged) follow all strong ones, in the same order.
  std::vector<int> order_split, order_single, weak_split, weak_single;
  for (size_t k = 0; k < candidates.size(); ++k) {
    for (int e = 0; e < count[k]; ++e) refined[k][e].weak = is_weak[k];
    if (count[k] == 2) (is_weak[k] ? weak_split : order_split).push_back(static_cast<int>(k));
    if (count[k] == 1) (is_weak[k] ? weak_single : order_single).push_back(static_cast<int>(k));
  }
  auto brightest = [&](int k) {
    return count[k] == 2 ? std::max(refined[k][0].signal, refined[k][1].signal)
                         : refined[k][0].signal;
  };
  for (std::vector<int>* v : {&order_split, &order_single, &weak_split, &weak_single}) {
    std::stable_sort(v->begin(), v->end(),
                     [&](int a, int b) { return brightest(a) > brightest(b); });
  }
  std::vector<Detection> out;
  std::vector<int> group;  // the split's candidate, -1 for a single detection
  for (const std::vector<int>* v : {&order_split, &order_single, &weak_split, &weak_single}) {
    for (int k : *v) {
      for (int e = 0; e < count[k]; ++e) {
        out.push_back(refined[k][e]);
        group.push_back(count[k] == 2 ? k : -1);
      }
    }
  }
  // Non-maximum suppression: one detection per image, also along a streak (whose smoothed image
  // can hold several maxima). A detection is dropped when its centre lies on the image of a kept
  // one (within `near` of the kept one's segment) or the kept one's centre lies on its image.
  // (A radius of the window plus both half-lengths around the centre also dropped grains flying
  // beside a streak: 0.7 points of the fast preset's in-sheet grain-frames.)
  std::vector<Detection> kept;
  std::vector<int> kept_group;
  kept.reserve(out.size());
  const double near = std::max(0.5 * radius, 1.5 * o.spot_sigma_px);
  auto on_image = [&](const Detection& seg, const Detection& p) {
    const double th = seg.streak_angle * M_PI / 180;
    return SegmentDistance2(p.x - seg.x, p.y - seg.y, std::cos(th), std::sin(th),
                            0.5 * seg.streak_length) < near * near;
  };
  for (size_t i = 0; i < out.size(); ++i) {
    const Detection& d = out[i];
    bool suppressed = false;
    for (size_t j = 0; j < kept.size(); ++j) {
      const Detection& k = kept[j];
      if (group[i] >= 0 && kept_group[j] == group[i]) continue;
      // Neither centre can lie on the other's image when they are farther apart than the longer
      // half-length plus `near` (the cheap test first: most pairs are far apart).
      const double reach = 0.5 * std::max(k.streak_length, d.streak_length) + near;
      if ((d.x - k.x) * (d.x - k.x) + (d.y - k.y) * (d.y - k.y) >= reach * reach) continue;
      if (on_image(k, d) || on_image(d, k)) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) {
      kept.push_back(d);
      kept_group.push_back(group[i]);
    }
  }
  std::sort(kept.begin(), kept.end(), [](const Detection& a, const Detection& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return kept;
}

double FitNoise2(double raw_sigma, double amplitude) {
  return raw_sigma * raw_sigma + kGaussianMismatch2 * amplitude * amplitude;
}

double RadiusOfGyration(const Detection& d) {
  const double s = d.sigma_fit > 0 ? d.sigma_fit : d.size;
  return std::sqrt(2 * s * s + d.streak_length * d.streak_length / 12);
}

core::Table DetectionsTable(const std::vector<Detection>& d, double full_scale) {
  const double fs = full_scale;
  core::Table t;
  auto add = [&](const char* name, const char* unit, bool integer, auto get) {
    auto& v = t.AddColumn(name, unit, integer).values;
    v.reserve(d.size());
    for (const Detection& x : d) v.push_back(get(x));
  };
  add("frame", "frame", true, [](const Detection& x) { return x.frame; });
  add("x", "px", false, [](const Detection& x) { return x.x; });
  add("y", "px", false, [](const Detection& x) { return x.y; });
  add("mass", "counts", false, [&](const Detection& x) { return fs * x.mass; });
  add("size", "px", false, [](const Detection& x) { return RadiusOfGyration(x); });
  add("ecc", "1", false, [](const Detection& x) { return x.ecc; });
  add("signal", "counts", false, [&](const Detection& x) { return fs * x.signal; });
  add("raw_mass", "counts", false, [&](const Detection& x) { return fs * x.raw_mass; });
  add("ep", "px", false, [](const Detection& x) { return x.ep; });
  add("amplitude", "counts", false, [&](const Detection& x) { return fs * x.amplitude; });
  add("sigma_fit", "px", false, [](const Detection& x) { return x.sigma_fit; });
  add("streak_length", "px", false, [](const Detection& x) { return x.streak_length; });
  add("streak_angle", "deg", false, [](const Detection& x) { return x.streak_angle; });
  add("fit_rms", "counts", false, [&](const Detection& x) { return fs * x.fit_rms; });
  add("weak", "1", true, [](const Detection& x) { return x.weak ? 1 : 0; });
  return t;
}

core::Result<std::vector<Detection>> DetectionsFromTable(const core::Table& t,
                                                         const std::string& name) {
  for (const char* c : {"frame", "x", "y"}) {
    if (!t.Has(c)) {
      return core::Fail(core::ErrorCode::kData,
                        "{}: no '{}' column (detections need frame, x, y; optional mass, "
                        "streak_length, streak_angle, weak)",
                        name, c);
    }
  }
  auto column = [&](const char* c) -> const std::vector<double>* {
    return t.Has(c) ? &t.Get(c).values : nullptr;
  };
  // The columns DetectionsTable writes as they are (in counts where it scales by full scale).
  struct Field {
    const char* name;
    double Detection::*member;
  };
  static const Field kFields[] = {
      {"x", &Detection::x},
      {"y", &Detection::y},
      {"mass", &Detection::mass},
      {"ecc", &Detection::ecc},
      {"signal", &Detection::signal},
      {"raw_mass", &Detection::raw_mass},
      {"ep", &Detection::ep},
      {"amplitude", &Detection::amplitude},
      {"sigma_fit", &Detection::sigma_fit},
      {"streak_length", &Detection::streak_length},
      {"streak_angle", &Detection::streak_angle},
      {"fit_rms", &Detection::fit_rms},
  };
  std::vector<const std::vector<double>*> cols;
  for (const Field& f : kFields) cols.push_back(column(f.name));
  const std::vector<double>& frame = t.Get("frame").values;
  const std::vector<double>* size = column("size");
  const std::vector<double>* weak = column("weak");
  std::vector<Detection> out(frame.size());
  for (size_t i = 0; i < frame.size(); ++i) {
    const double f = frame[i];
    if (!(f >= 0) || f != std::floor(f) || f > 1e9) {
      return core::Fail(
          core::ErrorCode::kData,
          "{}: row {} (counting from 1): frame must be a non-negative integer, got {}", name, i + 1,
          f);
    }
    Detection& d = out[i];
    d.frame = static_cast<int>(f);
    for (size_t k = 0; k < cols.size(); ++k) {
      if (cols[k] != nullptr) d.*kFields[k].member = (*cols[k])[i];
    }
    if (!std::isfinite(d.x) || !std::isfinite(d.y)) {
      return core::Fail(core::ErrorCode::kData,
                        "{}: row {} (counting from 1): x and y must be finite", name, i + 1);
    }
    // The table's size is the radius of gyration (RadiusOfGyration); the width it implies.
    if (size != nullptr) {
      const double rg = (*size)[i];
      d.size = std::sqrt(std::max(0.0, 0.5 * (rg * rg - d.streak_length * d.streak_length / 12)));
    }
    if (weak != nullptr) d.weak = (*weak)[i] != 0;
  }
  return out;
}

}  // namespace splash::tracking
