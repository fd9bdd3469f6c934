#include "sim/steady_state.h"

#include <algorithm>
#include <cmath>

namespace splash::sim {

SeriesFluctuation MeasureFluctuation(const std::vector<double>& y, int max_lag) {
  SeriesFluctuation r;
  const size_t n = y.size();
  if (n < 2) return r;
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(n);
  double c0 = 0;
  for (double v : y) c0 += (v - mean) * (v - mean);
  r.sd = std::sqrt(c0 / static_cast<double>(n - 1));
  if (n < 4 || max_lag < 1 || !(c0 > 0)) return r;
  const size_t lags = std::min<size_t>(static_cast<size_t>(max_lag), n - 1);
  for (size_t lag = 1; lag <= lags; ++lag) {
    double c = 0;
    for (size_t i = 0; i + lag < n; ++i) c += (y[i] - mean) * (y[i + lag] - mean);
    const double acf = c / c0;
    if (std::isnan(r.acf_min) || acf < r.acf_min) {
      r.acf_min = acf;
      r.acf_min_lag = static_cast<int>(lag);
    }
  }
  return r;
}

TrendTest TestTrend(const std::vector<double>& t, const std::vector<double>& y, int blocks) {
  TrendTest r;
  r.mean_se = NAN;
  r.slope_se = NAN;
  const size_t n = std::min(t.size(), y.size());
  if (n < 3 || blocks < 3) return r;
  const double t0 = t.front(), t1 = t.back();
  if (!(t1 > t0)) return r;
  std::vector<double> bt(blocks, 0), by(blocks, 0);
  std::vector<int> bn(blocks, 0);
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    int b = static_cast<int>((t[i] - t0) / (t1 - t0) * blocks);
    if (b >= blocks) b = blocks - 1;
    bt[b] += t[i];
    by[b] += y[i];
    ++bn[b];
    sum += y[i];
  }
  r.mean = sum / n;
  std::vector<double> xs, ys;
  for (int b = 0; b < blocks; ++b) {
    if (bn[b] == 0) return r;
    xs.push_back(bt[b] / bn[b]);
    ys.push_back(by[b] / bn[b]);
  }
  const int m = blocks;
  double xm = 0, ym = 0;
  for (int b = 0; b < m; ++b) {
    xm += xs[b] / m;
    ym += ys[b] / m;
  }
  double sxx = 0, sxy = 0;
  for (int b = 0; b < m; ++b) {
    sxx += (xs[b] - xm) * (xs[b] - xm);
    sxy += (xs[b] - xm) * (ys[b] - ym);
  }
  double syy = 0;
  for (int b = 0; b < m; ++b) syy += (ys[b] - ym) * (ys[b] - ym);
  r.mean_se = std::sqrt(syy / (m - 1) / m);
  r.slope = sxy / sxx;
  double rss = 0;
  for (int b = 0; b < m; ++b) {
    const double e = ys[b] - ym - r.slope * (xs[b] - xm);
    rss += e * e;
  }
  r.slope_se = std::sqrt(rss / (m - 2) / sxx);
  r.blocks = m;
  r.change = r.mean != 0 ? r.slope * (t1 - t0) / std::fabs(r.mean) : NAN;
  r.no_trend = std::fabs(r.slope) <= 2 * r.slope_se;
  return r;
}

StressClosure TestStressClosure(const std::vector<double>& z, const std::vector<double>& tau_f,
                                const std::vector<double>& tau_p, double tau, double tolerance) {
  StressClosure r;
  for (size_t k = 0; k < z.size() && k < tau_f.size() && k < tau_p.size(); ++k) {
    const double e = std::fabs(tau_f[k] + tau_p[k] - tau) / tau;
    if (!(e <= r.max_relative_error)) {
      r.max_relative_error = e;
      r.at_height = z[k];
    }
  }
  r.closed = !z.empty() && r.max_relative_error <= tolerance;
  return r;
}

}  // namespace splash::sim
