// Levenberg-Marquardt for small fixed-size problems whose cost accumulates its own normal
// equations (J^T J and J^T r summed pixel by pixel), so that no residual vector or Jacobian
// matrix is ever formed. The iteration is Ceres TinySolver's (ceres/tiny_solver.h, the same
// Jacobi scaling from the first evaluation's column norms, the same trust-region update and the
// same stopping rules), so both give the same minimum; only the order of the sums differs
// (tested). TinySolver forms the n x 5 Jacobian and multiplies it with Eigen's general matrix
// kernel, which dominated the detector's profile on frames of many round spots.
//
// Cost requirements: `static constexpr int kN` (parameters) and
//   double Normal(const double* p, double* jtj, double* jtr) const;
// which returns 1/2 sum r^2 at p and, when jtj is not null, fills jtj (kN x kN, row-major, whole)
// and jtr (kN) with J^T J and J^T r (r = model - data). Each trial point is evaluated once, cost
// and normal equations together.
// Thread-safe when each thread has its own cost.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

namespace splash::tracking {

struct SmallLmOptions {
  int max_num_iterations = 50;
  double gradient_tolerance = 1e-10;  // on max |g| of the scaled problem (absolute)
  double parameter_tolerance = 1e-8;  // relative step size
  double function_tolerance = 1e-6;   // absolute change of 2 x the cost
  double initial_trust_region_radius = 1e4;
};

// Minimises the cost from p (in place); returns the final 1/2 sum r^2 (NaN if p is not finite).
template <typename Cost>
double SolveSmallLm(const Cost& cost, const SmallLmOptions& o, double* p) {
  constexpr int kN = Cost::kN;
  using Vec = Eigen::Matrix<double, kN, 1>;
  using Mat = Eigen::Matrix<double, kN, kN>;
  Vec x, scale, g;
  for (int i = 0; i < kN; ++i) x[i] = p[i];
  Mat jtj;
  double raw_jtj[kN * kN], raw_jtr[kN];
  bool first = true;
  double c = 0;
  // J^T J and the gradient of the Jacobi-scaled problem at x (TinySolver's Update), from the
  // normal equations in raw_jtj, raw_jtr at x with cost c.
  auto update = [&]() {
    if (first) {
      for (int i = 0; i < kN; ++i) scale[i] = 1.0 / (1.0 + std::sqrt(raw_jtj[i * kN + i]));
      first = false;
    }
    for (int i = 0; i < kN; ++i) {
      g[i] = -scale[i] * raw_jtr[i];
      for (int j = 0; j < kN; ++j) jtj(i, j) = scale[i] * scale[j] * raw_jtj[i * kN + j];
    }
  };
  auto done = [&]() {
    for (int i = 0; i < kN; ++i) p[i] = x[i];
    return x.allFinite() ? c : std::numeric_limits<double>::quiet_NaN();
  };
  c = cost.Normal(x.data(), raw_jtj, raw_jtr);
  update();
  if (g.cwiseAbs().maxCoeff() < o.gradient_tolerance) return done();
  if (c < std::numeric_limits<double>::epsilon()) return done();
  double u = 1.0 / o.initial_trust_region_radius, v = 2;
  Eigen::LDLT<Mat> ldlt;
  for (int it = 1; it < o.max_num_iterations; ++it) {
    Mat reg = jtj;
    for (int i = 0; i < kN; ++i) reg(i, i) += u * std::min(std::max(jtj(i, i), 1e-6), 1e32);
    ldlt.compute(reg);
    const Vec step = ldlt.solve(g);
    const Vec dx = scale.asDiagonal() * step;
    if (dx.norm() < o.parameter_tolerance * (x.norm() + o.parameter_tolerance)) break;
    const Vec x_new = x + dx;
    // The trial point's cost and normal equations in one pass (TinySolver evaluates the cost,
    // then, when the step is taken, the Jacobian at the same point: the same numbers).
    double new_jtj[kN * kN], new_jtr[kN];
    const double c_new = cost.Normal(x_new.data(), new_jtj, new_jtr);
    const double change = 2 * c - 2 * c_new;
    const double model_change = step.dot(2 * g - jtj * step);
    const double rho = change / model_change;
    if (rho > 0) {
      x = x_new;
      if (std::abs(change) < o.function_tolerance) {
        c = c_new;
        break;
      }
      c = c_new;
      std::copy(new_jtj, new_jtj + kN * kN, raw_jtj);
      std::copy(new_jtr, new_jtr + kN, raw_jtr);
      update();
      if (g.cwiseAbs().maxCoeff() < o.gradient_tolerance) break;
      if (c < std::numeric_limits<double>::epsilon()) break;
      const double t = 2 * rho - 1;
      u *= std::max(1 / 3.0, 1 - t * t * t);
      v = 2;
    } else {
      if (std::abs(change) < o.function_tolerance) break;
      u *= v;
      v *= 2;
    }
  }
  return done();
}

}  // namespace splash::tracking
