#include "tracking/linker.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace splash::tracking {
namespace {

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Constant-acceleration extrapolation from point a to k frames beyond it, through the points b
// and c that lie on the other side of a (earlier for a forward prediction, later for the
// backward one; times are frame distances): the acceleration from the second difference of a, b,
// c, or (0, ay0) without c; the velocity at a under that acceleration.
void Extrapolate(const TrackPoint& a, const TrackPoint& b, const TrackPoint* c, double ay0,
                 double k, double* px, double* py) {
  const double dt1 = std::abs(a.frame - b.frame);
  const double v1x = (a.x - b.x) / dt1, v1y = (a.y - b.y) / dt1;
  double ax = 0, ay = ay0;
  if (c) {
    const double dt2 = std::abs(b.frame - c->frame);
    const double v2x = (b.x - c->x) / dt2, v2y = (b.y - c->y) / dt2;
    ax = (v1x - v2x) / (0.5 * (dt1 + dt2));
    ay = (v1y - v2y) / (0.5 * (dt1 + dt2));
  }
  const double vx = v1x + 0.5 * ax * dt1, vy = v1y + 0.5 * ay * dt1;
  *px = a.x + vx * k + 0.5 * ax * k * k;
  *py = a.y + vy * k + 0.5 * ay * k * k;
}

// Backward prediction error of point k of a track from points k+1, k+2, k+3, per frame: constant
// acceleration (ballistic) or constant velocity.
double BackwardResidual(const std::vector<TrackPoint>& p, size_t k, bool accel) {
  const double kk = p[k + 1].frame - p[k].frame;
  double px, py;
  Extrapolate(p[k + 1], p[k + 2], accel ? &p[k + 3] : nullptr, 0, kk, &px, &py);
  return std::hypot(p[k].x - px, p[k].y - py) / kk;
}

// Position at `frame` of a straight line under gravity (y += gravity_px tau^2 / 2) fitted by
// least squares to the last (from_end) or first five points of a track: the extrapolation used
// to join track pieces across a gap (a quadratic through three noisy points extrapolates
// tens of times its noise over a few frames; this stays within a few times it).
void FitLine(const std::vector<TrackPoint>& p, bool from_end, int frame, double gravity_px,
             double* x, double* y) {
  const size_t n = std::min<size_t>(p.size(), 5);
  const size_t lo = from_end ? p.size() - n : 0;
  double st = 0, stt = 0, sx = 0, sy = 0, stx = 0, sty = 0;
  for (size_t k = lo; k < lo + n; ++k) {
    const double tau = p[k].frame - frame;
    const double yy = p[k].y - 0.5 * gravity_px * tau * tau;
    st += tau;
    stt += tau * tau;
    sx += p[k].x;
    sy += yy;
    stx += tau * p[k].x;
    sty += tau * yy;
  }
  const double det = n * stt - st * st;
  // Intercept at tau = 0 (the target frame); the points span >= 2 frames, so det > 0.
  *x = (stt * sx - st * stx) / det;
  *y = (stt * sy - st * sty) / det;
}

// Speed between two track points, px per frame.
double Speed(const TrackPoint& a, const TrackPoint& b) {
  return std::hypot(a.x - b.x, a.y - b.y) / std::abs(a.frame - b.frame);
}

// Forward prediction error of point k+1 of a track from points k, k-1, k-2, per frame.
double ForwardResidual(const std::vector<TrackPoint>& p, size_t k, bool accel) {
  const double kk = p[k + 1].frame - p[k].frame;
  double px, py;
  Extrapolate(p[k], p[k - 1], accel ? &p[k - 2] : nullptr, 0, kk, &px, &py);
  return std::hypot(p[k + 1].x - px, p[k + 1].y - py) / kk;
}

}  // namespace

core::Result<MotionModel> ParseMotionModel(const std::string& name, const std::string& key) {
  if (name == "ballistic") return MotionModel::kBallistic;
  if (name == "constant-velocity") return MotionModel::kConstantVelocity;
  if (name == "nearest") return MotionModel::kNearest;
  return core::Fail(core::ErrorCode::kInvalidArgument,
                    "{} must be \"ballistic\", \"constant-velocity\" or \"nearest\", got \"{}\"",
                    key, name);
}

