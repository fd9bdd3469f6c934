#include "tracking/track_evaluation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/window_gamma.h"

namespace splash::tracking {

namespace {

// The truth's frame and image-centre columns (frame, x_px, y_px).
struct TruthImageColumns {
  const std::vector<double>&frame, &x_px, &y_px;
};
TruthImageColumns TruthImages(const core::Table& truth) {
  return {truth.Get("frame").values, truth.Get("x_px").values, truth.Get("y_px").values};
}

// The truth row of the grain each track point follows (-1: none): a track follows the grain
// matched by most of its points (ties: the lowest grain id).
std::vector<long> FollowedRows(const core::Table& tracks, const core::Table& truth,
                               const TrackPointMatches& pm) {
  const auto& pid = tracks.Get("particle").values;
  const auto& tid = truth.Get("particle").values;
  std::map<long, std::vector<size_t>> per_track;
  for (size_t k = 0; k < pid.size(); ++k) per_track[static_cast<long>(pid[k])].push_back(k);
  std::vector<long> followed(pid.size(), -1);
  for (const auto& [id, rows] : per_track) {
    if (!pm.Scored(id)) continue;
    std::map<double, int> votes;
    for (size_t k : rows) {
      std::vector<double> seen;
      for (long i : pm.matches[k]) {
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
      for (long i : pm.matches[k]) {
        if (tid[i] == major) followed[k] = i;
      }
    }
  }
  return followed;
}

// Row of each (particle, frame) in the tracks table: samples rows align with track rows by it.
std::map<std::pair<long, long>, size_t> TrackRowIndex(const core::Table& tracks) {
  const auto& pid = tracks.Get("particle").values;
  const auto& pf = tracks.Get("frame").values;
  std::map<std::pair<long, long>, size_t> row;
  for (size_t k = 0; k < pid.size(); ++k) {
    row[{static_cast<long>(pid[k]), static_cast<long>(pf[k])}] = k;
  }
  return row;
}

}  // namespace

TrackPointMatches MatchTrackPoints(const core::Table& tracks, const core::Table& samples,
                                   const core::Table& truth, double match_px, int min_length) {
  TrackPointMatches pm;
  pm.min_length = min_length;
  for (double id : samples.Get("particle").values) pm.with_samples.insert(static_cast<long>(id));
  std::unordered_map<long, std::vector<size_t>> by_frame;
  const auto& [tf, txp, typ] = TruthImages(truth);
  for (size_t i = 0; i < tf.size(); ++i) by_frame[static_cast<long>(tf[i])].push_back(i);
  const auto& pid = tracks.Get("particle").values;
  const auto& pf = tracks.Get("frame").values;
  const auto& px = tracks.Get("x").values;
  const auto& py = tracks.Get("y").values;
  pm.match.assign(pid.size(), -1);
  pm.matches.resize(pid.size());
  for (double id : pid) ++pm.length[static_cast<long>(id)];
  for (size_t k = 0; k < pid.size(); ++k) {
    if (!pm.Scored(static_cast<long>(pid[k]))) continue;
    ++pm.scored;
    double best = match_px * match_px;
    for (size_t i : by_frame[static_cast<long>(pf[k])]) {
      const double d2 = std::pow(txp[i] - px[k], 2) + std::pow(typ[i] - py[k], 2);
      if (d2 < match_px * match_px) pm.matches[k].push_back(static_cast<long>(i));
      if (d2 < best) {
        best = d2;
        pm.match[k] = static_cast<long>(i);
      }
    }
    if (pm.match[k] >= 0) {
      ++pm.matched;
      pm.se += best;
    }
  }
  return pm;
}

TrackScore ScoreTracking(const core::Table& tracks, const core::Table& samples,
                         const core::Table& truth, double match_px, int min_length,
                         double min_brightness, double d_m) {
  return ScoreTracking(tracks, samples, truth,
                       MatchTrackPoints(tracks, samples, truth, match_px, min_length),
                       min_brightness, d_m);
}

TrackScore ScoreTracking(const core::Table& tracks, const core::Table& samples,
                         const core::Table& truth, const TrackPointMatches& pm,
                         double min_brightness, double d_m) {
  TrackScore s;
  const auto& tf = truth.Get("frame").values;
  const auto& tid = truth.Get("particle").values;
  const auto& tin = truth.Get("in_sheet").values;
  const auto& tbr = truth.Get("brightness").values;
  const std::vector<double>* tsnr = truth.Has("snr") ? &truth.Get("snr").values : nullptr;
  const auto& tvz = truth.Get("vz").values;
  const auto& tz = truth.Get("z").values;
  const auto& pid = tracks.Get("particle").values;
  const std::vector<long>& match = pm.match;
  const std::vector<std::vector<long>>& matches = pm.matches;
  s.track_points = pm.scored;
  s.matched_points = pm.matched;
  const double se = pm.se;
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
  // The truth row of the track's grain at each point.
  const std::vector<long> followed = FollowedRows(tracks, truth, pm);
  for (const auto& [id, rows] : per_track) {
    // Tracks too short to give samples (written to /tracks, scored neither for purity nor for
    // completeness).
    if (!pm.Scored(id)) continue;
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
  const std::map<std::pair<long, long>, size_t> track_row = TrackRowIndex(tracks);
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
    if (core::InGammaWindow(szd[j])) {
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

core::Result<SelectionScore> ScoreSelection(const core::Table& detections,
                                            const core::Table& tracks, const core::Table& samples,
                                            const core::Table& truth,
                                            const SelectionScoreOptions& o) {
  return ScoreSelection(detections, tracks, samples, truth, nullptr, o);
}

core::Result<SelectionScore> ScoreSelection(const core::Table& detections,
                                            const core::Table& tracks, const core::Table& samples,
                                            const core::Table& truth,
                                            const TrackPointMatches* matches,
                                            const SelectionScoreOptions& o) {
  if (!(o.d_m > 0) || !(o.pixel_size_m > 0) || !(o.exposure_s >= 0) || !(o.match_px > 0)) {
    return core::MakeError(core::ErrorCode::kInvalidArgument,
                           "selection score: d_m and pixel_size_m must be > 0, exposure_s >= 0, "
                           "match_px > 0");
  }
  for (const char* c : {"frame", "x_px", "y_px", "particle", "in_sheet", "snr", "vx", "vz", "z"}) {
    if (!truth.Has(c)) {
      return core::Fail(core::ErrorCode::kData, "selection score: the truth has no column '{}'", c);
    }
  }
  for (const char* c : {"frame", "x", "y"}) {
    if (!detections.Has(c)) {
      return core::Fail(core::ErrorCode::kData,
                        "selection score: the detections have no column '{}'", c);
    }
  }
  SelectionScore sc;
  sc.all.name = "all";
  sc.by_direction = {{"rising"}, {"falling"}};
  for (size_t b = 0; b <= o.streak_edges_px.size(); ++b) {
    const double lo = b == 0 ? 0 : o.streak_edges_px[b - 1];
    sc.by_streak.push_back({b < o.streak_edges_px.size()
                                ? fmt::format("{:g}-{:g} px", lo, o.streak_edges_px[b])
                                : fmt::format(">= {:g} px", lo)});
  }
  // Detections per frame.
  const auto& df = detections.Get("frame").values;
  const auto& dx = detections.Get("x").values;
  const auto& dy = detections.Get("y").values;
  std::unordered_map<long, std::vector<size_t>> det_by_frame;
  long last_frame = -1;
  for (size_t j = 0; j < df.size(); ++j) {
    det_by_frame[static_cast<long>(df[j])].push_back(j);
    last_frame = std::max(last_frame, static_cast<long>(df[j]));
  }
  // The truth row each sampled track point follows.
  std::optional<TrackPointMatches> own;
  if (matches == nullptr) own = MatchTrackPoints(tracks, samples, truth, o.match_px, o.min_length);
  const TrackPointMatches& pm = matches ? *matches : *own;
  const std::vector<long> followed = FollowedRows(tracks, truth, pm);
  const std::map<std::pair<long, long>, size_t> track_row = TrackRowIndex(tracks);
  std::vector<char> sampled(truth.num_rows(), 0);
  const auto& sid = samples.Get("particle").values;
  const auto& sf = samples.Get("frame").values;
  for (size_t j = 0; j < sid.size(); ++j) {
    auto it = track_row.find({static_cast<long>(sid[j]), static_cast<long>(sf[j])});
    if (it != track_row.end() && followed[it->second] >= 0) sampled[followed[it->second]] = 1;
  }
  const auto& [tf, txp, typ] = TruthImages(truth);
  const auto& tin = truth.Get("in_sheet").values;
  const auto& tsnr = truth.Get("snr").values;
  const auto& tvx = truth.Get("vx").values;
  const auto& tvz = truth.Get("vz").values;
  const auto& tz = truth.Get("z").values;
  core::GammaMoments all, on_detected, on_sampled;
  for (size_t i = 0; i < tf.size(); ++i) {
    const double zd = tz[i] / o.d_m;
    if (tin[i] == 0 || !(tsnr[i] >= o.min_snr) || !core::InGammaWindow(zd) ||
        static_cast<long>(tf[i]) > last_frame) {
      continue;
    }
    const double len = std::hypot(tvx[i], tvz[i]) * o.exposure_s / o.pixel_size_m;
    const double reach = o.match_px + 0.25 * len;
    bool det = false;
    if (auto it = det_by_frame.find(static_cast<long>(tf[i])); it != det_by_frame.end()) {
      for (size_t j : it->second) {
        det = det || std::pow(dx[j] - txp[i], 2) + std::pow(dy[j] - typ[i], 2) < reach * reach;
      }
    }
    const bool smp = sampled[i] != 0;
    size_t bin = 0;
    while (bin < o.streak_edges_px.size() && len >= o.streak_edges_px[bin]) ++bin;
    for (SelectionClass* c : {&sc.all, &sc.by_direction[tvz[i] > 0 ? 0 : 1], &sc.by_streak[bin]}) {
      ++c->n;
      c->detected += det;
      c->sampled += smp;
    }
    all.Add(tvz[i]);
    if (det) on_detected.Add(tvz[i]);
    if (smp) on_sampled.Add(tvz[i]);
  }
  // Ratios of gamma estimates: g~ cancels (1 stands for it).
  const double g0 = all.Gamma(1);
  if (std::isfinite(g0) && g0 != 0) {
    sc.gamma_ratio_detected = on_detected.Gamma(1) / g0;
    sc.gamma_ratio_sampled = on_sampled.Gamma(1) / g0;
  }
  return sc;
}

std::string ScoresJson(const TrackScore& t, const SelectionScore& s) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["link_purity"] = num(t.purity());
  j["link_purity_above_bed"] = num(t.purity_above_bed());
  j["links"] = t.links;
  j["completeness_in_sheet"] = num(t.completeness());
  j["completeness_bright"] = num(t.detectable_completeness());
  j["completeness_snr_ge_5"] = num(t.visible_completeness());
  j["position_rms_px"] = num(t.position_rms_px);
  j["vz_rms_error_over_sd"] = num(t.vz_sd > 0 ? t.vz_rms_error / t.vz_sd : NAN);
  j["vz_rms_error_over_sd_window"] =
      num(t.vz_sd_window > 0 ? t.vz_rms_error_window / t.vz_sd_window : NAN);
  auto cls = [&](const SelectionClass& c) {
    return nlohmann::json{{"class", c.name},
                          {"n", c.n},
                          {"detected", c.detected},
                          {"sampled", c.sampled},
                          {"detected_share", num(c.detected_share())},
                          {"sampled_share", num(c.sampled_share())}};
  };
  nlohmann::json w;
  w["all"] = cls(s.all);
  for (const SelectionClass& c : s.by_direction) w["by_direction"].push_back(cls(c));
  for (const SelectionClass& c : s.by_streak) w["by_streak_length"].push_back(cls(c));
  w["gamma_ratio_detected"] = num(s.gamma_ratio_detected);
  w["gamma_ratio_sampled"] = num(s.gamma_ratio_sampled);
  j["window_selection"] = w;
  return j.dump(2);
}

}  // namespace splash::tracking
