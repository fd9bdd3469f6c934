// Image models of one grain for the detector's least-squares fits (Ceres TinySolver cost
// functors with analytic Jacobians): a Gaussian spot and a Gaussian streak (a spot integrated
// along a segment, the image of a grain moving during the exposure). Pixel (col, row) has its
// centre at (col, row); y down. Residuals are model - image over a w x h window whose top-left
// pixel is (c0, r0); the Jacobian is column-major (TinySolver's layout). Thread-safe when each
// thread has its own functor.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace splash::tracking {

// Residuals of a Gaussian spot A exp(-r^2/(2 s^2)) + b over a w x h window, for Ceres'
// TinySolver (a small dense Levenberg-Marquardt without the set-up cost of ceres::Solve: the fit
// of one spot takes a few microseconds); parameters p = (x0, y0, A, s, b); the Jacobian is
// column-major, as TinySolver expects.
struct GaussianSpotCost {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 5 };
  GaussianSpotCost(const cv::Mat* image, int col0, int row0, int width, int height,
                   const std::vector<unsigned char>* use = nullptr)
      : img(image), c0(col0), r0(row0), w(width), h(height), mask(use), ex(width), ey(height) {}
  const cv::Mat* img;
  int c0, r0, w, h;
  const std::vector<unsigned char>* mask;  // w x h, 0: pixel left out (a neighbour's); null: all
  mutable std::vector<double> ex, ey;      // the separable factors exp(-dx^2/2s^2), exp(-dy^2/2s^2)
  int NumResiduals() const { return w * h; }
  bool operator()(const double* p, double* residuals, double* jacobian) const {
    const double x0 = p[0], y0 = p[1], a = p[2], s = std::max(p[3], 0.05), b = p[4];
    const double inv = 1.0 / (2 * s * s), inv_s2 = 1.0 / (s * s);
    for (int c = 0; c < w; ++c) ex[c] = std::exp(-(c0 + c - x0) * (c0 + c - x0) * inv);
    for (int r = 0; r < h; ++r) ey[r] = std::exp(-(r0 + r - y0) * (r0 + r - y0) * inv);
    const int n = w * h;
    int k = 0;
    for (int r = 0; r < h; ++r) {
      const float* row = img->ptr<float>(r0 + r);
      const double dy = r0 + r - y0;
      for (int c = 0; c < w; ++c, ++k) {
        const double dx = c0 + c - x0;
        const double r2 = dx * dx + dy * dy;
        const double e = ex[c] * ey[r];
        if (mask && !(*mask)[k]) {
          residuals[k] = 0;
          if (jacobian) {
            for (int q = 0; q < 5; ++q) jacobian[q * n + k] = 0;
          }
          continue;
        }
        residuals[k] = a * e + b - row[c0 + c];
        if (jacobian) {
          const double ae = a * e * inv_s2;
          jacobian[k] = ae * dx;
          jacobian[n + k] = ae * dy;
          jacobian[2 * n + k] = e;
          jacobian[3 * n + k] = ae * r2 / s;
          jacobian[4 * n + k] = 1;
        }
      }
    }
    return true;
  }
  // The same model for SolveSmallLm (tracking/small_lm.h): 1/2 sum r^2 and, with jtj, the normal
  // equations summed pixel by pixel (J^T J row-major 5 x 5, J^T r).
  static constexpr int kN = 5;
  double Normal(const double* p, double* jtj, double* jtr) const {
    const double x0 = p[0], y0 = p[1], a = p[2], s = std::max(p[3], 0.05), b = p[4];
    const double inv = 1.0 / (2 * s * s), inv_s2 = 1.0 / (s * s);
    for (int c = 0; c < w; ++c) ex[c] = std::exp(-(c0 + c - x0) * (c0 + c - x0) * inv);
    for (int r = 0; r < h; ++r) ey[r] = std::exp(-(r0 + r - y0) * (r0 + r - y0) * inv);
    double cost = 0;
    double m[15] = {0}, v[5] = {0};  // upper triangle of J^T J, J^T r
    int k = 0;
    for (int r = 0; r < h; ++r) {
      const float* row = img->ptr<float>(r0 + r);
      const double dy = r0 + r - y0;
      for (int c = 0; c < w; ++c, ++k) {
        if (mask && !(*mask)[k]) continue;
        const double dx = c0 + c - x0;
        const double e = ex[c] * ey[r];
        const double res = a * e + b - row[c0 + c];
        cost += res * res;
        if (!jtj) continue;
        const double ae = a * e * inv_s2;
        const double j[5] = {ae * dx, ae * dy, e, ae * (dx * dx + dy * dy) / s, 1.0};
        int q = 0;
        for (int i = 0; i < 5; ++i) {
          v[i] += j[i] * res;
          for (int l = i; l < 5; ++l) m[q++] += j[i] * j[l];
        }
      }
    }
    if (jtj) {
      int q = 0;
      for (int i = 0; i < 5; ++i) {
        jtr[i] = v[i];
        for (int l = i; l < 5; ++l, ++q) jtj[i * 5 + l] = jtj[l * 5 + i] = m[q];
      }
    }
    return 0.5 * cost;
  }
};

