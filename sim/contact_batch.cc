#include "sim/contact_batch.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace splash::sim {
namespace {

// The reference: ContactKernel pair by pair (the tail of a range, and processors without AVX2).
void LoopScalar(const ContactBatchInput& in, long k0, long k1, const ContactBatchOutput& out,
                double* max_overlap) {
  const ContactOptions& o = in.options;
  const double L = in.length_x;
  const bool history = o.tangential == TangentialLaw::kCundallStrack;
  for (long k = k0; k < k1; ++k) {
    const Particle& a = in.particles[in.pi[k]];
    const Particle& b = in.particles[in.pj[k]];
    double rx = a.x - b.x;
    if (rx > 0.5 * L) rx -= L;
    if (rx < -0.5 * L) rx += L;
    const double rz = a.z - b.z;
    const double ra = 0.5 * a.d, rb = 0.5 * b.d;
    const double d2 = rx * rx + rz * rz;
    if (out.rx && out.rz) {  // as in LoopAvx2: both or neither
      out.rx[k] = rx;
      out.rz[k] = rz;
    }
    if (d2 >= (ra + rb) * (ra + rb) || d2 == 0) {
      if (history) in.spring[k] = {};
      out.fx[k] = out.fz[k] = out.torque_i[k] = out.torque_j[k] = out.overlap[k] = 0;
      continue;
    }
    const ContactForce cf = ContactKernel({{a.vx, a.vz}, a.omega, ra}, {{b.vx, b.vz}, b.omega, rb},
                                          {rx, rz}, std::sqrt(d2), o, in.nu_n ? in.nu_n[k] : o.nu_n,
                                          in.dt, history ? &in.spring[k] : nullptr);
    out.fx[k] = cf.on_m.x;
    out.fz[k] = cf.on_m.z;
    out.torque_i[k] = cf.torque_m;
    out.torque_j[k] = cf.torque_n;
    out.overlap[k] = cf.overlap;
    *max_overlap = std::max(*max_overlap, cf.overlap);
  }
}

// The same law four pairs at a time with AVX2 intrinsics (no FMA: every operation rounds as
// the scalar loop's does). A particle's (x, z, vx, vz) is one 256-bit load and (omega, d) one
// 128-bit load, transposed across the four pairs in registers; the compiler's own vector code
// loaded every element separately. The stages below are inlined into LoopAvx2's loop.
#pragma GCC push_options
#pragma GCC target("avx2")
// mask ? if_true : if_false, per lane.
#define SPLASH_SEL(mask, if_true, if_false) _mm256_blendv_pd((if_false), (if_true), (mask))
#define SPLASH_INLINE inline __attribute__((always_inline))

// The law's constants in every lane.
struct Consts4 {
  __m256d half, zero, sign, L, halfL, nhalfL, k_n, nu_n0, mu, neg_nu_t, nu_t, neg_k_t, dt;
  bool clamp;
};
Consts4 MakeConsts4(const ContactBatchInput& in) {
  const ContactOptions& o = in.options;
  return {_mm256_set1_pd(0.5),
          _mm256_setzero_pd(),
          _mm256_set1_pd(-0.0),
          _mm256_set1_pd(in.length_x),
          _mm256_set1_pd(0.5 * in.length_x),
          _mm256_set1_pd(-0.5 * in.length_x),
          _mm256_set1_pd(o.k_n),
          _mm256_set1_pd(o.nu_n),
          _mm256_set1_pd(o.mu),
          _mm256_set1_pd(-o.nu_t),
          _mm256_set1_pd(o.nu_t),
          _mm256_set1_pd(-o.k_t),
          _mm256_set1_pd(in.dt),
          o.clamp_normal};
}

// Four particles' kinematics, one vector per component.
struct Body4 {
  __m256d x, z, vx, vz, om, d;
};
SPLASH_INLINE Body4 Load4(const char* base, const int32_t* idx) {
  static_assert(offsetof(Particle, z) == 8 && offsetof(Particle, vx) == 16 &&
                offsetof(Particle, vz) == 24 && offsetof(Particle, omega) == 32 &&
                offsetof(Particle, d) == 40);
  const char* p0 = base + sizeof(Particle) * idx[0];
  const char* p1 = base + sizeof(Particle) * idx[1];
  const char* p2 = base + sizeof(Particle) * idx[2];
  const char* p3 = base + sizeof(Particle) * idx[3];
  const __m256d a0 = _mm256_loadu_pd(reinterpret_cast<const double*>(p0));
  const __m256d a1 = _mm256_loadu_pd(reinterpret_cast<const double*>(p1));
  const __m256d a2 = _mm256_loadu_pd(reinterpret_cast<const double*>(p2));
  const __m256d a3 = _mm256_loadu_pd(reinterpret_cast<const double*>(p3));
  const __m256d t0 = _mm256_unpacklo_pd(a0, a1);  // x0 x1 vx0 vx1
  const __m256d t1 = _mm256_unpackhi_pd(a0, a1);  // z0 z1 vz0 vz1
  const __m256d t2 = _mm256_unpacklo_pd(a2, a3);
  const __m256d t3 = _mm256_unpackhi_pd(a2, a3);
  Body4 b;
  b.x = _mm256_permute2f128_pd(t0, t2, 0x20);
  b.vx = _mm256_permute2f128_pd(t0, t2, 0x31);
  b.z = _mm256_permute2f128_pd(t1, t3, 0x20);
  b.vz = _mm256_permute2f128_pd(t1, t3, 0x31);
  const __m128d b0 = _mm_loadu_pd(reinterpret_cast<const double*>(p0 + 32));  // omega, d
  const __m128d b1 = _mm_loadu_pd(reinterpret_cast<const double*>(p1 + 32));
  const __m128d b2 = _mm_loadu_pd(reinterpret_cast<const double*>(p2 + 32));
  const __m128d b3 = _mm_loadu_pd(reinterpret_cast<const double*>(p3 + 32));
  const __m256d c02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(b0), b2, 1);
  const __m256d c13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(b1), b3, 1);
  b.om = _mm256_unpacklo_pd(c02, c13);
  b.d = _mm256_unpackhi_pd(c02, c13);
  return b;
}

