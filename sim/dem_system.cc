#include "sim/dem_system.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <omp.h>

#include "core/check.h"
#include "sim/contact_batch.h"
#include "sim/units.h"

namespace splash::sim {
namespace {

double BodyMass(BodyShape shape, double d) {
  return shape == BodyShape::kSphere ? SphereMass(d) : M_PI * d * d / 4;
}
double BodyInertia(BodyShape shape, double d) {
  return shape == BodyShape::kSphere ? SphereInertia(d) : BodyMass(shape, d) * d * d / 8;
}

}  // namespace

core::Status DemOptions::Validate(double min_diameter) const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(contact.Validate());
  if (!(length_x >= 3)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "domain.length_x must be at least 3 grain diameters, got {}", length_x);
  }
  if (!(g_reduced >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "g_reduced must be >= 0");
  }
  const double m_min = BodyMass(shape, min_diameter);
  const double tc_min = contact.ContactTime(m_min / 2);
  if (!(dt >= 0) || dt > tc_min / 5) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "time.dt = {} is above the stability limit t_c,min/5 = {} (or negative)", dt,
                      tc_min / 5);
  }
  if (!(max_overlap > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "max_overlap must be > 0");
  }
  if (!(skin > 0)) return core::Fail(ErrorCode::kInvalidArgument, "neighbour skin must be > 0");
  if (!(skin_horizon >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "neighbour skin horizon must be >= 0");
  }
  if (!(skin_max >= 0.5 * skin)) {
    return core::Fail(ErrorCode::kInvalidArgument, "largest half-skin must be >= skin/2");
  }
  if (threads < 0) return core::Fail(ErrorCode::kInvalidArgument, "threads must be >= 0");
  return core::Ok();
}

core::Result<DemSystem> DemSystem::Create(std::vector<Particle> particles, const DemOptions& o) {
  if (particles.empty()) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "no particles");
  }
  double dmin = INFINITY, dmax = 0;
  for (const Particle& q : particles) {
    dmin = std::min(dmin, q.d);
    dmax = std::max(dmax, q.d);
  }
  if (!(dmin > 0)) return core::Fail(core::ErrorCode::kInvalidArgument, "diameters must be > 0");
  SPLASH_RETURN_IF_ERROR(o.Validate(dmin));
  if (o.length_x < 3 * dmax) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "domain.length_x = {} must be at least 3 times the largest diameter ({})",
                      o.length_x, dmax);
  }
  DemSystem s(std::move(particles), o);
  s.dmin_ = dmin;
  s.dmax_ = dmax;
  s.dt_ = o.dt > 0 ? o.dt : o.contact.ContactTime(BodyMass(o.shape, dmin) / 2) / 20;
  SPLASH_RETURN_IF_ERROR(s.ComputeForces(nullptr));
  return s;
}

core::Result<DemSystem> DemSystem::Restore(DemState st, const DemOptions& o) {
  const size_t n = st.particles.size();
  if (n == 0 || st.force.size() != n || st.drag.size() != n || st.torque.size() != n ||
      !(st.dt > 0)) {
    return core::Fail(core::ErrorCode::kData, "DEM state is inconsistent ({} particles)", n);
  }
  double dmin = INFINITY, dmax = 0;
  for (const Particle& q : st.particles) {
    dmin = std::min(dmin, q.d);
    dmax = std::max(dmax, q.d);
  }
  if (!(dmin > 0)) return core::Fail(core::ErrorCode::kData, "DEM state: diameters must be > 0");
  SPLASH_RETURN_IF_ERROR(o.Validate(dmin));
  DemSystem s(std::move(st.particles), o);
  s.dmin_ = dmin;
  s.dmax_ = dmax;
  s.f_ = std::move(st.force);
  s.drag_ = std::move(st.drag);
  s.torque_ = std::move(st.torque);
  s.dt_ = st.dt;
  s.time_ = st.time;
  s.step_ = st.step;
  s.BuildNeighbourList();
  if (o.contact.tangential == TangentialLaw::kCundallStrack) {
    for (const DemState::Spring& sp : st.springs) {
      const auto lo = std::lower_bound(s.pi_.begin(), s.pi_.end(), sp.i) - s.pi_.begin();
      const auto hi = std::upper_bound(s.pi_.begin(), s.pi_.end(), sp.i) - s.pi_.begin();
      const auto it = std::lower_bound(s.pj_.begin() + lo, s.pj_.begin() + hi, sp.j);
      if (it == s.pj_.begin() + hi || *it != sp.j) {
        return core::Fail(core::ErrorCode::kData,
                          "DEM state: spring of pair ({}, {}) has no contact", sp.i, sp.j);
      }
      s.spring_[it - s.pj_.begin()] = sp.spring;
    }
  }
  return s;
}

