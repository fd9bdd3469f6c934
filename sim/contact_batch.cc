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
// loaded every element separately and was no faster than scalar code. Returns the end of the
// pairs done (a multiple of four from k0); the caller finishes the rest with LoopScalar.
#pragma GCC push_options
#pragma GCC target("avx2")
// mask ? if_true : if_false, per lane.
#define SPLASH_SEL(mask, if_true, if_false) _mm256_blendv_pd((if_false), (if_true), (mask))
template <bool kHistory, bool kPerPairNu, bool kBranch>
long LoopAvx2(const ContactBatchInput& in, long k0, long k1, const ContactBatchOutput& out,
              double* max_out) {
  static_assert(offsetof(Particle, z) == 8 && offsetof(Particle, vx) == 16 &&
                offsetof(Particle, vz) == 24 && offsetof(Particle, omega) == 32 &&
                offsetof(Particle, d) == 40);
  const char* const base = reinterpret_cast<const char*>(in.particles);
  const int32_t* __restrict const PI = in.pi;
  const int32_t* __restrict const PJ = in.pj;
  const ContactOptions& o = in.options;
  const __m256d half = _mm256_set1_pd(0.5), zero = _mm256_setzero_pd();
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d L = _mm256_set1_pd(in.length_x), halfL = _mm256_set1_pd(0.5 * in.length_x);
  const __m256d nhalfL = _mm256_set1_pd(-0.5 * in.length_x);
  const __m256d k_n = _mm256_set1_pd(o.k_n), nu_n0 = _mm256_set1_pd(o.nu_n);
  const __m256d mu = _mm256_set1_pd(o.mu), neg_nu_t = _mm256_set1_pd(-o.nu_t);
  const __m256d nu_t = _mm256_set1_pd(o.nu_t);
  const __m256d neg_k_t = _mm256_set1_pd(-o.k_t);
  const __m256d dt = _mm256_set1_pd(in.dt);
  const bool clamp = o.clamp_normal;
  __m256d vmax = zero;
  // (x, z, vx, vz) of four particles -> one vector per component.
  auto kin4 = [&](const int32_t* idx, __m256d* x, __m256d* z, __m256d* vx, __m256d* vz, __m256d* om,
                  __m256d* d) __attribute__((always_inline)) {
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
    *x = _mm256_permute2f128_pd(t0, t2, 0x20);
    *vx = _mm256_permute2f128_pd(t0, t2, 0x31);
    *z = _mm256_permute2f128_pd(t1, t3, 0x20);
    *vz = _mm256_permute2f128_pd(t1, t3, 0x31);
    const __m128d b0 = _mm_loadu_pd(reinterpret_cast<const double*>(p0 + 32));  // omega, d
    const __m128d b1 = _mm_loadu_pd(reinterpret_cast<const double*>(p1 + 32));
    const __m128d b2 = _mm_loadu_pd(reinterpret_cast<const double*>(p2 + 32));
    const __m128d b3 = _mm_loadu_pd(reinterpret_cast<const double*>(p3 + 32));
    const __m256d c02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(b0), b2, 1);
    const __m256d c13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(b1), b3, 1);
    *om = _mm256_unpacklo_pd(c02, c13);
    *d = _mm256_unpackhi_pd(c02, c13);
  };
  long k = k0;
  for (; k + 4 <= k1; k += 4) {
    __m256d ax, az, avx, avz, aom, ad, bx, bz, bvx, bvz, bom, bd;
    kin4(PI + k, &ax, &az, &avx, &avz, &aom, &ad);
    kin4(PJ + k, &bx, &bz, &bvx, &bvz, &bom, &bd);
    __m256d rx = _mm256_sub_pd(ax, bx);
    rx = SPLASH_SEL(_mm256_cmp_pd(rx, halfL, _CMP_GT_OQ), _mm256_sub_pd(rx, L), rx);
    rx = SPLASH_SEL(_mm256_cmp_pd(rx, nhalfL, _CMP_LT_OQ), _mm256_add_pd(rx, L), rx);
    const __m256d rz = _mm256_sub_pd(az, bz);
    const __m256d ra = _mm256_mul_pd(half, ad), rb = _mm256_mul_pd(half, bd);
    const __m256d d2 = _mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(rz, rz));
    const __m256d sum_r = _mm256_add_pd(ra, rb);
    const __m256d apart = _mm256_or_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(sum_r, sum_r), _CMP_GE_OQ),
                                       _mm256_cmp_pd(d2, zero, _CMP_EQ_OQ));
    const __m256d dist = _mm256_sqrt_pd(d2);
    const __m256d delta = _mm256_sub_pd(sum_r, dist);
    const __m256d inv = _mm256_div_pd(_mm256_set1_pd(1.0), dist);
    const __m256d nhx = _mm256_mul_pd(rx, inv), nhz = _mm256_mul_pd(rz, inv);
    const __m256d dvx = _mm256_sub_pd(avx, bvx), dvz = _mm256_sub_pd(avz, bvz);
    const __m256d delta_dot =
        _mm256_xor_pd(sign, _mm256_add_pd(_mm256_mul_pd(dvx, nhx), _mm256_mul_pd(dvz, nhz)));
    const __m256d nu = kPerPairNu ? _mm256_loadu_pd(in.nu_n + k) : nu_n0;
    __m256d fn = _mm256_add_pd(_mm256_mul_pd(k_n, delta), _mm256_mul_pd(nu, delta_dot));
    if (clamp) fn = SPLASH_SEL(_mm256_cmp_pd(fn, zero, _CMP_LT_OQ), zero, fn);
    const __m256d spin = _mm256_add_pd(_mm256_mul_pd(aom, ra), _mm256_mul_pd(bom, rb));
    const __m256d thx = nhz, thz = _mm256_xor_pd(sign, nhx);
    const __m256d vts =
        _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(dvx, thx), _mm256_mul_pd(dvz, thz)), spin);
    const __m256d fmax =
        _mm256_mul_pd(mu, SPLASH_SEL(_mm256_cmp_pd(fn, zero, _CMP_GT_OQ), fn, zero));
    __m256d fts;
    if constexpr (!kHistory) {
      fts = _mm256_mul_pd(neg_nu_t, vts);
      const __m256d nfmax = _mm256_xor_pd(sign, fmax);
      const __m256d lo = SPLASH_SEL(_mm256_cmp_pd(fts, nfmax, _CMP_LT_OQ), nfmax, fts);
      fts = SPLASH_SEL(_mm256_cmp_pd(fts, fmax, _CMP_GT_OQ), fmax, lo);
    } else {
      double* sp = reinterpret_cast<double*>(in.spring + k);
      const __m256d s01 = _mm256_loadu_pd(sp), s23 = _mm256_loadu_pd(sp + 4);
      const __m256d u0 = _mm256_permute2f128_pd(s01, s23, 0x20);  // sx0 sz0 sx2 sz2
      const __m256d u1 = _mm256_permute2f128_pd(s01, s23, 0x31);  // sx1 sz1 sx3 sz3
      const __m256d sx0 = _mm256_unpacklo_pd(u0, u1), sz0 = _mm256_unpackhi_pd(u0, u1);
      const __m256d sn = _mm256_add_pd(_mm256_mul_pd(sx0, nhx), _mm256_mul_pd(sz0, nhz));
      __m256d sx = _mm256_add_pd(_mm256_sub_pd(sx0, _mm256_mul_pd(sn, nhx)),
                                 _mm256_mul_pd(_mm256_mul_pd(vts, thx), dt));
      __m256d sz = _mm256_add_pd(_mm256_sub_pd(sz0, _mm256_mul_pd(sn, nhz)),
                                 _mm256_mul_pd(_mm256_mul_pd(vts, thz), dt));
      // As ContactKernel: the spring alone shrunk to the cap, then spring + dashpot capped.
      // Most groups of four have no sliding contact: the square roots and divisions of the
      // caps (the slowest instructions here) only where one slides.
      const __m256d fmax2 = _mm256_mul_pd(fmax, fmax);
      __m256d fsx = _mm256_mul_pd(neg_k_t, sx), fsz = _mm256_mul_pd(neg_k_t, sz);
      const __m256d fs2 = _mm256_add_pd(_mm256_mul_pd(fsx, fsx), _mm256_mul_pd(fsz, fsz));
      const __m256d over = _mm256_cmp_pd(fs2, fmax2, _CMP_GT_OQ);
      if (_mm256_movemask_pd(over) != 0) {
        const __m256d scale = _mm256_div_pd(fmax, _mm256_sqrt_pd(fs2));  // used where fs2 > 0
        sx = SPLASH_SEL(over, _mm256_mul_pd(sx, scale), sx);
        sz = SPLASH_SEL(over, _mm256_mul_pd(sz, scale), sz);
        fsx = SPLASH_SEL(over, _mm256_mul_pd(fsx, scale), fsx);
        fsz = SPLASH_SEL(over, _mm256_mul_pd(fsz, scale), fsz);
      }
      const __m256d dash = _mm256_mul_pd(nu_t, vts);
      __m256d ftx = _mm256_sub_pd(fsx, _mm256_mul_pd(dash, thx));
      __m256d ftz = _mm256_sub_pd(fsz, _mm256_mul_pd(dash, thz));
      const __m256d f2 = _mm256_add_pd(_mm256_mul_pd(ftx, ftx), _mm256_mul_pd(ftz, ftz));
      const __m256d slide = _mm256_cmp_pd(f2, fmax2, _CMP_GT_OQ);
      if (_mm256_movemask_pd(slide) != 0) {
        const __m256d scale = _mm256_div_pd(fmax, _mm256_sqrt_pd(f2));
        ftx = SPLASH_SEL(slide, _mm256_mul_pd(ftx, scale), ftx);
        ftz = SPLASH_SEL(slide, _mm256_mul_pd(ftz, scale), ftz);
      }
      fts = _mm256_add_pd(_mm256_mul_pd(ftx, thx), _mm256_mul_pd(ftz, thz));
      sx = _mm256_andnot_pd(apart, sx);  // a separate pair's spring is reset
      sz = _mm256_andnot_pd(apart, sz);
      const __m256d w0 = _mm256_unpacklo_pd(sx, sz);  // sx0 sz0 sx2 sz2
      const __m256d w1 = _mm256_unpackhi_pd(sx, sz);  // sx1 sz1 sx3 sz3
      _mm256_storeu_pd(sp, _mm256_permute2f128_pd(w0, w1, 0x20));
      _mm256_storeu_pd(sp + 4, _mm256_permute2f128_pd(w0, w1, 0x31));
    }
    const __m256d ftx = _mm256_mul_pd(fts, thx), ftz = _mm256_mul_pd(fts, thz);
    _mm256_storeu_pd(out.fx + k,
                     _mm256_andnot_pd(apart, _mm256_add_pd(_mm256_mul_pd(fn, nhx), ftx)));
    _mm256_storeu_pd(out.fz + k,
                     _mm256_andnot_pd(apart, _mm256_add_pd(_mm256_mul_pd(fn, nhz), ftz)));
    _mm256_storeu_pd(out.torque_i + k,
                     _mm256_andnot_pd(apart, _mm256_mul_pd(_mm256_xor_pd(sign, ra), fts)));
    _mm256_storeu_pd(out.torque_j + k,
                     _mm256_andnot_pd(apart, _mm256_mul_pd(_mm256_xor_pd(sign, rb), fts)));
    const __m256d ov = _mm256_andnot_pd(apart, delta);
    _mm256_storeu_pd(out.overlap + k, ov);
    vmax = SPLASH_SEL(_mm256_cmp_pd(ov, vmax, _CMP_GT_OQ), ov, vmax);
    if constexpr (kBranch) {
      _mm256_storeu_pd(out.rx + k, rx);
      _mm256_storeu_pd(out.rz + k, rz);
    }
  }
  alignas(32) double m[4];
  _mm256_store_pd(m, vmax);
  *max_out = std::max({m[0], m[1], m[2], m[3]});
  return k;
}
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