const char* MotionModelName(MotionModel m) {
  switch (m) {
    case MotionModel::kBallistic:
      return "ballistic";
    case MotionModel::kConstantVelocity:
      return "constant-velocity";
    case MotionModel::kNearest:
      return "nearest";
  }
  return "?";
}

std::string MotionAdvice(const LinkStats& s, MotionModel chosen) {
  if (s.predictions < 200) return "";
  const double n = static_cast<double>(s.predictions);
  const std::pair<MotionModel, double> miss[3] = {
      {MotionModel::kBallistic, 1 - s.hits_ballistic / n},
      {MotionModel::kConstantVelocity, 1 - s.hits_constant_velocity / n},
      {MotionModel::kNearest, 1 - s.hits_nearest / n}};
  double mine = 0;
  std::pair<MotionModel, double> best = miss[0];
  for (const auto& m : miss) {
    if (m.first == chosen) mine = m.second;
    if (m.second < best.second) best = m;
  }
  if (best.first == chosen || !(mine > 2 * best.second && mine > best.second + 0.1)) return "";
  return fmt::format(
      "the {} motion model's predictions missed {:.0f} % of the time (no detection within the "
      "search radius), a {} prediction would have missed {:.0f} %: try --motion {}",
      MotionModelName(chosen), 100 * mine, MotionModelName(best.first), 100 * best.second,
      MotionModelName(best.first));
}

core::Status LinkerOptions::Validate() const {
  using core::ErrorCode;
  if (!(search_radius_px > 0 && new_track_radius_px > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "link.search_radius_px (--search-radius) and link.new_track_radius_px "
                      "(--new-track-radius) must be > 0, got {} and {}",
                      search_radius_px, new_track_radius_px);
  }
  if (max_gap < 0) return core::Fail(ErrorCode::kInvalidArgument, "link.max_gap must be >= 0");
  if (gap_radius_growth_px < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "link.gap_radius_growth_px must be >= 0");
  }
  if (!(gate_sigma >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "link.gate_sigma must be >= 0");
  }
  if ((gate_sigma > 0 || backward_sigma > 0) &&
      !(min_search_radius_px > 0 && min_search_radius_px <= search_radius_px)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "link.min_search_radius_px must be in (0, search_radius_px]");
  }
  if (stitch_max_gap < -1 || !(stitch_radius_px > 0) || !(stitch_radius_growth_px >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "link.stitch_max_gap must be >= -1, stitch_radius_px > 0 and "
                      "stitch_radius_growth_px >= 0");
  }
  if (!(exposure_frames >= 0) || !(streak_excess_px >= 0) || !(streak_excess_rel >= 0) ||
      !(end_streak_excess_px >= 0) || !(end_streak_excess_rel >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "link.exposure_frames and the streak_excess tolerances must be >= 0");
  }
  if (!(backward_sigma >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "link.backward_sigma must be >= 0");
  }
  if (!(streak_prior_rel >= 0) || !(streak_prior_min_px >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "link.streak_prior_rel and link.streak_prior_min_px must be >= 0");
  }
  if (max_component < 2) {
    return core::Fail(ErrorCode::kInvalidArgument, "link.max_component must be >= 2");
  }
  return core::Ok();
}