// Four pairs' geometry and relative motion, as ContactKernel's: branch vector (minimum image),
// radii, separate pairs (`apart`), overlap, normal n^ and tangent t^, the normal and tangential
// relative velocities.
struct Pair4 {
  __m256d rx, rz, ra, rb, apart, delta, nhx, nhz, thx, thz, delta_dot, vts;
};
SPLASH_INLINE Pair4 Geometry4(const Consts4& c, const Body4& a, const Body4& b) {
  Pair4 p;
  __m256d rx = _mm256_sub_pd(a.x, b.x);
  rx = SPLASH_SEL(_mm256_cmp_pd(rx, c.halfL, _CMP_GT_OQ), _mm256_sub_pd(rx, c.L), rx);
  p.rx = SPLASH_SEL(_mm256_cmp_pd(rx, c.nhalfL, _CMP_LT_OQ), _mm256_add_pd(rx, c.L), rx);
  p.rz = _mm256_sub_pd(a.z, b.z);
  p.ra = _mm256_mul_pd(c.half, a.d);
  p.rb = _mm256_mul_pd(c.half, b.d);
  const __m256d d2 = _mm256_add_pd(_mm256_mul_pd(p.rx, p.rx), _mm256_mul_pd(p.rz, p.rz));
  const __m256d sum_r = _mm256_add_pd(p.ra, p.rb);
  p.apart = _mm256_or_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(sum_r, sum_r), _CMP_GE_OQ),
                         _mm256_cmp_pd(d2, c.zero, _CMP_EQ_OQ));
  const __m256d dist = _mm256_sqrt_pd(d2);
  p.delta = _mm256_sub_pd(sum_r, dist);
  const __m256d inv = _mm256_div_pd(_mm256_set1_pd(1.0), dist);
  p.nhx = _mm256_mul_pd(p.rx, inv);
  p.nhz = _mm256_mul_pd(p.rz, inv);
  const __m256d dvx = _mm256_sub_pd(a.vx, b.vx), dvz = _mm256_sub_pd(a.vz, b.vz);
  p.delta_dot =
      _mm256_xor_pd(c.sign, _mm256_add_pd(_mm256_mul_pd(dvx, p.nhx), _mm256_mul_pd(dvz, p.nhz)));
  const __m256d spin = _mm256_add_pd(_mm256_mul_pd(a.om, p.ra), _mm256_mul_pd(b.om, p.rb));
  p.thx = p.nhz;
  p.thz = _mm256_xor_pd(c.sign, p.nhx);
  p.vts = _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(dvx, p.thx), _mm256_mul_pd(dvz, p.thz)), spin);
  return p;
}

// The normal force k_n delta + nu delta_dot (clamped at 0 when the law says so).
SPLASH_INLINE __m256d NormalForce4(const Consts4& c, const Pair4& p, __m256d nu) {
  __m256d fn = _mm256_add_pd(_mm256_mul_pd(c.k_n, p.delta), _mm256_mul_pd(nu, p.delta_dot));
  if (c.clamp) fn = SPLASH_SEL(_mm256_cmp_pd(fn, c.zero, _CMP_LT_OQ), c.zero, fn);
  return fn;
}