// Residuals of a Gaussian streak, a spot of width s integrated along a segment of length L at
// angle theta (image coordinates, from +x towards +y) centred on (x0, y0):
//   I = A exp(-q^2 / (2 s^2)) [erf((l + L/2) / (sqrt(2) s)) - erf((l - L/2) / (sqrt(2) s))] / 2 + b
// with l, q the pixel's offsets along and across the segment; A is the peak of a long streak.
// Parameters p = (x0, y0, A, s, L, theta, b); analytic Jacobian, column-major. The residuals are
// over a list of pixels (the detector passes those near the segment, not a whole window).
struct StreakPixel {
  double x, y;  // pixel centre, px
  double v;     // image value
};

// erf(x), with exp(-x^2) written to *gauss: the streak model needs both (erf for its value,
// the Gaussian for its derivatives), and erfc(|x|) is exp(-x^2) times a rational function, so
// the one exponential serves both. W. J. Cody's rational Chebyshev approximations (Math. Comp.
// 23, 631-637, 1969; the coefficients of his CALERF): x R1(x^2) for |x| <= 0.46875,
// erfc = exp(-x^2) R2(|x|) up to 4 and exp(-x^2) (1/sqrt(pi) - R3(1/x^2)/x^2) / |x| beyond.
// Agrees with std::erf within 5e-16 absolute (tested); exp(-x^2) is the plain exp (relative
// error about x^2 ulp). NaN gives NaN, +-inf give +-1 with a Gaussian of 0. `gauss` must not be
// null.
inline double ErfWithGaussian(double x, double* gauss) {
  const double y = std::fabs(x), ysq = x * x;
  *gauss = std::exp(-ysq);
  if (y <= 0.46875) {
    constexpr double a[5] = {3.16112374387056560e00, 1.13864154151050156e02, 3.77485237685302021e02,
                             3.20937758913846947e03, 1.85777706184603153e-1};
    constexpr double b[4] = {2.36012909523441209e01, 2.44024637934444173e02, 1.28261652607737228e03,
                             2.84423683343917062e03};
    double num = a[4] * ysq, den = ysq;
    for (int i = 0; i < 3; ++i) {
      num = (num + a[i]) * ysq;
      den = (den + b[i]) * ysq;
    }
    return x * (num + a[3]) / (den + b[3]);
  }
  double r;  // erfc(y) / exp(-y^2)
  if (y <= 4) {
    constexpr double c[9] = {
        5.64188496988670089e-1, 8.88314979438837594e00, 6.61191906371416295e01,
        2.98635138197400131e02, 8.81952221241769090e02, 1.71204761263407058e03,
        2.05107837782607147e03, 1.23033935479799725e03, 2.15311535474403846e-8};
    constexpr double d[8] = {1.57449261107098347e01, 1.17693950891312499e02, 5.37181101862009858e02,
                             1.62138957456669019e03, 3.29079923573345963e03, 4.36261909014324716e03,
                             3.43936767414372164e03, 1.23033935480374942e03};
    double num = c[8] * y, den = y;
    for (int i = 0; i < 7; ++i) {
      num = (num + c[i]) * y;
      den = (den + d[i]) * y;
    }
    r = (num + c[7]) / (den + d[7]);
  } else {
    constexpr double p[6] = {3.05326634961232344e-1, 3.60344899949804439e-1,
                             1.25781726111229246e-1, 1.60837851487422766e-2,
                             6.58749161529837803e-4, 1.63153871373020978e-2};
    constexpr double q[5] = {2.56852019228982242e00, 1.87295284992346047e00, 5.27905102951428412e-1,
                             6.05183413124413191e-2, 2.33520497626869185e-3};
    const double z = 1 / ysq;
    double num = p[5] * z, den = z;
    for (int i = 0; i < 4; ++i) {
      num = (num + p[i]) * z;
      den = (den + q[i]) * z;
    }
    r = (0.56418958354775628695 - z * (num + p[4]) / (den + q[4])) / y;  // 1/sqrt(pi) - ...
  }
  const double erfc = *gauss * r;
  return x > 0 ? (0.5 - erfc) + 0.5 : (erfc - 0.5) - 0.5;
}