void Linker::Predict(const Live& t, int frame, double* px, double* py, double* gate) const {
  const auto& pts = t.track.points;
  const int k = frame - t.last_frame;
  const TrackPoint& a = pts.back();
  if (o_.motion == MotionModel::kNearest) {
    *px = a.x;
    *py = a.y;
  }
  if (pts.size() == 1 && o_.motion == MotionModel::kNearest) {
    *gate = o_.search_radius_px + o_.gap_radius_growth_px * (k - 1);
    return;
  }
  if (pts.size() == 1) {
    const double prior = std::hypot(prior_dx_, prior_dy_);
    if (o_.streak_prior_rel > 0 && o_.exposure_frames > 0 &&
        a.streak_length >= o_.streak_prior_min_px && prior > 0) {
      const double th = a.streak_angle * M_PI / 180;
      double ux = std::cos(th), uy = std::sin(th);
      const double along = (ux * prior_dx_ + uy * prior_dy_) / prior;
      if (std::fabs(along) >= 0.5) {  // within 60 degrees of the mean flow: the sign is known
        if (along < 0) {
          ux = -ux;
          uy = -uy;
        }
        const double step = a.streak_length / o_.exposure_frames;  // px per frame
        *px = a.x + ux * step * k;
        const double g = o_.motion == MotionModel::kBallistic ? o_.gravity_px : 0.0;
        *py = a.y + uy * step * k + 0.5 * g * k * k;
        *gate = std::min(o_.new_track_radius_px, o_.search_radius_px + o_.streak_prior_rel * step) +
                o_.gap_radius_growth_px * (k - 1);
        return;
      }
    }
    *px = a.x + prior_dx_ * k;
    *py = a.y + prior_dy_ * k;
    *gate = o_.new_track_radius_px + o_.gap_radius_growth_px * (k - 1);
    return;
  }
  if (o_.motion == MotionModel::kBallistic) {
    const TrackPoint* c = pts.size() >= 3 ? &pts[pts.size() - 3] : nullptr;
    Extrapolate(a, pts[pts.size() - 2], c, o_.gravity_px, k, px, py);
  } else if (o_.motion == MotionModel::kConstantVelocity) {
    Extrapolate(a, pts[pts.size() - 2], nullptr, 0, k, px, py);
  }
  double base = o_.search_radius_px;
  if (o_.gate_sigma > 0 && t.innovations >= 2) {
    base = std::clamp(o_.gate_sigma * std::sqrt(t.innovation2), o_.min_search_radius_px,
                      o_.search_radius_px);
  }
  *gate = base + o_.gap_radius_growth_px * (k - 1);
}

void Linker::AddFrame(int frame, const std::vector<Detection>& dets) {
  const int nd = static_cast<int>(dets.size());
  // Cells of at least the track gate (DetectionGrid).
  ws_.grid.Build(dets, o_.search_radius_px);
  // The mean-flow prior of one-point tracks, once per frame.
  prior_dx_ = recent_dx_.empty() ? o_.prior_dx_px : MedianOf(recent_dx_);
  prior_dy_ = recent_dy_.empty() ? o_.prior_dy_px : MedianOf(recent_dy_);
  GateLinks(frame, dets);
  CountMotionHits(frame);
  std::vector<int> det_to_track(nd, -1), track_to_det(live_.size(), -1);
  Assign(nd, &det_to_track, &track_to_det);
  ApplyLinks(frame, dets, det_to_track, track_to_det);
}

void Linker::GateLinks(int frame, const std::vector<Detection>& dets) {
  Workspace& w = ws_;
  const int nt = static_cast<int>(live_.size());
  // Link costs: the squared distance to the prediction over the track's squared gate, and 1 for
  // a track left unlinked or a detection starting a track (normalised_cost), or the squared
  // distance and the squared gates (the alternative).
  const bool norm = o_.normalised_cost;
  std::vector<Edge>& gated = w.edges;
  gated.clear();
  std::vector<double>& gate2 = w.gate2;
  gate2.resize(nt);
  w.pred_x.resize(nt);
  w.pred_y.resize(nt);
  for (int i = 0; i < nt; ++i) {
    double px, py, gate;
    Predict(live_[i], frame, &px, &py, &gate);
    gate2[i] = gate * gate;
    w.pred_x[i] = px;
    w.pred_y[i] = py;
    // The longest streak this grain can leave: its speed times the exposure, plus the margin.
    double max_len = std::numeric_limits<double>::infinity();
    double weak_min_len = 0;
    const auto& tp = live_[i].track.points;
    if (o_.exposure_frames > 0 && tp.size() >= 2) {
      const double k = frame - live_[i].last_frame;
      // The predicted speed; the nearest model's prediction carries none, so the last step's.
      const double speed = o_.motion == MotionModel::kNearest
                               ? Speed(tp.back(), tp[tp.size() - 2])
                               : std::hypot(px - tp.back().x, py - tp.back().y) / k;
      max_len = MaxStreakLength(speed);
      // A weak streak must also be as long as the speed implies (the test of a track's ends).
      weak_min_len = MinStreakLength(speed);
    }
    w.grid.ForEachNear(px, py, gate, [&](int j, double d2) {
      if (d2 > gate2[i] || dets[j].streak_length > max_len) return true;
      // Weak detections: established tracks only, with a streak of the expected length.
      if (dets[j].weak && (tp.size() < 2 || dets[j].streak_length < weak_min_len)) return true;
      gated.push_back({i, j, norm ? d2 / gate2[i] : d2});
      return true;
    });
  }
}