DemState DemSystem::SaveState() const {
  DemState st;
  st.particles = p_;
  st.force = f_;
  st.drag = drag_;
  st.torque = torque_;
  st.dt = dt_;
  st.time = time_;
  st.step = step_;
  if (o_.contact.tangential == TangentialLaw::kCundallStrack) {
    for (size_t k = 0; k < pi_.size(); ++k) {
      if (spring_[k].x != 0 || spring_[k].z != 0)
        st.springs.push_back({pi_[k], pj_[k], spring_[k]});
    }
  }
  return st;
}

DemSystem::DemSystem(std::vector<Particle> p, const DemOptions& o) : o_(o), p_(std::move(p)) {
  const size_t n = p_.size();
  m_.resize(n);
  inertia_.resize(n);
  inv_m_.resize(n);
  inv_i_.resize(n);
  drag_coef_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    m_[i] = BodyMass(o_.shape, p_[i].d);
    inertia_[i] = BodyInertia(o_.shape, p_[i].d);
    inv_m_[i] = 1.0 / m_[i];
    inv_i_[i] = 1.0 / inertia_[i];
    drag_coef_[i] = DragCoefficients::For(p_[i].d, o_.rho_f, o_.nu, o_.drag_law);
    if (!(p_[i].x >= 0 && p_[i].x < o_.length_x)) {  // wrap only when outside (exactness)
      p_[i].x = std::fmod(std::fmod(p_[i].x, o_.length_x) + o_.length_x, o_.length_x);
    }
  }
  f_.assign(n, {});
  drag_.assign(n, {});
  torque_.assign(n, 0.0);
}

double DemSystem::KineticEnergy() const {
  double e = 0;
  for (size_t i = 0; i < p_.size(); ++i) {
    if (p_[i].fixed) continue;
    e += 0.5 * m_[i] * (p_[i].vx * p_[i].vx + p_[i].vz * p_[i].vz) +
         0.5 * inertia_[i] * p_[i].omega * p_[i].omega;
  }
  return e;
}

// Columns of width >= the largest reach by a counting sort (stable in the index), each sorted by
// z; a sweep over every column and its right neighbour then finds all pairs in O(N) per rebuild.
DemSystem::Columns DemSystem::SortIntoColumns() {
  const size_t n = p_.size();
  Columns g;
  g.reach = dmax_ + o_.skin;  // the largest reach: every pair is in one or two columns
  g.count = std::max(3L, static_cast<long>(std::floor(o_.length_x / g.reach)));
  g.width = o_.length_x / g.count;
  const long ncx = g.count;
  col_start_.assign(ncx + 2, 0);
  col_of_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    col_of_[i] = static_cast<int32_t>(std::min(ncx - 1, static_cast<long>(p_[i].x / g.width)));
    ++col_start_[col_of_[i] + 2];
  }
  for (long c = 0; c < ncx; ++c) col_start_[c + 2] += col_start_[c + 1];
  col_order_.resize(n);
  for (size_t i = 0; i < n; ++i) col_order_[col_start_[col_of_[i] + 1]++] = static_cast<int32_t>(i);
  for (long c = 0; c < ncx; ++c) {  // col_start_[c] is now the start of column c
    std::sort(
        col_order_.begin() + col_start_[c], col_order_.begin() + col_start_[c + 1],
        [&](int32_t u, int32_t v) { return p_[u].z < p_[v].z || (p_[u].z == p_[v].z && u < v); });
  }
  return g;
}

// Half-skins: skin/2, or grown for fast mobile particles (the wide ones, h > skin/2). Returns
// the largest half-skin.
double DemSystem::GrowHalfSkins() {
  const size_t n = p_.size();
  const double h0 = 0.5 * o_.skin;
  half_skin_.assign(n, h0);
  wide_.clear();
  double h_wide = h0;
  if (o_.skin_horizon > 0) {
    for (size_t i = 0; i < n; ++i) {
      if (p_[i].fixed) continue;
      const double grow = std::hypot(p_[i].vx, p_[i].vz) * o_.skin_horizon;
      if (!(grow >= h0)) continue;  // at least doubled, else the list would hold the bed twice
      const double h = std::min(o_.skin_max, h0 + grow);
      if (!(h > h0)) continue;  // skin_max = skin/2: nothing grows
      half_skin_[i] = h;
      h_wide = std::max(h_wide, h);
      wide_.push_back(static_cast<int32_t>(i));
    }
  }
  inv_half_skin2_.resize(n);
  for (size_t i = 0; i < n; ++i) inv_half_skin2_[i] = 1 / (half_skin_[i] * half_skin_[i]);
  return h_wide;
}

