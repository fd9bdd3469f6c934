#include "tracking/trackpy_comparison.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>
#include <vector>

namespace splash::tracking {

std::string TrackpyComparison::ToJson() const {
  nlohmann::json j;
  j["features"] = features;
  j["detections"] = detections;
  j["frames"] = frames;
  j["recall_above_p20_mass"] = recall;
  j["recall_all"] = recall_all;
  j["precision"] = precision;
  j["count_ratio_mean"] = count_ratio_mean;
  j["count_ratio_worst"] = count_ratio_worst;
  j["subpixel_middle_fraction"] = subpixel_middle;
  j["trajectories_ge5"] = trajectories;
  j["trajectories_whole"] = trajectories_whole;
  j["trajectories_one_track"] = trajectories_one_track;
  j["links"] = links;
  j["links_judged"] = links_judged;
  j["links_in_trackpy"] = links_in_trackpy;
  return j.dump(2);
}

core::Status CheckTrackpyTable(const core::Table& tp, const std::string& source) {
  for (const char* c : {"frame", "x", "y", "mass", "particle"}) {
    if (!tp.Has(c)) {
      return core::Fail(core::ErrorCode::kData,
                        "{}: missing column '{}' (trackpy's features with trajectory ids: frame, "
                        "x, y, mass, particle)",
                        source, c);
    }
  }
  return core::Ok();
}

namespace {

// The one-to-one match of trackpy's features and splash's detections, per frame.
struct FeatureMatch {
  std::map<long, std::vector<size_t>> det_of;  // detections by frame
  std::vector<long> tp_match;                  // per feature: its detection, -1 for none
  std::vector<long> det_to_tp;                 // per detection: its feature, -1 for none
  std::vector<char> det_near;                  // per detection: a feature within the radius
};

// Nearest neighbours both ways, per frame (brute force: a few hundred per frame). A feature
// matches its nearest detection within radius_px unless a nearer feature takes it (one to one).
// The frames and the per-frame count ratios in *out.
FeatureMatch MatchFeatures(const core::Table& det, const core::Table& tp, double radius_px,
                           TrackpyComparison* out) {
  const auto &df = det.Get("frame").values, &dx = det.Get("x").values, &dy = det.Get("y").values;
  const auto &tf = tp.Get("frame").values, &tx = tp.Get("x").values, &ty = tp.Get("y").values;
  FeatureMatch m;
  std::map<long, std::vector<size_t>> tp_of;
  for (size_t i = 0; i < df.size(); ++i) m.det_of[std::lround(df[i])].push_back(i);
  for (size_t i = 0; i < tf.size(); ++i) tp_of[std::lround(tf[i])].push_back(i);
  std::vector<long>& tp_match = m.tp_match;
  std::vector<long>& det_to_tp = m.det_to_tp;
  tp_match.assign(tf.size(), -1);
  det_to_tp.assign(df.size(), -1);
  std::vector<double> tp_d2(tf.size(), 0), det_best(df.size(), 0);
  m.det_near.assign(df.size(), 0);
  const double r2 = radius_px * radius_px;
  double ratio_sum = 0, worst = 1;
  for (const auto& [frame, tps] : tp_of) {
    const std::vector<size_t>& ds = m.det_of[frame];
    ++out->frames;
    const double ratio = static_cast<double>(ds.size()) / tps.size();
    ratio_sum += ratio;
    if (std::fabs(ratio - 1) > std::fabs(worst - 1)) worst = ratio;
    for (size_t i : tps) {
      double best = r2;
      for (size_t k : ds) {
        const double d2 = (dx[k] - tx[i]) * (dx[k] - tx[i]) + (dy[k] - ty[i]) * (dy[k] - ty[i]);
        if (d2 <= best) {
          best = d2;
          tp_match[i] = static_cast<long>(k);
        }
        if (d2 <= r2) m.det_near[k] = 1;
      }
      tp_d2[i] = best;
    }
  }
  for (size_t i = 0; i < tf.size(); ++i) {  // the nearest feature keeps a shared detection
    const long k = tp_match[i];
    if (k < 0) continue;
    if (det_to_tp[k] < 0 || tp_d2[i] < det_best[k]) {
      det_to_tp[k] = static_cast<long>(i);
      det_best[k] = tp_d2[i];
    }
  }
  for (size_t i = 0; i < tf.size(); ++i) {
    if (tp_match[i] >= 0 && det_to_tp[tp_match[i]] != static_cast<long>(i)) tp_match[i] = -1;
  }
  out->count_ratio_mean = out->frames > 0 ? ratio_sum / out->frames : 0;
  out->count_ratio_worst = worst;
  return m;
}

// Recall (of the features above trackpy's 20th mass percentile, and of all), precision and the
// detections' subpixel distribution.
void ScoreDetections(const core::Table& det, const core::Table& tp, const FeatureMatch& m,
                     TrackpyComparison* out) {
  const auto &dx = det.Get("x").values, &dy = det.Get("y").values;
  const auto& tm = tp.Get("mass").values;
  const size_t n_det = m.det_near.size(), n_tp = m.tp_match.size();
  // trackpy's 20th mass percentile (the lower of the two values around it, of the finite
  // masses; a feature must lie strictly above it).
  std::vector<double> mass;
  for (double v : tm) {
    if (std::isfinite(v)) mass.push_back(v);
  }
  double p20 = 0;
  if (!mass.empty()) {
    std::sort(mass.begin(), mass.end());
    p20 = mass[static_cast<size_t>(0.2 * (mass.size() - 1))];
  }
  long strong = 0, strong_found = 0, found = 0;
  for (size_t i = 0; i < n_tp; ++i) {
    found += m.tp_match[i] >= 0;
    if (tm[i] > p20) {
      ++strong;
      strong_found += m.tp_match[i] >= 0;
    }
  }
  out->recall = strong > 0 ? static_cast<double>(strong_found) / strong : 0;
  out->recall_all = n_tp == 0 ? 0 : static_cast<double>(found) / n_tp;
  long near = 0, middle = 0;
  for (size_t k = 0; k < n_det; ++k) {
    near += m.det_near[k];
    for (double v : {dx[k], dy[k]}) {
      const double f = v - std::floor(v);
      middle += f >= 0.25 && f < 0.75;
    }
  }
  out->precision = n_det == 0 ? 0 : static_cast<double>(near) / n_det;
  out->subpixel_middle = n_det == 0 ? 0 : middle / (2.0 * n_det);
}

// trackpy's trajectories of at least 5 features: followed whole by one splash track, or by one
// track from end to end; `det_track` is each detection's splash track (-1: none).
void ScoreTrajectories(const core::Table& tp, const FeatureMatch& m,
                       const std::vector<long>& det_track, TrackpyComparison* out) {
  const auto &tf = tp.Get("frame").values, &tpid = tp.Get("particle").values;
  std::map<long, std::vector<size_t>> traj;
  for (size_t i = 0; i < tf.size(); ++i) traj[std::lround(tpid[i])].push_back(i);
  long whole = 0, one = 0;
  for (auto& [id, pts] : traj) {
    if (pts.size() < 5) continue;
    ++out->trajectories;
    std::sort(pts.begin(), pts.end(), [&](size_t a, size_t b) { return tf[a] < tf[b]; });
    bool all = true, same = true;
    long first = -2;
    for (size_t i : pts) {
      const long k = m.tp_match[i];
      if (k < 0) {
        all = false;
        continue;
      }
      const long t = det_track[k];
      if (first == -2) first = t;
      if (t < 0 || t != first) same = false;
    }
    whole += all && same && first >= 0;
    one += same && first >= 0 && m.tp_match[pts.front()] >= 0 && m.tp_match[pts.back()] >= 0;
  }
  out->trajectories_whole =
      out->trajectories > 0 ? static_cast<double>(whole) / out->trajectories : 0;
  out->trajectories_one_track =
      out->trajectories > 0 ? static_cast<double>(one) / out->trajectories : 0;
}

}  // namespace

core::Result<TrackpyComparison> CompareWithTrackpy(const core::Table& det, const core::Table& trk,
                                                   const core::Table& tp, double radius_px) {
  SPLASH_RETURN_IF_ERROR(CheckTrackpyTable(tp, "trackpy table"));
  struct Need {
    const core::Table* table;
    const char* name;
    std::vector<const char*> columns;
  };
  for (const Need& n : {Need{&det, "detections", {"frame", "x", "y"}},
                        Need{&trk, "tracks", {"particle", "frame", "x", "y"}}}) {
    for (const char* c : n.columns) {
      if (!n.table->Has(c)) {
        return core::Fail(core::ErrorCode::kData, "{} table: missing column '{}'", n.name, c);
      }
    }
  }
  TrackpyComparison out;
  const auto &dx = det.Get("x").values, &dy = det.Get("y").values;
  out.features = static_cast<long>(tp.Get("frame").values.size());
  out.detections = static_cast<long>(det.Get("frame").values.size());
  FeatureMatch m = MatchFeatures(det, tp, radius_px, &out);
  ScoreDetections(det, tp, m, &out);
  // The splash track of each detection, by frame and exact position.
  const auto &kp = trk.Get("particle").values, &kf = trk.Get("frame").values;
  const auto &kx = trk.Get("x").values, &ky = trk.Get("y").values;
  std::vector<long> det_track(dx.size(), -1), point_det(kp.size(), -1);
  for (size_t q = 0; q < kp.size(); ++q) {
    for (size_t k : m.det_of[std::lround(kf[q])]) {
      if (dx[k] == kx[q] && dy[k] == ky[q]) {
        det_track[k] = std::lround(kp[q]);
        point_det[q] = static_cast<long>(k);
        break;
      }
    }
  }
  ScoreTrajectories(tp, m, det_track, &out);
  // splash's links (rows of one track are contiguous, in frame order).
  const auto& tpid = tp.Get("particle").values;
  long agree = 0;
  for (size_t q = 1; q < kp.size(); ++q) {
    if (kp[q] != kp[q - 1]) continue;
    ++out.links;
    const long a = point_det[q - 1], b = point_det[q];
    if (a < 0 || b < 0 || m.det_to_tp[a] < 0 || m.det_to_tp[b] < 0) continue;
    ++out.links_judged;
    agree += tpid[m.det_to_tp[a]] == tpid[m.det_to_tp[b]];
  }
  out.links_in_trackpy = out.links_judged > 0 ? static_cast<double>(agree) / out.links_judged : 0;
  return out;
}

}  // namespace splash::tracking