// The motion check (LinkStats::hits_*): would each model's prediction have found a detection?
void Linker::CountMotionHits(int frame) {
  const DetectionGrid& grid = ws_.grid;
  const int nt = static_cast<int>(live_.size());
  for (int i = 0; i < nt; ++i) {
    const auto& tp = live_[i].track.points;
    if (tp.size() < 2 || !grid.any()) continue;
    const int k = frame - live_[i].last_frame;
    const double r = o_.search_radius_px + o_.gap_radius_growth_px * (k - 1);
    const TrackPoint* c = tp.size() >= 3 ? &tp[tp.size() - 3] : nullptr;
    double bx, by, vx, vy;
    Extrapolate(tp.back(), tp[tp.size() - 2], c, o_.gravity_px, k, &bx, &by);
    Extrapolate(tp.back(), tp[tp.size() - 2], nullptr, 0, k, &vx, &vy);
    ++stats_.predictions;
    stats_.hits_ballistic += grid.AnyWithin(bx, by, r);
    stats_.hits_constant_velocity += grid.AnyWithin(vx, vy, r);
    stats_.hits_nearest += grid.AnyWithin(tp.back().x, tp.back().y, r);
  }
}

void Linker::ApplyLinks(int frame, const std::vector<Detection>& dets,
                        const std::vector<int>& det_to_track,
                        const std::vector<int>& track_to_det) {
  Workspace& w = ws_;
  const int nt = static_cast<int>(track_to_det.size());
  const int nd = static_cast<int>(dets.size());
  // Apply links, collect displacement statistics.
  std::vector<double>& dxs = w.dxs;
  std::vector<double>& dys = w.dys;
  dxs.clear();
  dys.clear();
  std::vector<Live> next;
  next.reserve(live_.size() + nd);
  for (int i = 0; i < nt; ++i) {
    Live& t = live_[i];
    const int j = track_to_det[i];
    if (j >= 0) {
      const int k = frame - t.last_frame;
      if (k > 1) ++stats_.gap_links;
      ++stats_.links;
      if (dets[j].weak) ++stats_.weak_links;
      if (t.track.points.size() >= 2) {
        dxs.push_back((dets[j].x - t.track.points.back().x) / k);
        dys.push_back((dets[j].y - t.track.points.back().y) / k);
      }
      if (t.track.points.size() >= 3) {
        // Prediction error of a constant-acceleration prediction, per frame of the step.
        const double e2 =
            (std::pow(dets[j].x - w.pred_x[i], 2) + std::pow(dets[j].y - w.pred_y[i], 2)) /
            (static_cast<double>(k) * k);
        const double a = t.innovations < 4 ? 1.0 / (t.innovations + 1) : 0.25;
        t.innovation2 += a * (e2 - t.innovation2);
        ++t.innovations;
      }
      t.track.points.push_back({frame, j, dets[j].x, dets[j].y, dets[j].streak_length,
                                dets[j].streak_angle, dets[j].weak, dets[j].mass});
      t.last_frame = frame;
      next.push_back(std::move(t));
    } else if (frame - t.last_frame > o_.max_gap) {
      Emit(std::move(t.track));
    } else {
      next.push_back(std::move(t));
    }
  }
  for (int j = 0; j < nd; ++j) {
    if (det_to_track[j] >= 0) continue;
    if (dets[j].weak) {  // never starts a track
      ++stats_.weak_unlinked;
      continue;
    }
    Live t;
    t.track.id = next_id_++;
    t.track.points.push_back({frame, j, dets[j].x, dets[j].y, dets[j].streak_length,
                              dets[j].streak_angle, dets[j].weak, dets[j].mass});
    t.last_frame = frame;
    ++stats_.tracks_started;
    next.push_back(std::move(t));
  }
  live_ = std::move(next);
  if (o_.stitch_max_gap >= 0) {
    std::vector<int> young;
    for (int i = 0; i < static_cast<int>(live_.size()); ++i) {
      if (live_[i].last_frame == frame && live_[i].track.points.size() == 3) young.push_back(i);
    }
    Stitch(frame, young);
  }
  if (dxs.size() >= 3) {
    recent_dx_ = dxs;
    recent_dy_ = dys;
  }
}

