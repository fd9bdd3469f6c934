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
    const double hh = 0.5 * (std::erf(ap) - std::erf(am));
    if (d) {
      const double ep = std::exp(-ap * ap), em = std::exp(-am * am);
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

}  // namespace splash::tracking
