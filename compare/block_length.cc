#include "compare/block_length.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace splash::compare {

BlockLengthResult PolitisWhiteBlockLength(std::span<const double> series) {
  BlockLengthResult r;
  const size_t n = series.size();
  if (n < 8) return r;
  double mean = 0;
  for (double v : series) mean += v;
  mean /= n;
  std::vector<double> e(n);
  for (size_t i = 0; i < n; ++i) e[i] = series[i] - mean;
  const double log10n = std::log10(static_cast<double>(n));
  const int kn = std::max(5, static_cast<int>(std::ceil(std::sqrt(log10n))));
  const int m_max = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n)))) + kn;
  const double b_max = std::ceil(std::min(3 * std::sqrt(static_cast<double>(n)), n / 3.0));
  const double crit = 2 * std::sqrt(log10n / n);

  const int max_lag = std::min<int>(m_max + kn, static_cast<int>(n) - 1);
  std::vector<double> acov(max_lag + 1, 0.0);
  for (int k = 0; k <= max_lag; ++k) {
    double s = 0;
    for (size_t i = k; i < n; ++i) s += e[i] * e[i - k];
    acov[k] = s / n;
  }
  if (!(acov[0] > 0)) return r;
  // m_hat: smallest m such that rho(m+1..m+kn) are all insignificant.
  int m_hat = -1;
  for (int m = 0; m + kn <= max_lag; ++m) {
    bool all_small = true;
    for (int k = m + 1; k <= m + kn; ++k) {
      if (std::fabs(acov[k] / acov[0]) >= crit) {
        all_small = false;
        break;
      }
    }
    if (all_small) {
      m_hat = m;
      break;
    }
  }
  int M = m_hat < 0 ? m_max : std::min(2 * std::max(m_hat, 1), m_max);
  M = std::min(M, max_lag);
  r.bandwidth = M;
  auto lambda = [](double t) {
    t = std::fabs(t);
    if (t <= 0.5) return 1.0;
    if (t <= 1.0) return 2.0 * (1.0 - t);
    return 0.0;
  };
  double g0 = acov[0];  // sum over k = -M..M of lambda(k/M) R(k)
  double G = 0;         // sum over k = -M..M of lambda(k/M) |k| R(k)
  for (int k = 1; k <= M; ++k) {
    double lam = lambda(static_cast<double>(k) / M);
    g0 += 2 * lam * acov[k];
    G += 2 * lam * k * acov[k];
  }
  if (!(g0 > 0) || G == 0) return r;
  const double d_cb = (4.0 / 3.0) * g0 * g0;
  const double d_sb = 2.0 * g0 * g0;
  const double cbrt_n = std::cbrt(static_cast<double>(n));
  r.circular = std::clamp(std::cbrt(2 * G * G / d_cb) * cbrt_n, 1.0, b_max);
  r.stationary = std::clamp(std::cbrt(2 * G * G / d_sb) * cbrt_n, 1.0, b_max);
  return r;
}

}  // namespace splash::compare