double Linker::MaxStreakLength(double speed) const {
  return speed * o_.exposure_frames * (1 + o_.streak_excess_rel) + o_.streak_excess_px;
}

double Linker::MinStreakLength(double speed) const {
  return speed * o_.exposure_frames * (1 - o_.streak_excess_rel) - o_.streak_excess_px;
}

void Linker::Emit(Track&& t) {
  std::vector<TrackPoint>& p = t.points;
  if (o_.exposure_frames > 0) {
    // Partly lit streaks at the ends (see LinkerOptions::exposure_frames).
    auto partial = [&](const TrackPoint& end, const TrackPoint& a, const TrackPoint& b) {
      const double speed = Speed(a, b), expected = speed * o_.exposure_frames;
      const double min_len = MinStreakLength(speed);
      const double max_len = expected * (1 + o_.end_streak_excess_rel) + o_.end_streak_excess_px;
      return end.streak_length < min_len || end.streak_length > max_len;
    };
    if (p.size() >= 4 && partial(p.back(), p[p.size() - 2], p[p.size() - 3])) {
      p.pop_back();
      ++stats_.partial_ends;
    }
    if (p.size() >= 4 && partial(p.front(), p[1], p[2])) {
      p.erase(p.begin());
      ++stats_.partial_ends;
    }
  }
  if (!(o_.backward_sigma > 0) || p.size() < 5 || o_.motion == MotionModel::kNearest) {
    Park(std::move(t));
    return;
  }
  // The tail: the last two links have no three points after them, so no backward prediction;
  // the forward prediction of point k+1 from points k, k-1, k-2 must accept them instead, within
  // backward_sigma x the track's rms forward error (clamped as below). A failed tail link
  // ends the track there; the points after it start a new one. (A track ending in a switch to a
  // neighbour's image carried its velocity fit away at the end points.)
  const size_t n = p.size();
  std::vector<double> fwd;
  const bool accel = o_.motion == MotionModel::kBallistic;
  for (size_t k = 2; k + 1 < n; ++k) fwd.push_back(ForwardResidual(p, k, accel));
  const double fwd_gate = std::clamp(o_.backward_sigma * 1.2011 * MedianOf(fwd),
                                     o_.min_search_radius_px, o_.search_radius_px);
  std::vector<TrackPoint> tail;
  for (size_t k = std::max<size_t>(2, n - 3); k + 1 < n; ++k) {
    if (ForwardResidual(p, k, accel) <= fwd_gate) continue;
    tail.assign(p.begin() + k + 1, p.end());
    p.resize(k + 1);
    ++stats_.tail_cuts;
    break;
  }
  Park(SplitBackward(std::move(t)));
  if (!tail.empty()) {
    Track rest;
    rest.id = next_id_++;
    rest.points = std::move(tail);
    finished_.push_back(std::move(rest));
  }
}

void Linker::Park(Track&& t) {
  if (o_.stitch_max_gap >= 0 && t.points.size() >= 3) {
    ended_.push_back(std::move(t));
  } else {
    finished_.push_back(std::move(t));
  }
}