// Lists (min, max) in pair_buf_ when i and j are within their reach (not both fixed).
inline void DemSystem::ConsiderPair(int32_t i, int32_t j) {
  const double L = o_.length_x;
  if (p_[i].fixed && p_[j].fixed) return;
  double rx = p_[i].x - p_[j].x;
  if (rx > 0.5 * L) rx -= L;
  if (rx < -0.5 * L) rx += L;
  const double rz = p_[i].z - p_[j].z;
  const double reach = 0.5 * (p_[i].d + p_[j].d) + half_skin_[i] + half_skin_[j];
  if (rx * rx + rz * rz >= reach * reach) return;
  pair_buf_.push_back({std::min(i, j), std::max(i, j)});
}

// The column sweep lists the pairs of two ordinary particles (reach <= the column width)...
void DemSystem::SweepColumns(const Columns& g) {
  const double h0 = 0.5 * o_.skin;
  const double cs = g.reach;
  const long ncx = g.count;
  auto ordinary = [&](int32_t i, int32_t j) {
    if (!(half_skin_[i] > h0) && !(half_skin_[j] > h0)) ConsiderPair(i, j);
  };
  for (long c = 0; c < ncx; ++c) {
    const int32_t* a0 = col_order_.data() + col_start_[c];
    const int32_t* a1 = col_order_.data() + col_start_[c + 1];
    const long c2 = (c + 1) % ncx;
    const int32_t* b0 = col_order_.data() + col_start_[c2];
    const int32_t* b1 = col_order_.data() + col_start_[c2 + 1];
    for (const int32_t* a = a0; a < a1; ++a) {
      const double za = p_[*a].z;
      for (const int32_t* b = a + 1; b < a1 && p_[*b].z - za < cs; ++b) ordinary(*a, *b);
      while (b0 < b1 && p_[*b0].z <= za - cs) ++b0;  // za increases along the column
      for (const int32_t* b = b0; b < b1 && p_[*b].z - za < cs; ++b) ordinary(*a, *b);
    }
  }
}

// ...and each wide particle searches the columns and heights within its own reach (a pair of
// two wide ones from the lower index).
void DemSystem::SearchWide(const Columns& g, double h_wide) {
  const double h0 = 0.5 * o_.skin;
  const long ncx = g.count;
  auto is_wide = [&](int32_t i) { return half_skin_[i] > h0; };
  for (int32_t w : wide_) {
    const double reach = 0.5 * (p_[w].d + dmax_) + half_skin_[w] + h_wide;
    const long span = static_cast<long>(std::ceil(reach / g.width));
    const long c_lo = 2 * span + 1 >= ncx ? 0 : col_of_[w] - span;
    const long c_hi = 2 * span + 1 >= ncx ? ncx - 1 : col_of_[w] + span;
    const double z_lo = p_[w].z - reach, z_hi = p_[w].z + reach;
    for (long cc = c_lo; cc <= c_hi; ++cc) {
      const long c = (cc % ncx + ncx) % ncx;
      const int32_t* b = std::partition_point(col_order_.data() + col_start_[c],
                                              col_order_.data() + col_start_[c + 1],
                                              [&](int32_t u) { return p_[u].z < z_lo; });
      for (; b < col_order_.data() + col_start_[c + 1] && p_[*b].z <= z_hi; ++b) {
        if (*b != w && !(is_wide(*b) && *b < w)) ConsiderPair(w, *b);
      }
    }
  }
}

