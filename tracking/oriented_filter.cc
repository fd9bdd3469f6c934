#include "tracking/oriented_filter.h"

#include <algorithm>
#include <cmath>

namespace splash::tracking {
namespace {

// Bilinear value of `img` at (x, y), 0 outside.
inline double Sample(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return 0;
  const double fx = x - x0, fy = y - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// Mean of `img` over `n` points spaced `step` along (ct, st) centred on (x, y).
double SegmentMean(const cv::Mat& img, double x, double y, double ct, double st, int n,
                   double step) {
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double s = (i - 0.5 * (n - 1)) * step;
    sum += Sample(img, x + s * ct, y + s * st);
  }
  return sum / n;
}

}  // namespace

std::vector<double> OrientedLengths(double spot_sigma_px, double max_length_px) {
  std::vector<double> out;
  for (double l = 4 * spot_sigma_px; l <= max_length_px; l *= 2) out.push_back(l);
  if (!out.empty() && max_length_px > std::sqrt(2.0) * out.back()) out.push_back(max_length_px);
  return out;
}

double SegmentNoiseFactor(int n, double step, double spot_sigma_px) {
  double s = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double d = (i - j) * step;
      s += std::exp(-d * d / (4 * spot_sigma_px * spot_sigma_px));
    }
  }
  return std::sqrt(s) / n;
}

std::vector<OrientedCandidate> OrientedCandidates(const cv::Mat& smooth, double median,
                                                  double noise_sd, const OrientedBank& bank,
                                                  double threshold_sigma, int margin) {
  std::vector<OrientedCandidate> out;
  if (bank.lengths_px.empty() || bank.angles < 1 || smooth.empty() || !(noise_sd > 0)) return out;
  // Sample spacing along a segment: half a spot sigma, at most 1 px.
  const double step = std::min(1.0, 0.5 * bank.spot_sigma_px);
  struct Filter {
    int n;
    double length, inv_sd;
  };
  std::vector<Filter> filters;
  for (double l : bank.lengths_px) {
    const int n = std::max(2, static_cast<int>(std::lround(l / step)) + 1);
    filters.push_back({n, l, 1 / (noise_sd * SegmentNoiseFactor(n, step, bank.spot_sigma_px))});
  }
  std::vector<double> ct(bank.angles), st(bank.angles);
  for (int a = 0; a < bank.angles; ++a) {
    const double th = M_PI * a / bank.angles;
    ct[a] = std::cos(th);
    st[a] = std::sin(th);
  }
  const float seed = static_cast<float>(median + bank.seed_sigma * noise_sd);
  const int m0 = std::max(margin, 1);
  std::vector<OrientedCandidate> found;
  for (int r = m0; r < smooth.rows - m0; ++r) {
    const float* up = smooth.ptr<float>(r - 1);
    const float* s = smooth.ptr<float>(r);
    const float* dn = smooth.ptr<float>(r + 1);
    for (int c = m0; c < smooth.cols - m0; ++c) {
      const float v = s[c];
      if (v < seed || v < s[c + 1] || v <= s[c - 1] || v < up[c - 1] || v < up[c] ||
          v < up[c + 1] || v < dn[c - 1] || v < dn[c] || v < dn[c + 1]) {
        continue;
      }
      // The best filter through the seed, then its best centre along its axis.
      double best = -1e300;
      int bf = 0, ba = 0;
      for (size_t f = 0; f < filters.size(); ++f) {
        for (int a = 0; a < bank.angles; ++a) {
          const double z = (SegmentMean(smooth, c, r, ct[a], st[a], filters[f].n, step) - median) *
                           filters[f].inv_sd;
          if (z > best) {
            best = z;
            bf = static_cast<int>(f);
            ba = a;
          }
        }
      }
      double bx = c, by = r;
      const int reach = static_cast<int>(0.5 * filters[bf].length);
      for (int k = -reach; k <= reach; ++k) {
        if (k == 0) continue;
        const double x = c + k * ct[ba], y = r + k * st[ba];
        const double z = (SegmentMean(smooth, x, y, ct[ba], st[ba], filters[bf].n, step) - median) *
                         filters[bf].inv_sd;
        if (z > best) {
          best = z;
          bx = x;
          by = y;
        }
      }
      if (best < threshold_sigma) continue;
      const int rr = static_cast<int>(std::lround(by)), cc = static_cast<int>(std::lround(bx));
      if (rr < margin || cc < margin || rr >= smooth.rows - margin || cc >= smooth.cols - margin) {
        continue;
      }
      found.push_back({rr, cc, filters[bf].length, 180.0 * ba / bank.angles, best});
    }
  }
  // Several seeds along one streak find the same segment: keep the strongest.
  std::sort(found.begin(), found.end(),
            [](const OrientedCandidate& a, const OrientedCandidate& b) { return a.snr > b.snr; });
  for (const OrientedCandidate& f : found) {
    bool near = false;
    for (const OrientedCandidate& k : out) {
      const double reach = 0.5 * std::min(f.length_px, k.length_px) + 2 * bank.spot_sigma_px;
      near = near || std::hypot(f.col - k.col, f.row - k.row) < reach;
    }
    if (!near) out.push_back(f);
  }
  std::sort(out.begin(), out.end(), [](const OrientedCandidate& a, const OrientedCandidate& b) {
    return a.row != b.row ? a.row < b.row : a.col < b.col;
  });
  return out;
}

}  // namespace splash::tracking