// One streak's constants (its width s and angle theta) and its value and derivatives at a pixel:
// the shared part of the streak costs below.
struct StreakShape {
  double s, ct, st, inv2s2, is2, isq2s, k;
  StreakShape(double sigma, double theta)
      : s(std::max(sigma, 0.05)),
        ct(std::cos(theta)),
        st(std::sin(theta)),
        inv2s2(1.0 / (2 * s * s)),
        is2(1.0 / (s * s)),
        isq2s(1.0 / (M_SQRT2 * s)),
        k(1.0 / (std::sqrt(2 * M_PI) * s)) {}  // d erf((l +- L/2)/(sqrt2 s))/dl / 2
  // The streak A g hh centred on (x0, y0) at pixel e: returns its value; with `d` non-null, also
  // its derivatives with respect to (x0, y0, A, s, L, theta) in d[0..5].
  double Eval(const StreakPixel& e, double x0, double y0, double a, double len, double* d) const {
    const double dx = e.x - x0, dy = e.y - y0;
    const double l = dx * ct + dy * st, q = -dx * st + dy * ct;
    const double g = std::exp(-q * q * inv2s2);
    const double ap = (l + 0.5 * len) * isq2s, am = (l - 0.5 * len) * isq2s;
    double ep, em;  // exp(-ap^2), exp(-am^2)
    const double hh = 0.5 * (ErfWithGaussian(ap, &ep) - ErfWithGaussian(am, &em));
    if (d) {
      const double dh_dl = k * (ep - em), dh_dlen = 0.5 * k * (ep + em);
      const double dh_ds = -(ap * ep - am * em) / (std::sqrt(M_PI) * s);
      const double dg_dq = -q * is2 * g, dg_ds = q * q * is2 / s * g;
      d[0] = a * (dg_dq * st * hh - g * dh_dl * ct);
      d[1] = a * (-dg_dq * ct * hh - g * dh_dl * st);
      d[2] = g * hh;
      d[3] = a * (dg_ds * hh + g * dh_ds);
      d[4] = a * g * dh_dlen;
      d[5] = a * (-dg_dq * l * hh + g * dh_dl * q);
    }
    return a * g * hh;
  }
};

struct GaussianStreakCost {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 7 };
  explicit GaussianStreakCost(const std::vector<StreakPixel>* pixels) : px(pixels) {}
  const std::vector<StreakPixel>* px;
  int NumResiduals() const { return static_cast<int>(px->size()); }
  bool operator()(const double* p, double* residuals, double* jacobian) const {
    const StreakShape shape(p[3], p[5]);
    const int n = NumResiduals();
    double d[6];
    for (int i = 0; i < n; ++i) {
      const StreakPixel& e = (*px)[i];
      residuals[i] = shape.Eval(e, p[0], p[1], p[2], p[4], jacobian ? d : nullptr) + p[6] - e.v;
      if (jacobian) {
        for (int q = 0; q < 6; ++q) jacobian[q * n + i] = d[q];
        jacobian[6 * n + i] = 1;
      }
    }
    return true;
  }
};