// Regularised Coulomb: -nu_t v_t clamped to [-fmax, fmax].
SPLASH_INLINE __m256d Coulomb4(const Consts4& c, const Pair4& p, __m256d fmax) {
  __m256d fts = _mm256_mul_pd(c.neg_nu_t, p.vts);
  const __m256d nfmax = _mm256_xor_pd(c.sign, fmax);
  const __m256d lo = SPLASH_SEL(_mm256_cmp_pd(fts, nfmax, _CMP_LT_OQ), nfmax, fts);
  return SPLASH_SEL(_mm256_cmp_pd(fts, fmax, _CMP_GT_OQ), fmax, lo);
}

// (x, z) times `scale` in the lanes of `mask`.
SPLASH_INLINE void ScaleLanes(__m256d mask, __m256d scale, __m256d* x, __m256d* z) {
  *x = SPLASH_SEL(mask, _mm256_mul_pd(*x, scale), *x);
  *z = SPLASH_SEL(mask, _mm256_mul_pd(*z, scale), *z);
}

// Cundall-Strack: the four springs at `sp` (x, z interleaved) rotated into the tangent plane
// and advanced by v_t dt; as ContactKernel, the spring alone shrunk to the cap, then spring +
// dashpot capped; a separate pair's spring is reset. Returns the tangential force along t^.
SPLASH_INLINE __m256d CundallStrack4(const Consts4& c, const Pair4& p, __m256d fmax, double* sp) {
  const __m256d s01 = _mm256_loadu_pd(sp), s23 = _mm256_loadu_pd(sp + 4);
  const __m256d u0 = _mm256_permute2f128_pd(s01, s23, 0x20);  // sx0 sz0 sx2 sz2
  const __m256d u1 = _mm256_permute2f128_pd(s01, s23, 0x31);  // sx1 sz1 sx3 sz3
  const __m256d sx0 = _mm256_unpacklo_pd(u0, u1), sz0 = _mm256_unpackhi_pd(u0, u1);
  const __m256d sn = _mm256_add_pd(_mm256_mul_pd(sx0, p.nhx), _mm256_mul_pd(sz0, p.nhz));
  __m256d sx = _mm256_add_pd(_mm256_sub_pd(sx0, _mm256_mul_pd(sn, p.nhx)),
                             _mm256_mul_pd(_mm256_mul_pd(p.vts, p.thx), c.dt));
  __m256d sz = _mm256_add_pd(_mm256_sub_pd(sz0, _mm256_mul_pd(sn, p.nhz)),
                             _mm256_mul_pd(_mm256_mul_pd(p.vts, p.thz), c.dt));
  // Most groups of four have no sliding contact: the square roots and divisions of the caps
  // (the slowest instructions here) only where one slides.
  const __m256d fmax2 = _mm256_mul_pd(fmax, fmax);
  __m256d fsx = _mm256_mul_pd(c.neg_k_t, sx), fsz = _mm256_mul_pd(c.neg_k_t, sz);
  const __m256d fs2 = _mm256_add_pd(_mm256_mul_pd(fsx, fsx), _mm256_mul_pd(fsz, fsz));
  const __m256d over = _mm256_cmp_pd(fs2, fmax2, _CMP_GT_OQ);
  if (_mm256_movemask_pd(over) != 0) {
    const __m256d scale = _mm256_div_pd(fmax, _mm256_sqrt_pd(fs2));  // used where fs2 > 0
    ScaleLanes(over, scale, &sx, &sz);
    ScaleLanes(over, scale, &fsx, &fsz);
  }
  const __m256d dash = _mm256_mul_pd(c.nu_t, p.vts);
  __m256d ftx = _mm256_sub_pd(fsx, _mm256_mul_pd(dash, p.thx));
  __m256d ftz = _mm256_sub_pd(fsz, _mm256_mul_pd(dash, p.thz));
  const __m256d f2 = _mm256_add_pd(_mm256_mul_pd(ftx, ftx), _mm256_mul_pd(ftz, ftz));
  const __m256d slide = _mm256_cmp_pd(f2, fmax2, _CMP_GT_OQ);
  if (_mm256_movemask_pd(slide) != 0) {
    ScaleLanes(slide, _mm256_div_pd(fmax, _mm256_sqrt_pd(f2)), &ftx, &ftz);
  }
  sx = _mm256_andnot_pd(p.apart, sx);
  sz = _mm256_andnot_pd(p.apart, sz);
  const __m256d w0 = _mm256_unpacklo_pd(sx, sz);  // sx0 sz0 sx2 sz2
  const __m256d w1 = _mm256_unpackhi_pd(sx, sz);  // sx1 sz1 sx3 sz3
  _mm256_storeu_pd(sp, _mm256_permute2f128_pd(w0, w1, 0x20));
  _mm256_storeu_pd(sp + 4, _mm256_permute2f128_pd(w0, w1, 0x31));
  return _mm256_add_pd(_mm256_mul_pd(ftx, p.thx), _mm256_mul_pd(ftz, p.thz));
}