// The listed pairs sorted by (i, j) into pi_, pj_ (a counting sort by i, then each i's short
// list by j), with the tangential springs of the pairs that were listed before.
void DemSystem::AdoptSortedPairs() {
  const size_t n = p_.size();
  pair_start_.assign(n + 1, 0);
  for (const auto& q : pair_buf_) ++pair_start_[q.first + 1];
  for (size_t i = 0; i < n; ++i) pair_start_[i + 1] += pair_start_[i];
  const size_t np = pair_buf_.size();
  std::vector<int32_t> new_i(np), new_j(np);
  {
    std::vector<int32_t> fill(pair_start_.begin(), pair_start_.end() - 1);
    for (const auto& q : pair_buf_) new_j[fill[q.first]++] = q.second;
  }
  for (size_t i = 0; i < n; ++i) {
    std::sort(new_j.begin() + pair_start_[i], new_j.begin() + pair_start_[i + 1]);
    for (int32_t k = pair_start_[i]; k < pair_start_[i + 1]; ++k)
      new_i[k] = static_cast<int32_t>(i);
  }
  // Carry the tangential springs over (both lists are sorted).
  std::vector<Vec2> new_spring(np);
  size_t old = 0;
  for (size_t k = 0; k < np; ++k) {
    while (old < pi_.size() &&
           (pi_[old] < new_i[k] || (pi_[old] == new_i[k] && pj_[old] < new_j[k]))) {
      ++old;
    }
    if (old < pi_.size() && pi_[old] == new_i[k] && pj_[old] == new_j[k]) {
      new_spring[k] = spring_[old];
    }
  }
  pi_.swap(new_i);
  pj_.swap(new_j);
  spring_.swap(new_spring);
}

// Per-pair results zeroed, per-pair damping, the reference positions, and each particle's list
// of its pairs in pair order (CSR) for the gather of the forces.
void DemSystem::IndexPairs() {
  const size_t n = p_.size();
  for (auto* v : {&pair_fx_, &pair_fz_, &pair_ti_, &pair_tj_, &pair_overlap_, &pair_rx_, &pair_rz_})
    v->assign(pi_.size(), 0.0);
  if (o_.contact.damping_alpha > 0) {  // per-pair damping alpha sqrt(m_eff k_n), fixed per pair
    pair_nu_.resize(pi_.size());
    for (size_t k = 0; k < pi_.size(); ++k) {
      const double ma = m_[pi_[k]], mb = m_[pj_[k]];
      const double meff = p_[pi_[k]].fixed ? mb : p_[pj_[k]].fixed ? ma : ma * mb / (ma + mb);
      pair_nu_[k] = o_.contact.damping_alpha * std::sqrt(meff * o_.contact.k_n);
    }
  }
  x_ref_.resize(n);
  z_ref_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    x_ref_[i] = p_[i].x;
    z_ref_[i] = p_[i].z;
  }
  csr_start_.assign(n + 1, 0);
  for (size_t k = 0; k < pi_.size(); ++k) {
    ++csr_start_[pi_[k] + 1];
    ++csr_start_[pj_[k] + 1];
  }
  for (size_t i = 0; i < n; ++i) csr_start_[i + 1] += csr_start_[i];
  csr_pair_.resize(2 * pi_.size());
  std::vector<int32_t> fill(csr_start_.begin(), csr_start_.end() - 1);
  for (size_t k = 0; k < pi_.size(); ++k) {  // increasing k: each list is in pair order
    csr_pair_[fill[pi_[k]]++] = static_cast<int32_t>(2 * k);
    csr_pair_[fill[pj_[k]]++] = static_cast<int32_t>(2 * k + 1);
  }
}

void DemSystem::BuildNeighbourList() {
  const Columns columns = SortIntoColumns();
  const double h_wide = GrowHalfSkins();
  pair_buf_.clear();
  SweepColumns(columns);
  SearchWide(columns, h_wide);
  AdoptSortedPairs();
  IndexPairs();
  list_valid_ = true;
  ++rebuilds_;
}