// Two Gaussian streaks of one width s over a common background b (two grains whose images
// overlap): p = (x1, y1, A1, L1, theta1, x2, y2, A2, L2, theta2, s, b). Analytic Jacobian,
// column-major.
struct GaussianStreakPairCost {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 12 };
  explicit GaussianStreakPairCost(const std::vector<StreakPixel>* pixels) : px(pixels) {}
  const std::vector<StreakPixel>* px;
  int NumResiduals() const { return static_cast<int>(px->size()); }
  bool operator()(const double* p, double* residuals, double* jacobian) const {
    const StreakShape one(p[10], p[4]), two(p[10], p[9]);
    const int n = NumResiduals();
    double d1[6], d2[6];
    for (int i = 0; i < n; ++i) {
      const StreakPixel& e = (*px)[i];
      residuals[i] = one.Eval(e, p[0], p[1], p[2], p[3], jacobian ? d1 : nullptr) +
                     two.Eval(e, p[5], p[6], p[7], p[8], jacobian ? d2 : nullptr) + p[11] - e.v;
      if (jacobian) {
        // (x0, y0, A, s, L, theta) of each streak into its columns; s is shared.
        const int col[6] = {0, 1, 2, 10, 3, 4};
        for (int q = 0; q < 6; ++q) {
          if (q == 3) continue;
          jacobian[col[q] * n + i] = d1[q];
          jacobian[(col[q] + 5) * n + i] = d2[q];
        }
        jacobian[10 * n + i] = d1[3] + d2[3];
        jacobian[11 * n + i] = 1;
      }
    }
    return true;
  }
};

// One grain's flat-topped streak (a disc's image swept along a segment, or a large grain's
// round image): two Gaussian streaks of width s, amplitude A/2, one length L and angle theta,
// side by side at +-a across the axis from (x0, y0), with a = s (1 - cos t) / 2 in [0, s]: the
// sum never dips between them (an image of one convex grain has no valley), and a = 0 is the
// Gaussian streak of peak A. Parameters p = (x0, y0, A, s, L, theta, b, t); analytic Jacobian,
// column-major. The detector's one-grain alternative to two grains' streaks
// (DetectorOptions::split_evidence).
struct FlatStreakCost {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 8 };
  explicit FlatStreakCost(const std::vector<StreakPixel>* pixels) : px(pixels) {}
  const std::vector<StreakPixel>* px;
  int NumResiduals() const { return static_cast<int>(px->size()); }
  static double Offset(double s, double t) { return 0.5 * s * (1 - std::cos(t)); }
  // The two halves share the pixel's offset l along the axis, so the along-axis erf factor (and
  // its derivatives) is computed once; only the across Gaussians differ.
  bool operator()(const double* p, double* residuals, double* jacobian) const {
    const StreakShape sh(p[3], p[5]);
    const double s = sh.s, ct = sh.ct, st = sh.st, amp = 0.5 * p[2], len = p[4];
    const double a = Offset(s, p[7]);
    const double da_ds = 0.5 * (1 - std::cos(p[7])), da_dt = 0.5 * s * std::sin(p[7]);
    const int n = NumResiduals();
    for (int i = 0; i < n; ++i) {
      const StreakPixel& e = (*px)[i];
      const double dx = e.x - p[0], dy = e.y - p[1];
      const double l = dx * ct + dy * st, q = -dx * st + dy * ct;
      const double u1 = q - a, u2 = q + a;
      const double g1 = std::exp(-u1 * u1 * sh.inv2s2), g2 = std::exp(-u2 * u2 * sh.inv2s2);
      const double gg = g1 + g2;
      const double ap = (l + 0.5 * len) * sh.isq2s, am = (l - 0.5 * len) * sh.isq2s;
      double ep, em;
      const double hh = 0.5 * (ErfWithGaussian(ap, &ep) - ErfWithGaussian(am, &em));
      residuals[i] = amp * gg * hh + p[6] - e.v;
      if (jacobian) {
        const double dh_dl = sh.k * (ep - em), dh_dlen = 0.5 * sh.k * (ep + em);
        const double dh_ds = -(ap * ep - am * em) / (std::sqrt(M_PI) * s);
        const double g_q = -(u1 * g1 + u2 * g2) * sh.is2;  // d gg / dq
        const double g_a = (u1 * g1 - u2 * g2) * sh.is2;   // d gg / da
        const double g_s = (u1 * u1 * g1 + u2 * u2 * g2) * sh.is2 / s;
        jacobian[0 * n + i] = amp * (g_q * st * hh - gg * dh_dl * ct);
        jacobian[1 * n + i] = amp * (-g_q * ct * hh - gg * dh_dl * st);
        jacobian[2 * n + i] = 0.5 * gg * hh;
        jacobian[3 * n + i] = amp * (g_s * hh + gg * dh_ds + g_a * hh * da_ds);
        jacobian[4 * n + i] = amp * gg * dh_dlen;
        jacobian[5 * n + i] = amp * (-g_q * l * hh + gg * dh_dl * q);
        jacobian[6 * n + i] = 1;
        jacobian[7 * n + i] = amp * g_a * hh * da_dt;
      }
    }
    return true;
  }
};

