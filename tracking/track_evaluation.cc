#include "tracking/track_evaluation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace splash::tracking {

TrackScore ScoreTracking(const core::Table& tracks, const core::Table& samples,
                         const core::Table& truth, double match_px, int min_length,
                         double min_brightness, double d_m) {
  TrackScore s;
  // Truth rows per frame.
  std::unordered_map<long, std::vector<size_t>> by_frame;
  const auto& tf = truth.Get("frame").values;
  for (size_t i = 0; i < tf.size(); ++i) by_frame[static_cast<long>(tf[i])].push_back(i);
  const auto& txp = truth.Get("x_px").values;
  const auto& typ = truth.Get("y_px").values;
  const auto& tid = truth.Get("particle").values;
  const auto& tin = truth.Get("in_sheet").values;
  const auto& tbr = truth.Get("brightness").values;
  const std::vector<double>* tsnr = truth.Has("snr") ? &truth.Get("snr").values : nullptr;
  const auto& tvz = truth.Get("vz").values;
  const auto& tz = truth.Get("z").values;
  const auto& pid = tracks.Get("particle").values;
  const auto& pf = tracks.Get("frame").values;
  const auto& px = tracks.Get("x").values;
  const auto& py = tracks.Get("y").values;
  // Each track point matches every true grain image within match_px (two crossing grains whose
  // images merge are both matched by the one detection); `match` is the nearest of them.
  std::vector<long> match(pid.size(), -1);  // truth row
  std::vector<std::vector<long>> matches(pid.size());
  double se = 0;
  // Only tracks of >= min_length points are scored (the shorter ones give no samples).
  std::unordered_map<long, int> length;
  for (double id : pid) ++length[static_cast<long>(id)];
  auto scored = [&](size_t k) { return length[static_cast<long>(pid[k])] >= min_length; };
  for (size_t k = 0; k < pid.size(); ++k) {
    if (!scored(k)) continue;
    ++s.track_points;
    double best = match_px * match_px;
    for (size_t i : by_frame[static_cast<long>(pf[k])]) {
      const double d2 = std::pow(txp[i] - px[k], 2) + std::pow(typ[i] - py[k], 2);
      if (d2 < match_px * match_px) matches[k].push_back(static_cast<long>(i));
      if (d2 < best) {
        best = d2;
        match[k] = static_cast<long>(i);
      }
    }
    if (match[k] >= 0) {
      ++s.matched_points;
      se += best;
    }
  }
  s.position_rms_px = s.matched_points > 0 ? std::sqrt(se / s.matched_points) : NAN;
  auto has_grain = [&](size_t k, double grain) {
    for (long i : matches[k]) {
      if (tid[i] == grain) return true;
    }
    return false;
  };
  // Group points per track (rows of one track are contiguous, in frame order).
  std::map<long, std::vector<size_t>> per_track;
  for (size_t k = 0; k < pid.size(); ++k) per_track[static_cast<long>(pid[k])].push_back(k);
  std::vector<char> found(tf.size(), 0);
  std::vector<long> followed(pid.size(), -1);  // truth row of the track's grain at this point
  for (const auto& [id, rows] : per_track) {
    // Tracks too short to give samples (written to /tracks, scored neither for purity nor for
    // completeness).
    if (static_cast<int>(rows.size()) < min_length) continue;
    for (size_t a = 1; a < rows.size(); ++a) {
      ++s.links;
      // Pure: the two points share a true grain.
      bool pure = false;
      for (long i : matches[rows[a - 1]]) pure = pure || has_grain(rows[a], tid[i]);
      if (pure) ++s.pure_links;
      const long m0 = match[rows[a - 1]], m1 = match[rows[a]];
      if (d_m > 0 && m0 >= 0 && m1 >= 0 && tz[m0] >= 2 * d_m && tz[m1] >= 2 * d_m) {
        ++s.links_above_bed;
        if (pure) ++s.pure_links_above_bed;
      }
    }
    // The grain the track follows: matched by most of its points.
    std::map<double, int> votes;
    for (size_t k : rows) {
      std::vector<double> seen;
      for (long i : matches[k]) {
        if (std::find(seen.begin(), seen.end(), tid[i]) != seen.end()) continue;
        seen.push_back(tid[i]);
        ++votes[tid[i]];
      }
    }
    double major = -1;
    int best = 0;
    for (const auto& [g, n] : votes) {
      if (n > best) {
        best = n;
        major = g;
      }
    }
    for (size_t k : rows) {
      for (long i : matches[k]) {
        if (tid[i] == major) followed[k] = i;
      }
    }
    if (static_cast<int>(rows.size()) < min_length) continue;
    for (size_t k : rows) {
      if (followed[k] >= 0) found[followed[k]] = 1;
    }
  }
  for (size_t i = 0; i < tf.size(); ++i) {
    if (tin[i] == 0) continue;
    ++s.truth_in_sheet;
    s.truth_found += found[i];
    if (tbr[i] >= min_brightness) {
      ++s.truth_detectable;
      s.detectable_found += found[i];
    }
    if (tsnr && (*tsnr)[i] >= TrackScore::kVisibleSnr) {
      ++s.truth_visible;
      s.visible_found += found[i];
    }
    if (tsnr && (*tsnr)[i] >= TrackScore::kCeilingSnr) ++s.truth_above_ceiling;
  }
  // Velocity errors: samples rows align with track rows by (particle, frame).
  std::map<std::pair<long, long>, size_t> track_row;
  for (size_t k = 0; k < pid.size(); ++k) {
    track_row[{static_cast<long>(pid[k]), static_cast<long>(pf[k])}] = k;
  }
  const auto& sid = samples.Get("particle").values;
  const auto& sf = samples.Get("frame").values;
  const auto& svz = samples.Get("vz").values;
  const auto& szd = samples.Get("z_over_d").values;
  double w2 = 0, wm = 0, wm2 = 0;
  long wn = 0;
  double e2 = 0, m = 0, m2 = 0;
  std::vector<double> abs_err;
  for (size_t j = 0; j < sid.size(); ++j) {
    auto it = track_row.find({static_cast<long>(sid[j]), static_cast<long>(sf[j])});
    if (it == track_row.end() || match[it->second] < 0) continue;
    // Against the grain the track follows where this point matches it, else the nearest.
    const long ti = followed[it->second] >= 0 ? followed[it->second] : match[it->second];
    const double truth_vz = tvz[ti];
    e2 += std::pow(svz[j] - truth_vz, 2);
    abs_err.push_back(std::fabs(svz[j] - truth_vz));
    if (szd[j] > 8 && szd[j] < 18) {
      w2 += std::pow(svz[j] - truth_vz, 2);
      wm += truth_vz;
      wm2 += truth_vz * truth_vz;
      ++wn;
    }
    m += truth_vz;
    m2 += truth_vz * truth_vz;
    ++s.vz_samples;
  }
  if (s.vz_samples > 1) {
    s.vz_rms_error = std::sqrt(e2 / s.vz_samples);
    m /= s.vz_samples;
    s.vz_sd = std::sqrt(std::max(0.0, m2 / s.vz_samples - m * m));
    std::nth_element(abs_err.begin(), abs_err.begin() + abs_err.size() / 2, abs_err.end());
    s.vz_median_abs_error = abs_err[abs_err.size() / 2];
  }
  if (wn > 1) {
    s.vz_rms_error_window = std::sqrt(w2 / wn);
    wm /= wn;
    s.vz_sd_window = std::sqrt(std::max(0.0, wm2 / wn - wm * wm));
  }
  return s;
}

}  // namespace splash::tracking