core::Status DemSystem::ComputeForces(const std::function<double(double)>& fluid_u) {
  const long n = static_cast<long>(p_.size());
  if (!list_valid_) BuildNeighbourList();
  const int nt = threads();
  const bool with_drag = o_.drag && fluid_u;
  // Drag and body force into drag_[i]; then f_ and torque_ start from them in a second pass.
  // (The callback writes to memory: a Vec2 returned in two registers gets packed through the
  // stack into one vector register, a failed store forwarding per particle.)
  auto body = [&](long i) {
    Vec2& out = drag_[i];
    out = {};
    if (p_[i].fixed) return;
    if (body_force_) body_force_(i, p_[i], &out);
    if (with_drag) {
      const Vec2 fd = drag_coef_[i].Force({fluid_u(p_[i].z) - p_[i].vx, -p_[i].vz});
      out.x = fd.x + out.x;
      out.z = fd.z + out.z;
    }
  };
  auto start = [&](long i) {
    f_[i] = {0 + drag_[i].x, -m_[i] * o_.g_reduced + drag_[i].z};
    torque_[i] = 0;
  };
  const long np = static_cast<long>(pi_.size());
  const double L = o_.length_x;
  // Every listed pair's force, branch-free and vectorised (sim/contact_batch.h), into the pair
  // slots; then each particle's sum in pair order.
  const ContactBatchInput in{p_.data(),
                             pi_.data(),
                             pj_.data(),
                             o_.contact.damping_alpha > 0 ? pair_nu_.data() : nullptr,
                             spring_.data(),
                             L,
                             dt_,
                             o_.contact};
  const ContactBatchOutput out{pair_fx_.data(),
                               pair_fz_.data(),
                               pair_ti_.data(),
                               pair_tj_.data(),
                               pair_overlap_.data(),
                               record_contacts_ ? pair_rx_.data() : nullptr,
                               record_contacts_ ? pair_rz_.data() : nullptr};
  const int32_t* __restrict const PI = pi_.data();
  const int32_t* __restrict const PJ = pj_.data();
  const double* __restrict const FX = pair_fx_.data();
  const double* __restrict const FZ = pair_fz_.data();
  const double* __restrict const TI = pair_ti_.data();
  const double* __restrict const TJ = pair_tj_.data();
  double max_overlap = 0;
  if (nt == 1) {
    // Serial: scatter each pair's force at once, in pair order. A particle's sum is then
    // accumulated in the same order as the parallel gather below, so the results are the same
    // bit for bit.
    for (long i = 0; i < n; ++i) body(i);
    for (long i = 0; i < n; ++i) start(i);
    max_overlap = ContactBatch(in, 0, np, out);
    Vec2* __restrict const F = f_.data();
    double* __restrict const T = torque_.data();
    for (long k = 0; k < np; ++k) {
      Vec2& fi = F[PI[k]];
      Vec2& fj = F[PJ[k]];
      fi.x += FX[k];
      fi.z += FZ[k];
      T[PI[k]] += TI[k];
      fj.x -= FX[k];
      fj.z -= FZ[k];
      T[PJ[k]] += TJ[k];
    }
  } else {
#pragma omp parallel num_threads(nt) reduction(max : max_overlap)
    {
#pragma omp for schedule(static) nowait
      for (long i = 0; i < n; ++i) {
        body(i);
        start(i);
      }
      const long tid = omp_get_thread_num(), nth = omp_get_num_threads();
      max_overlap = ContactBatch(in, np * tid / nth, np * (tid + 1) / nth, out);
#pragma omp barrier
      // Each particle sums its pairs in pair order (the order of the serial scatter), so the
      // sums do not depend on the thread count.
#pragma omp for schedule(static)
      for (long i = 0; i < n; ++i) {
        Vec2 f = f_[i];
        double t = torque_[i];
        for (int32_t a = csr_start_[i]; a < csr_start_[i + 1]; ++a) {
          const int32_t code = csr_pair_[a];
          const long k = code >> 1;
          if (code & 1) {  // second member: the opposite force
            f.x -= FX[k];
            f.z -= FZ[k];
            t += TJ[k];
          } else {
            f.x += FX[k];
            f.z += FZ[k];
            t += TI[k];
          }
        }
        f_[i] = f;
        torque_[i] = t;
      }
    }
  }
  if (max_overlap > o_.max_overlap) {
    for (long k = 0; k < np; ++k) {
      const int i = pi_[k], j = pj_[k];
      double rx = p_[i].x - p_[j].x;
      rx -= L * std::round(rx / L);
      const double overlap =
          0.5 * (p_[i].d + p_[j].d) - std::sqrt(rx * rx + std::pow(p_[i].z - p_[j].z, 2));
      if (overlap > o_.max_overlap) {
        return core::Fail(core::ErrorCode::kRuntime,
                          "step {}: overlap {:.3g} d between particles {} at ({:.4g}, {:.4g}) "
                          "and {} at ({:.4g}, {:.4g}) exceeds max_overlap {}",
                          step_, overlap, i, p_[i].x, p_[i].z, j, p_[j].x, p_[j].z, o_.max_overlap);
      }
    }
  }
  return core::Ok();
}