// The four pairs' results into slots k..k+3 (zeros for separate pairs); the overlaps' running
// maximum in *vmax.
template <bool kBranch>
SPLASH_INLINE void Store4(const Consts4& c, const Pair4& p, __m256d fn, __m256d fts,
                          const ContactBatchOutput& out, long k, __m256d* vmax) {
  const __m256d ftx = _mm256_mul_pd(fts, p.thx), ftz = _mm256_mul_pd(fts, p.thz);
  _mm256_storeu_pd(out.fx + k,
                   _mm256_andnot_pd(p.apart, _mm256_add_pd(_mm256_mul_pd(fn, p.nhx), ftx)));
  _mm256_storeu_pd(out.fz + k,
                   _mm256_andnot_pd(p.apart, _mm256_add_pd(_mm256_mul_pd(fn, p.nhz), ftz)));
  _mm256_storeu_pd(out.torque_i + k,
                   _mm256_andnot_pd(p.apart, _mm256_mul_pd(_mm256_xor_pd(c.sign, p.ra), fts)));
  _mm256_storeu_pd(out.torque_j + k,
                   _mm256_andnot_pd(p.apart, _mm256_mul_pd(_mm256_xor_pd(c.sign, p.rb), fts)));
  const __m256d ov = _mm256_andnot_pd(p.apart, p.delta);
  _mm256_storeu_pd(out.overlap + k, ov);
  *vmax = SPLASH_SEL(_mm256_cmp_pd(ov, *vmax, _CMP_GT_OQ), ov, *vmax);
  if constexpr (kBranch) {
    _mm256_storeu_pd(out.rx + k, p.rx);
    _mm256_storeu_pd(out.rz + k, p.rz);
  }
}

// Pairs [k0, k0 + 4m) four at a time. Returns the end of the pairs done (a multiple of four from
// k0); the caller finishes the rest with LoopScalar.
template <bool kHistory, bool kPerPairNu, bool kBranch>
long LoopAvx2(const ContactBatchInput& in, long k0, long k1, const ContactBatchOutput& out,
              double* max_out) {
  const char* const base = reinterpret_cast<const char*>(in.particles);
  const int32_t* __restrict const PI = in.pi;
  const int32_t* __restrict const PJ = in.pj;
  const Consts4 c = MakeConsts4(in);
  __m256d vmax = c.zero;
  long k = k0;
  for (; k + 4 <= k1; k += 4) {
    const Pair4 p = Geometry4(c, Load4(base, PI + k), Load4(base, PJ + k));
    const __m256d nu = kPerPairNu ? _mm256_loadu_pd(in.nu_n + k) : c.nu_n0;
    const __m256d fn = NormalForce4(c, p, nu);
    const __m256d fmax =
        _mm256_mul_pd(c.mu, SPLASH_SEL(_mm256_cmp_pd(fn, c.zero, _CMP_GT_OQ), fn, c.zero));
    __m256d fts;
    if constexpr (!kHistory) {
      fts = Coulomb4(c, p, fmax);
    } else {
      fts = CundallStrack4(c, p, fmax, reinterpret_cast<double*>(in.spring + k));
    }
    Store4<kBranch>(c, p, fn, fts, out, k, &vmax);
  }
  alignas(32) double m[4];
  _mm256_store_pd(m, vmax);
  *max_out = std::max({m[0], m[1], m[2], m[3]});
  return k;
}
#undef SPLASH_INLINE
#undef SPLASH_SEL
#pragma GCC pop_options

template <bool kHistory, bool kPerPairNu>
double WithBranch(const ContactBatchInput& in, long k0, long k1, const ContactBatchOutput& out) {
  double max_overlap = 0;
  const long k = out.rx && out.rz
                     ? LoopAvx2<kHistory, kPerPairNu, true>(in, k0, k1, out, &max_overlap)
                     : LoopAvx2<kHistory, kPerPairNu, false>(in, k0, k1, out, &max_overlap);
  LoopScalar(in, k, k1, out, &max_overlap);
  return max_overlap;
}

}  // namespace

double ContactBatch(const ContactBatchInput& in, long k0, long k1, const ContactBatchOutput& out) {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (!avx2 || in.reference_only) {
    double max_overlap = 0;
    LoopScalar(in, k0, k1, out, &max_overlap);
    return max_overlap;
  }
  const bool history = in.options.tangential == TangentialLaw::kCundallStrack;
  if (history) {
    return in.nu_n ? WithBranch<true, true>(in, k0, k1, out)
                   : WithBranch<true, false>(in, k0, k1, out);
  }
  return in.nu_n ? WithBranch<false, true>(in, k0, k1, out)
                 : WithBranch<false, false>(in, k0, k1, out);
}

}  // namespace splash::sim