void Linker::Stitch(int frame, const std::vector<int>& young) {
  // Candidates: (young live track, ended track) pairs whose gap is within stitch_max_gap and
  // whose extrapolations meet within the gate both ways; taken greedily by cost.
  struct Pair {
    int live, ended;
    double cost;
  };
  std::vector<Pair> pairs;
  for (int i : young) {
    const std::vector<TrackPoint>& b = live_[i].track.points;
    for (int e = 0; e < static_cast<int>(ended_.size()); ++e) {
      const std::vector<TrackPoint>& a = ended_[e].points;
      const int missing = b.front().frame - a.back().frame - 1;
      if (missing < 0 || missing > o_.stitch_max_gap) continue;
      if (o_.exposure_frames > 0) {  // the shape gate of AddFrame, from the ended track's speed
        if (b.front().streak_length > MaxStreakLength(Speed(a[a.size() - 1], a[a.size() - 2]))) {
          continue;
        }
      }
      const double gate = o_.stitch_radius_px + o_.stitch_radius_growth_px * (missing + 1);
      double fx, fy, bx, by;
      if (o_.motion == MotionModel::kNearest) {  // no motion: the pieces' own ends
        fx = a.back().x;
        fy = a.back().y;
        bx = b.front().x;
        by = b.front().y;
      } else {
        const double g = o_.motion == MotionModel::kBallistic ? o_.gravity_px : 0.0;
        FitLine(a, /*from_end=*/true, b.front().frame, g, &fx, &fy);
        FitLine(b, /*from_end=*/false, a.back().frame, g, &bx, &by);
      }
      const double d2f = std::pow(fx - b.front().x, 2) + std::pow(fy - b.front().y, 2);
      const double d2b = std::pow(bx - a.back().x, 2) + std::pow(by - a.back().y, 2);
      if (d2f > gate * gate || d2b > gate * gate) continue;
      pairs.push_back({i, e, (d2f + d2b) / (gate * gate)});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return x.cost < y.cost ||
           (x.cost == y.cost && (x.live < y.live || (x.live == y.live && x.ended < y.ended)));
  });
  std::vector<char> live_used(live_.size(), 0), ended_used(ended_.size(), 0);
  for (const Pair& q : pairs) {
    if (live_used[q.live] || ended_used[q.ended]) continue;
    live_used[q.live] = ended_used[q.ended] = 1;
    Track& b = live_[q.live].track;
    Track& a = ended_[q.ended];
    a.points.insert(a.points.end(), b.points.begin(), b.points.end());
    b.points = std::move(a.points);
    b.id = a.id;
    ++stats_.stitches;
  }
  // Ended tracks no young track can reach any more are finished.
  const int horizon = o_.stitch_max_gap + 3 + 2 * o_.max_gap;
  std::vector<Track> keep;
  for (size_t e = 0; e < ended_.size(); ++e) {
    if (ended_used[e]) continue;
    if (frame - ended_[e].points.back().frame > horizon) {
      finished_.push_back(std::move(ended_[e]));
    } else {
      keep.push_back(std::move(ended_[e]));
    }
  }
  ended_ = std::move(keep);
}

Track Linker::SplitBackward(Track&& t) {
  const std::vector<TrackPoint>& p = t.points;
  if (p.size() < 6) return std::move(t);
  // Forward-backward consistency: every link k -> k+1 was accepted by the forward prediction
  // from the past; the backward prediction of point k from the three points after it must
  // accept it too. Gate: backward_sigma x the track's own rms backward error (robust: from the
  // median), between min_search_radius_px and search_radius_px. A failed link splits the track.
  const size_t nl = p.size() - 3;  // links k -> k+1 with three points after k
  std::vector<double> r(nl);
  const bool accel = o_.motion == MotionModel::kBallistic;
  for (size_t k = 0; k < nl; ++k) r[k] = BackwardResidual(p, k, accel);
  // For a 2D Gaussian error the rms of |e| is 1.20 x its median.
  const double rms = 1.2011 * MedianOf(r);
  const double gate =
      std::clamp(o_.backward_sigma * rms, o_.min_search_radius_px, o_.search_radius_px);
  size_t start = 0;
  for (size_t k = 0; k < nl; ++k) {
    // A switch between grains also spoils the backward predictions whose three points straddle
    // it: of a run of failed links, the last one (its three points all after the switch) is cut.
    if (r[k] <= gate || (k + 1 < nl && r[k + 1] > gate)) continue;
    Track piece;
    piece.id = start == 0 ? t.id : next_id_++;
    piece.points.assign(p.begin() + start, p.begin() + k + 1);
    finished_.push_back(std::move(piece));
    ++stats_.backward_cuts;
    start = k + 1;
  }
  if (start == 0) return std::move(t);
  Track last;
  last.id = next_id_++;
  last.points.assign(p.begin() + start, p.end());
  return last;
}

std::vector<Track> Linker::TakeFinished() {
  std::vector<Track> out;
  out.reserve(finished_.size());
  for (Track& t : finished_) {
    std::vector<TrackPoint>& p = t.points;
    size_t lead = 0;
    while (lead < p.size() && p[lead].weak) ++lead;
    stats_.weak_trimmed += static_cast<long>(lead);
    if (lead == p.size()) continue;
    p.erase(p.begin(), p.begin() + static_cast<long>(lead));
    out.push_back(std::move(t));
  }
  finished_.clear();
  return out;
}

void Linker::Finish() {
  for (Live& t : live_) Emit(std::move(t.track));
  live_.clear();
  for (Track& t : ended_) finished_.push_back(std::move(t));
  ended_.clear();
}

}  // namespace splash::tracking