core::Status DemSystem::Step(const std::function<double(double)>& fluid_u) {
  const double h = 0.5 * dt_, dt = dt_;
  const double L = o_.length_x, escape = o_.escape_height;
  const long n = static_cast<long>(p_.size());
  const int nt = threads();
  const bool track = list_valid_;
  // The loops run over particle ranges through local restrict pointers (with the members
  // reached through `this`, every store to a particle reloaded them), serially or split over
  // the threads. Per particle the arithmetic is the same on any thread count.
  Particle* __restrict const P = p_.data();
  const Vec2* __restrict const F = f_.data();
  const double* __restrict const T = torque_.data();
  const double* __restrict const IM = inv_m_.data();
  const double* __restrict const II = inv_i_.data();
  const double* __restrict const XR = x_ref_.data();
  const double* __restrict const ZR = z_ref_.data();
  const double* __restrict const IH2 = inv_half_skin2_.data();
  auto half_kick = [=](Particle & q, long i) __attribute__((always_inline)) {
    q.vx += h * F[i].x * IM[i];
    q.vz += h * F[i].z * IM[i];
    q.omega += h * T[i] * II[i];
  };
  // First half-kick and drift of [i0, i1); returns the largest squared displacement since the
  // last rebuild over the squared half-skin, and writes the first particle that is not finite or
  // escaped (n: none) to *bad.
  auto drift = [=](long i0, long i1, long* bad) {
    double max_moved2 = 0;
    long first_bad = n;
    for (long i = i0; i < i1; ++i) {
      Particle& q = P[i];
      if (q.fixed) continue;
      half_kick(q, i);
      q.x += dt * q.vx;
      q.z += dt * q.vz;
      if (q.x >= L) q.x -= L;
      if (q.x < 0) q.x += L;
      if (!(q.x >= 0 && q.x < L)) q.x = std::fmod(std::fmod(q.x, L) + L, L);
      if (track) {
        double dx = q.x - XR[i];
        if (dx > 0.5 * L) dx -= L;
        if (dx < -0.5 * L) dx += L;
        const double dz = q.z - ZR[i];
        max_moved2 = std::max(max_moved2, (dx * dx + dz * dz) * IH2[i]);
      }
      // One test for all four (a sum of finite values is finite short of overflow).
      if (!std::isfinite(q.z + q.vx + q.vz + q.omega) || q.z > escape) {
        first_bad = std::min(first_bad, i);
      }
    }
    *bad = first_bad;
    return max_moved2;
  };
  auto kick = [=](long i0, long i1) {  // second half-kick of [i0, i1)
    for (long i = i0; i < i1; ++i) {
      if (!P[i].fixed) half_kick(P[i], i);
    }
  };
  // The range of thread t of nt.
  auto range = [n](int t, int nt) { return std::pair<long, long>{n * t / nt, n * (t + 1) / nt}; };
  double max_moved2 = 0;
  long bad = n;
  if (nt == 1) {
    max_moved2 = drift(0, n, &bad);
  } else {
#pragma omp parallel num_threads(nt) reduction(max : max_moved2) reduction(min : bad)
    {
      const auto [i0, i1] = range(omp_get_thread_num(), omp_get_num_threads());
      max_moved2 = drift(i0, i1, &bad);
    }
  }
  if (bad < n) {
    const Particle& q = p_[bad];
    if (!std::isfinite(q.z + q.vx + q.vz + q.omega)) {
      return core::Fail(core::ErrorCode::kRuntime, "step {}: particle {} is not finite", step_,
                        bad);
    }
    return core::Fail(core::ErrorCode::kRuntime,
                      "step {}: particle {} at ({:.4g}, {:.4g}) escaped above z = {} d", step_, bad,
                      q.x, q.z, o_.escape_height);
  }
  if (!(max_moved2 < 1)) list_valid_ = false;
  SPLASH_RETURN_IF_ERROR(ComputeForces(fluid_u));
  if (nt == 1) {
    kick(0, n);
  } else {
#pragma omp parallel num_threads(nt)
    {
      const auto [i0, i1] = range(omp_get_thread_num(), omp_get_num_threads());
      kick(i0, i1);
    }
  }
  time_ += dt_;
  ++step_;
  return core::Ok();
}

int DemSystem::threads() const { return o_.threads > 0 ? o_.threads : omp_get_max_threads(); }

core::Status DemSystem::Run(long steps, const std::function<double(double)>& fluid_u) {
  for (long k = 0; k < steps; ++k) SPLASH_RETURN_IF_ERROR(Step(fluid_u));
  return core::Ok();
}

}  // namespace splash::sim
