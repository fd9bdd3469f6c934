#include "tracking/linker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace splash::tracking {
namespace {

struct UnionFind {
  std::vector<int> p;
  explicit UnionFind(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int Find(int x) { return p[x] == x ? x : p[x] = Find(p[x]); }
  void Unite(int a, int b) { p[Find(a)] = Find(b); }
};

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

core::Status LinkerOptions::Validate() const {
  using core::ErrorCode;
  if (!(search_radius_px > 0 && new_track_radius_px > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "link: search radii must be > 0");
  }
  if (max_gap < 0) return core::Fail(ErrorCode::kInvalidArgument, "link.max_gap must be >= 0");
  if (gap_radius_growth_px < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "link.gap_radius_growth_px must be >= 0");
  }
  if (max_component < 2) {
    return core::Fail(ErrorCode::kInvalidArgument, "link.max_component must be >= 2");
  }
  return core::Ok();
}

std::vector<int> SolveAssignment(const std::vector<double>& cost, int n, int m) {
  // Hungarian algorithm with potentials (e-maxx formulation), 1-based internally.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(m + 1, 0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> row_to_col(n, -1);
  for (int j = 1; j <= m; ++j) {
    if (p[j] != 0) row_to_col[p[j] - 1] = j - 1;
  }
  return row_to_col;
}

void Linker::Predict(const Live& t, int frame, double* px, double* py, double* gate) const {
  const auto& pts = t.track.points;
  const int k = frame - t.last_frame;
  const TrackPoint& a = pts.back();
  if (pts.size() == 1) {
    const double dx = recent_dx_.empty() ? o_.prior_dx_px : MedianOf(recent_dx_);
    const double dy = recent_dy_.empty() ? o_.prior_dy_px : MedianOf(recent_dy_);
    *px = a.x + dx * k;
    *py = a.y + dy * k;
    *gate = o_.new_track_radius_px + o_.gap_radius_growth_px * (k - 1);
    return;
  }
  const TrackPoint& b = pts[pts.size() - 2];
  const double dt1 = a.frame - b.frame;
  double ax = 0, ay = o_.gravity_px;
  if (pts.size() >= 3) {
    const TrackPoint& c = pts[pts.size() - 3];
    const double dt2 = b.frame - c.frame;
    const double v1x = (a.x - b.x) / dt1, v1y = (a.y - b.y) / dt1;
    const double v2x = (b.x - c.x) / dt2, v2y = (b.y - c.y) / dt2;
    ax = (v1x - v2x) / (0.5 * (dt1 + dt2));
    ay = (v1y - v2y) / (0.5 * (dt1 + dt2));
  }
  // Velocity at the last point under constant acceleration.
  const double vx = (a.x - b.x) / dt1 + 0.5 * ax * dt1;
  const double vy = (a.y - b.y) / dt1 + 0.5 * ay * dt1;
  *px = a.x + vx * k + 0.5 * ax * k * k;
  *py = a.y + vy * k + 0.5 * ay * k * k;
  *gate = o_.search_radius_px + o_.gap_radius_growth_px * (k - 1);
}

void Linker::AddFrame(int frame, const std::vector<Detection>& dets) {
  const int nt = static_cast<int>(live_.size());
  const int nd = static_cast<int>(dets.size());
  // Grid of detections.
  const double cell = std::max(o_.search_radius_px, 4.0);
  auto key = [&](double x, double y) {
    const long cx = static_cast<long>(std::floor(x / cell));
    const long cy = static_cast<long>(std::floor(y / cell));
    return (cx << 32) ^ (cy & 0xffffffffL);
  };
  std::unordered_map<long, std::vector<int>> grid;
  for (int j = 0; j < nd; ++j) grid[key(dets[j].x, dets[j].y)].push_back(j);
  struct Edge {
    int t, d;
    double cost;
  };
  std::vector<Edge> edges;
  std::vector<double> gate2(nt);
  for (int i = 0; i < nt; ++i) {
    double px, py, gate;
    Predict(live_[i], frame, &px, &py, &gate);
    gate2[i] = gate * gate;
    const long r = static_cast<long>(std::ceil(gate / cell));
    const long cx = static_cast<long>(std::floor(px / cell));
    const long cy = static_cast<long>(std::floor(py / cell));
    for (long gx = cx - r; gx <= cx + r; ++gx) {
      for (long gy = cy - r; gy <= cy + r; ++gy) {
        auto it = grid.find((gx << 32) ^ (gy & 0xffffffffL));
        if (it == grid.end()) continue;
        for (int j : it->second) {
          const double dx = dets[j].x - px, dy = dets[j].y - py;
          const double d2 = dx * dx + dy * dy;
          if (d2 <= gate2[i]) edges.push_back({i, j, d2});
        }
      }
    }
  }
  // Components of the bipartite graph (tracks 0..nt-1, detections nt..nt+nd-1).
  UnionFind uf(nt + nd);
  for (const Edge& e : edges) uf.Unite(e.t, nt + e.d);
  std::unordered_map<int, std::vector<int>> comp_edges;
  for (size_t k = 0; k < edges.size(); ++k)
    comp_edges[uf.Find(edges[k].t)].push_back(static_cast<int>(k));
  std::vector<int> det_to_track(nd, -1), track_to_det(nt, -1);
  for (auto& [root, eidx] : comp_edges) {
    std::vector<int> ts, ds;
    std::unordered_map<int, int> tpos, dpos;
    for (int k : eidx) {
      if (tpos.emplace(edges[k].t, ts.size()).second) ts.push_back(edges[k].t);
      if (dpos.emplace(edges[k].d, ds.size()).second) ds.push_back(edges[k].d);
    }
    const int a = static_cast<int>(ts.size()), b = static_cast<int>(ds.size());
    stats_.largest_component = std::max<long>(stats_.largest_component, a + b);
    if (a + b > o_.max_component) {
      ++stats_.greedy_components;
      std::vector<int> order(eidx);
      std::sort(order.begin(), order.end(),
                [&](int x, int y) { return edges[x].cost < edges[y].cost; });
      for (int k : order) {
        if (track_to_det[edges[k].t] < 0 && det_to_track[edges[k].d] < 0) {
          track_to_det[edges[k].t] = edges[k].d;
          det_to_track[edges[k].d] = edges[k].t;
        }
      }
      continue;
    }
    // Square (a + b) problem: real links, "track unlinked" and "detection unlinked" dummies.
    const int n = a + b;
    const double big = 1e18;
    std::vector<double> cost(static_cast<size_t>(n) * n, big);
    for (int k : eidx) cost[tpos[edges[k].t] * n + dpos[edges[k].d]] = edges[k].cost;
    for (int i = 0; i < a; ++i) cost[i * n + b + i] = gate2[ts[i]];  // track i ends or gaps
    for (int j = 0; j < b; ++j) {
      // Detection j starts a new track: dummy row a + j, real column j.
      double g = 0;
      for (int k : eidx) {
        if (edges[k].d == ds[j]) g = std::max(g, gate2[edges[k].t]);
      }
      cost[(a + j) * n + j] = g;
      for (int i = 0; i < a; ++i) cost[(a + j) * n + b + i] = 0;  // dummy-dummy
    }
    const std::vector<int> sol = SolveAssignment(cost, n, n);
    for (int i = 0; i < a; ++i) {
      const int j = sol[i];
      if (j >= 0 && j < b && cost[i * n + j] < big) {
        track_to_det[ts[i]] = ds[j];
        det_to_track[ds[j]] = ts[i];
      }
    }
  }
  // Apply links, collect displacement statistics.
  std::vector<double> dxs, dys;
  std::vector<Live> next;
  next.reserve(live_.size() + nd);
  for (int i = 0; i < nt; ++i) {
    Live& t = live_[i];
    const int j = track_to_det[i];
    if (j >= 0) {
      const int k = frame - t.last_frame;
      if (k > 1) ++stats_.gap_links;
      ++stats_.links;
      if (t.track.points.size() >= 2) {
        dxs.push_back((dets[j].x - t.track.points.back().x) / k);
        dys.push_back((dets[j].y - t.track.points.back().y) / k);
      }
      t.track.points.push_back({frame, j, dets[j].x, dets[j].y});
      t.last_frame = frame;
      next.push_back(std::move(t));
    } else if (frame - t.last_frame > o_.max_gap) {
      finished_.push_back(std::move(t.track));
    } else {
      next.push_back(std::move(t));
    }
  }
  for (int j = 0; j < nd; ++j) {
    if (det_to_track[j] >= 0) continue;
    Live t;
    t.track.id = next_id_++;
    t.track.points.push_back({frame, j, dets[j].x, dets[j].y});
    t.last_frame = frame;
    ++stats_.tracks_started;
    next.push_back(std::move(t));
  }
  live_ = std::move(next);
  if (dxs.size() >= 3) {
    recent_dx_ = dxs;
    recent_dy_ = dys;
  }
}

std::vector<Track> Linker::TakeFinished() {
  std::vector<Track> out;
  out.swap(finished_);
  return out;
}

void Linker::Finish() {
  for (Live& t : live_) finished_.push_back(std::move(t.track));
  live_.clear();
}

}  // namespace splash::tracking
