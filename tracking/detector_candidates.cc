#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "tracking/detector_stages.h"
#include "tracking/oriented_filter.h"
#include "tracking/segment_geometry.h"
#include "tracking/trackpy_locate.h"

namespace splash::tracking::detector_internal {
namespace {

double Median(std::vector<float>& v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

}  // namespace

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

int FitRadius(const DetectorOptions& o) {
  return o.radius_px > 0 ? o.radius_px : static_cast<int>(std::lround(2.5 * o.spot_sigma_px)) + 1;
}

FrameNoise MeasureNoise(const cv::Mat& sub, const cv::Mat& smooth, std::vector<float>* sample) {
  const int stride =
      std::max(4, static_cast<int>(std::sqrt(static_cast<double>(smooth.total()) / 16384)));
  FrameNoise n;
  n.sigma = MadNoise(smooth, stride, sample, &n.median);
  // The unsmoothed image's noise (on the same subsample), for the fits' residuals.
  n.raw_sigma = MadNoise(sub, stride, sample, nullptr);
  return n;
}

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

void AddOrientedCandidates(const cv::Mat& smooth, const FrameNoise& noise, const DetectorOptions& o,
                           int radius, int margin, Candidates* c) {
  std::vector<std::pair<int, int>>& candidates = c->pos;
  std::vector<double>& hint_len = c->hint_len;
  std::vector<double>& hint_angle = c->hint_angle;
  hint_len.assign(candidates.size(), 0);
  hint_angle.assign(candidates.size(), 0);
  if (!(o.streaks && o.oriented_max_length_px > 0 && o.candidates == "maxima")) return;
  OrientedBank bank;
  bank.lengths_px = OrientedLengths(o.spot_sigma_px, o.oriented_max_length_px);
  bank.angles = o.oriented_angles;
  bank.spot_sigma_px = o.spot_sigma_px;
  const double thr_sigma = o.weak_threshold_sigma > 0 ? o.weak_threshold_sigma : o.threshold_sigma;
  const size_t n_spot = candidates.size();
  for (const OrientedCandidate& oc :
       OrientedCandidates(smooth, noise.median, noise.sigma, bank, thr_sigma, margin)) {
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
  if (candidates.size() == n_spot) return;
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

void MarkWeak(const cv::Mat& smooth, double threshold, const DetectorOptions& o, Candidates* c) {
  const float thr_strong = static_cast<float>(threshold);
  c->is_weak.assign(c->size(), 0);
  if (o.weak_threshold_sigma > 0) {
    for (size_t k = 0; k < c->size(); ++k) {
      c->is_weak[k] = smooth.at<float>(c->pos[k].first, c->pos[k].second) < thr_strong;
    }
  }
}

void FindSeparate(const cv::Mat& smooth, double split_saddle, int radius, Candidates* c) {
  const std::vector<std::pair<int, int>>& candidates = c->pos;
  const std::vector<char>& is_weak = c->is_weak;
  std::vector<std::vector<int>>& separate = c->separate;
  separate.assign(candidates.size(), {});
  if (!(split_saddle > 0)) return;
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
      if (low < split_saddle * std::min(pi, pj)) {
        if (is_weak[i] || !is_weak[j]) separate[i].push_back(static_cast<int>(j));
        if (is_weak[j] || !is_weak[i]) separate[j].push_back(static_cast<int>(i));
      }
    }
  }
}

}  // namespace splash::tracking::detector_internal