// Two grains' flat-topped streaks (FlatStreakCost each) of one width s over a common background:
// p = (x1, y1, A1, L1, theta1, t1, x2, y2, A2, L2, theta2, t2, s, b). Analytic Jacobian,
// column-major. The two-grain model where grains are imaged as discs.
struct FlatStreakPairCost {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 14 };
  explicit FlatStreakPairCost(const std::vector<StreakPixel>* pixels) : px(pixels), one(pixels) {}
  const std::vector<StreakPixel>* px;
  FlatStreakCost one;
  int NumResiduals() const { return static_cast<int>(px->size()); }
  // The FlatStreakCost parameters (x0, y0, A, s, L, theta, b, t) of streak k (0 or 1); the
  // background goes with the first.
  static void Single(const double* p, int k, double* q) {
    const double* h = p + 6 * k;
    const double v[8] = {h[0], h[1], h[2], p[12], h[3], h[4], k == 0 ? p[13] : 0.0, h[5]};
    std::copy(v, v + 8, q);
  }
  bool operator()(const double* p, double* residuals, double* jacobian) const {
    const int n = NumResiduals();
    thread_local std::vector<double> r2, j1, j2;
    r2.resize(n);
    if (jacobian) {
      j1.resize(8 * static_cast<size_t>(n));
      j2.resize(8 * static_cast<size_t>(n));
    }
    double q1[8], q2[8];
    Single(p, 0, q1);
    Single(p, 1, q2);
    one(q1, residuals, jacobian ? j1.data() : nullptr);  // m1 + b - v
    one(q2, r2.data(), jacobian ? j2.data() : nullptr);  // m2 - v
    for (int i = 0; i < n; ++i) residuals[i] += r2[i] + (*px)[i].v;
    if (jacobian) {
      // FlatStreakCost columns (x0, y0, A, s, L, theta, b, t) -> this cost's columns.
      const int col[8] = {0, 1, 2, 12, 3, 4, 13, 5};
      for (int k = 0; k < 2; ++k) {
        const std::vector<double>& j = k == 0 ? j1 : j2;
        for (int c = 0; c < 8; ++c) {
          if (c == 3 || c == 6) continue;
          std::copy(j.begin() + c * n, j.begin() + (c + 1) * n, jacobian + (col[c] + 6 * k) * n);
        }
      }
      for (int i = 0; i < n; ++i) {
        jacobian[12 * n + i] = j1[3 * n + i] + j2[3 * n + i];
        jacobian[13 * n + i] = 1;
      }
    }
    return true;
  }
};

}  // namespace splash::tracking
