#include "sim/energy_balance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>

namespace splash::sim {
namespace {

DemOptions Gas() {
  DemOptions o;
  o.length_x = 10;
  o.g_reduced = 0;
  o.contact = ContactOptions::Cited(1.0);
  return o;
}

TEST(EnergyBalanceTest, KineticMomentsMatchTheirDefinitions) {
  // Two grains in bin 4 (z in [1, 1.25)), far apart: rho, <v_x>, T_ij and q^t exactly.
  auto s = DemSystem::Create(
      {{1.0, 1.1, 1.0, 0.5, 0, 1.0, false}, {6.0, 1.2, 3.0, -0.5, 0, 1.0, false}}, Gas());
  ASSERT_TRUE(s) << s.error().message;
  EnergyBalance e(0.25, 8, 10.0);
  e.AddKineticSample(*s);
  const auto p = e.Compute(0.5, 0.0);
  const double m = s->mass(0);
  EXPECT_DOUBLE_EQ(p.rho[4], 2 * m / (10.0 * 0.25));
  EXPECT_DOUBLE_EQ(p.vx[4], 2.0);
  EXPECT_DOUBLE_EQ(p.T_xx[4], 1.0);
  EXPECT_DOUBLE_EQ(p.T_zz[4], 0.25);
  // c = (-1, 0.5) and (1, -0.5): <c_z c_x^2> = 0, <c_z^3> = 0; P^t_zx = rho <c_x c_z> = -0.5 rho.
  EXPECT_NEAR(p.q_t_zxx[4], 0.0, 1e-15);
  EXPECT_NEAR(p.q_t_zzz[4], 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(p.P_t_zx[4], -0.5 * p.rho[4]);
  EXPECT_EQ(p.rho[3], 0.0);
  // gamma over the window: -(g~/2) sum v_z^3 / sum v_z^2 = 0 (symmetric v_z).
  EXPECT_NEAR(e.WindowGamma(1.0, 1.25, 0.5, true), 0.0, 1e-15);
}

TEST(EnergyBalanceTest, ContactTermsUseDeltaLineWeightsAndHalfTheDissipationPerGrain) {
  std::vector<Particle> p = {{1.0, 1.1, 0.2, -1.0, 0, 1.0, false},
                             {1.1, 0.6, 0.0, 1.0, 0, 1.0, false}};
  EnergyBalance e(0.25, 8, 10.0);
  const Vec2 r{-0.1, 0.5}, f{0.3, 2.0};  // force on m (upper) from n
  e.AddContact(0, 1, r, f, p);
  e.EndContactStep();
  const auto q = e.Compute(0.5, 0.0);
  const double vol = 10.0 * 0.25;
  // Segment z in [0.6, 1.1]: fractions 0.3 (bin 2), 0.5 (bin 3), 0.2 (bin 4).
  EXPECT_NEAR(q.P_c_zz[2], 0.3 * f.z * r.z / vol, 1e-15);
  EXPECT_NEAR(q.P_c_zz[3], 0.5 * f.z * r.z / vol, 1e-15);
  EXPECT_NEAR(q.P_c_zz[4], 0.2 * f.z * r.z / vol, 1e-15);
  EXPECT_NEAR(q.P_c_zx[3], 0.5 * f.x * r.z / vol, 1e-15);
  // Integral of P^c over the bins: F_j r_i / (A) for one contact (independent of dz).
  double sum = 0;
  for (double v : q.P_c_zz) sum += v * 0.25;
  EXPECT_NEAR(sum, f.z * r.z / 10.0, 1e-15);
  // Gamma^coll_zz: -F_z (v^m_z - v^n_z)/2 to the bins of m (4) and n (2).
  const double g = -0.5 * f.z * (-1.0 - 1.0) / vol;
  EXPECT_NEAR(q.gamma_coll_zz[4], g, 1e-15);
  EXPECT_NEAR(q.gamma_coll_zz[2], g, 1e-15);
  EXPECT_GT(g, 0);  // approaching grains lose energy
  // Contacts with glued grains are external: ignored.
  p[1].fixed = true;
  EnergyBalance e2(0.25, 8, 10.0);
  e2.AddContact(0, 1, r, f, p);
  e2.EndContactStep();
  EXPECT_EQ(e2.Compute(0.5, 0.0).P_c_zz[3], 0.0);
}

TEST(EnergyBalanceTest, SerialisesExactly) {
  std::vector<Particle> p = {{1.0, 1.1, 0.2, -1.0, 0, 1.0, false},
                             {1.1, 0.6, 0.0, 1.0, 0, 1.0, false}};
  EnergyBalance e(0.25, 8, 10.0), back;
  e.AddContact(0, 1, {-0.1, 0.5}, {0.3, 2.0}, p);
  e.EndContactStep();
  ASSERT_TRUE(back.Deserialise(e.Serialise()));
  EXPECT_EQ(back.Serialise(), e.Serialise());
  EXPECT_FALSE(back.Deserialise({1.0, 2.0}));
}

TEST(EnergyBalanceTest, DifferencesOfCumulativeSumsAreTheBlockAccumulations) {
  // (A then B).Minus(A) has the same profiles as B accumulated alone.
  std::vector<Particle> p = {{1.0, 1.1, 0.2, -1.0, 0, 1.0, false},
                             {1.1, 0.6, 0.0, 1.0, 0, 1.0, false}};
  auto sa = DemSystem::Create(
      {{1.0, 1.1, 1.0, 0.5, 0, 1.0, false}, {6.0, 1.2, 3.0, -0.5, 0, 1.0, false}}, Gas());
  auto sb = DemSystem::Create(
      {{1.0, 0.9, -1.0, 0.25, 0, 1.0, false}, {6.0, 1.7, 2.0, 1.5, 0, 1.0, false}}, Gas());
  ASSERT_TRUE(sa && sb);
  EnergyBalance total(0.25, 8, 10.0), only_b(0.25, 8, 10.0);
  total.AddKineticSample(*sa);
  total.AddContact(0, 1, {-0.1, 0.5}, {0.3, 2.0}, p);
  total.EndContactStep();
  const EnergyBalance mark = total;
  for (EnergyBalance* e : {&total, &only_b}) {
    e->AddKineticSample(*sb);
    e->AddKineticSample(*sa);
    e->AddContact(1, 0, {0.1, -0.5}, {-1.0, 0.5}, p);
    e->EndContactStep();
  }
  const EnergyBalance diff = total.Minus(mark);
  EXPECT_EQ(diff.kinetic_samples(), 2);
  EXPECT_EQ(diff.contact_steps(), 1);
  const auto a = diff.Compute(0.5, 0.0), b = only_b.Compute(0.5, 0.0);
  for (const ProfileColumn& c : ProfileColumns()) {
    const auto& va = a.*c.member;
    const auto& vb = b.*c.member;
    ASSERT_EQ(va.size(), vb.size()) << c.name;
    for (size_t k = 0; k < va.size(); ++k) {
      if (std::isnan(vb[k])) {
        EXPECT_TRUE(std::isnan(va[k])) << c.name << " bin " << k;
      } else {
        EXPECT_NEAR(va[k], vb[k], 1e-12 * (1 + std::fabs(vb[k]))) << c.name << " bin " << k;
      }
    }
  }
}

TEST(EnergyBalanceTest, FluctuationPairingSubtractsTheBinMeanVelocities) {
  // Grains at z = 1.1 (bin 4) and 0.6 (bin 2) moving at their bins' mean velocities (0.2 and
  // 0): c = 0 for both, so Gamma^coll_xx[c] and the particle-centre q^c_zxx vanish, while
  // Gamma^coll_xx[v] = -F_x (0.2 - 0) / 2 per grain and the field-point q^c does not.
  auto kin = DemSystem::Create(
      {{1.0, 1.1, 0.2, 0.0, 0, 1.0, false}, {6.0, 0.6, 0.0, 0.0, 0, 1.0, false}}, Gas());
  ASSERT_TRUE(kin);
  std::vector<Particle> p = {{1.0, 1.1, 0.2, 0.0, 0, 1.0, false},
                             {1.0, 0.6, 0.0, 0.0, 0, 1.0, false}};
  EnergyBalance e(0.25, 8, 10.0);
  e.AddKineticSample(*kin);
  const Vec2 f{0.3, 2.0}, r{0.0, 0.5};
  e.AddContact(0, 1, r, f, p);
  e.EndContactStep();
  const auto pr = e.Compute(0.5, 0.0);
  const double vol = 10.0 * 0.25;
  EXPECT_DOUBLE_EQ(pr.vx[4], 0.2);
  EXPECT_DOUBLE_EQ(pr.vx[2], 0.0);
  EXPECT_DOUBLE_EQ(pr.gamma_coll_xx[4], -0.5 * 0.3 * 0.2 / vol);
  EXPECT_DOUBLE_EQ(pr.gamma_coll_xx[2], -0.5 * 0.3 * 0.2 / vol);
  for (int b = 0; b < 8; ++b) {
    EXPECT_NEAR(pr.gamma_coll_xx_c[b], 0.0, 1e-15) << b;
    EXPECT_NEAR(pr.q_c_zxx_centre[b], 0.0, 1e-15) << b;
  }
  // Field-point q^c in bin 4 (weight 0.1/0.5 of the branch): raw uses (v^m + v^n)/2 = 0.1.
  EXPECT_NEAR(pr.q_c_zxx[4], 0.2 * f.x * r.z * 0.1 / vol - pr.P_c_zx[4] * 0.2, 1e-15);
  EXPECT_GT(std::fabs(pr.q_c_zxx[4]), 1e-4);
  // The two shear works split the total one.
  for (int b = 0; b < 8; ++b) {
    EXPECT_NEAR(pr.w_shear_kinetic[b] + pr.w_shear_contact[b], pr.w_shear[b], 1e-15) << b;
  }
  // The band sums survive serialisation and differences.
  EnergyBalance back;
  ASSERT_TRUE(back.Deserialise(e.Serialise()));
  EXPECT_EQ(back.Compute(0.5, 0.0).gamma_coll_xx_c, pr.gamma_coll_xx_c);
  const auto zero = e.Minus(e).Compute(0.5, 0.0);
  for (int b = 0; b < 8; ++b) EXPECT_EQ(zero.gamma_coll_xx_c[b], 0.0);
}

// Random grains (small, so they never touch) in z in [0, 2) and random contacts between them
// (branch vectors < 1.2 d), fed to every balance in `es`.
void FeedRandomColumn(std::vector<EnergyBalance*> es) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0, 10), uz(0, 2), uv(-1, 1);
  std::vector<Particle> p;
  for (int i = 0; i < 400; ++i) {
    const double z = uz(rng);
    p.push_back({ux(rng), z, 2 * z * z + 0.3 * uv(rng), 0.4 * uv(rng), 0, 0.02, false});
  }
  auto s = DemSystem::Create(p, Gas());
  ASSERT_TRUE(s) << s.error().message;
  for (EnergyBalance* e : es) e->AddKineticSample(*s);
  for (int c = 0; c < 600; ++c) {
    const int m = static_cast<int>(rng() % p.size()), n = static_cast<int>(rng() % p.size());
    if (m == n || std::fabs(p[m].z - p[n].z) > 1.2) continue;
    const Vec2 r{p[m].x - p[n].x, p[m].z - p[n].z}, f{uv(rng), uv(rng)};
    for (EnergyBalance* e : es) e->AddContact(m, n, r, f, p);
  }
  for (EnergyBalance* e : es) e->EndContactStep();
}

TEST(EnergyBalanceTest, SubBinsAverageToTheProfileBinsAndKeepTheBinFreeQuantities) {
  // refine = 4 on bins of d/4 against the same sums on bins of d/16 (refine 1) and on bins of
  // d/4 (refine 1): the x-balance terms are the sub-bin means, the vertical balance and the
  // pooled quantities are those of the profile bins.
  EnergyBalance sub(0.25, 8, 10.0, 4), fine(0.0625, 32, 10.0), coarse(0.25, 8, 10.0);
  FeedRandomColumn({&sub, &fine, &coarse});
  const auto a = sub.Compute(0.5, 0.0), f = fine.Compute(0.5, 0.0), c = coarse.Compute(0.5, 0.0);
  ASSERT_EQ(a.z.size(), 8u);
  ASSERT_EQ(f.z.size(), 32u);
  using P = EnergyBalance::Profiles;
  for (auto col : {&P::rho, &P::P_c_zx, &P::P_t_zx, &P::q_c_zxx, &P::q_t_zxx, &P::gamma_coll_xx,
                   &P::gamma_coll_zz, &P::gamma_drag_xx, &P::w_shear, &P::gamma_coll_xx_c,
                   &P::q_c_zxx_centre, &P::e2_rhs, &P::e2c_rhs}) {
    for (int k = 0; k < 8; ++k) {
      double mean = 0;
      for (int j = 0; j < 4; ++j) mean += (f.*col)[4 * k + j] / 4;
      EXPECT_NEAR((a.*col)[k], mean, 1e-12 * (1 + std::fabs(mean))) << "bin " << k;
    }
  }
  double coll_a = 0, coll_c = 0, pc_a = 0, pc_c = 0;
  for (int k = 0; k < 8; ++k) {
    // The vertical balance stays on the profile bins.
    EXPECT_NEAR(a.q_t_zzz[k], c.q_t_zzz[k], 1e-12 * (1 + std::fabs(c.q_t_zzz[k]))) << "bin " << k;
    EXPECT_NEAR(a.q_c_zzz[k], c.q_c_zzz[k], 1e-12 * (1 + std::fabs(c.q_c_zzz[k]))) << "bin " << k;
    EXPECT_NEAR(a.gamma_drag_zz[k], c.gamma_drag_zz[k], 1e-12 * (1 + std::fabs(c.gamma_drag_zz[k])))
        << "bin " << k;
    EXPECT_NEAR(a.e1_rhs[k], c.e1_rhs[k], 1e-12 * (1 + std::fabs(c.e1_rhs[k]))) << "bin " << k;
    EXPECT_NEAR(a.T_zz[k], c.T_zz[k], 1e-12 * (1 + std::fabs(c.T_zz[k]))) << "bin " << k;
    // Pooled per-mass quantities do not depend on the sub-bins.
    EXPECT_NEAR(a.vx[k], c.vx[k], 1e-12) << "bin " << k;
    EXPECT_NEAR(a.gamma_z[k], c.gamma_z[k], 1e-12) << "bin " << k;
    EXPECT_NEAR(a.m_above[k], c.m_above[k], 1e-12) << "bin " << k;
    coll_a += a.gamma_coll_ii[k];
    coll_c += c.gamma_coll_ii[k];
    pc_a += a.P_c_zz[k];
    pc_c += c.P_c_zz[k];
  }
  // Bin-free integrals (model.md 6.9): int Gamma^coll[v] dz and int P^c dz.
  EXPECT_NEAR(coll_a, coll_c, 1e-12 * std::fabs(coll_c));
  EXPECT_NEAR(pc_a, pc_c, 1e-12 * std::fabs(pc_c));
  // A window on bin edges pools the same grains (edges inside bins are shared out in proportion
  // to the overlap, which the sub-bins make finer).
  EXPECT_NEAR(sub.WindowGamma(0.25, 1.75, 0.5, true), coarse.WindowGamma(0.25, 1.75, 0.5, true),
              1e-12);
  // The sub-bins survive a round trip; accumulators with the older 5-value header (no sub-bins)
  // still load, as one sub-bin per bin.
  EnergyBalance back;
  ASSERT_TRUE(back.Deserialise(sub.Serialise()));
  EXPECT_EQ(back.refine(), 4);
  EXPECT_EQ(back.Serialise(), sub.Serialise());
  std::vector<double> old = coarse.Serialise();
  old.erase(old.begin() + 5);
  ASSERT_TRUE(back.Deserialise(old));
  EXPECT_EQ(back.refine(), 1);
  EXPECT_EQ(back.Compute(0.5, 0.0).w_shear, c.w_shear);
}

TEST(EnergyBalanceTest, SubBinsRemoveTheBinAveragingErrorOfTheShearWork) {
  // A uniform contact stress P^c_zx = P0 (vertical branches of 0.5 d, evenly spread) under a
  // mean velocity u(z) = z^3 carried by a dense, fluctuation-free column of grains: the exact
  // bin average of W^shear = -P0 u' is -P0 (u(top) - u(bottom)) / dz. The central difference
  // of bin means misses it by O(dz^2 u'''); four sub-bins shrink the error ~16-fold.
  std::vector<Particle> p;
  const int n = 3200;
  for (int i = 0; i < n; ++i) {
    const double z = (i + 0.5) * 3.0 / n;
    p.push_back({std::fmod(i * 0.61803398875, 1.0) * 10, z, z * z * z, 0, 0, 0.01, false});
  }
  auto s = DemSystem::Create(p, Gas());
  ASSERT_TRUE(s) << s.error().message;
  std::vector<Particle> ends;
  for (int i = 0; i < 2000; ++i) {
    const double z = -0.5 + (i + 0.5) * 4.0 / 2000;
    ends.push_back({0, z + 0.5, 0, 0, 0, 0.01, false});
    ends.push_back({0, z, 0, 0, 0, 0.01, false});
  }
  EnergyBalance one(0.25, 12, 10.0), four(0.25, 12, 10.0, 4);
  for (EnergyBalance* e : {&one, &four}) {
    e->AddKineticSample(*s);
    for (int i = 0; i < 2000; ++i) e->AddContact(2 * i, 2 * i + 1, {0, 0.5}, {1.0, 0}, ends);
    e->EndContactStep();
  }
  const auto a = one.Compute(0.5, 0.0), b = four.Compute(0.5, 0.0);
  double err1 = 0, err4 = 0;
  for (int k = 2; k < 10; ++k) {  // interior bins, uniform stress
    const double p0 = a.P_c_zx[k];
    ASSERT_NEAR(b.P_c_zx[k], p0, 1e-12);
    const double lo = k * 0.25, hi = lo + 0.25;
    const double exact = -p0 * (hi * hi * hi - lo * lo * lo) / 0.25;
    err1 = std::max(err1, std::fabs(a.w_shear[k] - exact) / std::fabs(exact));
    err4 = std::max(err4, std::fabs(b.w_shear[k] - exact) / std::fabs(exact));
  }
  EXPECT_GT(err1, 3e-3);  // the error the sub-bins are there to remove is really there
  EXPECT_LT(err4, err1 / 8);
}

TEST(EnergyBalanceTest, BlockStandardErrorIsTheSpreadOverRootN) {
  std::vector<EnergyBalance::Profiles> blocks(3);
  const double rho[3][2] = {{1, 4}, {2, NAN}, {3, 5}};
  for (int b = 0; b < 3; ++b) {
    blocks[b].z = {0.125, 0.375};
    for (const ProfileColumn& c : ProfileColumns()) (blocks[b].*c.member).assign(2, 0.0);
    blocks[b].rho = {rho[b][0], rho[b][1]};
  }
  const auto se = BlockStandardErrors(blocks);
  EXPECT_DOUBLE_EQ(se.rho[0], 1.0 / std::sqrt(3.0));             // sd 1 over 3 blocks
  EXPECT_DOUBLE_EQ(se.rho[1], std::sqrt(0.5) / std::sqrt(2.0));  // NaN block left out
  EXPECT_EQ(se.T[0], 0.0);
  EXPECT_EQ(se.z, blocks[0].z);
  // A name appears once per column.
  std::set<std::string> names;
  for (const ProfileColumn& c : ProfileColumns())
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
}

}  // namespace
}  // namespace splash::sim
