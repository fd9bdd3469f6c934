// CandidateRefiner (tracking/detector_stages.h): one candidate to one detection (or two split
// streaks), in stages: iterative centroid, moments of the window, the streak window grown along
// an elongated image, then the Gaussian spot fit or the streak fit (Gaussian, flat-topped, a
// pair), then the final filters.
#include <algorithm>
#include <cmath>

#include "tracking/detector_stages.h"
#include "tracking/segment_geometry.h"
#include "tracking/small_lm.h"

namespace splash::tracking::detector_internal {

// What the stages of one candidate's refinement pass on.
struct CandidateRefiner::State {
  int k = 0, r = 0, c = 0;                   // the candidate and its pixel (row, col)
  const std::vector<int>* others = nullptr;  // separate neighbours whose pixels are not its own
  Detection det;
  double x = 0, y = 0;                     // the centre so far, px
  int cx = 0, cy = 0;                      // the window's centre pixel (after the centroid)
  int wr0 = 0, wr1 = 0, wc0 = 0, wc1 = 0;  // the window, relative to (cy, cx), clipped
  double dif = 0;        // sqrt((ixx - iyy)^2 + 4 ixy^2) of the window's second moments, px^2
  double ecc_noise = 0;  // the eccentricity's rms under pixel noise alone (WindowMoments)
};

CandidateRefiner::CandidateRefiner(const cv::Mat& frame, const cv::Mat& sub, const cv::Mat& smooth,
                                   const FrameNoise& noise, const Candidates& candidates,
                                   const DetectorOptions& o, int index, int radius, int keep)
    : frame_(frame),
      sub_(sub),
      smooth_(smooth),
      noise_(noise),
      c_(candidates),
      o_(o),
      index_(index),
      radius_(radius),
      keep_(keep),
      max_size_(o.MaxSize()) {}

bool CandidateRefiner::Mine(const State& st, int row, int col) const {
  const int d0 = (row - st.r) * (row - st.r) + (col - st.c) * (col - st.c);
  for (int q : *st.others) {
    const int dr = row - c_.pos[q].first, dc = col - c_.pos[q].second;
    if (dr * dr + dc * dc < d0) return false;
  }
  return true;
}

bool CandidateRefiner::Inside(int cx, int cy) const {
  return !(cx < keep_ || cy < keep_ || cx >= sub_.cols - keep_ || cy >= sub_.rows - keep_);
}

int CandidateRefiner::Refine(int k, Detection* result, bool voronoi, bool force_streak,
                             bool* poor) const {
  static const std::vector<int> kNone;
  State st;
  st.k = k;
  st.r = c_.pos[k].first;
  st.c = c_.pos[k].second;
  st.others = voronoi ? &c_.separate[k] : &kNone;
  if (poor) *poor = false;
  st.det.frame = index_;
  st.det.signal = smooth_.ptr<float>(st.r)[st.c];
  st.x = st.c;
  st.y = st.r;
  Centroid(&st);
  st.cx = static_cast<int>(std::lround(st.x));
  st.cy = static_cast<int>(std::lround(st.y));
  if (!Inside(st.cx, st.cy)) return 0;
  if (!WindowMoments(&st)) return 0;
  Detection& det = st.det;
  const bool elongated =
      o_.streaks && det.ecc > o_.streak_ecc &&
      (o_.streak_noise_sigmas == 0 || det.ecc > o_.streak_noise_sigmas * st.ecc_noise);
  if (c_.hint_len[k] > 0 && !force_streak) {
    // An oriented filter's streak: too faint for the moments above 5 noise sigmas, so the
    // filter's centre, length and angle start the streak fit.
    st.x = st.c;
    st.y = st.r;
    det.streak_length = c_.hint_len[k];
    det.streak_angle = c_.hint_angle[k] >= 90 ? c_.hint_angle[k] - 180 : c_.hint_angle[k];
    det.size = o_.spot_sigma_px;
  } else if (elongated || force_streak) {
    StreakMoments(&st);
  }
  if (o_.gaussian_fit && det.streak_length == 0) {
    FitSpot(&st, poor);
  } else if (o_.gaussian_fit && det.streak_length > 0) {
    const int pair = FitStreak(&st, voronoi, poor, result);
    if (pair > 0) return pair;
  }
  return Finish(&st, result);
}

void CandidateRefiner::Centroid(State* st) const {
  double& x = st->x;
  double& y = st->y;
  for (int it = 0; it < o_.centroid_iterations; ++it) {
    const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
    if (!Inside(cx, cy)) break;
    double m = 0, mx = 0, my = 0;
    for (int rr = std::max(-radius_, -cy); rr <= std::min(radius_, sub_.rows - 1 - cy); ++rr) {
      const float* row = sub_.ptr<float>(cy + rr);
      for (int cc = std::max(-radius_, -cx); cc <= std::min(radius_, sub_.cols - 1 - cx); ++cc) {
        if (rr * rr + cc * cc > radius_ * radius_ || !Mine(*st, cy + rr, cx + cc)) continue;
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
}

bool CandidateRefiner::WindowMoments(State* st) const {
  const int cx = st->cx, cy = st->cy;
  const double x = st->x, y = st->y;
  // The window around the refined centre, clipped to the image.
  st->wr0 = std::max(-radius_, -cy);
  st->wr1 = std::min(radius_, sub_.rows - 1 - cy);
  st->wc0 = std::max(-radius_, -cx);
  st->wc1 = std::min(radius_, sub_.cols - 1 - cx);
  double m = 0, raw = 0, sxx = 0, syy = 0, sxy = 0, sr4 = 0;
  for (int rr = st->wr0; rr <= st->wr1; ++rr) {
    const float* row = sub_.ptr<float>(cy + rr);
    const float* rawrow = frame_.ptr<float>(cy + rr);
    for (int cc = st->wc0; cc <= st->wc1; ++cc) {
      if (rr * rr + cc * cc > radius_ * radius_ || !Mine(*st, cy + rr, cx + cc)) continue;
      const double v = row[cx + cc];
      const double dx = cx + cc - x, dy = cy + rr - y;
      m += v;
      raw += rawrow[cx + cc];
      const double vp = std::max(0.0, v);
      sxx += vp * dx * dx;
      syy += vp * dy * dy;
      sxy += vp * dx * dy;
      sr4 += (dx * dx + dy * dy) * (dx * dx + dy * dy);
    }
  }
  if (m <= 0) return false;
  const double mp = std::max(m, 1e-12);
  const double ixx = sxx / mp, iyy = syy / mp, ixy = sxy / mp;
  const double tr = ixx + iyy, dif = std::sqrt((ixx - iyy) * (ixx - iyy) + 4 * ixy * ixy);
  Detection& det = st->det;
  det.mass = m;
  det.raw_mass = raw;
  det.size = std::sqrt(std::max(0.0, tr / 2));
  det.ecc = tr > 0 ? dif / tr : 0;
  st->dif = dif;
  // The eccentricity noise alone gives a round image: under pixel noise sigma_raw the two
  // components of (ixx - iyy, 2 ixy) / tr scatter with a combined rms of
  // sigma_raw sqrt(sum r^4) / sum(v r^2), so ecc is Rayleigh-distributed with that rms; an image
  // is elongated only beyond streak_noise_sigmas of it (at 2, one round spot in ~55 is looked
  // at again, where the grown window and the shortest streak decide).
  st->ecc_noise = tr > 0 ? noise_.raw_sigma * std::sqrt(sr4) / (tr * mp) : 1.0;
  det.ecc_sigmas = det.ecc / std::max(st->ecc_noise, 1e-12);
  return true;
}

// Perhaps a streak (one longer than the window looks round in it): grow the window to cover it
// and recompute centroid and moments from the smoothed image, using only pixels above 5 noise
// sigmas. The smoothing widens the image by the same sigma in every direction, so the difference
// of the two moments, and with it the length sqrt(12 (l1 - l2)), is not changed by it, and the
// smoothed image's SNR is higher than the raw one's (moments of the raw image above 2 raw-noise
// sigmas found 0.4 points less of the fast preset's in-sheet grain-frames, seed 12). A streak when
// it is at least min_streak_sigmas spot sigmas long; otherwise the round-window values stand.
void CandidateRefiner::StreakMoments(State* st) const {
  double& x = st->x;
  double& y = st->y;
  Detection& det = st->det;
  const double x_round = x, y_round = y, ecc_round = det.ecc, size_round = det.size;
  // (A weak candidate's peak may lie below 5 sigmas: its floor is the weak threshold.)
  const double floor_v =
      (c_.is_weak[st->k] ? std::min(5.0, o_.weak_threshold_sigma) : 5.0) * noise_.sigma;
  double len = std::sqrt(std::max(0.0, 12 * 0.5 * st->dif));
  for (int it = 0; it < 6; ++it) {
    const int rr_max = radius_ + static_cast<int>(std::ceil(0.5 * len)) + 1;
    const int ccx = static_cast<int>(std::lround(x)), ccy = static_cast<int>(std::lround(y));
    // Raw moments of the pixels above the floor in the window, in one pass.
    double sm = 0, smx = 0, smy = 0, smxx = 0, smyy = 0, smxy = 0;
    for (int rr = -rr_max; rr <= rr_max; ++rr) {
      const int row_i = ccy + rr;
      if (row_i < 0 || row_i >= sub_.rows) continue;
      const float* row = smooth_.ptr<float>(row_i);
      for (int cc = -rr_max; cc <= rr_max; ++cc) {
        const int col_i = ccx + cc;
        if (col_i < 0 || col_i >= sub_.cols || rr * rr + cc * cc > rr_max * rr_max ||
            !Mine(*st, row_i, col_i)) {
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
    det.size = std::sqrt(std::max(0.0, 0.5 * (t2 - d2) - o_.spot_sigma_px * o_.spot_sigma_px));
    det.streak_angle = 0.5 * std::atan2(2 * qxy, qxx - qyy) * 180 / M_PI;
    const bool converged = std::fabs(new_len - len) < 0.05;
    len = new_len;
    if (converged) break;
  }
  if (len >= o_.min_streak_sigmas * o_.spot_sigma_px) {
    det.streak_length = len;
  } else {
    x = x_round;
    y = y_round;
    det.ecc = ecc_round;
    det.size = size_round;
    det.streak_angle = 0;
  }
}

void CandidateRefiner::FitSpot(State* st, bool* poor) const {
  double& x = st->x;
  double& y = st->y;
  Detection& det = st->det;
  const float signal = smooth_.ptr<float>(st->r)[st->c];
  double p[5] = {x, y, std::max<double>(signal, 1e-6) * 2, o_.spot_sigma_px, 0.0};
  const int w = st->wc1 - st->wc0 + 1, h = st->wr1 - st->wr0 + 1;
  const int c0 = st->cx + st->wc0, r0 = st->cy + st->wr0;
  const bool all_mine = st->others->empty();
  thread_local std::vector<unsigned char> use;
  use.assign(static_cast<size_t>(w) * h, 1);
  double data2 = 0;  // scale of the cost, for a relative stopping rule
  int used = 0;
  for (int rr = 0; rr < h; ++rr) {
    const float* row = sub_.ptr<float>(r0 + rr);
    for (int cc = 0; cc < w; ++cc) {
      if (!all_mine && !Mine(*st, r0 + rr, c0 + cc)) {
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
  const double final_cost =
      SolveSmallLm(GaussianSpotCost(&sub_, c0, r0, w, h, all_mine ? nullptr : &use), lm, p);
  const bool sane = std::isfinite(final_cost) && std::fabs(p[0] - x) < 1.5 &&
                    std::fabs(p[1] - y) < 1.5 && p[2] > 0 && p[3] > 0.2 && p[3] < 3 * radius_;
  // Poor: the fit failed, is much wider than a grain, or leaves more than split_streak_chi2
  // x the noise (as for streaks): perhaps a piece of two streaks side by side.
  if (poor && (!sane || p[3] > 1.5 * o_.spot_sigma_px ||
               2 * final_cost > o_.split_streak_chi2 * used * FitNoise2(noise_.raw_sigma, p[2]))) {
    *poor = true;
  }
  if (sane) {
    x = p[0];
    y = p[1];
    det.amplitude = p[2];
    det.sigma_fit = p[3];
    det.fit_rms = std::sqrt(2 * final_cost / std::max(used, 1));
  }
}

// A streak: least-squares fit of the Gaussian streak, started from the moments, over the pixels
// within 3 spot sigmas (+1 px) of the segment; where it fits badly, the flat-topped streak
// (FitFlatStreak) and the split into two streaks (SplitInTwo).
int CandidateRefiner::FitStreak(State* state, bool voronoi, bool* poor, Detection* result) const {
  double& x = state->x;
  double& y = state->y;
  Detection& det = state->det;
  const double len = det.streak_length, th = det.streak_angle * M_PI / 180;
  const double ct = std::cos(th), st = std::sin(th);
  const int half = radius_ + static_cast<int>(std::ceil(0.5 * len)) + 1;
  const int ccx = static_cast<int>(std::lround(x)), ccy = static_cast<int>(std::lround(y));
  const int c0 = std::max(0, ccx - half), c1 = std::min(sub_.cols - 1, ccx + half);
  const int r0 = std::max(0, ccy - half), r1 = std::min(sub_.rows - 1, ccy + half);
  // (Measured over the whole image, as wide as the moments found it: two streaks side by side.)
  const double reach = 3 * (voronoi ? o_.spot_sigma_px : std::max(o_.spot_sigma_px, det.size)) + 1;
  thread_local std::vector<StreakPixel> pixels;
  pixels.clear();
  double data2 = 0, peak = 0;
  for (int rr = r0; rr <= r1; ++rr) {
    const float* row = sub_.ptr<float>(rr);
    for (int cc = c0; cc <= c1; ++cc) {
      const double dx = cc - x, dy = rr - y;
      const double l = std::clamp(dx * ct + dy * st, -0.5 * len, 0.5 * len);
      if (std::hypot(dx - l * ct, dy - l * st) > reach || !Mine(*state, rr, cc)) continue;
      pixels.push_back({static_cast<double>(cc), static_cast<double>(rr), row[cc]});
      data2 += row[cc] * row[cc];
      peak = std::max(peak, static_cast<double>(row[cc]));
    }
  }
  const int used = static_cast<int>(pixels.size());
  double q[7] = {x, y, std::max(peak, 1e-6), o_.spot_sigma_px, len, th, 0.0};
  const double final_cost = Fit(GaussianStreakCost(&pixels), data2, 1e-5, 30, q);
  const bool sane = std::isfinite(final_cost) && std::hypot(q[0] - x, q[1] - y) < 0.5 * len + 1.5 &&
                    q[2] > 0 && q[3] > 0.2 && q[3] < 3 * radius_ &&
                    std::fabs(q[4]) < 2 * len + 2 * half;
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
  // split_streak_chi2 x the fit noise, or its fit failed (two ridges side by side, with a valley
  // along the moments' axis; then compared with no grain at all).
  const double floor2 = FitNoise2(noise_.raw_sigma, sane ? q[2] : std::max(peak, 1e-6));
  bool bad_fit = !sane || PoorFit(final_cost, floor2, used);
  // The best one-grain model: where the Gaussian streak fits badly, a flat-topped streak.
  double cost_one = sane ? final_cost : 0.5 * data2;
  double q_one[7] = {x, y, std::max(peak, 1e-6), o_.spot_sigma_px, len, th, 0.0};
  if (sane) std::copy(q, q + 7, q_one);
  if (bad_fit && o_.flat_grains && used > 8) {
    FitFlatStreak(state, pixels, data2, len, half, q_one, &cost_one, &bad_fit);
  }
  if (poor && bad_fit) *poor = true;
  if (o_.split_evidence > 0 && used > 24 && bad_fit) {
    return SplitInTwo(*state, pixels, q_one, cost_one, floor2, result);
  }
  return 0;
}

// Poor beyond the noise: chi^2 above its mean n by 5 of its sd sqrt(2 n), or above
// split_streak_chi2 x n (dim images of two grains are not fitted poorly by much more than the
// noise, bright ones by far more).
bool CandidateRefiner::PoorFit(double cost, double noise2, int used) const {
  return 2 * cost >
         std::min(o_.split_streak_chi2 * used, used + 5 * std::sqrt(2.0 * used)) * noise2;
}

// A flat-topped streak (a disc's image swept along its path, FlatStreakCost) started from the
// best one-grain model q_one, kept as the detection (and as q_one, *cost_one) where it fits
// better (its width the second moment across, sqrt(s^2 + a^2)); *bad_fit then says whether it
// too fits poorly.
void CandidateRefiner::FitFlatStreak(State* state, const std::vector<StreakPixel>& pixels,
                                     double data2, double len, int half, double* q_one,
                                     double* cost_one, bool* bad_fit) const {
  const int used = static_cast<int>(pixels.size());
  double& x = state->x;
  double& y = state->y;
  Detection& det = state->det;
  double f[8] = {q_one[0], q_one[1], q_one[2], q_one[3], q_one[4], q_one[5], q_one[6], M_PI / 2};
  const double cost_flat = Fit(FlatStreakCost(&pixels), data2, 1e-5, 30, f);
  const bool flat_sane = std::isfinite(cost_flat) && cost_flat < *cost_one &&
                         std::hypot(f[0] - x, f[1] - y) < 0.5 * len + 1.5 && f[2] > 0 &&
                         f[3] > 0.2 && f[3] < 3 * radius_ && std::fabs(f[4]) < 2 * len + 2 * half;
  if (!flat_sane) return;
  *cost_one = cost_flat;
  std::copy(f, f + 7, q_one);
  const double a = FlatStreakCost::Offset(f[3], f[7]);
  x = f[0];
  y = f[1];
  det.amplitude = f[2];
  det.sigma_fit = std::sqrt(f[3] * f[3] + a * a);
  det.streak_length = std::fabs(f[4]);
  det.streak_angle = SegmentAngleDeg(f[5]);
  det.fit_rms = std::sqrt(2 * cost_flat / std::max(used, 1));
  *bad_fit = PoorFit(cost_flat, FitNoise2(noise_.raw_sigma, f[2]), used);
}

// Two grains' streaks (SplitStreak) into result[0..1], kept where both centres lie on this
// candidate's pixels (not a neighbour's) and at least one passes the filters; their count, or 0.
int CandidateRefiner::SplitInTwo(const State& state, const std::vector<StreakPixel>& pixels,
                                 const double* q_one, double cost_one, double floor2,
                                 Detection* result) const {
  Detection pair[2];
  if (!SplitStreak(pixels, q_one, cost_one, floor2, o_, radius_, state.det, pair)) return 0;
  int kept_pair = 0;
  bool owned = true;
  for (Detection& e : pair) {
    const int ex = static_cast<int>(std::lround(e.x)), ey = static_cast<int>(std::lround(e.y));
    if (e.x < 0 || e.y < 0 || e.x > sub_.cols - 1 || e.y > sub_.rows - 1) continue;
    if (!Mine(state, ey, ex)) owned = false;
    e.signal = smooth_.at<float>(ey, ex);
    e.ep = StaticError(noise_.raw_sigma, e.mass, radius_ + 0.5 * e.streak_length);
    if (e.mass < o_.min_mass || e.size > max_size_) continue;
    result[kept_pair++] = e;
  }
  return owned && kept_pair > 0 ? kept_pair : 0;
}

int CandidateRefiner::Finish(State* st, Detection* result) const {
  const double x = st->x, y = st->y;
  Detection& det = st->det;
  // A grain whose centre lies outside the frame (only its flank is in view) is not reported.
  if (x < 0 || y < 0 || x > sub_.cols - 1 || y > sub_.rows - 1) return 0;
  det.x = x;
  det.y = y;
  if (det.amplitude == 0) {
    det.amplitude = smooth_.ptr<float>(st->r)[st->c];
    det.sigma_fit = det.size;
  }
  det.ep = StaticError(noise_.raw_sigma, det.mass, radius_ + 0.5 * det.streak_length);
  if (det.mass < o_.min_mass || det.size > max_size_ ||
      det.fit_rms > o_.max_fit_rms * std::max(det.amplitude, 1e-12)) {
    return 0;
  }
  *result = det;
  return 1;
}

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

}  // namespace splash::tracking::detector_internal
