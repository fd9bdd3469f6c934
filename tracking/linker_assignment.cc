// The linker's assignment (tracking/linker.h): the matching cascade over the components of the
// gated links, each solved exactly (SolveAssignment) or, when too large, greedily.
#include <algorithm>
#include <limits>
#include <numeric>

#include "tracking/linker.h"

namespace splash::tracking {
namespace {

struct UnionFind {
  std::vector<int> p;
  explicit UnionFind(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int Find(int x) { return p[x] == x ? x : p[x] = Find(p[x]); }
  void Unite(int a, int b) { p[Find(a)] = Find(b); }
};

}  // namespace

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

void Linker::Assign(int nd, std::vector<int>* det_to_track_out,
                    std::vector<int>* track_to_det_out) {
  Workspace& w = ws_;
  const int nt = static_cast<int>(live_.size());
  const std::vector<Edge>& gated = w.edges;
  std::vector<int>& det_to_track = *det_to_track_out;
  std::vector<int>& track_to_det = *track_to_det_out;
  // The assignment in two stages (a matching cascade): tracks with >= 2 points first, then
  // one-point tracks for the detections left, so that a new track's wide gate cannot take a
  // detection from an established track (with one stage, leaving the established track unlinked
  // costs only its small gate^2).
  w.tpos.assign(nt, -1);
  w.dpos.assign(nd, -1);
  for (int stage = 0; stage < (o_.established_first ? 2 : 1); ++stage) {
    std::vector<Edge>& edges = w.stage_edges;
    edges.clear();
    for (const Edge& e : gated) {
      const bool established = live_[e.t].track.points.size() >= 2;
      if (o_.established_first && (stage == 0) != established) continue;
      if (det_to_track[e.d] >= 0) continue;
      edges.push_back(e);
    }
    // Components of the bipartite graph (tracks 0..nt-1, detections nt..nt+nd-1), their edges
    // grouped by component root (counting sort).
    UnionFind uf(nt + nd);
    for (const Edge& e : edges) uf.Unite(e.t, nt + e.d);
    w.comp_start.assign(static_cast<size_t>(nt + nd) + 1, 0);
    for (const Edge& e : edges) ++w.comp_start[uf.Find(e.t) + 1];
    for (size_t c = 1; c < w.comp_start.size(); ++c) w.comp_start[c] += w.comp_start[c - 1];
    w.comp_edges.resize(edges.size());
    w.fill.assign(w.comp_start.begin(), w.comp_start.end() - 1);
    for (size_t k = 0; k < edges.size(); ++k) {
      w.comp_edges[w.fill[uf.Find(edges[k].t)]++] = static_cast<int>(k);
    }
    for (int root = 0; root < nt + nd; ++root) {
      const int e0 = w.comp_start[root], e1 = w.comp_start[root + 1];
      if (e0 == e1) continue;
      if (e1 - e0 == 1) {
        // One track, one detection: the link (d2 <= the gate) always beats leaving both unlinked.
        const Edge& e = edges[w.comp_edges[e0]];
        track_to_det[e.t] = e.d;
        det_to_track[e.d] = e.t;
        stats_.largest_component = std::max<long>(stats_.largest_component, 2);
        continue;
      }
      AssignComponent(edges, e0, e1, &det_to_track, &track_to_det);
    }
  }
}

void Linker::AssignComponent(const std::vector<Edge>& edges, int e0, int e1,
                             std::vector<int>* det_to_track_out,
                             std::vector<int>* track_to_det_out) {
  Workspace& w = ws_;
  std::vector<int>& det_to_track = *det_to_track_out;
  std::vector<int>& track_to_det = *track_to_det_out;
  const bool norm = o_.normalised_cost;
  const std::vector<double>& gate2 = w.gate2;
  std::vector<int>& ts = w.ts;
  std::vector<int>& ds = w.ds;
  ts.clear();
  ds.clear();
  for (int q = e0; q < e1; ++q) {
    const Edge& e = edges[w.comp_edges[q]];
    if (w.tpos[e.t] < 0) {
      w.tpos[e.t] = static_cast<int>(ts.size());
      ts.push_back(e.t);
    }
    if (w.dpos[e.d] < 0) {
      w.dpos[e.d] = static_cast<int>(ds.size());
      ds.push_back(e.d);
    }
  }
  const int a = static_cast<int>(ts.size()), b = static_cast<int>(ds.size());
  stats_.largest_component = std::max<long>(stats_.largest_component, a + b);
  if (a + b > o_.max_component) {
    ++stats_.greedy_components;
    std::vector<int> order(w.comp_edges.begin() + e0, w.comp_edges.begin() + e1);
    std::sort(order.begin(), order.end(),
              [&](int x, int y) { return edges[x].cost < edges[y].cost; });
    for (int k : order) {
      if (track_to_det[edges[k].t] < 0 && det_to_track[edges[k].d] < 0) {
        track_to_det[edges[k].t] = edges[k].d;
        det_to_track[edges[k].d] = edges[k].t;
      }
    }
  } else {
    // Square (a + b) problem: real links, "track unlinked" and "detection unlinked" dummies.
    const int n = a + b;
    const double big = 1e18;
    std::vector<double>& cost = w.cost;
    cost.assign(static_cast<size_t>(n) * n, big);
    std::vector<double>& det_gate = w.det_gate;  // detection j unlinked: its largest gate
    det_gate.assign(b, 0);
    for (int q = e0; q < e1; ++q) {
      const Edge& e = edges[w.comp_edges[q]];
      cost[w.tpos[e.t] * n + w.dpos[e.d]] = e.cost;
      det_gate[w.dpos[e.d]] = std::max(det_gate[w.dpos[e.d]], norm ? 1.0 : gate2[e.t]);
    }
    for (int i = 0; i < a; ++i) {
      cost[i * n + b + i] = norm ? 1.0 : gate2[ts[i]];  // track i ends or gaps
    }
    for (int j = 0; j < b; ++j) {
      // Detection j starts a new track: dummy row a + j, real column j.
      cost[(a + j) * n + j] = det_gate[j];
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
  for (int t : ts) w.tpos[t] = -1;
  for (int d : ds) w.dpos[d] = -1;
}

}  // namespace splash::tracking
