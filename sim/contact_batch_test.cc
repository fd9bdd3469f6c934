#include "sim/contact_batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace splash::sim {
namespace {

// Pairs of every kind: overlapping (approaching and separating, spinning, sliding and sticking),
// just apart, far apart, across the periodic boundary, and coincident centres.
struct Pairs {
  std::vector<Particle> p;
  std::vector<int32_t> i, j;
  std::vector<double> nu;
  std::vector<Vec2> spring;
};

Pairs MakePairs(int n, double L, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Pairs s;
  for (int k = 0; k < n; ++k) {
    Particle a, b;
    a.d = 0.8 + 0.4 * u(rng);
    b.d = 0.8 + 0.4 * u(rng);
    a.x = L * u(rng);
    a.z = 5 * u(rng);
    const double kind = u(rng);
    const double dist = kind < 0.7    ? 0.5 * (a.d + b.d) * (1 - 0.05 * u(rng))  // touching
                        : kind < 0.9  ? 0.5 * (a.d + b.d) * (1 + 0.2 * u(rng))   // apart
                        : kind < 0.97 ? 0.5 * (a.d + b.d)                        // just touching
                                      : 0.0;                                     // coincident
    const double phi = 2 * M_PI * u(rng);
    b.x = std::fmod(a.x + dist * std::cos(phi) + L, L);  // often across the boundary near 0, L
    b.z = a.z + dist * std::sin(phi);
    a.vx = u(rng) - 0.5;
    a.vz = u(rng) - 0.5;
    b.vx = 3 * (u(rng) - 0.5);
    b.vz = u(rng) - 0.5;
    a.omega = 4 * (u(rng) - 0.5);
    b.omega = 4 * (u(rng) - 0.5);
    s.i.push_back(static_cast<int32_t>(s.p.size()));
    s.p.push_back(a);
    s.j.push_back(static_cast<int32_t>(s.p.size()));
    s.p.push_back(b);
    s.nu.push_back(0.5 + u(rng));
    // Springs from zero to well past the Coulomb cap, so some contacts slide.
    const double big = u(rng) < 0.5 ? 1.0 : 1e-3;
    s.spring.push_back({0.5 * big * (u(rng) - 0.5), 0.5 * big * (u(rng) - 0.5)});
  }
  return s;
}

struct Result {
  std::vector<double> fx, fz, ti, tj, ov, rx, rz;
  std::vector<Vec2> spring;
  double max_overlap = 0;
};

Result RunBatch(const Pairs& s, const ContactOptions& o, double L, bool per_pair_nu, bool branch,
                bool reference, long k0, long k1) {
  Result r;
  const size_t n = s.i.size();
  for (auto* v : {&r.fx, &r.fz, &r.ti, &r.tj, &r.ov, &r.rx, &r.rz}) v->assign(n, -1.0);
  r.spring = s.spring;
  ContactBatchInput in{s.p.data(),      s.i.data(), s.j.data(), per_pair_nu ? s.nu.data() : nullptr,
                       r.spring.data(), L,          1e-2,       o};
  in.reference_only = reference;
  const ContactBatchOutput out{r.fx.data(),
                               r.fz.data(),
                               r.ti.data(),
                               r.tj.data(),
                               r.ov.data(),
                               branch ? r.rx.data() : nullptr,
                               branch ? r.rz.data() : nullptr};
  r.max_overlap = ContactBatch(in, k0, k1, out);
  return r;
}

TEST(ContactBatchTest, ReferenceLoopIsContactKernelAndZeroApart) {
  const double L = 20;
  const Pairs s = MakePairs(400, L, 3);
  ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
  const Result r = RunBatch(s, o, L, false, true, true, 0, 400);
  int touching = 0, apart = 0;
  for (size_t k = 0; k < s.i.size(); ++k) {
    const Particle& a = s.p[s.i[k]];
    const Particle& b = s.p[s.j[k]];
    double rx = a.x - b.x;
    rx -= L * std::round(rx / L);
    if (std::abs(std::hypot(rx, a.z - b.z) - 0.5 * (a.d + b.d)) < 1e-9) continue;  // a tie
    const ContactForce cf = ComputeContact({{a.vx, a.vz}, a.omega, a.d / 2},
                                           {{b.vx, b.vz}, b.omega, b.d / 2}, {rx, a.z - b.z}, o);
    EXPECT_NEAR(r.rx[k], rx, 1e-12);
    if (cf.overlap > 0) {
      ++touching;
      EXPECT_DOUBLE_EQ(r.fx[k], cf.on_m.x) << k;
      EXPECT_DOUBLE_EQ(r.fz[k], cf.on_m.z) << k;
      EXPECT_DOUBLE_EQ(r.ti[k], cf.torque_m) << k;
      EXPECT_DOUBLE_EQ(r.tj[k], cf.torque_n) << k;
      EXPECT_DOUBLE_EQ(r.ov[k], cf.overlap) << k;
    } else {
      ++apart;
      EXPECT_EQ(r.fx[k], 0.0) << k;
      EXPECT_EQ(r.fz[k], 0.0) << k;
      EXPECT_EQ(r.ti[k], 0.0) << k;
      EXPECT_EQ(r.tj[k], 0.0) << k;
      EXPECT_EQ(r.ov[k], 0.0) << k;
    }
  }
  EXPECT_GT(touching, 250);
  EXPECT_GT(apart, 60);
}

// The AVX2 path against the reference, bit for bit, for both tangential laws, constant and
// per-pair damping, clamped and unclamped normal force, with and without the branch vectors, and
// ranges that do not start or end on a multiple of four.
TEST(ContactBatchTest, VectorPathEqualsReferenceBitForBit) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2 here: only the reference runs";
  const double L = 20;
  const Pairs s = MakePairs(1003, L, 7);
  int sliding = 0, dashpot_capped = 0, compared = 0;
  for (const TangentialLaw law :
       {TangentialLaw::kRegularisedCoulomb, TangentialLaw::kCundallStrack})
    for (const bool per_pair_nu : {false, true})
      for (const bool clamp : {true, false})
        for (const bool branch : {false, true})
          for (const auto& [k0, k1] : {std::pair<long, long>{0, 1003}, {5, 998}, {2, 4}}) {
            ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
            o.tangential = law;
            o.clamp_normal = clamp;
            SCOPED_TRACE(::testing::Message()
                         << "law " << static_cast<int>(law) << " nu " << per_pair_nu << " clamp "
                         << clamp << " branch " << branch << " range " << k0 << "-" << k1);
            const Result v = RunBatch(s, o, L, per_pair_nu, branch, false, k0, k1);
            const Result r = RunBatch(s, o, L, per_pair_nu, branch, true, k0, k1);
            ContactOptions no_cap = o;
            no_cap.mu = 1e12;
            const Result u = RunBatch(s, no_cap, L, per_pair_nu, branch, true, k0, k1);
            EXPECT_EQ(v.max_overlap, r.max_overlap);
            for (long k = 0; k < 1003; ++k) {
              ASSERT_EQ(v.fx[k], r.fx[k]) << k;
              ASSERT_EQ(v.fz[k], r.fz[k]) << k;
              ASSERT_EQ(v.ti[k], r.ti[k]) << k;
              ASSERT_EQ(v.tj[k], r.tj[k]) << k;
              ASSERT_EQ(v.ov[k], r.ov[k]) << k;
              ASSERT_EQ(v.spring[k].x, r.spring[k].x) << k;
              ASSERT_EQ(v.spring[k].z, r.spring[k].z) << k;
              if (branch) {
                ASSERT_EQ(v.rx[k], r.rx[k]) << k;
                ASSERT_EQ(v.rz[k], r.rz[k]) << k;
              }
              ++compared;
              // A Cundall-Strack spring capped by the law (changed, not just rotated or reset).
              if (law == TangentialLaw::kCundallStrack && r.ov[k] > 0 &&
                  std::hypot(r.spring[k].x, r.spring[k].z) <
                      0.999 * std::hypot(s.spring[k].x, s.spring[k].z))
                ++sliding;
              // The second cap: the spring within it, spring + dashpot beyond it.
              if (law == TangentialLaw::kCundallStrack && r.ov[k] > 0 &&
                  r.spring[k].x == u.spring[k].x && r.spring[k].z == u.spring[k].z &&
                  std::fabs(r.ti[k]) < 0.999 * std::fabs(u.ti[k]))
                ++dashpot_capped;
            }
          }
  EXPECT_GT(compared, 40000);
  EXPECT_GT(sliding, 100);  // the caps (the masked square roots and divisions) were exercised
  EXPECT_GT(dashpot_capped, 100);
}

}  // namespace
}  // namespace splash::sim
