// SplitStreak (tracking/detector_stages.h): two grains' streaks fitted as one, in stages: the
// pair fit from two starts, the flat-topped pair where grains are discs, the tests on evidence
// and plausibility, and the two detections.
#include <algorithm>
#include <cmath>
#include <limits>

#include "tracking/detector_stages.h"
#include "tracking/segment_geometry.h"

namespace splash::tracking::detector_internal {
namespace {

// The flat models' own mismatch to a disc's image, as a fraction of the peak (for Gaussian
// grains FitNoise2's 1 %, kGaussianMismatch2 its square).
constexpr double kFlatMismatch = 0.05;

// One grain of a fitted pair: (x, y, A, L, theta) and its width (px).
struct PairFit {
  double g[2][6];
  double width[2];
  double s;     // the shared width parameter
  double cost;  // 1/2 RSS
};

// Start of one streak of a pair (t[0..4] = x, y, A, L, theta) from the second moments of the
// pixels on one side (`half` 0: behind, 1: ahead) of the single streak q's centre along (ux, uy);
// false when that side holds no signal above q's background.
bool HalfStart(const std::vector<StreakPixel>& pixels, const double* q, double ux, double uy,
               int half, double* h) {
  double m = 0, mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
  for (const StreakPixel& e : pixels) {
    if (((e.x - q[0]) * ux + (e.y - q[1]) * uy >= 0) != (half == 1)) continue;
    const double w = std::max(0.0, e.v - q[6]);
    m += w;
    mx += w * e.x;
    my += w * e.y;
  }
  if (!(m > 0)) return false;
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
  h[0] = mx;
  h[1] = my;
  h[2] = q[2];
  h[3] = std::max(1.0, std::sqrt(12 * dif));  // the half's own second moments: 12 (l1 - l2)
  h[4] = 0.5 * std::atan2(2 * mxy, mxx - myy);
  return true;
}

// The Gaussian pair (GaussianStreakPairCost) from two starts, the pixels split across the single
// streak's axis (grains flying side by side) and along it (streaks crossing or end to end): the
// lower residual's 12 parameters in p, its cost returned (infinity when neither fits).
double FitGaussianPair(const std::vector<StreakPixel>& pixels, const double* q, double data2,
                       double spot_sigma_px, double* p) {
  const double ct = std::cos(q[5]), st = std::sin(q[5]);
  double cost2 = std::numeric_limits<double>::infinity();
  for (int start = 0; start < 2; ++start) {
    const double ux = start == 0 ? -st : ct, uy = start == 0 ? ct : st;
    double t[12];
    if (!HalfStart(pixels, q, ux, uy, 0, t) || !HalfStart(pixels, q, ux, uy, 1, t + 5)) continue;
    // Across: the single fit's width spans both grains; start from the expected spot width.
    t[10] = start == 0 ? std::min(q[3], spot_sigma_px) : q[3];
    t[11] = q[6];
    const double c = Fit(GaussianStreakPairCost(&pixels), data2, 1e-5, 20, t);
    if (std::isfinite(c) && c < cost2) {
      cost2 = c;
      std::copy(t, t + 12, p);
    }
  }
  return cost2;
}

// Each grain as (x, y, A, L, theta, width): the Gaussian pair p's, or with flat_grains the pair of
// flat streaks started from it where that fits better (a disc pair's flat tops leave the
// Gaussian pair above the noise; its widths are then the second moments across).
PairFit BestPair(const std::vector<StreakPixel>& pixels, const double* p, double cost2,
                 double data2, bool flat_grains) {
  PairFit r;
  r.cost = cost2;
  r.s = p[10];
  r.width[0] = r.width[1] = p[10];
  for (int half = 0; half < 2; ++half) std::copy(p + 5 * half, p + 5 * half + 5, r.g[half]);
  if (!flat_grains) return r;
  double f[14] = {p[0], p[1], p[2], p[3], p[4],     M_PI / 2, p[5],
                  p[6], p[7], p[8], p[9], M_PI / 2, p[10],    p[11]};
  const double c = Fit(FlatStreakPairCost(&pixels), data2, 1e-5, 20, f);
  if (std::isfinite(c) && c < r.cost && f[12] > 0.2) {
    r.cost = c;
    r.s = f[12];
    for (int half = 0; half < 2; ++half) {
      const double* h = f + 6 * half;
      std::copy(h, h + 5, r.g[half]);
      const double a = FlatStreakCost::Offset(r.s, h[5]);
      r.width[half] = std::sqrt(r.s * r.s + a * a);
    }
  }
  return r;
}

// Evidence against the noise, not against the pair's own residual: a flat-topped image that
// no one-grain model fits exactly is fitted better by two streaks too, by far more than the
// noise explains when measured against the pair's residual (an F statistic split 22-25 % of
// single disc streaks at a peak SNR of 40). The noise is the pixels' plus the models' own
// mismatch: 1 % of the peak for Gaussian images, kFlatMismatch where grains are discs (whose
// images the flat streaks only approach: at a peak SNR of 40, single disc streaks gave up to
// 115 noise variances of evidence against the raw noise, touching pairs 3 000-6 000).
// ... and the pair must explain the image: one that still leaves more than split_streak_chi2 x
// the noise is not two grains' streaks (a third grain, a wrong start), and its positions are not
// to be trusted (kept, it raised the rms vz error of a 10 000-frame fine-sand recording from
// 1.67 to 2.41 % of sd(vz); rejected, 1.62 %).
bool PairExplainsImage(const PairFit& r, int n, const double* q, double cost1, double noise2,
                       const DetectorOptions& o) {
  const double noise2_eff =
      noise2 +
      (o.flat_grains ? (kFlatMismatch * kFlatMismatch - kGaussianMismatch2) * q[2] * q[2] : 0.0);
  if (!(2 * (cost1 - r.cost) > o.split_evidence * noise2_eff)) return false;
  return 2 * r.cost <= o.split_streak_chi2 * n * noise2_eff;
}

// Two plausible streaks where the single one q was: a sane width and amplitudes, both near the
// single streak and no longer than twice it, and distinct (axes more than 15 degrees apart, or a
// centre more than 1.5 widths off the other's axis).
bool PairPlausible(const PairFit& r, const double* q, int radius) {
  const double s = r.s;
  if (!(s > 0.2 && s < 3 * radius) || !(r.g[0][2] > 0) || !(r.g[1][2] > 0)) return false;
  const double wide = std::max(r.width[0], r.width[1]);
  const double reach = 0.5 * std::fabs(q[4]) + 1.5 * wide + 1;
  for (int half = 0; half < 2; ++half) {
    const double* h = r.g[half];
    if (std::hypot(h[0] - q[0], h[1] - q[1]) > reach || std::fabs(h[3]) > 2 * std::fabs(q[4]) + 2) {
      return false;
    }
  }
  const double dth = AxisDifference(r.g[0][4], r.g[1][4], M_PI);
  auto off_axis = [&](const double* a, const double* b) {
    return std::fabs(-(b[0] - a[0]) * std::sin(a[4]) + (b[1] - a[1]) * std::cos(a[4]));
  };
  return dth > 15 * M_PI / 180 || off_axis(r.g[0], r.g[1]) > 1.5 * s ||
         off_axis(r.g[1], r.g[0]) > 1.5 * s;
}

// The pair's two detections (`det`'s other fields; the raw mass shared in proportion to the
// fitted masses).
void PairDetections(const PairFit& r, int n, const Detection& det, Detection* out) {
  const double s = r.s;
  const double m1 = r.g[0][2] * std::sqrt(2 * M_PI) * s * std::fabs(r.g[0][3]);
  const double m2 = r.g[1][2] * std::sqrt(2 * M_PI) * s * std::fabs(r.g[1][3]);
  const double rms = std::sqrt(2 * r.cost / n);
  for (int half = 0; half < 2; ++half) {
    const double* h = r.g[half];
    Detection e = det;
    e.x = h[0];
    e.y = h[1];
    e.amplitude = h[2];
    e.sigma_fit = r.width[half];
    e.size = r.width[half];
    e.streak_length = std::fabs(h[3]);
    e.streak_angle = SegmentAngleDeg(h[4]);
    const double l2 = e.streak_length * e.streak_length / 12;  // along-axis variance
    e.ecc = l2 / (l2 + 2 * r.width[half] * r.width[half]);
    e.mass = half == 0 ? m1 : m2;
    e.raw_mass = det.raw_mass * e.mass / std::max(m1 + m2, 1e-12);
    e.fit_rms = rms;
    out[half] = e;
  }
}

}  // namespace

bool SplitStreak(const std::vector<StreakPixel>& pixels, const double* q, double cost1,
                 double noise2, const DetectorOptions& o, int radius, const Detection& det,
                 Detection* out) {
  const int n = static_cast<int>(pixels.size());
  if (n <= 12) return false;
  double data2 = 0;
  for (const StreakPixel& e : pixels) data2 += e.v * e.v;
  double p[12];
  const double cost2 = FitGaussianPair(pixels, q, data2, o.spot_sigma_px, p);
  if (!std::isfinite(cost2) || !(cost2 > 0)) return false;
  const PairFit r = BestPair(pixels, p, cost2, data2, o.flat_grains);
  if (!PairExplainsImage(r, n, q, cost1, noise2, o) || !PairPlausible(r, q, radius)) return false;
  PairDetections(r, n, det, out);
  return true;
}

}  // namespace splash::tracking::detector_internal
